// A calibrated camera for overlay rendering: ROS camera_info intrinsics
// (plumb_bob distortion) plus the robot base pose in the camera frame.
//
// Conventions (docs/rendering.md): OpenCV camera frame (x right, y down,
// z forward), metres; pixel centres at integer coordinates, (0,0) is the
// centre of the top-left pixel. K = [fx s cx; 0 fy cy; 0 0 1], the skew s
// being K[0][1]; distortion acts on normalized coordinates before K, as in
// OpenCV and ROS image_geometry.
#pragma once

#include <Eigen/Geometry>

#include <array>
#include <string>

namespace tars::render
{

struct CameraModel {
    std::string camera_name;
    std::string info_path; // where the intrinsics came from (for messages)
    int width = 0;
    int height = 0;
    Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
    // plumb_bob: k1, k2, p1, p2, k3.
    std::array<double, 5> dist{};
    // Carried for completeness (stereo rectification); the overlay is drawn
    // on the raw distorted image and uses neither.
    Eigen::Matrix3d R_rect = Eigen::Matrix3d::Identity();
    Eigen::Matrix<double, 3, 4> P = Eigen::Matrix<double, 3, 4>::Zero();
    // Maps points from the robot base frame into the camera frame.
    Eigen::Isometry3d T_camera_base = Eigen::Isometry3d::Identity();

    bool has_distortion() const;
    // True when both describe the same image formation (size, K, dist);
    // the pose may differ. Used to reuse a distortion map.
    bool same_intrinsics(const CameraModel &o) const;
};

// Reads a ROS camera_info YAML. On failure returns false and sets *err to
// "PATH: FIELD: reason". Fills everything but T_camera_base.
bool load_camera_info(const std::string &info_yaml, CameraModel *out, std::string *err);

// Reads `T_camera_base: {rows: 4, cols: 4, data: [16 numbers, row-major]}`.
// The rotation must be orthonormal (tolerance 1e-5) with det +1 and the last
// row 0 0 0 1; it is re-orthonormalized to double precision.
bool load_camera_pose(const std::string &pose_yaml, Eigen::Isometry3d *T_camera_base,
                      std::string *err);

// Both of the above. *out is untouched on failure.
bool load_camera(const std::string &info_yaml, const std::string &pose_yaml, CameraModel *out,
                 std::string *err);

// Checks a 4x4 row-major rigid transform (shared with the scene file loader).
// On failure *err is "reason" without file/field (caller adds them).
bool rigid_from_rowmajor(const double *m16, Eigen::Isometry3d *out, std::string *err);

} // namespace tars::render
