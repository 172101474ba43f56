// An off-screen OpenGL context behind a small interface, so the renderer
// does not care how it was made. Two backends:
//   osmesa  gl_context_osmesa.cpp, the only file that calls OSMesa (Mesa
//           25.1 removed OSMesa, so it will not be there forever);
//   egl     gl_context_egl.cpp, EGL on Mesa's surfaceless platform (no
//           display, no window) rendering into a framebuffer object.
// Both offer legacy/compatibility GL (1.x-2.x fixed function), which is what
// the renderer draws with.
//
// GL entry points: the renderer never calls gl* symbols directly. Each
// context resolves the few it needs through its own GetProcAddress into a
// GlFunctions table (gl()). libOSMesa exports its own gl* symbols and so
// does glvnd's libOpenGL; which one a direct call binds to would depend on
// link order, and only one of them dispatches to each backend's context.
#pragma once

#include <GL/gl.h>

#include <cstdint>
#include <memory>
#include <string>

namespace tars::render
{

// The GL 1.x functions the renderer and the backends use, by name without
// the gl prefix.
// One table, laid out by hand (clang-format would staircase it).
// clang-format off
#define TARS_GL_FUNCTIONS(X)                                                                   \
    X(Clear) X(ClearColor) X(ColorMaterial) X(ColorPointer) X(CullFace) X(DepthFunc)          \
    X(Disable) X(DisableClientState) X(DrawElements) X(Enable) X(EnableClientState)           \
    X(FrontFace) X(GetError) X(GetString) X(LightModelfv) X(Lightfv) X(LineWidth)             \
    X(LoadIdentity) X(LoadMatrixd) X(Materialfv) X(MatrixMode) X(NormalPointer)                \
    X(PixelStorei) X(ReadPixels) X(Scissor) X(ShadeModel) X(VertexPointer) X(Viewport)
// clang-format on

struct GlFunctions {
#define TARS_GL_MEMBER(name) decltype(&::gl##name) name = nullptr;
    TARS_GL_FUNCTIONS(TARS_GL_MEMBER)
#undef TARS_GL_MEMBER
};

// Sets LP_NUM_THREADS=0 (llvmpipe rasterizes on the calling thread) unless
// the environment already sets it; both backends call it before creating
// their first context. See docs/rendering.md, Performance.
void default_llvmpipe_threads();

// Fills *out through `get` (a backend's GetProcAddress). False + *err naming
// the first missing function.
bool load_gl_functions(void *(*get)(const char *name), const std::string &backend, GlFunctions *out,
                       std::string *err);

class GlContext
{
  public:
    virtual ~GlContext() = default;
    // Binds the context to the calling thread. Must be called before any GL
    // call (a context is used by one thread at a time).
    virtual bool make_current(std::string *err) = 0;
    // Changes the drawable size (keeps the context and its GL state).
    virtual bool resize(int width, int height, std::string *err) = 0;
    virtual int width() const = 0;
    virtual int height() const = 0;
    // Finishes rendering and returns the colour buffer's pixels in the box
    // (x, y, w, h) of GL window coordinates: RGBA8, *stride_px pixels per
    // row, first row = window row y. Valid until the next call; null + *err
    // on error. Reading only a box matters: software GL is memory bound.
    virtual const uint8_t *read_pixels(int x, int y, int w, int h, int *stride_px,
                                       std::string *err) = 0;
    // A short description for messages/benchmarks (e.g. "osmesa llvmpipe").
    virtual std::string describe() const = 0;
    // This context's GL entry points (valid while it is current).
    const GlFunctions &gl() const
    {
        return gl_;
    }

  protected:
    // Which of our contexts the calling thread made current last. Backends
    // skip their (costly) MakeCurrent when it is this one. Tracked here, not
    // asked of the libraries: OSMesa and Mesa's EGL driver share one GL
    // dispatch (libglapi), so making an EGL context current also switches
    // what OSMesa's entry points draw into, behind OSMesa's back.
    bool current_on_this_thread() const;
    void set_current_on_this_thread(bool current);
    // After releasing the thread's GL binding: none of ours is current.
    static void forget_current_on_this_thread();

    GlFunctions gl_;
};

// RGBA8 colour + 24-bit depth. Null + *err on failure.
std::unique_ptr<GlContext> make_osmesa_context(int width, int height, std::string *err);

// EGL, platform surfaceless (EGL_MESA_platform_surfaceless), desktop GL
// compatibility profile, RGBA8 + 24-bit depth framebuffer object. The
// context is current on the calling thread on return. Null + *err on
// failure (e.g. no EGL driver, or built without EGL).
std::unique_ptr<GlContext> make_egl_context(int width, int height, std::string *err);

// backend: "osmesa", "egl", or "auto" (EGL first, OSMesa if EGL cannot be
// created; *err is then untouched). Null + *err on failure or an unknown
// backend name.
std::unique_ptr<GlContext> make_gl_context(const std::string &backend, int width, int height,
                                           std::string *err);

} // namespace tars::render
