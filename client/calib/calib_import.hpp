// Other tools' stereo calibrations -> camera_info + stereo.yaml:
// OpenCV's stereo_calib sample (intrinsics.yml: M1 D1 M2 D2; extrinsics.yml:
// R T R1 R2 P1 P2 Q; YAML or XML, cv::FileStorage) and Kalibr's
// camchain.yaml (cam0, cam1: pinhole + radtan, T_cn_cnm1).
#pragma once

#include "calib/calib_files.hpp"

#include <Eigen/Geometry>

#include <string>

namespace tars::calib
{

struct ImportedStereo {
    CameraInfo cam[2];              // R and P filled (rectification of the pair)
    Eigen::Isometry3d T_right_left; // X_right = T_right_left X_left
    std::string source;             // for the files' comments
};

// stereo_calib's files carry no image size: width/height come from the user.
bool import_opencv_stereo(const std::string &intrinsics, const std::string &extrinsics, int width,
                          int height, ImportedStereo *out, std::string *err);
bool import_kalibr_camchain(const std::string &camchain, ImportedStereo *out, std::string *err);

// left.yaml, right.yaml, stereo.yaml into out_dir, all or nothing.
bool write_imported(const std::string &out_dir, const ImportedStereo &s, std::string *err);

} // namespace tars::calib
