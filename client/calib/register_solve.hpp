// Robot-base registration from a marker on the flange, seen by both
// cameras at several arm poses (the math of `tars-calib register`, no I/O).
//
// Unknowns: T_camera_base for each eye and T_flange_marker. Per pose i the
// marker's corners p are seen at K, D applied to T_camera_base *
// T_base_flange_i * T_flange_marker * p. Initial values come from
// cv::calibrateRobotWorldHandEye per eye (on solvePnP poses of the marker);
// then all three transforms are refined together by Levenberg-Marquardt
// over the reprojection error of both eyes.
#pragma once

#include "calib/flange_marker.hpp"

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <array>
#include <string>
#include <vector>

namespace tars::calib
{

struct RegCamera {
    Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
    std::array<double, 5> dist{}; // plumb_bob
    int width = 0, height = 0;
};

struct RegObservation {
    std::string label;               // "pose 3" (for messages)
    std::array<double, 6> q{};       // joint state at capture, rad
    Eigen::Isometry3d T_base_flange; // FK of q
    bool seen[2] = {false, false};
    std::vector<cv::Point2f> corners[2]; // ordered marker corners per eye
};

struct RegPoseError {
    double px[2] = {0, 0}; // RMS reprojection per eye (0 when not seen)
    double mm[2] = {0, 0}; // mean 3-D corner distance, solved vs solvePnP
};

struct RegResult {
    Eigen::Isometry3d T_camera_base[2];
    Eigen::Isometry3d T_flange_marker;
    double rms_px[2] = {0, 0};  // over all corners of each eye
    double mean_mm[2] = {0, 0}; // over poses
    double max_mm[2] = {0, 0};
    std::vector<RegPoseError> per_pose;
    int iterations = 0;
    // Corner sets read in reverse or left out as outliers, by pose and eye.
    std::vector<std::string> notes;
};

// How much the flange turned between the poses: the eigenvalues (deg,
// ascending) of the spread of relative rotation vectors, and the axis (base
// frame) that the poses turn most about. A hand-eye solve needs turns about
// two non-parallel axes: second() small means the poses turn about one
// axis only (main_axis), largest() small that they hardly turn at all.
// With eye 0 or 1, only the poses where that eye found the marker count
// (those are the ones its hand-eye solve has); -1 counts every pose.
struct RotationSpread {
    Eigen::Vector3d deg = Eigen::Vector3d::Zero();
    Eigen::Vector3d main_axis = Eigen::Vector3d::UnitZ();
    double second() const
    {
        return deg[1];
    }
    double largest() const
    {
        return deg[2];
    }
};
RotationSpread rotation_spread(const std::vector<RegObservation> &obs, int eye = -1);

// Below these the solve is ill-conditioned (docs/calibration.md).
constexpr double kMinRotationSpreadDeg = 8.0;

// False + *err (what is wrong and which poses to add) when the poses that
// count for `eye` (as rotation_spread) do not turn by kMinRotationSpreadDeg
// about two axes. `which` names them in the message ("the left camera saw",
// "planned").
bool rotation_spread_ok(const std::vector<RegObservation> &obs, int eye, const std::string &which,
                        std::string *err);
constexpr int kMinPosesPerEye = 4;
// A pose's corners in one eye are an outlier when their RMS against the
// solve is above both of these (px; times that eye's median).
constexpr double kOutlierMinPx = 1.5;
constexpr double kOutlierTimesMedian = 4.0;

// Returns false with *err a reason (ill-conditioned: which rotations to add).
bool solve_registration(const std::vector<RegObservation> &obs, const RegCamera cams[2],
                        const FlangeMarker &marker, RegResult *out, std::string *err);

// Corner pixels of the marker for one eye (tests, the live error).
std::vector<cv::Point2f> project_marker(const RegCamera &cam,
                                        const Eigen::Isometry3d &T_camera_base,
                                        const Eigen::Isometry3d &T_base_flange,
                                        const FlangeMarker &marker);

} // namespace tars::calib
