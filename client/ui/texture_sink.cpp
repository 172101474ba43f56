#include "texture_sink.hpp"

#include <opencv2/imgproc.hpp>

namespace tars::ui
{

Uint32 window_pixel_format(SDL_Renderer *r)
{
    SDL_Window *w = r ? SDL_RenderGetWindow(r) : nullptr;
    const Uint32 f = w ? SDL_GetWindowPixelFormat(w) : Uint32(SDL_PIXELFORMAT_UNKNOWN);
    switch (f) {
    case SDL_PIXELFORMAT_ARGB8888:
    case SDL_PIXELFORMAT_RGB888:
    case SDL_PIXELFORMAT_ABGR8888:
    case SDL_PIXELFORMAT_BGR888:
        return f;
    default:
        return SDL_PIXELFORMAT_BGR24;
    }
}

namespace
{

// BGR into the texture's bytes (B G R A or R G B A in memory).
bool upload(SDL_Texture *tex, Uint32 format, const cv::Mat &bgr, std::string *err)
{
    if (format == SDL_PIXELFORMAT_BGR24) {
        if (SDL_UpdateTexture(tex, nullptr, bgr.data, static_cast<int>(bgr.step)) != 0) {
            *err = std::string("window: SDL_UpdateTexture: ") + SDL_GetError();
            return false;
        }
        return true;
    }
    void *px = nullptr;
    int pitch = 0;
    if (SDL_LockTexture(tex, nullptr, &px, &pitch) != 0) {
        *err = std::string("window: SDL_LockTexture: ") + SDL_GetError();
        return false;
    }
    cv::Mat dst(bgr.rows, bgr.cols, CV_8UC4, px, static_cast<size_t>(pitch));
    const bool rgba = format == SDL_PIXELFORMAT_ABGR8888 || format == SDL_PIXELFORMAT_BGR888;
    cv::cvtColor(bgr, dst, rgba ? cv::COLOR_BGR2RGBA : cv::COLOR_BGR2BGRA);
    SDL_UnlockTexture(tex);
    return true;
}

} // namespace

TextureSink::~TextureSink()
{
    if (tex_)
        SDL_DestroyTexture(tex_);
}

bool TextureSink::consume(const tars::client::PairWork &w, bool pixels, std::string *err)
{
    if (!pixels)
        return true;
    const cv::Mat &m = w.packed.empty() ? w.img[eye_ ? 1 : 0] : w.packed;
    if (m.type() != CV_8UC3 || m.empty()) {
        *err = "window: composited image is not 8-bit BGR";
        return false;
    }
    if (!tex_ || m.cols != w_ || m.rows != h_) {
        if (tex_)
            SDL_DestroyTexture(tex_);
        format_ = window_pixel_format(renderer_);
        tex_ = SDL_CreateTexture(renderer_, format_, SDL_TEXTUREACCESS_STREAMING, m.cols, m.rows);
        if (!tex_) {
            *err = std::string("window: SDL_CreateTexture: ") + SDL_GetError();
            return false;
        }
        SDL_SetTextureBlendMode(tex_, SDL_BLENDMODE_NONE); // opaque video, alpha unused
        w_ = m.cols;
        h_ = m.rows;
    }
    if (!upload(tex_, format_, m, err))
        return false;
    pair_id_ = w.msg->pair_id;
    pending_capture_us_ = w.msg->left.capture_us;
    uploads_++;
    return true;
}

void TextureSink::presented(int64_t now_us)
{
    if (pending_capture_us_) {
        // Same host only: capture_us is the server's CLOCK_MONOTONIC.
        latency_.add((now_us - pending_capture_us_) / 1000.0);
        pending_capture_us_ = 0;
    }
}

} // namespace tars::ui
