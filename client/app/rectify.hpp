// The --rectify option: undistort the video instead of distorting the
// overlay. Each camera's raw image is remapped once per frame to the ideal
// pinhole image with the SAME camera matrix K (R = identity), and the
// overlay is drawn with that camera and no distortion, so it still
// registers. Why K and not camera_info's P: T_camera_base is calibrated in
// the raw camera's frame; undistorting with R = I keeps that frame, so the
// pose stays valid as is. P (with R_rect) would rotate each eye into a
// common stereo-rectified frame; that needs a stereo calibration our
// camera_info files need not carry (their R is often the identity and P a
// copy of K) and the pose would have to be rotated with it.
#pragma once

#include <opencv2/core.hpp>
#include <string>

#include "render/camera_model.hpp"

namespace tars::client
{

struct Rectifier {
    tars::render::CameraModel raw;       // as calibrated
    tars::render::CameraModel rectified; // same K and pose, no distortion
    cv::Mat map1, map2;                  // fixed-point remap tables (CV_16SC2, CV_16UC1)
};

// Builds the remap tables once per camera. Without skew (K[0][1] == 0) they
// are cv::initUndistortRectifyMap(K, dist, I, K); OpenCV's maps ignore a
// skew, so with one they are computed here from the same plumb_bob model the
// renderer uses (raw pixel = K distort(K^-1 rectified pixel)).
bool make_rectifier(const tars::render::CameraModel &cam, Rectifier *out, std::string *err);

// The rectified -> raw pixel map (CV_32FC2, camera size) of the plumb_bob
// model with K's skew honoured: raw = K distort(K^-1 rectified).
cv::Mat plumb_bob_rectify_map(const tars::render::CameraModel &cam);

// raw BGR frame (the camera's size) -> rectified frame (bilinear; pixels
// whose source lies outside the raw image are black). `out` may not alias.
bool rectify_frame(const Rectifier &r, const cv::Mat &raw_bgr, cv::Mat *out, std::string *err);

} // namespace tars::client
