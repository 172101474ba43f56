// The AR step of the client: the arm at a joint state drawn into both images
// of a stereo pair, each eye with its own calibrated camera.
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <string>

#include "kin/robot_model.hpp"
#include "render/camera_model.hpp"

namespace tars::client {

struct OverlayOptions {
    int segments = 50;      // cylinder segments (thesis: 8, 50, 100)
    bool wireframe = false;
};

class StereoOverlay {
public:
    // Null + *err when a camera cannot be set up (GL context, distortion map).
    static std::unique_ptr<StereoOverlay> create(const tars::kin::RobotModel &robot,
                                                 const tars::render::CameraModel &left,
                                                 const tars::render::CameraModel &right,
                                                 const OverlayOptions &opt, std::string *err);
    ~StereoOverlay();

    // Draws the arm at q (gripper 0..1) over both BGR frames in place. The
    // frames must have their camera's calibrated size.
    bool compose(const tars::kin::JointVector &q, double gripper, cv::Mat &left_bgr,
                 cv::Mat &right_bgr, std::string *err);

private:
    struct Impl;
    explicit StereoOverlay(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> impl_;
};

} // namespace tars::client
