// What tars-calib writes: ROS camera_info YAML (the format
// render::load_camera_info reads), 4x4 transforms in the pose-file layout
// (firmware_shims/lab/*_pose.yaml), and an output directory that appears
// whole or not at all.
#pragma once

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace tars::calib
{

struct CameraInfo {
    std::string name;
    int width = 0, height = 0;
    cv::Mat K, D, R, P; // 3x3, 1x5, 3x3, 3x4 (CV_64F); R/P empty: I and [K|0]
};

std::string camera_info_yaml(const CameraInfo &c, const std::string &comment);

// `KEY: {rows: 4, cols: 4, data: [...]}` with a comment block above.
std::string transform_yaml(const std::string &key, const Eigen::Isometry3d &T,
                           const std::string &comment);
Eigen::Isometry3d to_isometry(const cv::Mat &R, const cv::Mat &t);

// Collects files in a fresh temporary directory beside `out_dir`; commit()
// moves them into out_dir (created if missing) only after every file was
// written. The destructor removes the temporary directory.
class OutputDir
{
  public:
    explicit OutputDir(const std::string &out_dir);
    ~OutputDir();
    bool ok(std::string *err) const; // the temp dir could be made
    bool add(const std::string &name, const std::string &contents, std::string *err);
    std::string path(const std::string &name) const; // for writers that need a path
    bool commit(std::string *err);

  private:
    std::string out_, tmp_;
    std::vector<std::string> names_;
    std::string make_err_;
};

// A JSON string literal (quotes and escapes).
std::string json_str(const std::string &s);

} // namespace tars::calib
