// libFuzzer target for the calibration files the client reads
// (client/render/camera_model; make fuzz): a ROS camera_info YAML
// (load_camera_info) and a robot-base pose YAML (load_camera_pose), both on
// every input, from a file as tars-client --calib DIR reads them.
//
// Properties (abort() on violation): no out-of-bounds access, UB or escaping
// exception (ASan/UBSan); intrinsics that load have a usable image size, a
// finite K with positive fx, fy and the [fx s cx; 0 fy cy; 0 0 1] shape, and
// finite distortion, rectification and projection; a pose that loads is
// finite and rigid (orthonormal rotation, det +1, last row 0 0 0 1).
#include "fuzz_file.h"
#include "render/camera_model.hpp"

#include <cmath>
#include <cstdlib>

using tars::render::CameraModel;

namespace
{

bool finite(const Eigen::MatrixXd &m)
{
    return m.allFinite();
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t len)
{
    const std::string path = fuzz_file(data, len);
    std::string err;
    CameraModel cam;
    if (tars::render::load_camera_info(path, &cam, &err)) {
        if (cam.width <= 0 || cam.height <= 0 || cam.width > 16384 || cam.height > 16384)
            std::abort();
        if (!finite(cam.K) || !(cam.K(0, 0) > 0) || !(cam.K(1, 1) > 0) || cam.K(1, 0) != 0 ||
            cam.K(2, 0) != 0 || cam.K(2, 1) != 0 || cam.K(2, 2) != 1)
            std::abort();
        for (double d : cam.dist)
            if (!std::isfinite(d))
                std::abort();
        if (!finite(cam.R_rect) || !finite(cam.P))
            std::abort();
    } else if (err.empty()) {
        std::abort(); // a refusal must say why
    }
    Eigen::Isometry3d T;
    err.clear();
    if (tars::render::load_camera_pose(path, &T, &err)) {
        const Eigen::Matrix3d R = T.linear();
        if (!T.matrix().allFinite() ||
            !(R.transpose() * R).isApprox(Eigen::Matrix3d::Identity(), 1e-9) ||
            std::fabs(R.determinant() - 1) > 1e-9 ||
            T.matrix().row(3) != Eigen::RowVector4d(0, 0, 0, 1))
            std::abort();
    } else if (err.empty()) {
        std::abort();
    }
    return 0;
}
