// The registration marker on the gripper: a chessboard plate bolted to the
// flange, facing along the flange's z axis just beyond the fingers. The
// filmed lab (firmware_shims/lab_scene) paints it, tars-calib register
// finds it, and the live registration error (registration_error.hpp)
// compares where it is seen with where the joint state puts it.
//
// 5x4 inner corners (6x5 squares of 30 mm; 5 + 4 is odd, so the pattern
// has no 180-degree symmetry and the corner order is unique, see
// order_marker_corners), on a 210 x 180 mm plate.
#pragma once

#include "calib/board.hpp"
#include "scene/primitives.hpp"

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <vector>

namespace tars::calib
{

struct FlangeMarker {
    Board board;
    double margin_squares = 0.5; // white plate beyond the outer squares
    double thickness = 0.006;    // m, plate thickness (for rendering)
    Eigen::Isometry3d T_flange_marker = Eigen::Isometry3d::Identity();
};

// The marker as mounted in the lab: printed side facing out along the
// flange's z axis (board z = -flange z), 0.10 m out, centred on the axis.
FlangeMarker default_flange_marker();

// The plate as a box (base frame) for the renderer, with mask id `id`.
Box marker_plate_box(const FlangeMarker &m, const Eigen::Isometry3d &T_base_flange, uint8_t id);

// Board-frame corner positions (ids 0..n-1) in the flange frame.
std::vector<Eigen::Vector3d> marker_corners_in_flange(const FlangeMarker &m);

// The chessboard detector may return the corners in either of two orders
// (the grid read from its other end). The first corner's outer square is
// black (TargetFace); this picks the order with the darker square there,
// reversing `corners` if needed. False when the image cannot tell (both
// squares of similar brightness).
bool order_marker_corners(const cv::Mat &gray, const Board &b, std::vector<cv::Point2f> *corners);

// Finds the marker in a grey image: detect_board + order_marker_corners.
// live: the bounded search of the live registration error (board.hpp).
bool detect_flange_marker(const cv::Mat &gray, const FlangeMarker &m,
                          std::vector<cv::Point2f> *corners,
                          DetectEffort effort = DetectEffort::calibration);

} // namespace tars::calib
