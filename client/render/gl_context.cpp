// Backend-neutral parts of GlContext: the entry-point table loader and the
// backend factory.
#include "render/gl_context.hpp"

#include <cstdlib>
#include <mutex>

namespace tars::render
{

bool load_gl_functions(void *(*get)(const char *name), const std::string &backend, GlFunctions *out,
                       std::string *err)
{
    GlFunctions f;
    // Each entry: look the name up, fail naming it if the driver lacks it.
#define TARS_GL_LOAD(name)                                                                         \
    f.name = reinterpret_cast<decltype(f.name)>(get("gl" #name));                                  \
    if (!f.name) {                                                                                 \
        if (err)                                                                                   \
            *err = backend + ": GL function gl" #name " not found";                                \
        return false;                                                                              \
    }
    TARS_GL_FUNCTIONS(TARS_GL_LOAD)
#undef TARS_GL_LOAD
    *out = f;
    return true;
}

namespace
{
thread_local const GlContext *t_current = nullptr;
} // namespace

void default_llvmpipe_threads()
{
    // Measured on the 2-core target under load (docs/rendering.md,
    // Performance): llvmpipe rasterizing on the calling thread
    // (LP_NUM_THREADS=0) is as fast as its default of one thread per core
    // and up to ~25% faster per stereo pair when the cores are busy: a
    // frame's few small bins cost less than waking threads that must first
    // be scheduled. It also leaves the other core to the rest of the client. Only a default: an
    // LP_NUM_THREADS already in the environment wins. Must run before the
    // first llvmpipe screen is created (the variable is read once).
    static std::once_flag once;
    std::call_once(once, [] { setenv("LP_NUM_THREADS", "0", /*overwrite=*/0); });
}

bool GlContext::current_on_this_thread() const
{
    return t_current == this;
}

void GlContext::set_current_on_this_thread(bool current)
{
    if (current)
        t_current = this;
    else if (t_current == this)
        t_current = nullptr;
}

void GlContext::forget_current_on_this_thread()
{
    t_current = nullptr;
}

std::unique_ptr<GlContext> make_gl_context(const std::string &backend, int width, int height,
                                           std::string *err)
{
    if (backend == "osmesa")
        return make_osmesa_context(width, height, err);
    if (backend == "egl")
        return make_egl_context(width, height, err);
    if (backend == "auto") {
        // EGL is the backend with a future (OSMesa is gone from Mesa 25.1);
        // OSMesa remains the fallback where no EGL driver loads.
        std::string egl_err;
        if (auto c = make_egl_context(width, height, &egl_err))
            return c;
        std::string osm_err;
        if (auto c = make_osmesa_context(width, height, &osm_err))
            return c;
        if (err)
            *err = "gl auto: no backend works (" + egl_err + "; " + osm_err + ")";
        return nullptr;
    }
    if (err)
        *err = "gl backend '" + backend + "' unknown (osmesa, egl or auto)";
    return nullptr;
}

} // namespace tars::render
