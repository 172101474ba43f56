#include "png_sink.hpp"
#include "registration_hook.hpp"

#include <opencv2/imgcodecs.hpp>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace tars::client
{

bool write_png(const std::string &path, const cv::Mat &bgr, std::string *err)
{
    std::string tmp = path + ".tmp.png";
    bool ok = false;
    try {
        ok = cv::imwrite(tmp, bgr);
    } catch (const cv::Exception &e) {
        *err = path + ": " + e.what();
        return false;
    }
    if (!ok || std::rename(tmp.c_str(), path.c_str()) != 0) {
        *err = path + ": cannot write (" + std::strerror(errno) + ")";
        std::remove(tmp.c_str());
        return false;
    }
    return true;
}

bool PngSink::open(const std::string &dir, long every, bool save_raw, std::string *err)
{
    dir_ = dir;
    every_ = every > 0 ? every : 1;
    save_raw_ = save_raw;
    return log_.open(dir + "/pairs.csv", err);
}

bool PngSink::consume(const PairWork &w, bool pixels, std::string *err)
{
    const tars::joint_state_t *js = w.js ? &*w.js : nullptr;
    double reg_px[2];
    registration_columns(w.reg, reg_px);
    // Logged all the same when not written: latency statistics want every pair.
    if (!pixels)
        return log_.append(*w.msg, js, w.composited_us, false, err, reg_px);
    const long long id = static_cast<long long>(w.msg->pair_id);
    char name[96];
    bool ok = true;
    if (w.layout != tars::render::Layout::Separate) {
        std::snprintf(name, sizeof name, "/pair_%06lld_%s.png", id,
                      tars::render::layout_name(w.layout));
        ok = write_png(dir_ + name, w.packed, err);
    }
    for (int e = 0; e < 2 && ok; e++) {
        std::snprintf(name, sizeof name, "/pair_%06lld_%s.png", id, e ? "right" : "left");
        if (w.layout == tars::render::Layout::Separate)
            ok = write_png(dir_ + name, w.img[e], err);
        if (ok && save_raw_) {
            std::snprintf(name, sizeof name, "/pair_%06lld_%s_raw.png", id, e ? "right" : "left");
            ok = write_png(dir_ + name, w.raw[e], err);
        }
    }
    if (ok)
        ok = log_.append(*w.msg, js, w.composited_us, true, err, reg_px);
    if (ok)
        written_++;
    return ok;
}

} // namespace tars::client
