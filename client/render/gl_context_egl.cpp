// The EGL backend of GlContext: every EGL call of the project is here.
//
// Mesa's surfaceless platform (EGL_MESA_platform_surfaceless) gives a GL
// context with no window system and no surface at all; we render into a
// framebuffer object (RGBA8 colour + 24-bit depth renderbuffers) instead of
// a drawable. Desktop GL is bound (eglBindAPI(EGL_OPENGL_API)) with a
// compatibility profile, so the renderer's fixed-function code runs as on
// OSMesa. On Debian 12 this is libEGL (glvnd) + libegl-mesa0 -> llvmpipe.
//
// FBO rows: window row 0 is the bottom row of the FBO, and glReadPixels
// returns rows bottom-up from y, exactly as OSMesa with OSMESA_Y_UP; the
// renderer's projection relies on that, so both backends give the same image.
#include "render/gl_context.hpp"

#ifdef TARS_HAVE_EGL

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/glext.h>

#include <cstdio>
#include <cstring>
#include <mutex>
#include <vector>

namespace tars::render
{

namespace
{

constexpr int kMaxSide = 16384; // llvmpipe's limit per side

std::string egl_error_str(EGLint e)
{
    char buf[32];
    std::snprintf(buf, sizeof buf, "0x%04x", static_cast<unsigned>(e));
    return buf;
}

void *egl_proc(const char *name)
{
    return reinterpret_cast<void *>(eglGetProcAddress(name));
}

bool has_ext(const char *list, const char *ext)
{
    if (!list)
        return false;
    const size_t n = std::strlen(ext);
    for (const char *p = list; (p = std::strstr(p, ext)) != nullptr; p += n)
        if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0'))
            return true;
    return false;
}

// One surfaceless EGLDisplay per process, initialized on first use and never
// terminated: eglTerminate would pull it from under every other context.
EGLDisplay surfaceless_display(std::string *err)
{
    static std::mutex mu;
    static EGLDisplay dpy = EGL_NO_DISPLAY;
    static std::string init_err;
    std::lock_guard<std::mutex> lock(mu);
    if (dpy != EGL_NO_DISPLAY)
        return dpy;
    if (!init_err.empty()) { // a failure does not get better on retry
        *err = init_err;
        return EGL_NO_DISPLAY;
    }
    default_llvmpipe_threads();
    const char *client_ext = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    if (!has_ext(client_ext, "EGL_MESA_platform_surfaceless") ||
        !has_ext(client_ext, "EGL_EXT_platform_base")) {
        init_err = "egl: EGL_MESA_platform_surfaceless not offered by libEGL (is libegl-mesa0 "
                   "installed?)";
        *err = init_err;
        return EGL_NO_DISPLAY;
    }
    auto get_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
        eglGetProcAddress("eglGetPlatformDisplayEXT"));
    EGLDisplay d = get_display
                       ? get_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr)
                       : EGL_NO_DISPLAY;
    EGLint major = 0, minor = 0;
    if (d == EGL_NO_DISPLAY || !eglInitialize(d, &major, &minor)) {
        init_err = "egl: cannot initialize the surfaceless display (EGL error " +
                   egl_error_str(eglGetError()) + ")";
        *err = init_err;
        return EGL_NO_DISPLAY;
    }
    const char *ext = eglQueryString(d, EGL_EXTENSIONS);
    if (!has_ext(ext, "EGL_KHR_surfaceless_context") ||
        !has_ext(ext, "EGL_KHR_no_config_context") || !has_ext(ext, "EGL_KHR_create_context")) {
        init_err = "egl: the driver lacks EGL_KHR_surfaceless_context, "
                   "EGL_KHR_no_config_context or EGL_KHR_create_context";
        *err = init_err;
        return EGL_NO_DISPLAY;
    }
    dpy = d;
    return dpy;
}

// Framebuffer-object entry points (GL 3.0 / ARB_framebuffer_object); only
// this backend needs them.
struct FboFunctions {
    PFNGLGENFRAMEBUFFERSPROC GenFramebuffers = nullptr;
    PFNGLDELETEFRAMEBUFFERSPROC DeleteFramebuffers = nullptr;
    PFNGLBINDFRAMEBUFFERPROC BindFramebuffer = nullptr;
    PFNGLGENRENDERBUFFERSPROC GenRenderbuffers = nullptr;
    PFNGLDELETERENDERBUFFERSPROC DeleteRenderbuffers = nullptr;
    PFNGLBINDRENDERBUFFERPROC BindRenderbuffer = nullptr;
    PFNGLRENDERBUFFERSTORAGEPROC RenderbufferStorage = nullptr;
    PFNGLFRAMEBUFFERRENDERBUFFERPROC FramebufferRenderbuffer = nullptr;
    PFNGLCHECKFRAMEBUFFERSTATUSPROC CheckFramebufferStatus = nullptr;

    bool load(std::string *err)
    {
#define TARS_FBO_LOAD(name)                                                                        \
    name = reinterpret_cast<decltype(name)>(eglGetProcAddress("gl" #name));                        \
    if (!name) {                                                                                   \
        *err = "egl: GL function gl" #name " not found (no framebuffer objects)";                  \
        return false;                                                                              \
    }
        TARS_FBO_LOAD(GenFramebuffers)
        TARS_FBO_LOAD(DeleteFramebuffers)
        TARS_FBO_LOAD(BindFramebuffer)
        TARS_FBO_LOAD(GenRenderbuffers)
        TARS_FBO_LOAD(DeleteRenderbuffers)
        TARS_FBO_LOAD(BindRenderbuffer)
        TARS_FBO_LOAD(RenderbufferStorage)
        TARS_FBO_LOAD(FramebufferRenderbuffer)
        TARS_FBO_LOAD(CheckFramebufferStatus)
#undef TARS_FBO_LOAD
        return true;
    }
};

class EglContext final : public GlContext
{
  public:
    EglContext(EGLDisplay dpy, EGLContext ctx) : dpy_(dpy), ctx_(ctx) {}
    ~EglContext() override
    {
        // Made current here for the deletes, then released: whatever GL
        // context this thread uses next must be made current again.
        if (fbo_ && eglMakeCurrent(dpy_, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx_)) {
            fb_.DeleteFramebuffers(1, &fbo_);
            fb_.DeleteRenderbuffers(2, rb_);
        }
        eglMakeCurrent(dpy_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
        eglDestroyContext(dpy_, ctx_);
        forget_current_on_this_thread();
    }
    EglContext(const EglContext &) = delete;
    EglContext &operator=(const EglContext &) = delete;

    // Second construction step, with the context current.
    bool init(int w, int h, std::string *err)
    {
        if (!make_current_only(err))
            return false;
        if (!load_gl_functions(egl_proc, "egl", &gl_, err) || !fb_.load(err))
            return false;
        fb_.GenFramebuffers(1, &fbo_);
        fb_.GenRenderbuffers(2, rb_);
        fb_.BindFramebuffer(GL_FRAMEBUFFER, fbo_);
        return resize(w, h, err);
    }

    bool make_current(std::string *err) override
    {
        if (!make_current_only(err))
            return false;
        // The FBO binding is context state; bind it anyway in case someone
        // else drew with this context into another framebuffer.
        fb_.BindFramebuffer(GL_FRAMEBUFFER, fbo_);
        return true;
    }

    bool resize(int w, int h, std::string *err) override
    {
        if (w <= 0 || h <= 0 || w > kMaxSide || h > kMaxSide) {
            *err = "egl: cannot make a " + std::to_string(w) + "x" + std::to_string(h) +
                   " framebuffer";
            return false;
        }
        if (w == w_ && h == h_)
            return make_current(err);
        if (!make_current(err))
            return false;
        fb_.BindRenderbuffer(GL_RENDERBUFFER, rb_[0]);
        fb_.RenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, w, h);
        fb_.BindRenderbuffer(GL_RENDERBUFFER, rb_[1]);
        fb_.RenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, w, h);
        fb_.BindRenderbuffer(GL_RENDERBUFFER, 0);
        fb_.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, rb_[0]);
        fb_.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, rb_[1]);
        GLenum st = fb_.CheckFramebufferStatus(GL_FRAMEBUFFER);
        GLenum e = gl_.GetError();
        if (st != GL_FRAMEBUFFER_COMPLETE || e != GL_NO_ERROR) {
            *err = "egl: " + std::to_string(w) + "x" + std::to_string(h) +
                   " framebuffer incomplete (status " + egl_error_str(static_cast<EGLint>(st)) +
                   ", GL error " + std::to_string(e) + ")";
            return false;
        }
        w_ = w;
        h_ = h;
        return true;
    }

    int width() const override
    {
        return w_;
    }
    int height() const override
    {
        return h_;
    }

    const uint8_t *read_pixels(int x, int y, int w, int h, int *stride_px,
                               std::string *err) override
    {
        if (x < 0 || y < 0 || w <= 0 || h <= 0 || x + w > w_ || y + h > h_) {
            *err = "egl: read box outside the " + std::to_string(w_) + "x" + std::to_string(h_) +
                   " framebuffer";
            return nullptr;
        }
        read_.resize(static_cast<size_t>(w) * h * 4);
        gl_.ReadPixels(x, y, w, h, GL_RGBA, GL_UNSIGNED_BYTE, read_.data());
        GLenum e = gl_.GetError();
        if (e != GL_NO_ERROR) {
            *err = "egl: GL error " + std::to_string(e) + " while rendering";
            return nullptr;
        }
        *stride_px = w;
        return read_.data();
    }

    std::string describe() const override
    {
        const GLubyte *r = gl_.GetString ? gl_.GetString(GL_RENDERER) : nullptr;
        return std::string("egl ") + (r ? reinterpret_cast<const char *>(r) : "?");
    }

  private:
    bool make_current_only(std::string *err)
    {
        if (current_on_this_thread())
            return true; // the per-frame case: skip the driver's revalidation
        if (!eglMakeCurrent(dpy_, EGL_NO_SURFACE, EGL_NO_SURFACE, ctx_)) {
            *err = "egl: eglMakeCurrent failed (EGL error " + egl_error_str(eglGetError()) + ")";
            return false;
        }
        set_current_on_this_thread(true);
        return true;
    }

    EGLDisplay dpy_;
    EGLContext ctx_;
    FboFunctions fb_;
    GLuint fbo_ = 0, rb_[2] = {0, 0}; // colour, depth
    int w_ = 0, h_ = 0;
    std::vector<uint8_t> read_; // read_pixels() boxes
};

} // namespace

std::unique_ptr<GlContext> make_egl_context(int width, int height, std::string *err)
{
    std::string local;
    if (!err)
        err = &local;
    if (width <= 0 || height <= 0 || width > kMaxSide || height > kMaxSide) {
        *err = "egl: invalid size " + std::to_string(width) + "x" + std::to_string(height);
        return nullptr;
    }
    EGLDisplay dpy = surfaceless_display(err);
    if (dpy == EGL_NO_DISPLAY)
        return nullptr;
    if (!eglBindAPI(EGL_OPENGL_API)) {
        *err = "egl: eglBindAPI(EGL_OPENGL_API) failed: no desktop GL in this EGL";
        return nullptr;
    }
    // Compatibility profile: the renderer uses fixed-function GL. No config
    // (EGL_KHR_no_config_context): there is no surface to match.
    const EGLint attribs[] = {EGL_CONTEXT_OPENGL_PROFILE_MASK,
                              EGL_CONTEXT_OPENGL_COMPATIBILITY_PROFILE_BIT, EGL_NONE};
    EGLContext ctx = eglCreateContext(dpy, EGL_NO_CONFIG_KHR, EGL_NO_CONTEXT, attribs);
    if (ctx == EGL_NO_CONTEXT) {
        *err = "egl: eglCreateContext (desktop GL, compatibility profile) failed (EGL error " +
               egl_error_str(eglGetError()) + ")";
        return nullptr;
    }
    auto c = std::make_unique<EglContext>(dpy, ctx);
    if (!c->init(width, height, err))
        return nullptr;
    return c;
}

} // namespace tars::render

#else // !TARS_HAVE_EGL

namespace tars::render
{

std::unique_ptr<GlContext> make_egl_context(int, int, std::string *err)
{
    if (err)
        *err = "egl: tars_render was built without EGL (pkg-config egl not found)";
    return nullptr;
}

} // namespace tars::render

#endif
