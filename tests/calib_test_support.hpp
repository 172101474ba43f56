// Shared by the tars-calib suites: synthetic stereo rigs rendered with
// target_render, running the built binary, temp directories.
#pragma once

#include "calib/board.hpp"
#include "calib/target_render.hpp"

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <array>
#include <string>
#include <vector>

namespace calib_test {

struct Cam {
    Eigen::Matrix3d K;
    std::array<double, 5> dist;
    int w = 640, h = 480;
};

// A rig: left and right camera, X_right = T_right_left X_left.
struct Rig {
    Cam cam[2];
    Eigen::Isometry3d T_right_left = Eigen::Isometry3d::Identity();
};

Rig default_rig();

// Board poses in the left camera: the board's centre 0.45..0.8 m away,
// tilted up to ~35 deg, spread over the image, whole in both eyes of rig.
std::vector<Eigen::Isometry3d> board_poses(const tars::calib::Board &b, int n, unsigned seed,
                                           const Rig &rig = default_rig());

// The set a lab is told to capture (docs/calibration.md): the board at each
// of 3x3 image positions at 3 distances, tilted ~45 deg about x, about y or
// ~32 deg about both, facing the camera; each whole in both eyes of rig, with
// half its white border, to 10 px from the edges (moved toward the image
// centre until it is; dropped if it never is). Up to 27
// poses per tilt at each position (tilts_per_position 1 or 2: a board with
// few corners needs more views), deterministic.
std::vector<Eigen::Isometry3d> capture_poses(const tars::calib::Board &b,
                                             const Rig &rig = default_rig(), int tilts_per_position = 1);

// Renders pair k of the poses into dir/left%02d.png, right%02d.png, with
// Gaussian noise (sigma grey levels). Returns false if the board leaves an image.
void render_pairs(const Rig &rig, const tars::calib::Board &b,
                  const std::vector<Eigen::Isometry3d> &T_left_board, const std::string &dir,
                  double noise_sigma, unsigned seed);

std::string make_tmpdir();
bool exists(const std::string &path);

// Runs argv (argv[0] a path), returns the exit status; output into *out
// (stdout and stderr merged).
int run(const std::vector<std::string> &argv, std::string *out, int timeout_ms = 120000);

std::string slurp(const std::string &path);

// The pose of a camera at centre c looking at `at` (world z up, OpenCV
// axes): T_camera_world.
Eigen::Isometry3d look_at(const Eigen::Vector3d &c, const Eigen::Vector3d &at);

// The lab's two cameras moved elsewhere (test_calib_lab's truth, and a rig
// the registration planner must serve): T_camera_base of left and right,
// 0.12 m apart along the left camera's x.
void moved_lab_cameras(Eigen::Isometry3d T[2]);

} // namespace calib_test
