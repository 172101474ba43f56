#include "render/camera_model.hpp"

#include "render/yaml_matrix.hpp"

#include <Eigen/SVD>

#include <cmath>
#include <cstdio>
#include <vector>

namespace tars::render
{

namespace
{

void set_err(std::string *err, const std::string &msg)
{
    if (err)
        *err = msg;
}

} // namespace

bool CameraModel::has_distortion() const
{
    for (double d : dist)
        if (d != 0.0)
            return true;
    return false;
}

bool CameraModel::same_intrinsics(const CameraModel &o) const
{
    return width == o.width && height == o.height && K == o.K && dist == o.dist;
}

bool rigid_from_rowmajor(const double *m, Eigen::Isometry3d *out, std::string *err)
{
    Eigen::Matrix4d T;
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c)
            T(r, c) = m[r * 4 + c];
    if (T(3, 0) != 0.0 || T(3, 1) != 0.0 || T(3, 2) != 0.0 || T(3, 3) != 1.0) {
        set_err(err, "last row must be 0 0 0 1");
        return false;
    }
    Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
    double off = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    if (off > 1e-5) {
        char buf[96];
        std::snprintf(buf, sizeof buf, "rotation is not orthonormal (|R'R - I| = %.3g)", off);
        set_err(err, buf);
        return false;
    }
    if (R.determinant() < 0.0) {
        set_err(err, "rotation has determinant -1 (a reflection, not a rotation)");
        return false;
    }
    // Files carry ~6-9 significant digits; snap to the nearest rotation so
    // that the transforms downstream stay rigid.
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Isometry3d iso = Eigen::Isometry3d::Identity();
    iso.linear() = svd.matrixU() * svd.matrixV().transpose();
    iso.translation() = T.topRightCorner<3, 1>();
    *out = iso;
    return true;
}

bool load_camera_info(const std::string &path, CameraModel *out, std::string *err)
{
    YAML::Node root;
    if (!yaml_load_file(path, &root, err))
        return false;
    const std::string pre = path + ": ";
    std::string e;
    CameraModel cam;
    cam.info_path = path;

    if (!yaml_int(root, "image_width", &cam.width, &e) ||
        !yaml_int(root, "image_height", &cam.height, &e)) {
        set_err(err, pre + e);
        return false;
    }
    if (cam.width <= 0 || cam.height <= 0 || cam.width > 16384 || cam.height > 16384) {
        set_err(err, pre + "image_width/image_height: " + std::to_string(cam.width) + "x" +
                         std::to_string(cam.height) + " is not a usable image size");
        return false;
    }
    // camera_name is informative only; ROS writes it, some tools do not.
    if (root["camera_name"].IsDefined() &&
        !yaml_string(root, "camera_name", &cam.camera_name, &e)) {
        set_err(err, pre + e);
        return false;
    }

    std::vector<double> k;
    if (!yaml_matrix(root, "camera_matrix", 3, 3, &k, &e)) {
        set_err(err, pre + e);
        return false;
    }
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c)
            cam.K(r, c) = k[r * 3 + c];
    if (cam.K(1, 0) != 0.0 || cam.K(2, 0) != 0.0 || cam.K(2, 1) != 0.0 || cam.K(2, 2) != 1.0) {
        set_err(err, pre + "camera_matrix: must be [fx s cx; 0 fy cy; 0 0 1]");
        return false;
    }
    if (!(cam.K(0, 0) > 0.0) || !(cam.K(1, 1) > 0.0)) {
        set_err(err, pre + "camera_matrix: fx and fy must be positive");
        return false;
    }

    std::string model;
    if (!yaml_string(root, "distortion_model", &model, &e)) {
        set_err(err, pre + e);
        return false;
    }
    if (model != "plumb_bob") {
        set_err(err, pre + "distortion_model: '" + model + "' is not supported (plumb_bob only)");
        return false;
    }
    // ROS writes distortion_coefficients as a {rows: 1, cols: 5, data} matrix.
    std::vector<double> d;
    if (!yaml_matrix(root, "distortion_coefficients", 1, 5, &d, &e)) {
        set_err(err, pre + e);
        return false;
    }
    for (int i = 0; i < 5; ++i)
        cam.dist[i] = d[i];

    std::vector<double> r, p;
    if (!yaml_matrix(root, "rectification_matrix", 3, 3, &r, &e) ||
        !yaml_matrix(root, "projection_matrix", 3, 4, &p, &e)) {
        set_err(err, pre + e);
        return false;
    }
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j)
            cam.R_rect(i, j) = r[i * 3 + j];
        for (int j = 0; j < 4; ++j)
            cam.P(i, j) = p[i * 4 + j];
    }
    *out = cam;
    return true;
}

bool load_camera_pose(const std::string &path, Eigen::Isometry3d *T_camera_base, std::string *err)
{
    YAML::Node root;
    if (!yaml_load_file(path, &root, err))
        return false;
    std::vector<double> m;
    std::string e;
    if (!yaml_matrix(root, "T_camera_base", 4, 4, &m, &e)) {
        set_err(err, path + ": " + e);
        return false;
    }
    if (!rigid_from_rowmajor(m.data(), T_camera_base, &e)) {
        set_err(err, path + ": T_camera_base: " + e);
        return false;
    }
    return true;
}

bool load_camera(const std::string &info_yaml, const std::string &pose_yaml, CameraModel *out,
                 std::string *err)
{
    CameraModel cam;
    if (!load_camera_info(info_yaml, &cam, err))
        return false;
    if (!load_camera_pose(pose_yaml, &cam.T_camera_base, err))
        return false;
    *out = cam;
    return true;
}

} // namespace tars::render
