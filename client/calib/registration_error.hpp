// The live registration error: how far the overlay is from the video, in
// pixels, measured on every pair where the flange marker is in view.
//
// The marker's corners are detected in each raw eye (near where the joint
// state says they should be) and compared with the corners projected from
// the joint state sampled at the frame's capture time, through the same
// calibration the overlay is drawn with. The mean distance per eye is the
// registration error a user sees: the overlay's arm is off by about that
// much at the flange.
//
//   RegistrationMonitor mon(robot, cam_left, cam_right, marker);
//   RegistrationError e = mon.measure(left_bgr, right_bgr, q_at_capture);
//   if (e.untrusted) hud warns;
#pragma once

#include "calib/flange_marker.hpp"
#include "kin/robot_model.hpp"
#include "render/camera_model.hpp"

#include <opencv2/core.hpp>

#include <string>

namespace tars::calib
{

struct EyeRegistration {
    bool predicted = false; // the marker should be fully in view (faces the camera)
    bool seen = false;      // and it was found there
    double mean_px = 0, max_px = 0;
};

struct RegistrationError {
    EyeRegistration eye[2];
    bool untrusted = false; // a seen eye's mean error is above the threshold
};

// Default threshold of the HUD warning (docs/calibration.md).
constexpr double kRegistrationWarnPx = 3.0;

class RegistrationMonitor
{
  public:
    RegistrationMonitor(const kin::RobotModel &robot, const render::CameraModel &left,
                        const render::CameraModel &right, const FlangeMarker &marker,
                        double warn_px = kRegistrationWarnPx);
    // bgr: CV_8UC3 frames as received (before any overlay is drawn).
    RegistrationError measure(const cv::Mat &left_bgr, const cv::Mat &right_bgr,
                              const kin::JointVector &q) const;
    // Where the marker's corners should be in eye e at q (empty when the
    // marker faces away from that camera).
    std::vector<cv::Point2f> predicted_corners(int eye, const kin::JointVector &q) const;

  private:
    EyeRegistration measure_eye(int e, const cv::Mat &bgr, const kin::JointVector &q) const;
    kin::RobotModel robot_;
    render::CameraModel cam_[2];
    FlangeMarker marker_;
    double warn_px_;
};

// calib DIR/flange_marker.yaml (tars-calib register's T_flange_marker) over
// the default marker's board; the default mount when the file is absent.
// False + *err only for a file that exists and is wrong.
bool load_flange_marker(const std::string &calib_dir, FlangeMarker *out, std::string *err);

} // namespace tars::calib
