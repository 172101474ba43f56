// The window's sink of the frame pipeline: the composited view (one eye or
// a packed stereo layout) uploaded into one SDL streaming texture, recreated
// when its size changes. The window draws the texture and, after
// SDL_RenderPresent, calls presented() so capture -> presented latency is
// measured on what the operator actually saw.
//
// The texture has the window's own 32-bit pixel format when it has one
// (window_pixel_format): the BGR image is converted on upload by OpenCV
// (vectorized), and SDL's software renderer then copies and scales it
// without converting every pixel again through its generic blitter.
#pragma once

#include <SDL.h>

#include <cstdint>

#include "frame_pipeline.hpp"
#include "latency_stats.hpp"

namespace tars::ui
{

// The renderer's window's pixel format when it is a 32-bit one OpenCV can
// write (ARGB8888/RGB888: bytes B G R A; ABGR8888/BGR888: R G B A), else
// SDL_PIXELFORMAT_BGR24 (uploaded as it is).
Uint32 window_pixel_format(SDL_Renderer *r);

class TextureSink : public tars::client::FrameSink
{
  public:
    explicit TextureSink(SDL_Renderer *r) : renderer_(r) {}
    ~TextureSink() override;
    TextureSink(const TextureSink &) = delete;
    TextureSink &operator=(const TextureSink &) = delete;

    void set_eye(int eye)
    {
        eye_ = eye;
    } // for Layout::Separate: 0 left, 1 right
    bool wants_pixels(long) const override
    {
        return true;
    }
    bool consume(const tars::client::PairWork &w, bool pixels, std::string *err) override;

    SDL_Texture *texture() const
    {
        return tex_;
    }
    int width() const
    {
        return w_;
    }
    int height() const
    {
        return h_;
    }
    int64_t pair_id() const
    {
        return pair_id_;
    }
    // After the frame with the newest upload was presented.
    void presented(int64_t now_us);
    const tars::client::LatencyStats &capture_to_presented() const
    {
        return latency_;
    }
    long uploads() const
    {
        return uploads_;
    }

    Uint32 format() const
    {
        return format_;
    }

  private:
    SDL_Renderer *renderer_;
    Uint32 format_ = 0; // of tex_
    SDL_Texture *tex_ = nullptr;
    int w_ = 0, h_ = 0, eye_ = 0;
    int64_t pair_id_ = -1, pending_capture_us_ = 0;
    long uploads_ = 0;
    tars::client::LatencyStats latency_;
};

} // namespace tars::ui
