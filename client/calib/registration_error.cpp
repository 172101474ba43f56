#include "calib/registration_error.hpp"

#include "kin/forward.hpp"
#include "render/yaml_matrix.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <fstream>

namespace tars::calib
{

namespace
{

// Search window around the predicted corners: as far as a badly registered
// overlay may be off and still be measured (beyond it the marker is just
// not found, which the HUD shows as "not seen").
constexpr int kSearchMarginPx = 40;

} // namespace

RegistrationMonitor::RegistrationMonitor(const kin::RobotModel &robot,
                                         const render::CameraModel &left,
                                         const render::CameraModel &right,
                                         const FlangeMarker &marker, double warn_px)
    : robot_(robot), cam_{left, right}, marker_(marker), warn_px_(warn_px)
{
}

std::vector<cv::Point2f> RegistrationMonitor::predicted_corners(int e,
                                                                const kin::JointVector &q) const
{
    const render::CameraModel &c = cam_[e];
    Eigen::Isometry3d T_cm =
        c.T_camera_base * kin::flange_pose(robot_, q) * marker_.T_flange_marker;
    // Printed side towards the camera (board z away from it), in front.
    if (T_cm.translation().z() <= 0 || T_cm.linear().col(2).dot(T_cm.translation()) <= 0)
        return {};
    std::vector<cv::Point3f> obj;
    for (int i = 0; i < marker_.board.corner_count(); ++i)
        obj.push_back(marker_.board.corner(i));
    cv::Mat R(3, 3, CV_64F), t(3, 1, CV_64F), K(3, 3, CV_64F), D(1, 5, CV_64F), rvec;
    for (int r = 0; r < 3; ++r) {
        for (int k = 0; k < 3; ++k) {
            R.at<double>(r, k) = T_cm.linear()(r, k);
            K.at<double>(r, k) = c.K(r, k);
        }
        t.at<double>(r) = T_cm.translation()(r);
    }
    for (int k = 0; k < 5; ++k)
        D.at<double>(k) = c.dist[size_t(k)];
    cv::Rodrigues(R, rvec);
    std::vector<cv::Point2f> px;
    cv::projectPoints(obj, rvec, t, K, D, px);
    return px;
}

EyeRegistration RegistrationMonitor::measure_eye(int e, const cv::Mat &bgr,
                                                 const kin::JointVector &q) const
{
    EyeRegistration r;
    std::vector<cv::Point2f> pred = predicted_corners(e, q);
    if (pred.empty() || bgr.empty())
        return r;
    cv::Rect box = cv::boundingRect(pred);
    const cv::Rect image(0, 0, bgr.cols, bgr.rows);
    if ((box & image) != box)
        return r; // part of the marker outside the image: not measured
    r.predicted = true;
    // The plate reaches a square beyond the outer corners; search a margin
    // beyond that.
    double sq = cv::norm(pred[1] - pred[0]);
    int m = int(std::ceil(1.5 * sq)) + kSearchMarginPx;
    cv::Rect roi = cv::Rect(box.x - m, box.y - m, box.width + 2 * m, box.height + 2 * m) & image;
    cv::Mat grey;
    cv::cvtColor(bgr(roi), grey, cv::COLOR_BGR2GRAY);
    std::vector<cv::Point2f> found;
    if (!detect_flange_marker(grey, marker_, &found, DetectEffort::live))
        return r;
    r.seen = true;
    double sum = 0;
    for (size_t i = 0; i < found.size(); ++i) {
        cv::Point2f d = found[i] + cv::Point2f(float(roi.x), float(roi.y)) - pred[i];
        double n = std::sqrt(d.dot(d));
        sum += n;
        r.max_px = std::max(r.max_px, n);
    }
    r.mean_px = sum / found.size();
    return r;
}

RegistrationError RegistrationMonitor::measure(const cv::Mat &left, const cv::Mat &right,
                                               const kin::JointVector &q) const
{
    RegistrationError out;
    out.eye[0] = measure_eye(0, left, q);
    out.eye[1] = measure_eye(1, right, q);
    for (const EyeRegistration &e : out.eye)
        out.untrusted = out.untrusted || (e.seen && e.mean_px > warn_px_);
    return out;
}

bool load_flange_marker(const std::string &dir, FlangeMarker *out, std::string *err)
{
    FlangeMarker m = default_flange_marker();
    const std::string path = dir + "/flange_marker.yaml";
    if (!std::ifstream(path)) {
        *out = m;
        return true;
    }
    YAML::Node root;
    std::vector<double> v;
    std::string e;
    if (!render::yaml_load_file(path, &root, err))
        return false;
    if (!render::yaml_matrix(root, "T_flange_marker", 4, 4, &v, &e) ||
        !render::rigid_from_rowmajor(v.data(), &m.T_flange_marker, &e)) {
        *err = path + ": T_flange_marker: " + e;
        return false;
    }
    *out = m;
    return true;
}

} // namespace tars::calib
