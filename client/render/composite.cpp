// Overlay-over-video compositing ("over" with a premultiplied source):
//   out = overlay + frame * (1 - alpha)
#include "render/renderer.hpp"

namespace tars::render
{

namespace
{

// Exact round(v / 255) for v in [0, 255*255]: ((v + 128) * 257) >> 16.
inline uint8_t div255(uint32_t v)
{
    return static_cast<uint8_t>(((v + 128) * 257) >> 16);
}

std::string size_str(const cv::Mat &m)
{
    return std::to_string(m.cols) + "x" + std::to_string(m.rows);
}

} // namespace

bool composite(cv::Mat &frame, const Overlay &ov, std::string *err)
{
    if (frame.type() != CV_8UC3) {
        if (err)
            *err = "composite: frame must be 8-bit BGR (CV_8UC3), has " +
                   std::to_string(frame.channels()) + " channel(s) of depth " +
                   std::to_string(frame.depth());
        return false;
    }
    if (ov.bgra.type() != CV_8UC4) {
        if (err)
            *err = "composite: overlay must be CV_8UC4 premultiplied BGRA";
        return false;
    }
    if (frame.size() != ov.bgra.size()) {
        if (err)
            *err =
                "composite: frame is " + size_str(frame) + " but overlay is " + size_str(ov.bgra);
        return false;
    }
    // Outside the renderer's ROI the overlay is all zero: skip it.
    const cv::Rect roi = ov.roi & cv::Rect(0, 0, frame.cols, frame.rows);
    for (int v = roi.y; v < roi.y + roi.height; ++v) {
        uint8_t *f = frame.ptr<uint8_t>(v) + 3 * roi.x;
        const uint8_t *o = ov.bgra.ptr<uint8_t>(v) + 4 * roi.x;
        for (int u = 0; u < roi.width; ++u, f += 3, o += 4) {
            const uint32_t a = o[3];
            if (a == 0)
                continue; // most of the frame: leave the video untouched
            const uint32_t ia = 255 - a;
            f[0] = static_cast<uint8_t>(std::min<uint32_t>(255, o[0] + div255(f[0] * ia)));
            f[1] = static_cast<uint8_t>(std::min<uint32_t>(255, o[1] + div255(f[1] * ia)));
            f[2] = static_cast<uint8_t>(std::min<uint32_t>(255, o[2] + div255(f[2] * ia)));
        }
    }
    return true;
}

} // namespace tars::render
