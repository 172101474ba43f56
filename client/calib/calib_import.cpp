#include "calib/calib_import.hpp"

#include "render/yaml_matrix.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/core/persistence.hpp>

#include <cmath>

namespace tars::calib
{

namespace
{

// D of any OpenCV length (4, 5, 8, 12, 14) as plumb_bob k1 k2 p1 p2 k3,
// refusing terms that plumb_bob cannot carry.
bool to_plumb_bob(const cv::Mat &d_in, cv::Mat *out, std::string *why)
{
    cv::Mat d;
    d_in.reshape(1, 1).convertTo(d, CV_64F);
    if (d.total() < 4) {
        *why = "has " + std::to_string(d.total()) + " coefficients, want at least 4";
        return false;
    }
    for (int i = 5; i < int(d.total()); ++i)
        if (d.at<double>(i) != 0.0) {
            *why = "coefficient " + std::to_string(i) +
                   " is non-zero (rational/thin-prism/tilted models are not plumb_bob)";
            return false;
        }
    *out = cv::Mat::zeros(1, 5, CV_64F);
    for (int i = 0; i < std::min(5, int(d.total())); ++i)
        out->at<double>(i) = d.at<double>(i);
    return true;
}

bool read_mat(const cv::FileStorage &fs, const std::string &path, const char *key, int rows,
              int cols, cv::Mat *out, std::string *err)
{
    cv::Mat m;
    try {
        fs[key] >> m;
    } catch (const cv::Exception &e) {
        *err = path + ": " + key + ": " + e.err;
        return false;
    }
    if (m.empty()) {
        *err = path + ": " + key + ": missing";
        return false;
    }
    if ((rows > 0 && m.rows * m.cols != rows * cols && !(m.rows == rows && m.cols == cols))) {
        *err = path + ": " + key + ": is " + std::to_string(m.rows) + "x" + std::to_string(m.cols) +
               ", want " + std::to_string(rows) + "x" + std::to_string(cols);
        return false;
    }
    m.convertTo(*out, CV_64F);
    if (rows > 0)
        *out = out->reshape(1, rows);
    for (int i = 0; i < int(out->total()); ++i)
        if (!std::isfinite(out->at<double>(i))) {
            *err = path + ": " + key + ": not finite";
            return false;
        }
    return true;
}

bool open_storage(const std::string &path, cv::FileStorage *fs, std::string *err)
{
    try {
        if (fs->open(path, cv::FileStorage::READ))
            return true;
    } catch (const cv::Exception &e) {
        *err = path + ": not an OpenCV YAML/XML file: " + e.err;
        return false;
    }
    *err = path + ": cannot open (missing or not an OpenCV YAML/XML file)";
    return false;
}

void rectify(ImportedStereo *s)
{
    cv::Mat R(3, 3, CV_64F), T(3, 1, CV_64F);
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c)
            R.at<double>(r, c) = s->T_right_left.linear()(r, c);
        T.at<double>(r) = s->T_right_left.translation()(r);
    }
    cv::Mat R1, R2, P1, P2, Q;
    cv::stereoRectify(s->cam[0].K, s->cam[0].D, s->cam[1].K, s->cam[1].D,
                      cv::Size(s->cam[0].width, s->cam[0].height), R, T, R1, R2, P1, P2, Q,
                      cv::CALIB_ZERO_DISPARITY, 0);
    s->cam[0].R = R1, s->cam[0].P = P1, s->cam[1].R = R2, s->cam[1].P = P2;
}

bool rigid(const cv::Mat &R, const std::string &what, std::string *err)
{
    cv::Mat e = R.t() * R - cv::Mat::eye(3, 3, CV_64F);
    if (cv::norm(e, cv::NORM_INF) > 1e-4 || cv::determinant(R) < 0) {
        *err = what + ": not a rotation";
        return false;
    }
    return true;
}

} // namespace

bool import_opencv_stereo(const std::string &intr, const std::string &extr, int width, int height,
                          ImportedStereo *out, std::string *err)
{
    cv::FileStorage fi, fe;
    if (!open_storage(intr, &fi, err) || !open_storage(extr, &fe, err))
        return false;
    ImportedStereo s;
    cv::Mat D[2], R, T, R1, R2, P1, P2;
    const char *mk[2] = {"M1", "M2"}, *dk[2] = {"D1", "D2"};
    for (int i = 0; i < 2; ++i) {
        cv::Mat d;
        if (!read_mat(fi, intr, mk[i], 3, 3, &s.cam[i].K, err) ||
            !read_mat(fi, intr, dk[i], 0, 0, &d, err))
            return false;
        std::string why;
        if (!to_plumb_bob(d, &s.cam[i].D, &why)) {
            *err = intr + ": " + dk[i] + ": " + why;
            return false;
        }
        s.cam[i].width = width, s.cam[i].height = height;
        s.cam[i].name = i ? "tars_right" : "tars_left";
    }
    if (!read_mat(fe, extr, "R", 3, 3, &R, err) || !read_mat(fe, extr, "T", 3, 1, &T, err) ||
        !rigid(R, extr + ": R", err))
        return false;
    s.T_right_left = to_isometry(R, T);
    // R1/P1... are used when present (stereo_calib writes them); else computed.
    rectify(&s);
    if (!fe["R1"].empty()) {
        if (!read_mat(fe, extr, "R1", 3, 3, &s.cam[0].R, err) ||
            !read_mat(fe, extr, "R2", 3, 3, &s.cam[1].R, err) ||
            !read_mat(fe, extr, "P1", 3, 4, &s.cam[0].P, err) ||
            !read_mat(fe, extr, "P2", 3, 4, &s.cam[1].P, err))
            return false;
    }
    s.source = "OpenCV stereo_calib " + intr + " + " + extr;
    *out = s;
    return true;
}

bool import_kalibr_camchain(const std::string &path, ImportedStereo *out, std::string *err)
{
    YAML::Node root;
    if (!render::yaml_load_file(path, &root, err))
        return false;
    ImportedStereo s;
    const char *names[2] = {"cam0", "cam1"};
    for (int i = 0; i < 2; ++i) {
        const std::string pre = path + ": " + names[i];
        YAML::Node c = root[names[i]];
        if (!c.IsDefined() || !c.IsMap()) {
            *err = pre + ": missing (a stereo camchain has cam0 and cam1)";
            return false;
        }
        std::string model, dmodel, e;
        std::vector<double> in, d, res;
        if (!render::yaml_string(c, "camera_model", &model, &e) ||
            !render::yaml_string(c, "distortion_model", &dmodel, &e) ||
            !render::yaml_vector(c, "intrinsics", 4, &in, &e) ||
            !render::yaml_vector(c, "distortion_coeffs", -1, &d, &e) ||
            !render::yaml_vector(c, "resolution", 2, &res, &e)) {
            *err = pre + "." + e;
            return false;
        }
        if (model != "pinhole") {
            *err = pre + ".camera_model: '" + model + "' is not supported (pinhole only)";
            return false;
        }
        if (dmodel != "radtan" || d.size() != 4) {
            *err = pre + ".distortion_model: '" + dmodel + "' with " + std::to_string(d.size()) +
                   " coefficients: only radtan k1 k2 p1 p2 maps onto plumb_bob";
            return false;
        }
        if (!(in[0] > 0) || !(in[1] > 0) || !(res[0] >= 1) || !(res[1] >= 1)) {
            *err = pre + ": intrinsics/resolution must be positive";
            return false;
        }
        CameraInfo &ci = s.cam[i];
        ci.name = i ? "tars_right" : "tars_left";
        ci.width = int(res[0]), ci.height = int(res[1]);
        ci.K = (cv::Mat_<double>(3, 3) << in[0], 0, in[2], 0, in[1], in[3], 0, 0, 1);
        ci.D = (cv::Mat_<double>(1, 5) << d[0], d[1], d[2], d[3], 0);
    }
    if (s.cam[0].width != s.cam[1].width || s.cam[0].height != s.cam[1].height) {
        *err = path + ": cam0 and cam1 resolutions differ";
        return false;
    }
    // Kalibr: T_cn_cnm1 takes points of camera n-1 into camera n.
    std::vector<double> m;
    std::string e;
    YAML::Node c1 = root["cam1"], t = c1["T_cn_cnm1"];
    if (!t.IsDefined() || !t.IsSequence() || t.size() != 4) {
        *err = path + ": cam1.T_cn_cnm1: want 4 rows of 4 numbers";
        return false;
    }
    cv::Mat R(3, 3, CV_64F), T(3, 1, CV_64F);
    for (int r = 0; r < 4; ++r) {
        YAML::Node row = t[r];
        std::vector<double> v;
        YAML::Node wrap;
        wrap["row"] = row;
        if (!render::yaml_vector(wrap, "row", 4, &v, &e)) {
            *err = path + ": cam1.T_cn_cnm1[" + std::to_string(r) + "]: " + e;
            return false;
        }
        if (r == 3) {
            if (v[0] != 0 || v[1] != 0 || v[2] != 0 || v[3] != 1) {
                *err = path + ": cam1.T_cn_cnm1: last row must be 0 0 0 1";
                return false;
            }
            continue;
        }
        for (int c = 0; c < 3; ++c)
            R.at<double>(r, c) = v[c];
        T.at<double>(r) = v[3];
    }
    if (!rigid(R, path + ": cam1.T_cn_cnm1", err))
        return false;
    s.T_right_left = to_isometry(R, T);
    rectify(&s);
    s.source = "Kalibr " + path;
    *out = s;
    return true;
}

bool write_imported(const std::string &out_dir, const ImportedStereo &s, std::string *err)
{
    OutputDir out(out_dir);
    const char *side[2] = {"left", "right"};
    for (int i = 0; i < 2; ++i)
        if (!out.add(std::string(side[i]) + ".yaml",
                     camera_info_yaml(s.cam[i], std::string("tars-calib import: ") + side[i] +
                                                    " camera from " + s.source),
                     err))
            return false;
    if (!out.add("stereo.yaml",
                 transform_yaml("T_right_left", s.T_right_left,
                                "tars-calib import from " + s.source +
                                    "\nX_right = T_right_left * X_left (metres)"),
                 err))
        return false;
    return out.commit(err);
}

} // namespace tars::calib
