#include "registration_worker.hpp"

#include <pthread.h>

#include "tars_time.h"

namespace tars::client
{

RegistrationWorker::RegistrationWorker(int64_t min_interval_us, int64_t miss_interval_us)
    : min_interval_us_(min_interval_us),
      miss_interval_us_(miss_interval_us >= 0 ? miss_interval_us : 5 * min_interval_us),
      thread_([this] { run(); })
{
}

RegistrationWorker::~RegistrationWorker()
{
    {
        std::lock_guard<std::mutex> l(mu_);
        stop_ = true;
    }
    cv_.notify_all();
    thread_.join();
}

bool RegistrationWorker::offer(std::shared_ptr<const calib::RegistrationMonitor> monitor,
                               const cv::Mat &left, const cv::Mat &right, const kin::JointVector &q)
{
    const int64_t now = tars_mono_us();
    std::lock_guard<std::mutex> l(mu_);
    if (monitor != newest_monitor_) {
        newest_monitor_ = monitor; // results of an older one are not shown
        latest_ = calib::RegistrationError{};
        missed_ = false; // a new calibration: look at once
    }
    if (busy_ || job_ || now - last_start_us_ < (missed_ ? miss_interval_us_ : min_interval_us_))
        return false;
    auto j = std::make_unique<Job>();
    j->monitor = std::move(monitor);
    j->img[0] = left.clone();
    j->img[1] = right.clone();
    j->q = q;
    job_ = std::move(j);
    last_start_us_ = now;
    cv_.notify_one();
    return true;
}

calib::RegistrationError RegistrationWorker::latest() const
{
    std::lock_guard<std::mutex> l(mu_);
    return latest_;
}

long RegistrationWorker::measured() const
{
    std::lock_guard<std::mutex> l(mu_);
    return measured_;
}

void RegistrationWorker::run()
{
    pthread_setname_np(pthread_self(), "tars-register");
    std::unique_lock<std::mutex> l(mu_);
    for (;;) {
        cv_.wait(l, [this] { return stop_ || job_; });
        if (stop_)
            return;
        std::unique_ptr<Job> j = std::move(job_);
        busy_ = true;
        l.unlock();
        calib::RegistrationError e = j->monitor->measure(j->img[0], j->img[1], j->q);
        l.lock();
        busy_ = false;
        measured_++;
        if (j->monitor == newest_monitor_) {
            latest_ = e;
            missed_ =
                (e.eye[0].predicted || e.eye[1].predicted) && !e.eye[0].seen && !e.eye[1].seen;
        }
    }
}

} // namespace tars::client
