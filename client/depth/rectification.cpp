// Stereo rectification (rectification.hpp).
#include "depth/rectification.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>

namespace tars::depth
{

namespace
{

cv::Matx33d K_of(const tars::render::CameraModel &c)
{
    cv::Matx33d K;
    for (int r = 0; r < 3; r++)
        for (int k = 0; k < 3; k++)
            K(r, k) = c.K(r, k);
    return K;
}

cv::Mat D_of(const tars::render::CameraModel &c)
{
    cv::Mat D(1, 5, CV_64F);
    for (int k = 0; k < 5; k++)
        D.at<double>(k) = c.dist[k];
    return D;
}

// K of the same lens sampled by a grid `s` times as fine (pixel centres stay
// centres).
cv::Matx33d scaled_K(const cv::Matx33d &K, double s)
{
    cv::Matx33d k = K;
    k(0, 0) *= s;
    k(0, 1) *= s;
    k(1, 1) *= s;
    k(0, 2) = (K(0, 2) + 0.5) * s - 0.5;
    k(1, 2) = (K(1, 2) + 0.5) * s - 0.5;
    return k;
}

bool check_pair(const tars::render::CameraModel &l, const tars::render::CameraModel &r,
                double scale, std::string *err)
{
    if (l.width <= 0 || l.height <= 0) {
        *err = l.info_path + ": image_width/image_height: not positive";
        return false;
    }
    if (l.width != r.width || l.height != r.height) {
        *err = r.info_path + ": image size " + std::to_string(r.width) + "x" +
               std::to_string(r.height) + " differs from the left camera's (" + l.info_path + ": " +
               std::to_string(l.width) + "x" + std::to_string(l.height) + "): not a stereo pair";
        return false;
    }
    if (!(scale > 0 && scale <= 1)) {
        *err = "depth scale " + std::to_string(scale) + ": expected 0 < scale <= 1";
        return false;
    }
    return true;
}

} // namespace

bool build_rectification(const tars::render::CameraModel &left,
                         const tars::render::CameraModel &right, const cv::Matx33d R[2],
                         const cv::Matx34d P[2], double scale, StereoRectification *out,
                         std::string *err)
{
    if (!check_pair(left, right, scale, err))
        return false;
    const double f = P[0](0, 0);
    if (!(f > 0) || std::fabs(P[1](0, 0) - f) > 1e-6 * f ||
        std::fabs(P[1](1, 1) - P[0](1, 1)) > 1e-6 * f ||
        std::fabs(P[1](1, 2) - P[0](1, 2)) > 1e-6 * f) {
        *err = right.info_path + ": projection_matrix: focal lengths or rows differ from the "
                                 "left's: not a rectified pair";
        return false;
    }
    const double B = -P[1](0, 3) / P[1](0, 0);
    if (!(B > 1e-3)) {
        *err = right.info_path + ": the stereo baseline is " + std::to_string(B * 1000) +
               " mm (the right camera must sit at least 1 mm to the right of the left): cannot "
               "compute depth";
        return false;
    }
    StereoRectification s;
    s.cam[0] = left;
    s.cam[1] = right;
    s.full = cv::Size(left.width, left.height);
    s.scale = scale;
    s.work = cv::Size(static_cast<int>(std::lround(left.width * scale)),
                      static_cast<int>(std::lround(left.height * scale)));
    s.f_full = f;
    s.cy_full = P[0](1, 2);
    s.baseline = B;
    const double sx = static_cast<double>(s.work.width) / s.full.width;
    s.f_work = f * sx;
    s.cy_work = (s.cy_full + 0.5) * sx - 0.5;
    for (int e = 0; e < 2; e++) {
        const tars::render::CameraModel &c = s.cam[e];
        s.R[e] = R[e];
        s.cx_full[e] = P[e](0, 2);
        s.cx_work[e] = (s.cx_full[e] + 0.5) * sx - 0.5;
        s.T_base_camera[e] = c.T_camera_base.inverse();
        const cv::Matx33d Kw = scaled_K(K_of(c), sx);
        const cv::Matx33d Pw(s.f_work, 0, s.cx_work[e], 0, s.f_work, s.cy_work, 0, 0, 1);
        try {
            cv::initUndistortRectifyMap(Kw, D_of(c), R[e], Pw, s.work, CV_16SC2, s.map1[e],
                                        s.map2[e]);
            std::vector<cv::Point2d> raw(static_cast<size_t>(s.work.area())), rect;
            for (int j = 0; j < s.work.height; j++)
                for (int i = 0; i < s.work.width; i++)
                    raw[static_cast<size_t>(j) * s.work.width + i] = cv::Point2d(i, j);
            cv::undistortPoints(
                raw, rect, Kw, D_of(c), R[e], Pw,
                cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 1e-10));
            s.raw_to_rect[e].create(s.work, CV_32FC2);
            for (int j = 0; j < s.work.height; j++)
                for (int i = 0; i < s.work.width; i++) {
                    const cv::Point2d &p = rect[static_cast<size_t>(j) * s.work.width + i];
                    s.raw_to_rect[e].at<cv::Vec2f>(j, i) =
                        cv::Vec2f(static_cast<float>(p.x), static_cast<float>(p.y));
                }
        } catch (const cv::Exception &ex) {
            *err = c.info_path + ": cannot rectify: " + ex.what();
            return false;
        }
    }
    *out = std::move(s);
    return true;
}

bool rectify_from_poses(const tars::render::CameraModel &left,
                        const tars::render::CameraModel &right, double scale,
                        StereoRectification *out, std::string *err)
{
    if (!check_pair(left, right, scale, err))
        return false;
    const Eigen::Isometry3d T_rl = right.T_camera_base * left.T_camera_base.inverse();
    if (!(T_rl.translation().norm() > 1e-3)) {
        *err = right.info_path + ": the two camera poses are " +
               std::to_string(T_rl.translation().norm() * 1000) +
               " mm apart (a stereo baseline of 0): cannot compute depth";
        return false;
    }
    cv::Matx33d Rlr;
    cv::Vec3d t;
    for (int r = 0; r < 3; r++) {
        t[r] = T_rl.translation()[r];
        for (int k = 0; k < 3; k++)
            Rlr(r, k) = T_rl.linear()(r, k);
    }
    cv::Mat R1, R2, P1, P2, Q;
    try {
        // alpha 0: the rectified image holds valid pixels only, so the
        // matcher never sees the black outside of the lens.
        cv::stereoRectify(K_of(left), D_of(left), K_of(right), D_of(right),
                          cv::Size(left.width, left.height), Rlr, t, R1, R2, P1, P2, Q,
                          cv::CALIB_ZERO_DISPARITY, 0);
    } catch (const cv::Exception &ex) {
        *err = right.info_path + ": cannot rectify the pair: " + ex.what();
        return false;
    }
    if (std::fabs(P2.at<double>(1, 3)) > 1e-9 * std::fabs(P2.at<double>(0, 3)) + 1e-9) {
        *err = right.info_path + ": the cameras sit above each other, not side by side: this "
                                 "depth pipeline matches along rows";
        return false;
    }
    cv::Matx33d R[2] = {cv::Matx33d(R1), cv::Matx33d(R2)};
    cv::Matx34d P[2] = {cv::Matx34d(P1), cv::Matx34d(P2)};
    return build_rectification(left, right, R, P, scale, out, err);
}

cv::Point2d StereoRectification::rectify_point(int eye, cv::Point2d raw_px) const
{
    std::vector<cv::Point2d> in{raw_px}, o;
    const cv::Matx33d P(f_full, 0, cx_full[eye], 0, f_full, cy_full, 0, 0, 1);
    cv::undistortPoints(
        in, o, K_of(cam[eye]), D_of(cam[eye]), R[eye], P,
        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 1e-12));
    return o[0];
}

cv::Point2d StereoRectification::unrectify_point(int eye, cv::Point2d rect_px) const
{
    // The rectified ray, back in the camera frame, through the raw lens.
    cv::Vec3d ray((rect_px.x - cx_full[eye]) / f_full, (rect_px.y - cy_full) / f_full, 1.0);
    cv::Vec3d c = R[eye].t() * ray;
    std::vector<cv::Point3d> p{cv::Point3d(c[0] / c[2], c[1] / c[2], 1.0)};
    std::vector<cv::Point2d> o;
    cv::projectPoints(p, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K_of(cam[eye]), D_of(cam[eye]), o);
    return o[0];
}

Eigen::Vector3d StereoRectification::point_camera(int eye, double x, double y, double d) const
{
    const double Z = f_full * baseline / d;
    const cv::Vec3d Xr((x - cx_full[eye]) * Z / f_full, (y - cy_full) * Z / f_full, Z);
    const cv::Vec3d Xc = R[eye].t() * Xr;
    return Eigen::Vector3d(Xc[0], Xc[1], Xc[2]);
}

} // namespace tars::depth
