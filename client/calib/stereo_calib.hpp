// tars-calib stereo: chessboard/ChArUco photographs of a stereo pair ->
// intrinsics of each camera, the pair's extrinsics and rectification.
//
//   StereoOptions o; o.left_glob = "shots/left*.jpg"; ... o.board = b;
//   StereoResult r; std::string err;
//   int rc = calibrate_stereo(o, &r, &err, [](const std::string &l) { puts(l.c_str()); });
//   if (rc) { fprintf(stderr, "tars-calib: %s\n", err.c_str()); exit(rc); }
//   write_stereo_outputs("out", r, &err);
#pragma once

#include "calib/board.hpp"

#include <opencv2/core.hpp>

#include <functional>
#include <string>
#include <vector>

namespace tars::calib
{

struct StereoOptions {
    std::string left_glob, right_glob;
    Board board;
    int min_views = 6;
    bool drop_outliers = false;
    // stereoCalibrate with the per-camera intrinsics held (fixed) or refined
    // jointly with the extrinsics (refined, the default). Both are computed
    // and reported; this picks the one written.
    bool fix_intrinsics = false;
    bool estimate_k3 = false; // default k3 = 0, as ROS camera_calibration
    // A view is an outlier when its RMS exceeds factor x the median and
    // min_px (tiny absolute differences on a clean set are not outliers).
    double outlier_factor = 3.0, outlier_min_px = 0.25;
};

struct ImageView {
    std::string path, name; // name: the file's base name
    Detection det;
};

struct ViewError {
    double left = 0, right = 0, stereo = 0; // RMS px
    double tilt_deg = 0;                    // the board's normal against the left camera's axis
};

// Views tilted at least this much (deg) fix the principal point; a set with
// fewer than max(kMinSteepViews, a quarter of the views) gets a note.
constexpr double kSteepTiltDeg = 40.0;
constexpr int kMinSteepViews = 4;

struct CameraResult {
    cv::Mat K, D;   // 3x3, 1x5 (k1 k2 p1 p2 k3), CV_64F
    double rms = 0; // px, over the views used
    // One standard deviation of fx fy cx cy k1 k2 p1 p2 from the camera's
    // own calibration (calibrateCamera's covariance): how well the view set
    // determines them. report.json's "std_dev".
    cv::Mat std_dev;   // 1x8, CV_64F
    cv::Mat R_rect, P; // 3x3, 3x4 from stereoRectify
};

struct StereoResult {
    cv::Size size;
    Board board;
    std::vector<ImageView> left, right; // every image, in pairing order
    std::vector<int> pairs;             // indices of pairs with the board in both
    std::vector<int> used;              // pairs used in the final solve
    std::vector<int> outliers;          // pairs flagged (reported by name)
    bool outliers_dropped = false;
    std::vector<ViewError> view_error; // per entry of `used`
    // Residuals (observed - projected, px) of the final solve, per camera.
    std::vector<cv::Point2f> residual_left, residual_right;
    CameraResult cam[2];
    cv::Mat R, T;                          // X_right = R X_left + T (m)
    double rms_stereo = 0;                 // of the written solution
    double rms_fixed = 0, rms_refined = 0; // both stereoCalibrate modes
    bool fixed_written = false;
    double baseline_m = 0;
    // Advice on the set (printed, and report.json's "notes"): what to add.
    std::vector<std::string> notes;
};

using Progress = std::function<void(const std::string &)>;

// 0, or an exit code (1 bad input data, 2 bad configuration) with *err a
// one-line reason naming the files at fault.
int calibrate_stereo(const StereoOptions &o, StereoResult *out, std::string *err,
                     const Progress &progress);

// Sorted matches of a glob pattern (GLOB_NOCHECK off: none is empty).
std::vector<std::string> glob_sorted(const std::string &pattern);

} // namespace tars::calib
