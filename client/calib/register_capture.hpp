// What tars-calib register sees over LCM: the joint state, and stereo
// frames taken while the arm holds still at each planned stop (the frame's
// own joint state, sampled at its capture time, says where the arm was).
#pragma once

#include "kin/robot_model.hpp"

#include <lcm/lcm-cpp.hpp>
#include <opencv2/core.hpp>

#include <atomic>
#include <string>
#include <vector>

namespace tars::calib
{

struct StopFrames {
    std::vector<cv::Mat> grey[2];    // frames held at this stop, per eye
    std::vector<kin::JointVector> q; // the joint state of each frame
};

class RegCapture
{
  public:
    explicit RegCapture(lcm::LCM *lcm);
    ~RegCapture();
    // The newest joint state within timeout_s. False on none.
    bool joint_state(double timeout_s, kin::JointVector *q);
    // One frame pair's size within timeout_s (to check the intrinsics).
    bool frame_size(double timeout_s, cv::Size *size, std::string *err);
    // Follows the arm through `stops` (in order) until the last stop has its
    // pairs, or 1 s after `done` is set (the plan ended, perhaps before the
    // last stop): at each stop keeps `per_stop` pairs whose joint state (and
    // the one before) is within tol of the stop.
    std::vector<StopFrames> collect(const std::vector<kin::JointVector> &stops, int per_stop,
                                    const std::atomic<bool> &done, const std::atomic<bool> &stop);
    std::string last_error() const
    {
        return err_;
    }

  private:
    struct Impl;
    Impl *impl_;
    lcm::LCM *lcm_;
    std::string err_;
};

} // namespace tars::calib
