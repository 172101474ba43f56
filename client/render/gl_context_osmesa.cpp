// The OSMesa backend of GlContext: every OSMesa call of the project is here.
#include "render/gl_context.hpp"

#include <GL/osmesa.h>

#include <vector>

namespace tars::render
{

namespace
{

// Mesa's software drivers are limited to 16384 pixels per side.
constexpr int kMaxSide = 16384;

void *osmesa_proc(const char *name)
{
    return reinterpret_cast<void *>(OSMesaGetProcAddress(name));
}

class OsmesaContext final : public GlContext
{
  public:
    OsmesaContext(OSMesaContext ctx, int w, int h, const GlFunctions &gl) : ctx_(ctx), w_(w), h_(h)
    {
        gl_ = gl;
        buf_.assign(static_cast<size_t>(w) * h * 4, 0);
    }
    ~OsmesaContext() override
    {
        set_current_on_this_thread(false);
        if (ctx_)
            OSMesaDestroyContext(ctx_);
    }
    OsmesaContext(const OsmesaContext &) = delete;
    OsmesaContext &operator=(const OsmesaContext &) = delete;

    bool make_current(std::string *err) override
    {
        // OSMesaMakeCurrent revalidates the framebuffer even when nothing
        // changed; a Renderer calls this every frame.
        if (current_on_this_thread())
            return true;
        if (!OSMesaMakeCurrent(ctx_, buf_.data(), GL_UNSIGNED_BYTE, w_, h_)) {
            if (err)
                *err = "osmesa: OSMesaMakeCurrent failed for " + std::to_string(w_) + "x" +
                       std::to_string(h_);
            return false;
        }
        // Row 0 of our buffer is GL window row 0 (OSMesa's default Y_UP);
        // the renderer's projection flips y so that memory rows come out in
        // image (top-down) order.
        OSMesaPixelStore(OSMESA_Y_UP, 1);
        set_current_on_this_thread(true);
        return true;
    }

    bool resize(int w, int h, std::string *err) override
    {
        if (w <= 0 || h <= 0 || w > kMaxSide || h > kMaxSide) {
            if (err)
                *err = "osmesa: cannot make a " + std::to_string(w) + "x" + std::to_string(h) +
                       " buffer";
            return false;
        }
        if (w == w_ && h == h_)
            return make_current(err);
        w_ = w;
        h_ = h;
        set_current_on_this_thread(false); // the new buffer must be bound
        buf_.assign(static_cast<size_t>(w) * h * 4, 0);
        return make_current(err);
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
            if (err)
                *err = "osmesa: read box outside the " + std::to_string(w_) + "x" +
                       std::to_string(h_) + " buffer";
            return nullptr;
        }
        // glReadPixels of the box only. glFinish would make gallium's OSMesa
        // copy the whole colour buffer into buf_ (~2 MB per eye per frame).
        read_.resize(static_cast<size_t>(w) * h * 4);
        gl_.ReadPixels(x, y, w, h, GL_RGBA, GL_UNSIGNED_BYTE, read_.data());
        GLenum e = gl_.GetError();
        if (e != GL_NO_ERROR) {
            if (err)
                *err = "osmesa: GL error " + std::to_string(e) + " while rendering";
            return nullptr;
        }
        *stride_px = w;
        return read_.data();
    }

    std::string describe() const override
    {
        const GLubyte *r = gl_.GetString(GL_RENDERER);
        return std::string("osmesa ") + (r ? reinterpret_cast<const char *>(r) : "?");
    }

  private:
    OSMesaContext ctx_;
    int w_, h_;
    std::vector<uint8_t> buf_;  // the drawable OSMesa renders into
    std::vector<uint8_t> read_; // read_pixels() boxes
};

} // namespace

std::unique_ptr<GlContext> make_osmesa_context(int width, int height, std::string *err)
{
    if (width <= 0 || height <= 0 || width > kMaxSide || height > kMaxSide) {
        if (err)
            *err = "osmesa: invalid size " + std::to_string(width) + "x" + std::to_string(height);
        return nullptr;
    }
    default_llvmpipe_threads();
    // Compatibility profile: the renderer uses fixed-function GL.
    const int attribs[] = {OSMESA_FORMAT,
                           OSMESA_RGBA,
                           OSMESA_DEPTH_BITS,
                           24,
                           OSMESA_STENCIL_BITS,
                           0,
                           OSMESA_ACCUM_BITS,
                           0,
                           OSMESA_PROFILE,
                           OSMESA_COMPAT_PROFILE,
                           0};
    OSMesaContext ctx = OSMesaCreateContextAttribs(attribs, nullptr);
    if (!ctx) {
        if (err)
            *err = "osmesa: OSMesaCreateContextAttribs failed (RGBA, 24-bit depth)";
        return nullptr;
    }
    GlFunctions gl;
    if (!load_gl_functions(osmesa_proc, "osmesa", &gl, err)) {
        OSMesaDestroyContext(ctx);
        return nullptr;
    }
    auto c = std::make_unique<OsmesaContext>(ctx, width, height, gl);
    if (!c->make_current(err))
        return nullptr;
    return c;
}

} // namespace tars::render
