// The disparity thread (depth_worker.hpp).
#include "depth/depth_worker.hpp"

#include <chrono>

namespace tars::depth
{

DepthWorker::DepthWorker(const StereoRectification &rect, const DepthOptions &opt)
    : depth_(rect, opt)
{
    thread_ = std::thread([this] { run(); });
}

DepthWorker::~DepthWorker()
{
    {
        std::lock_guard<std::mutex> l(mu_);
        stop_ = true;
    }
    cv_in_.notify_all();
    thread_.join();
}

void DepthWorker::submit(const cv::Mat &left, const cv::Mat &right, int64_t t_us, long index,
                         const double *joints)
{
    auto in = std::make_unique<Input>();
    left.copyTo(in->img[0]);
    right.copyTo(in->img[1]);
    in->t_us = t_us;
    in->index = index;
    if (joints) {
        for (int j = 0; j < 6; j++)
            in->joints[j] = joints[j];
        in->has_joints = true;
    }
    {
        std::lock_guard<std::mutex> l(mu_);
        if (pending_)
            skipped_++;
        pending_ = std::move(in);
    }
    cv_in_.notify_one();
}

void DepthWorker::run()
{
    for (;;) {
        std::unique_ptr<Input> in;
        {
            std::unique_lock<std::mutex> l(mu_);
            cv_in_.wait(l, [this] { return stop_ || pending_; });
            if (stop_)
                return;
            in = std::move(pending_);
        }
        auto f = std::make_shared<DepthFrame>();
        std::string err;
        const bool ok = depth_.compute(in->img[0], in->img[1], f.get(), &err);
        f->img[0] = std::move(in->img[0]);
        f->img[1] = std::move(in->img[1]);
        f->t_us = in->t_us;
        f->index = in->index;
        f->has_joints = in->has_joints;
        for (int j = 0; j < 6; j++)
            f->joints[j] = in->joints[j];
        {
            std::lock_guard<std::mutex> l(mu_);
            if (ok) {
                latest_ = std::move(f);
                computed_++;
            } else {
                error_ = err;
            }
        }
        cv_out_.notify_all();
    }
}

std::shared_ptr<const DepthFrame> DepthWorker::wait_for(long min_index, int timeout_ms)
{
    std::unique_lock<std::mutex> l(mu_);
    cv_out_.wait_for(l, std::chrono::milliseconds(timeout_ms),
                     [&] { return latest_ && latest_->index >= min_index; });
    return latest_;
}

std::shared_ptr<const DepthFrame> DepthWorker::latest()
{
    std::lock_guard<std::mutex> l(mu_);
    return latest_;
}

long DepthWorker::computed() const
{
    std::lock_guard<std::mutex> l(mu_);
    return computed_;
}

long DepthWorker::skipped() const
{
    std::lock_guard<std::mutex> l(mu_);
    return skipped_;
}

std::string DepthWorker::last_error() const
{
    std::lock_guard<std::mutex> l(mu_);
    return error_;
}

} // namespace tars::depth
