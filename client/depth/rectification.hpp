// Stereo rectification of the client's two calibrated cameras, at the full
// image size and at the reduced size the disparity is computed at.
//
//   StereoRectification r;
//   if (!rectify_from_poses(cam[0], cam[1], 0.5, &r, &err)) ...   // refused: *err says why
//
// Two ways in, one representation: from the two camera poses (T_camera_base
// of each eye, as tars-client --calib DIR reads them; cv::stereoRectify on
// T_right_left), or from given rectification rotations R and projections P
// (ROS camera_info's rectification_matrix / projection_matrix, or
// stereo.yaml of tars-calib), which build_rectification() takes as they are.
//
// Frames: "rect e" is eye e's camera frame rotated by R[e] (X_rect = R X_cam);
// both rect frames are parallel and differ by the baseline along x, so a
// point has the same rectified row in both eyes and disparity
// d = x_left - x_right = f * baseline / Z_rect.
#pragma once

#include "render/camera_model.hpp"

#include <opencv2/core.hpp>

#include <string>

namespace tars::depth
{

struct StereoRectification {
    tars::render::CameraModel cam[2]; // as calibrated (raw lens, pose)
    cv::Size full;                    // raw image size of both eyes
    cv::Size work;                    // the disparity's size (full * scale)
    double scale = 0.5;
    cv::Matx33d R[2];  // rect_from_camera per eye
    double f_full = 0; // rectified focal length, px, full size
    double cx_full[2] = {0, 0}, cy_full = 0;
    double f_work = 0, cx_work[2] = {0, 0}, cy_work = 0;
    double baseline = 0; // m, > 0: the right rect frame is at x = +baseline
    // work-size rectified pixel -> work-size raw pixel (for cv::remap of a
    // raw image first reduced to `work` with INTER_AREA), fixed point.
    cv::Mat map1[2], map2[2];
    // work-size raw pixel (i, j) -> its work-size rectified position (CV_32FC2).
    cv::Mat raw_to_rect[2];
    Eigen::Isometry3d T_base_camera[2];

    // A raw full-size pixel of eye e -> its full-size rectified position.
    cv::Point2d rectify_point(int eye, cv::Point2d raw_px) const;
    // A full-size rectified position of eye e -> its raw full-size pixel.
    cv::Point2d unrectify_point(int eye, cv::Point2d rect_px) const;
    // Full-size rectified (x, y) and disparity d (px) of eye e -> the point
    // in eye e's camera frame. Eye 1's disparity is x_left - x_right too.
    Eigen::Vector3d point_camera(int eye, double x, double y, double d) const;
};

// From the two poses: T_right_left = T_right_base * T_left_base^-1. Refused
// (false + *err naming the file and field) when the eyes' image sizes
// differ, the baseline is under 1 mm, or scale is outside (0, 1].
bool rectify_from_poses(const tars::render::CameraModel &left,
                        const tars::render::CameraModel &right, double scale,
                        StereoRectification *out, std::string *err);

// From given R (3x3) and P (3x4, full size) per eye; the baseline is
// -P_right(0,3) / P_right(0,0). The same refusals, plus P's of different
// focal lengths or rows (not a rectified pair).
bool build_rectification(const tars::render::CameraModel &left,
                         const tars::render::CameraModel &right, const cv::Matx33d R[2],
                         const cv::Matx34d P[2], double scale, StereoRectification *out,
                         std::string *err);

} // namespace tars::depth
