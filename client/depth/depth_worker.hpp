// The disparity pipeline on its own thread, never more than one pair behind.
//
//   DepthWorker w(rect, opt);
//   w.submit(left_bgr, right_bgr, t_us, index, joints);   // never blocks long
//   auto d = w.wait_for(index - 1, 200);                    // this pair's or the previous one
//
// One pending slot: a pair submitted while the thread is busy replaces the
// pair still waiting (it is counted as skipped), so the thread always works
// on the newest pair and a result is at most one pair older than the newest
// submitted. The images are copied at submit (the caller composites into
// its own in place).
#pragma once

#include "depth/stereo_depth.hpp"

#include <condition_variable>
#include <memory>
#include <mutex>
#include <thread>

namespace tars::depth
{

class DepthWorker
{
  public:
    DepthWorker(const StereoRectification &rect, const DepthOptions &opt);
    ~DepthWorker(); // stops and joins the thread
    DepthWorker(const DepthWorker &) = delete;
    DepthWorker &operator=(const DepthWorker &) = delete;

    // joints: the arm at capture (6 values, rad) or null.
    void submit(const cv::Mat &left, const cv::Mat &right, int64_t t_us, long index,
                const double *joints);
    // The newest result once its index is >= min_index, waiting up to
    // timeout_ms; otherwise the newest there is (may be null).
    std::shared_ptr<const DepthFrame> wait_for(long min_index, int timeout_ms);
    std::shared_ptr<const DepthFrame> latest();

    long computed() const;
    long skipped() const;
    // The last error of compute() (empty: none).
    std::string last_error() const;

  private:
    void run();

    StereoDepth depth_;
    mutable std::mutex mu_;
    std::condition_variable cv_in_, cv_out_;
    struct Input {
        cv::Mat img[2];
        int64_t t_us = 0;
        long index = -1;
        double joints[6] = {0, 0, 0, 0, 0, 0};
        bool has_joints = false;
    };
    std::unique_ptr<Input> pending_;
    std::shared_ptr<const DepthFrame> latest_;
    long computed_ = 0, skipped_ = 0;
    std::string error_;
    bool stop_ = false;
    std::thread thread_;
};

} // namespace tars::depth
