#include "texture_sink.hpp"

namespace tars::ui
{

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
        tex_ = SDL_CreateTexture(renderer_, SDL_PIXELFORMAT_BGR24, SDL_TEXTUREACCESS_STREAMING,
                                 m.cols, m.rows);
        if (!tex_) {
            *err = std::string("window: SDL_CreateTexture: ") + SDL_GetError();
            return false;
        }
        w_ = m.cols;
        h_ = m.rows;
    }
    if (SDL_UpdateTexture(tex_, nullptr, m.data, static_cast<int>(m.step)) != 0) {
        *err = std::string("window: SDL_UpdateTexture: ") + SDL_GetError();
        return false;
    }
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
