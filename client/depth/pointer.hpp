// The 3D pointer: the point in the robot base frame under a pixel of either
// eye, from the depth map, refined by matching along the epipolar line at
// full resolution; and the tape measure between two such points.
//
//   PointResult p;
//   if (point_at(rect, depth, left_bgr, right_bgr, /*eye*/ 0, {u, v}, &p))
//       draw a marker at p.px[0] and p.px[1]: both must sit on the same spot
//   double m = distance(a.p_base, b.p_base);
//
// Refinement: a 25x25 window around the pixel (Gaussian weights, sigma 6
// px), both eyes rectified at full size by sampling the raw images
// (lightly smoothed, bilinear) through the rectification; the disparity
// over the window is a plane d + a i + b j (a slanted surface, the floor
// at a grazing angle, changes it by more than a pixel across the window),
// seeded from the depth map; weighted zero-mean normalized
// cross-correlation over whole pixels of d, then Gauss-Newton on (d, a, b)
// (docs/stereo.md).
#pragma once

#include "depth/rectification.hpp"
#include "depth/stereo_depth.hpp"

#include <opencv2/core.hpp>

#include <string>

namespace tars::depth
{

struct PointResult {
    Eigen::Vector3d p_base = Eigen::Vector3d::Zero();   // m, robot base frame
    Eigen::Vector3d p_camera = Eigen::Vector3d::Zero(); // m, the clicked eye's frame
    double disparity = 0;                               // px at full size, refined
    double coarse_disparity = 0;                        // px at full size, from the depth map
    double score = 0;                                   // ZNCC of the refined match, -1..1
    cv::Point2d px[2]; // the point in the raw left and right images
};

// eye 0: (u, v) is a left pixel, 1: a right pixel (raw, full size). False +
// *why (no valid depth there, outside the rectified view, no reliable match)
// otherwise.
bool point_at(const StereoRectification &rect, const DepthFrame &depth, const cv::Mat &left,
              const cv::Mat &right, int eye, cv::Point2d px, PointResult *out, std::string *why);

// "U,V" -> a pixel; false for anything else.
bool parse_pixel(const std::string &s, cv::Point2d *px);

inline double distance(const Eigen::Vector3d &a, const Eigen::Vector3d &b)
{
    return (a - b).norm();
}

} // namespace tars::depth
