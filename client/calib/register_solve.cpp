#include "calib/register_solve.hpp"

#include <Eigen/Dense>
#include <opencv2/calib3d.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace tars::calib
{

namespace
{

cv::Point2d project(const RegCamera &c, const Eigen::Vector3d &X)
{
    double x = X.x() / X.z(), y = X.y() / X.z();
    const auto &d = c.dist;
    double r2 = x * x + y * y, rad = 1 + r2 * (d[0] + r2 * (d[1] + r2 * d[4]));
    double xd = x * rad + 2 * d[2] * x * y + d[3] * (r2 + 2 * x * x);
    double yd = y * rad + d[2] * (r2 + 2 * y * y) + 2 * d[3] * x * y;
    return {c.K(0, 0) * xd + c.K(0, 1) * yd + c.K(0, 2), c.K(1, 1) * yd + c.K(1, 2)};
}

cv::Mat cv_K(const RegCamera &c)
{
    cv::Mat K(3, 3, CV_64F);
    for (int r = 0; r < 3; ++r)
        for (int k = 0; k < 3; ++k)
            K.at<double>(r, k) = c.K(r, k);
    return K;
}

cv::Mat cv_D(const RegCamera &c)
{
    return (cv::Mat_<double>(1, 5) << c.dist[0], c.dist[1], c.dist[2], c.dist[3], c.dist[4]);
}

Eigen::Isometry3d iso(const cv::Mat &R, const cv::Mat &t)
{
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c)
            T.linear()(r, c) = R.at<double>(r, c);
        T.translation()(r) = t.at<double>(r);
    }
    return T;
}

void to_cv(const Eigen::Isometry3d &T, cv::Mat *R, cv::Mat *t)
{
    *R = cv::Mat(3, 3, CV_64F);
    *t = cv::Mat(3, 1, CV_64F);
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c)
            R->at<double>(r, c) = T.linear()(r, c);
        t->at<double>(r) = T.translation()(r);
    }
}

Eigen::Isometry3d exp_se3(const Eigen::Matrix<double, 6, 1> &v)
{
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    Eigen::Vector3d w = v.head<3>();
    double a = w.norm();
    if (a > 1e-15)
        T.linear() = Eigen::AngleAxisd(a, w / a).toRotationMatrix();
    T.translation() = v.tail<3>();
    return T;
}

std::vector<Eigen::Vector3d> board_points(const FlangeMarker &m)
{
    std::vector<Eigen::Vector3d> p;
    for (int i = 0; i < m.board.corner_count(); ++i) {
        cv::Point3f c = m.board.corner(i);
        p.emplace_back(c.x, c.y, c.z);
    }
    return p;
}

// Marker pose in an eye from its corners alone.
bool pnp(const RegCamera &c, const std::vector<Eigen::Vector3d> &obj,
         const std::vector<cv::Point2f> &img, Eigen::Isometry3d *T_cam_marker)
{
    std::vector<cv::Point3f> o;
    for (const auto &p : obj)
        o.emplace_back(float(p.x()), float(p.y()), float(p.z()));
    cv::Mat rvec, tvec;
    if (!cv::solvePnP(o, img, cv_K(c), cv_D(c), rvec, tvec, false, cv::SOLVEPNP_IPPE))
        return false;
    cv::solvePnPRefineLM(o, img, cv_K(c), cv_D(c), rvec, tvec);
    cv::Mat R;
    cv::Rodrigues(rvec, R);
    *T_cam_marker = iso(R, tvec);
    return true;
}

struct Problem {
    const std::vector<RegObservation> &obs;
    const RegCamera *cams;
    std::vector<Eigen::Vector3d> pts;
    int n_res = 0;
};

// Residuals (px) for X[0], X[1] (camera_T_base) and Y (flange_T_marker).
Eigen::VectorXd residuals(const Problem &p, const Eigen::Isometry3d X[2],
                          const Eigen::Isometry3d &Y)
{
    Eigen::VectorXd r(p.n_res);
    int k = 0;
    for (const RegObservation &o : p.obs)
        for (int e = 0; e < 2; ++e) {
            if (!o.seen[e])
                continue;
            Eigen::Isometry3d T = X[e] * o.T_base_flange * Y;
            for (size_t i = 0; i < p.pts.size(); ++i) {
                cv::Point2d q = project(p.cams[e], T * p.pts[i]);
                r[k++] = q.x - o.corners[e][i].x;
                r[k++] = q.y - o.corners[e][i].y;
            }
        }
    return r;
}

void apply(const Eigen::VectorXd &d, const Eigen::Isometry3d X0[2], const Eigen::Isometry3d &Y0,
           Eigen::Isometry3d X[2], Eigen::Isometry3d *Y)
{
    X[0] = exp_se3(d.segment<6>(0)) * X0[0];
    X[1] = exp_se3(d.segment<6>(6)) * X0[1];
    *Y = Y0 * exp_se3(d.segment<6>(12));
}

int refine(const Problem &p, Eigen::Isometry3d X[2], Eigen::Isometry3d *Y)
{
    double lambda = 1e-3;
    Eigen::VectorXd r = residuals(p, X, *Y);
    double cost = r.squaredNorm();
    int it = 0;
    for (; it < 100; ++it) {
        Eigen::MatrixXd J(p.n_res, 18);
        for (int j = 0; j < 18; ++j) {
            Eigen::VectorXd d = Eigen::VectorXd::Zero(18);
            const double h = j % 6 < 3 ? 1e-7 : 1e-8;
            d[j] = h;
            Eigen::Isometry3d Xp[2], Yp;
            apply(d, X, *Y, Xp, &Yp);
            Eigen::VectorXd rp = residuals(p, Xp, Yp);
            d[j] = -h;
            apply(d, X, *Y, Xp, &Yp);
            J.col(j) = (rp - residuals(p, Xp, Yp)) / (2 * h);
        }
        Eigen::MatrixXd A = J.transpose() * J;
        Eigen::VectorXd g = J.transpose() * r;
        bool improved = false;
        for (int tries = 0; tries < 10 && !improved; ++tries) {
            Eigen::MatrixXd Ad = A;
            Ad.diagonal() *= 1 + lambda;
            Eigen::VectorXd d = -Ad.ldlt().solve(g);
            Eigen::Isometry3d Xn[2], Yn;
            apply(d, X, *Y, Xn, &Yn);
            Eigen::VectorXd rn = residuals(p, Xn, Yn);
            double c = rn.squaredNorm();
            if (c < cost) {
                improved = true;
                X[0] = Xn[0], X[1] = Xn[1], *Y = Yn;
                double rel = (cost - c) / std::max(cost, 1e-30);
                cost = c, r = rn;
                lambda = std::max(lambda / 10, 1e-12);
                if (rel < 1e-12 || d.norm() < 1e-12)
                    return it + 1;
            } else {
                lambda *= 10;
            }
        }
        if (!improved)
            break;
    }
    return it;
}

// For messages: no "-0.00".
double tidy(double v)
{
    return std::abs(v) < 5e-3 ? 0.0 : v;
}

Eigen::Isometry3d snap(Eigen::Isometry3d T)
{
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(T.linear(), Eigen::ComputeFullU | Eigen::ComputeFullV);
    T.linear() = svd.matrixU() * svd.matrixV().transpose();
    return T;
}

} // namespace

RotationSpread rotation_spread(const std::vector<RegObservation> &obs, int eye)
{
    RotationSpread s;
    Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
    int n = 0;
    auto counts = [&](size_t i) { return eye < 0 || obs[i].seen[eye]; };
    for (size_t i = 0; i < obs.size(); ++i)
        for (size_t j = i + 1; j < obs.size(); ++j) {
            if (!counts(i) || !counts(j))
                continue;
            Eigen::AngleAxisd aa(obs[i].T_base_flange.linear().transpose() *
                                 obs[j].T_base_flange.linear());
            // In the base frame, so the advice names base axes.
            Eigen::Vector3d w = obs[i].T_base_flange.linear() * aa.axis() * aa.angle();
            M += w * w.transpose();
            ++n;
        }
    if (!n)
        return s;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(M / n);
    for (int k = 0; k < 3; ++k)
        s.deg[k] = std::sqrt(std::max(0.0, es.eigenvalues()[k])) * 180 / M_PI;
    s.main_axis = es.eigenvectors().col(2);
    // One sign for messages: the largest component positive.
    Eigen::Index k;
    s.main_axis.cwiseAbs().maxCoeff(&k);
    if (s.main_axis[k] < 0)
        s.main_axis = -s.main_axis;
    return s;
}

bool rotation_spread_ok(const std::vector<RegObservation> &obs, int eye, const std::string &which,
                        std::string *err)
{
    const RotationSpread sp = rotation_spread(obs, eye);
    if (sp.second() >= kMinRotationSpreadDeg)
        return true;
    char b[600];
    const Eigen::Vector3d &a = sp.main_axis;
    int n = 0;
    for (const RegObservation &o : obs)
        n += eye < 0 || o.seen[eye];
    if (sp.largest() < kMinRotationSpreadDeg)
        std::snprintf(b, sizeof b,
                      "ill-conditioned: the flange hardly turns between the %d poses %s "
                      "(rotation spread %.1f, %.1f, %.1f deg, need >= %.0f about two axes): add "
                      "poses tilted by 15-30 deg about two different axes, e.g. base x and base y",
                      n, which.c_str(), sp.deg[0], sp.deg[1], sp.deg[2], kMinRotationSpreadDeg);
    else
        std::snprintf(b, sizeof b,
                      "ill-conditioned: the %d poses %s turn about one axis only (%.1f deg about "
                      "base [%.2f %.2f %.2f], %.1f deg about any other, need >= %.0f): add poses "
                      "tilted by 15-30 deg about an axis perpendicular to it",
                      n, which.c_str(), sp.deg[2], tidy(a.x()), tidy(a.y()), tidy(a.z()), sp.deg[1],
                      kMinRotationSpreadDeg);
    *err = b;
    return false;
}

std::vector<cv::Point2f> project_marker(const RegCamera &cam, const Eigen::Isometry3d &X,
                                        const Eigen::Isometry3d &B, const FlangeMarker &m)
{
    std::vector<cv::Point2f> out;
    for (const Eigen::Vector3d &p : marker_corners_in_flange(m)) {
        cv::Point2d q = project(cam, X * B * p);
        out.emplace_back(float(q.x), float(q.y));
    }
    return out;
}

namespace
{

// One solve over every corner set marked seen: the checks, the hand-eye
// initial values and the joint refinement.
bool solve_once(const std::vector<RegObservation> &obs, const RegCamera cams[2],
                const FlangeMarker &marker, RegResult *out, std::string *err)
{
    const char *eye[2] = {"left", "right"};
    Problem p{obs, cams, board_points(marker)};
    for (int e = 0; e < 2; ++e) {
        int n = 0;
        for (const RegObservation &o : obs)
            n += o.seen[e];
        if (n < kMinPosesPerEye) {
            *err = std::string("the marker was found at ") + std::to_string(n) + " poses in the " +
                   eye[e] + " camera; the solve needs " + std::to_string(kMinPosesPerEye);
            return false;
        }
    }
    // Each eye's hand-eye solve has only the poses that eye saw: each set
    // must turn about two axes.
    for (int e = 0; e < 2; ++e)
        if (!rotation_spread_ok(obs, e, std::string("the ") + eye[e] + " camera saw", err))
            return false;
    // Initial values per eye: the marker in the camera by solvePnP, then
    // OpenCV's robot-world/hand-eye solve. Mapped onto its names with our
    // camera as its "world" and our marker as its "camera" (a camera
    // riding on the gripper): cTw = marker_T_camera, gTb = flange_T_base,
    // so its wTb is our camera_T_base and its cTg our marker_T_flange.
    std::vector<std::vector<Eigen::Isometry3d>> T_cm(2);
    Eigen::Isometry3d X[2], Y = Eigen::Isometry3d::Identity();
    Eigen::Isometry3d Y_eye[2];
    for (int e = 0; e < 2; ++e) {
        std::vector<cv::Mat> Rw2c, tw2c, Rb2g, tb2g;
        for (const RegObservation &o : obs) {
            if (!o.seen[e])
                continue;
            Eigen::Isometry3d Tcm;
            if (!pnp(cams[e], p.pts, o.corners[e], &Tcm)) {
                *err = o.label + ": " + eye[e] + " camera: solvePnP of the marker failed";
                return false;
            }
            cv::Mat R, t;
            to_cv(Tcm.inverse(), &R, &t);
            Rw2c.push_back(R), tw2c.push_back(t);
            to_cv(o.T_base_flange.inverse(), &R, &t);
            Rb2g.push_back(R), tb2g.push_back(t);
        }
        cv::Mat Rbw, tbw, Rgc, tgc;
        try {
            cv::calibrateRobotWorldHandEye(Rw2c, tw2c, Rb2g, tb2g, Rbw, tbw, Rgc, tgc,
                                           cv::CALIB_ROBOT_WORLD_HAND_EYE_SHAH);
        } catch (const cv::Exception &ex) {
            *err = std::string(eye[e]) + " camera: calibrateRobotWorldHandEye: " + ex.err;
            return false;
        }
        X[e] = snap(iso(Rbw, tbw));
        Y_eye[e] = snap(iso(Rgc, tgc).inverse());
    }
    Y = Y_eye[0];
    for (const RegObservation &o : obs)
        for (int e = 0; e < 2; ++e)
            p.n_res += o.seen[e] ? 2 * int(p.pts.size()) : 0;
    RegResult r;
    r.iterations = refine(p, X, &Y);
    r.T_camera_base[0] = snap(X[0]);
    r.T_camera_base[1] = snap(X[1]);
    r.T_flange_marker = snap(Y);
    // Residuals.
    double sum2[2] = {0, 0};
    int cnt[2] = {0, 0}, poses[2] = {0, 0};
    for (const RegObservation &o : obs) {
        RegPoseError pe;
        for (int e = 0; e < 2; ++e) {
            if (!o.seen[e])
                continue;
            Eigen::Isometry3d T = r.T_camera_base[e] * o.T_base_flange * r.T_flange_marker;
            double s2 = 0, smm = 0;
            Eigen::Isometry3d Tpnp;
            bool have_pnp = pnp(cams[e], p.pts, o.corners[e], &Tpnp);
            for (size_t i = 0; i < p.pts.size(); ++i) {
                cv::Point2d q = project(cams[e], T * p.pts[i]);
                double dx = q.x - o.corners[e][i].x, dy = q.y - o.corners[e][i].y;
                s2 += dx * dx + dy * dy;
                if (have_pnp)
                    smm += (T * p.pts[i] - Tpnp * p.pts[i]).norm() * 1e3;
            }
            pe.px[e] = std::sqrt(s2 / p.pts.size());
            pe.mm[e] = smm / p.pts.size();
            sum2[e] += s2;
            cnt[e] += int(p.pts.size());
            r.mean_mm[e] += pe.mm[e];
            r.max_mm[e] = std::max(r.max_mm[e], pe.mm[e]);
            ++poses[e];
        }
        r.per_pose.push_back(pe);
    }
    for (int e = 0; e < 2; ++e) {
        r.rms_px[e] = std::sqrt(sum2[e] / std::max(1, cnt[e]));
        r.mean_mm[e] /= std::max(1, poses[e]);
    }
    *out = r;
    return true;
}

// RMS px of one eye's corners against the marker projected from a solve.
double corner_rms(const RegCamera &cam, const RegResult &r, int e, const RegObservation &o,
                  const std::vector<cv::Point2f> &corners, const std::vector<Eigen::Vector3d> &pts)
{
    Eigen::Isometry3d T = r.T_camera_base[e] * o.T_base_flange * r.T_flange_marker;
    double s2 = 0;
    for (size_t i = 0; i < pts.size(); ++i) {
        cv::Point2d q = project(cam, T * pts[i]);
        s2 += std::pow(q.x - corners[i].x, 2) + std::pow(q.y - corners[i].y, 2);
    }
    return std::sqrt(s2 / double(pts.size()));
}

} // namespace

bool solve_registration(const std::vector<RegObservation> &obs, const RegCamera cams[2],
                        const FlangeMarker &marker, RegResult *out, std::string *err)
{
    // One corner set far off the solve pulls every unknown (least squares):
    // in the filmed lab one pose's plate, read in the reverse order by the
    // detector, was 8.7 px off and moved the left camera 13 mm. Such a set
    // is read back to front when that fits, else left out of the solve; both
    // are said in the result's notes, and the solve runs again without it.
    const char *eye[2] = {"left", "right"};
    const std::vector<Eigen::Vector3d> pts = board_points(marker);
    std::vector<RegObservation> work = obs;
    std::vector<std::string> notes;
    for (int round = 0;; ++round) { // at most 3 rounds of outliers
        RegResult r;
        if (!solve_once(work, cams, marker, &r, err)) {
            if (!notes.empty())
                *err += " (after " + notes.back() + ")";
            return false;
        }
        bool changed = false;
        for (int e = 0; e < 2 && round < 3; ++e) {
            std::vector<double> px;
            for (size_t i = 0; i < work.size(); ++i)
                if (work[i].seen[e])
                    px.push_back(r.per_pose[i].px[e]);
            std::nth_element(px.begin(), px.begin() + long(px.size() / 2), px.end());
            const double median = px[px.size() / 2];
            const double limit = std::max(kOutlierMinPx, kOutlierTimesMedian * median);
            for (size_t i = 0; i < work.size(); ++i) {
                RegObservation &o = work[i];
                const double was = r.per_pose[i].px[e];
                if (!o.seen[e] || was <= limit)
                    continue;
                std::vector<cv::Point2f> rev(o.corners[e].rbegin(), o.corners[e].rend());
                const double now = corner_rms(cams[e], r, e, o, rev, pts);
                char b[200];
                // Against a solve the outlier still pulls, the right order
                // fits far better but maybe not within the limit yet; the
                // next round judges it again.
                if (now < 0.25 * was) {
                    o.corners[e] = rev;
                    std::snprintf(b, sizeof b,
                                  "%s, %s camera: corners read in reverse order (%.2f px from "
                                  "the solve, %.2f px reversed)",
                                  o.label.c_str(), eye[e], was, now);
                } else {
                    o.seen[e] = false;
                    std::snprintf(b, sizeof b,
                                  "%s, %s camera: left out, %.2f px from the solve (median "
                                  "%.2f px)",
                                  o.label.c_str(), eye[e], was, median);
                }
                notes.push_back(b);
                changed = true;
            }
        }
        if (!changed) {
            r.notes = notes;
            *out = r;
            return true;
        }
    }
}

} // namespace tars::calib
