// An off-screen OpenGL context behind a small interface, so the renderer
// does not care how it was made. OSMesa is the backend today
// (gl_context_osmesa.cpp, the only file that calls OSMesa); Mesa 25.1 removed
// OSMesa, so an EGL surfaceless + FBO backend is meant to slot in here.
//
// The context offers legacy/compatibility GL (1.x-2.x fixed function).
#pragma once

#include <cstdint>
#include <memory>
#include <string>

namespace tars::render {

class GlContext {
public:
    virtual ~GlContext() = default;
    // Binds the context to the calling thread. Must be called before any GL
    // call (a context is used by one thread at a time).
    virtual bool make_current(std::string *err) = 0;
    // Changes the drawable size (keeps GL objects such as display lists).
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
};

// RGBA8 colour + 24-bit depth. Null + *err on failure.
std::unique_ptr<GlContext> make_osmesa_context(int width, int height, std::string *err);

} // namespace tars::render
