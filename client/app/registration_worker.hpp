// The live registration error (calib/registration_error.hpp) off the UI
// thread, for the operator's window.
//
//   RegistrationWorker w(200000);             // at most one measurement per 200 ms
//   w.offer(monitor, left_bgr, right_bgr, q);  // copies; never waits for a measurement
//   RegistrationError e = w.latest();          // the newest finished one
//
// Detecting the flange marker's chessboard in both eyes costs more than the
// rest of a UI frame (findChessboardCornersSB, then the classic detector when
// that fails): measured on the UI thread it was over half of the window's
// CPU (docs/performance.md). The error it reports changes with the
// calibration, not from pair to pair, so the window shows the newest
// measurement, a few pairs old. Headless runs measure every pair in line
// instead (pairs.csv has a value per pair).
//
// A measurement is made with the monitor it was offered with; one offered
// before a newer monitor (a registration nudge) is dropped, not shown.
//
// A search that found the marker in neither eye although it should be in
// view (hidden, or no marker on this arm) is the costliest (SB runs after
// the classic detector fails) and is made again only after miss_interval_us:
// by default 5x the interval (1 s in the window). A new monitor looks at
// once.
#pragma once

#include "calib/registration_error.hpp"

#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <thread>

namespace tars::client
{

class RegistrationWorker
{
  public:
    explicit RegistrationWorker(int64_t min_interval_us, int64_t miss_interval_us = -1);
    ~RegistrationWorker(); // stops and joins the thread
    RegistrationWorker(const RegistrationWorker &) = delete;
    RegistrationWorker &operator=(const RegistrationWorker &) = delete;

    // Starts measuring this pair when the thread is idle and min_interval_us
    // (after a miss: miss_interval_us) has passed since the last start;
    // otherwise does nothing. False: not taken.
    bool offer(std::shared_ptr<const calib::RegistrationMonitor> monitor, const cv::Mat &left,
               const cv::Mat &right, const kin::JointVector &q);
    // The newest measurement made with the newest monitor offered (none
    // yet: nothing seen, nothing untrusted).
    calib::RegistrationError latest() const;
    long measured() const;

  private:
    void run();

    const int64_t min_interval_us_, miss_interval_us_;
    bool missed_ = false; // the last measurement searched and found nothing
    mutable std::mutex mu_;
    std::condition_variable cv_;
    struct Job {
        std::shared_ptr<const calib::RegistrationMonitor> monitor;
        cv::Mat img[2];
        kin::JointVector q;
    };
    std::unique_ptr<Job> job_;
    bool busy_ = false, stop_ = false;
    int64_t last_start_us_ = INT64_MIN / 2;
    std::shared_ptr<const calib::RegistrationMonitor> newest_monitor_;
    calib::RegistrationError latest_;
    long measured_ = 0;
    std::thread thread_;
};

} // namespace tars::client
