// The --headless sink of the frame pipeline: every K-th rendered pair as
// PNG files (DIR/pair_NNNNNN_left.png and _right.png, or one
// pair_NNNNNN_<layout>.png; with save_raw also the received video), and one
// pairs.csv line per rendered pair, written or not.
#pragma once

#include <string>

#include "frame_pipeline.hpp"
#include "pair_log.hpp"

namespace tars::client
{

// PNG written to a temporary name and renamed: a reader never sees half a file.
bool write_png(const std::string &path, const cv::Mat &bgr, std::string *err);

class PngSink : public FrameSink
{
  public:
    // Opens DIR/pairs.csv (DIR must exist).
    bool open(const std::string &dir, long every, bool save_raw, std::string *err);
    bool wants_pixels(long index) const override
    {
        return index % every_ == 0;
    }
    bool wants_raw() const override
    {
        return save_raw_;
    }
    bool consume(const PairWork &w, bool pixels, std::string *err) override;
    long written() const
    {
        return written_;
    }

  private:
    std::string dir_;
    long every_ = 1;
    bool save_raw_ = false;
    long written_ = 0;
    PairLog log_;
};

} // namespace tars::client
