// Draws a planar calibration target as a camera with lens distortion sees
// it, by ray casting every pixel (supersampled) onto the board's plane: the
// synthetic test images of tars-calib, and the marker the filmed lab
// (firmware_shims/lab_scene) paints on the gripper.
#pragma once

#include "calib/board.hpp"

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <array>
#include <vector>

namespace tars::calib
{

// Normalized image coordinates (z = 1 rays) of ss x ss sub-pixel samples of
// every pixel of a camera (K with skew, plumb_bob k1 k2 p1 p2 k3), found by
// inverting the distortion to 1e-12. Built once per camera.
struct RayMap {
    int width = 0, height = 0, ss = 1;
    std::vector<cv::Point2f> xy; // (v * width + u) * ss * ss + sample
    bool valid() const
    {
        return width > 0;
    }
};
RayMap make_ray_map(const Eigen::Matrix3d &K, const std::array<double, 5> &dist, int width,
                    int height, int ss);

// The printed face of a target: reflectance 0 (black) .. 1 (white) at board
// coordinates (m, the Board frame), and whether (x, y) is on the plate.
class TargetFace
{
  public:
    // The plate extends `margin` squares beyond the outer squares.
    TargetFace(const Board &b, double margin_squares = 1.0);
    bool on_plate(double x, double y) const;
    double reflectance(double x, double y) const;
    const Board &board() const
    {
        return board_;
    }
    // Plate corners in the board frame (for bounding boxes): x0, y0, x1, y1.
    cv::Rect2d plate() const
    {
        return plate_;
    }

  private:
    Board board_;
    cv::Rect2d plate_;
    cv::Mat texture_; // ChArUco: the board drawn at kTexPx per square
    double tex_px_ = 0;
};

// Where the plate is seen: for each pixel, the fraction of samples on the
// plate's front face (0..1) and their mean reflectance. Only pixels inside
// `roi` are computed. T_camera_board maps board points into the camera.
// Returns false when the plate is behind the camera or seen from behind.
struct TargetSample {
    float coverage = 0, reflectance = 0;
};
bool sample_target(const RayMap &rays, const TargetFace &face,
                   const Eigen::Isometry3d &T_camera_board, const cv::Rect &roi,
                   std::vector<TargetSample> *out);

// A complete 8-bit grey image: the target over a flat grey (bg) background,
// black at `black`, white at `white` levels.
cv::Mat render_target_image(const RayMap &rays, const TargetFace &face,
                            const Eigen::Isometry3d &T_camera_board, uint8_t bg = 110,
                            uint8_t black = 25, uint8_t white = 230);

} // namespace tars::calib
