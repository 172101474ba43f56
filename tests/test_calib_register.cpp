// test_calib_register: the registration solve on synthetic observations
// (truth recovered; ill-conditioned poses refused, naming what to add), the
// flange marker's corner order, the live registration error, and the
// imports of OpenCV stereo_calib and Kalibr files.
#include "calib_test_support.hpp"

#include "calib/calib_import.hpp"
#include "calib/flange_marker.hpp"
#include "calib/register_plan.hpp"
#include "calib/register_solve.hpp"
#include "calib/registration_error.hpp"
#include "calib/target_render.hpp"
#include "kin/forward.hpp"
#include "registration_hook.hpp"
#include "registration_worker.hpp"
#include "render/camera_model.hpp"
#include "render/hud.hpp"

#include <opencv2/core/persistence.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <thread>

#include <check.h>
#include "check_main.h"

using namespace tars::calib;
using calib_test::make_tmpdir;

namespace
{

const std::string kLab = TARS_LAB_CALIB;
const std::string kData = TARS_TEST_DATA;

tars::render::CameraModel lab_cam(int e)
{
    tars::render::CameraModel c;
    std::string err;
    const char *s = e ? "right" : "left";
    ck_assert_msg(tars::render::load_camera(kLab + "/" + s + ".yaml", kLab + "/" + s + "_pose.yaml",
                                            &c, &err),
                  "%s", err.c_str());
    return c;
}

RegCamera reg_cam(const tars::render::CameraModel &c)
{
    RegCamera r;
    r.K = c.K, r.dist = c.dist, r.width = c.width, r.height = c.height;
    return r;
}

double rot_deg(const Eigen::Isometry3d &a, const Eigen::Isometry3d &b)
{
    return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle() * 180 / M_PI;
}

// Observations of the stops with corners projected through the truth plus
// Gaussian noise.
std::vector<RegObservation> observe(const std::vector<tars::kin::JointVector> &qs,
                                    const RegCamera cams[2], const Eigen::Isometry3d X[2],
                                    const FlangeMarker &m, double sigma)
{
    std::mt19937 rng(5);
    std::normal_distribution<double> n(0, sigma);
    const tars::kin::RobotModel robot = tars::kin::RobotModel::puma560();
    std::vector<RegObservation> obs;
    for (size_t i = 0; i < qs.size(); ++i) {
        RegObservation o;
        o.label = "pose " + std::to_string(i + 1);
        o.T_base_flange = tars::kin::flange_pose(robot, qs[i]);
        for (int e = 0; e < 2; ++e) {
            o.corners[e] = project_marker(cams[e], X[e], o.T_base_flange, m);
            for (auto &p : o.corners[e])
                p += cv::Point2f(float(n(rng)), float(n(rng)));
            o.seen[e] = true;
        }
        obs.push_back(o);
    }
    return obs;
}

std::vector<tars::kin::JointVector> planned_stops(int n, double tilt, double roll)
{
    tars::render::CameraModel c[2] = {lab_cam(0), lab_cam(1)};
    RegCamera cams[2] = {reg_cam(c[0]), reg_cam(c[1])};
    Eigen::Isometry3d est[2] = {c[0].T_camera_base, c[1].T_camera_base};
    PlanOptions po;
    po.max_tilt_deg = tilt, po.max_roll_deg = roll;
    PlannedPoses pp;
    std::string err;
    tars::kin::JointVector start;
    start << 0, 0.6, -2.4, 0, 0.4, 0;
    ck_assert_msg(plan_registration(tars::kin::RobotModel::puma560(), start,
                                    default_flange_marker(), cams, est, n, po, &pp, &err),
                  "%s", err.c_str());
    ck_assert_uint_eq(pp.q.size(), size_t(n));
    return pp.q;
}

} // namespace

START_TEST(solve_recovers_synthetic_truth)
{
    tars::render::CameraModel c[2] = {lab_cam(0), lab_cam(1)};
    RegCamera cams[2] = {reg_cam(c[0]), reg_cam(c[1])};
    Eigen::Isometry3d X[2] = {c[0].T_camera_base, c[1].T_camera_base};
    FlangeMarker truth = default_flange_marker();
    // The marker is not where the nominal mount says: 3 mm and 1 degree off.
    truth.T_flange_marker =
        truth.T_flange_marker * Eigen::AngleAxisd(0.017, Eigen::Vector3d::UnitY());
    truth.T_flange_marker.translation() += Eigen::Vector3d(0.003, -0.002, 0.001);
    auto obs = observe(planned_stops(10, 25, 60), cams, X, truth, 0.1);
    RegResult r;
    std::string err;
    ck_assert_msg(solve_registration(obs, cams, default_flange_marker(), &r, &err), "%s",
                  err.c_str());
    for (int e = 0; e < 2; ++e) {
        double dt = (r.T_camera_base[e].translation() - X[e].translation()).norm() * 1e3;
        double dr = rot_deg(r.T_camera_base[e], X[e]);
        std::printf("  eye %d: %.3f mm, %.4f deg; rms %.3f px, %.3f mm\n", e, dt, dr, r.rms_px[e],
                    r.mean_mm[e]);
        ck_assert_msg(dt < 1.5 && dr < 0.08, "eye %d off by %.3f mm %.4f deg", e, dt, dr);
        ck_assert_msg(r.rms_px[e] < 0.2, "rms %.3f", r.rms_px[e]);
    }
    double dy =
        (r.T_flange_marker.translation() - truth.T_flange_marker.translation()).norm() * 1e3;
    ck_assert_msg(dy < 1.0, "T_flange_marker off by %.3f mm", dy);
}
END_TEST

// A corner set read back to front (the detector's half-turn ambiguity, seen
// in the filmed lab) is put right, a set that fits no order is left out,
// both are named in the notes, and the truth is still recovered.
START_TEST(solve_survives_outlier_corner_sets)
{
    tars::render::CameraModel c[2] = {lab_cam(0), lab_cam(1)};
    RegCamera cams[2] = {reg_cam(c[0]), reg_cam(c[1])};
    Eigen::Isometry3d X[2] = {c[0].T_camera_base, c[1].T_camera_base};
    auto obs = observe(planned_stops(12, 25, 60), cams, X, default_flange_marker(), 0.1);
    std::reverse(obs[3].corners[0].begin(), obs[3].corners[0].end());
    for (size_t i = 0; i < obs[7].corners[1].size(); i += 2)
        obs[7].corners[1][i] += cv::Point2f(9, -7);
    RegResult r;
    std::string err;
    ck_assert_msg(solve_registration(obs, cams, default_flange_marker(), &r, &err), "%s",
                  err.c_str());
    for (const std::string &n : r.notes)
        std::printf("  note: %s\n", n.c_str());
    ck_assert_uint_eq(r.notes.size(), 2);
    ck_assert_msg(r.notes[0].find("pose 4, left camera: corners read in reverse order") == 0, "%s",
                  r.notes[0].c_str());
    ck_assert_msg(r.notes[1].find("pose 8, right camera: left out") == 0, "%s", r.notes[1].c_str());
    for (int e = 0; e < 2; ++e) {
        double dt = (r.T_camera_base[e].translation() - X[e].translation()).norm() * 1e3;
        double dr = rot_deg(r.T_camera_base[e], X[e]);
        std::printf("  eye %d: %.3f mm, %.4f deg; rms %.3f px\n", e, dt, dr, r.rms_px[e]);
        ck_assert_msg(dt < 1.5 && dr < 0.08, "eye %d off by %.3f mm %.4f deg", e, dt, dr);
        ck_assert_msg(r.rms_px[e] < 0.2, "rms %.3f", r.rms_px[e]);
    }
}
END_TEST

START_TEST(solve_refuses_ill_conditioned)
{
    tars::render::CameraModel c[2] = {lab_cam(0), lab_cam(1)};
    RegCamera cams[2] = {reg_cam(c[0]), reg_cam(c[1])};
    Eigen::Isometry3d X[2] = {c[0].T_camera_base, c[1].T_camera_base};
    // Translation only: every stop has the flange turned the same way.
    const tars::kin::RobotModel robot = tars::kin::RobotModel::puma560();
    auto stops = planned_stops(6, 0, 0);
    Eigen::Matrix3d R0 = tars::kin::flange_pose(robot, stops[0]).linear();
    std::vector<RegObservation> obs = observe(stops, cams, X, default_flange_marker(), 0.1);
    for (auto &o : obs) {
        o.T_base_flange.linear() = R0;
        for (int e = 0; e < 2; ++e)
            o.corners[e] = project_marker(cams[e], X[e], o.T_base_flange, default_flange_marker());
    }
    RegResult r;
    std::string err;
    ck_assert(!solve_registration(obs, cams, default_flange_marker(), &r, &err));
    ck_assert_msg(err.find("ill-conditioned") != std::string::npos &&
                      err.find("add poses tilted") != std::string::npos,
                  "%s", err.c_str());
    // Turning about one axis only: named.
    for (size_t i = 0; i < obs.size(); ++i) {
        obs[i].T_base_flange.linear() = Eigen::AngleAxisd(0.2 * i, Eigen::Vector3d::UnitZ()) * R0;
    }
    ck_assert(!solve_registration(obs, cams, default_flange_marker(), &r, &err));
    ck_assert_msg(err.find("about one axis only") != std::string::npos &&
                      err.find("[0.00 0.00 1.00]") != std::string::npos,
                  "%s", err.c_str());
}
END_TEST

// The survey and the registration plan stay at speed_fraction of every
// joint's speed and acceleration limits (the server's following-error
// watchdog aborted faster survey plans on a loaded machine), pass the
// server's validator, and hold still at each stop.
START_TEST(plans_are_gentle)
{
    const tars::kin::RobotModel robot = tars::kin::RobotModel::puma560();
    tars::render::CameraModel c[2] = {lab_cam(0), lab_cam(1)};
    RegCamera cams[2] = {reg_cam(c[0]), reg_cam(c[1])};
    Eigen::Isometry3d est[2] = {c[0].T_camera_base, c[1].T_camera_base};
    tars::kin::JointVector start;
    start << 0, 0.6, -2.4, 0, 0.4, 0;
    robot_model_t lim;
    robot_model_puma560(&lim);
    plan_rules_t rules;
    plan_rules_default(&rules);
    for (double f : {0.25, 0.1}) {
        PlanOptions po;
        po.speed_fraction = f;
        PlannedPoses pp[2];
        std::string err;
        ck_assert_msg(plan_survey(robot, start, default_flange_marker(), po, &pp[0], &err), "%s",
                      err.c_str());
        ck_assert_msg(plan_registration(robot, start, default_flange_marker(), cams, est, 15, po,
                                        &pp[1], &err),
                      "%s", err.c_str());
        for (int k = 0; k < 2; ++k) {
            plan_verdict_t v;
            ck_assert_int_eq(plan_validate(&rules, &lim, pp[k].plan.get(), nullptr, &v), PLAN_OK);
            std::printf("  speed_fraction %.2f %s: %zu stops, %.1f s, peak speed %.3f, acc %.3f of "
                        "the limits\n",
                        f, k ? "registration" : "survey", pp[k].q.size(),
                        plan_duration(pp[k].plan.get()), v.peak_vel_ratio, v.peak_acc_ratio);
            ck_assert_msg(v.peak_vel_ratio <= f + 1e-9 && v.peak_acc_ratio <= f + 1e-9,
                          "peak speed %.3f, acc %.3f of the limits (want <= %.2f)",
                          v.peak_vel_ratio, v.peak_acc_ratio, f);
            // Each stop is held: its two waypoints are the same q.
            for (size_t i = 0; i < pp[k].q.size(); ++i) {
                double qa[6], qb[6];
                plan_sample(pp[k].plan.get(), pp[k].dwell_start[i] + 0.01, qa, nullptr);
                plan_sample(pp[k].plan.get(), pp[k].dwell_start[i] + po.dwell_s - 0.01, qb,
                            nullptr);
                for (int j = 0; j < 6; ++j)
                    ck_assert_msg(std::abs(qa[j] - pp[k].q[i][j]) < 1e-9 &&
                                      std::abs(qb[j] - pp[k].q[i][j]) < 1e-9,
                                  "stop %zu not held", i);
            }
        }
    }
}
END_TEST


// The registration plan itself is well conditioned: the flange turns by
// 15-30 deg about at least two axes between its stops, for the lab's
// default cameras and for the pair test_calib_lab moves elsewhere, with
// every stop's marker predicted in view of both cameras. (The first lab
// runs planned stops whose rotations spread < 3 deg and were refused.)
START_TEST(registration_plan_is_well_conditioned)
{
    const tars::kin::RobotModel robot = tars::kin::RobotModel::puma560();
    tars::render::CameraModel c[2] = {lab_cam(0), lab_cam(1)};
    RegCamera cams[2] = {reg_cam(c[0]), reg_cam(c[1])};
    Eigen::Isometry3d rigs[2][2] = {{c[0].T_camera_base, c[1].T_camera_base}, {}};
    calib_test::moved_lab_cameras(rigs[1]);
    tars::kin::JointVector start;
    start << 0, 0.6, -2.4, 0, 0.4, 0;
    for (int k = 0; k < 2; ++k) {
        for (unsigned seed : {1u, 2u, 3u}) {
            PlanOptions po;
            po.seed = seed;
            PlannedPoses pp;
            std::string err;
            ck_assert_msg(plan_registration(robot, start, default_flange_marker(), cams, rigs[k],
                                            15, po, &pp, &err),
                          "%s", err.c_str());
            std::vector<RegObservation> obs =
                observe(pp.q, cams, rigs[k], default_flange_marker(), 0);
            RotationSpread sp = rotation_spread(obs);
            std::printf("  %s cameras, seed %u: %zu stops, rotation spread %.1f %.1f %.1f deg\n",
                        k ? "moved" : "default", seed, pp.q.size(), sp.deg[0], sp.deg[1],
                        sp.deg[2]);
            ck_assert_msg(sp.second() >= 12, "rotation spread %.1f %.1f %.1f deg", sp.deg[0],
                          sp.deg[1], sp.deg[2]);
            // On one branch of the arm: no elbow or shoulder swing between stops.
            for (size_t i = 1; i < pp.q.size(); ++i)
                ck_assert_msg((pp.q[i] - pp.q[i - 1]).head<3>().cwiseAbs().maxCoeff() <= 0.6,
                              "stop %zu: the arm swings to another branch", i + 1);
            for (const RegObservation &o : obs)
                for (int e = 0; e < 2; ++e)
                    for (const cv::Point2f &p : o.corners[e])
                        ck_assert_msg(p.x > 0 && p.y > 0 && p.x < cams[e].width &&
                                          p.y < cams[e].height,
                                      "%s: corner outside the image", o.label.c_str());
        }
    }
}
END_TEST

namespace
{

// The lab's left camera filming the marker plate at q: grey image.
cv::Mat film_marker(const tars::render::CameraModel &c, const tars::kin::JointVector &q,
                    const FlangeMarker &m, const RayMap &rays)
{
    TargetFace face(m.board, m.margin_squares);
    Eigen::Isometry3d T = c.T_camera_base *
                          tars::kin::flange_pose(tars::kin::RobotModel::puma560(), q) *
                          m.T_flange_marker;
    return render_target_image(rays, face, T, 120);
}

} // namespace

START_TEST(marker_corner_order_and_live_error)
{
    tars::render::CameraModel c[2] = {lab_cam(0), lab_cam(1)};
    FlangeMarker m = default_flange_marker();
    RayMap rays = make_ray_map(c[0].K, c[0].dist, c[0].width, c[0].height, 3);
    auto stops = planned_stops(6, 25, 80);
    RegistrationMonitor mon(tars::kin::RobotModel::puma560(), c[0], c[1], m);
    int measured = 0;
    for (const auto &q : stops) {
        cv::Mat g = film_marker(c[0], q, m, rays), bgr;
        std::vector<cv::Point2f> found, pred = mon.predicted_corners(0, q);
        ck_assert_uint_eq(pred.size(), 20);
        ck_assert_msg(detect_flange_marker(g, m, &found), "marker not found");
        double worst = 0;
        for (size_t i = 0; i < found.size(); ++i)
            worst = std::max(worst, double(cv::norm(found[i] - pred[i])));
        // In order (never the grid read from its other end): every corner
        // on its own projection.
        ck_assert_msg(worst < 0.5, "corner %.2f px from its projection", worst);
        cv::cvtColor(g, bgr, cv::COLOR_GRAY2BGR);
        RegistrationError e = mon.measure(bgr, bgr, q);
        ck_assert(e.eye[0].predicted && e.eye[0].seen);
        ck_assert_msg(e.eye[0].mean_px < 0.3, "%.3f px with the true calibration",
                      e.eye[0].mean_px);
        ck_assert(!e.untrusted || e.eye[1].mean_px > kRegistrationWarnPx);
        ++measured;
        // A camera pose 0.5 degree off: the error shows and the HUD warns.
        tars::render::CameraModel off = c[0];
        off.T_camera_base =
            Eigen::AngleAxisd(0.5 * M_PI / 180, Eigen::Vector3d::UnitY()) * off.T_camera_base;
        RegistrationMonitor bad(tars::kin::RobotModel::puma560(), off, c[1], m);
        RegistrationError eb = bad.measure(bgr, bgr, q);
        ck_assert(eb.eye[0].seen);
        ck_assert_msg(eb.eye[0].mean_px > 4.0 && eb.untrusted, "%.2f px", eb.eye[0].mean_px);
        // What the operator sees: the HUD line (white, no warning, with the
        // true calibration; red with OVERLAY NOT TRUSTED with the bad one),
        // and pairs.csv's reg_left_px, reg_right_px.
        for (int k = 0; k < 2; ++k) {
            const RegistrationError &r = k ? eb : e;
            tars::render::HudState hs;
            tars::client::registration_to_hud(r, &hs);
            const tars::render::HudLine *line = nullptr;
            auto lines = tars::render::hud_lines(hs);
            for (const auto &l : lines)
                if (l.text.rfind("registration", 0) == 0)
                    line = &l;
            ck_assert_msg(line, "no registration line in the HUD");
            char want[32];
            std::snprintf(want, sizeof want, "L %.2f px", r.eye[0].mean_px);
            ck_assert_msg(line->text.find(want) != std::string::npos, "%s", line->text.c_str());
            bool warned = line->text.find("OVERLAY NOT TRUSTED") != std::string::npos;
            bool red = line->bgr[2] > 200 && line->bgr[1] < 100;
            ck_assert_msg(warned == r.untrusted && red == r.untrusted, "%s: '%s'",
                          k ? "bad" : "true", line->text.c_str());
            double px[2];
            tars::client::registration_columns(r, px);
            ck_assert(std::abs(px[0] - r.eye[0].mean_px) < 1e-12);
        }
    }
    ck_assert_int_eq(measured, 6);
    // The marker turned away from the camera: not predicted, not measured.
    tars::kin::JointVector q = stops[0];
    q[0] += M_PI; // the arm turned round: the plate faces away from the cameras
    RegistrationError away = mon.measure(cv::Mat(480, 640, CV_8UC3, cv::Scalar(90, 90, 90)),
                                         cv::Mat(480, 640, CV_8UC3, cv::Scalar(90, 90, 90)), q);
    ck_assert(!away.eye[0].predicted && !away.eye[0].seen && !away.untrusted);
    // Nothing measured: no HUD line, empty pairs.csv columns.
    tars::render::HudState hs;
    tars::client::registration_to_hud(away, &hs);
    for (const auto &l : tars::render::hud_lines(hs))
        ck_assert_msg(l.text.rfind("registration", 0) != 0, "%s", l.text.c_str());
    double px[2];
    tars::client::registration_columns(away, px);
    ck_assert(std::isnan(px[0]) && std::isnan(px[1]));
}
END_TEST

namespace
{

// Waits until the worker has made n measurements (10 s at most).
bool wait_measured(const tars::client::RegistrationWorker &w, long n)
{
    for (int i = 0; i < 1000 && w.measured() < n; ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    return w.measured() >= n;
}

} // namespace

// The window's registration error, measured off its UI thread: the same
// figure as in line, only from the newest calibration (a nudge drops what
// the older one measured), and no more often than asked.
START_TEST(registration_worker_shows_newest_calibration)
{
    tars::render::CameraModel c[2] = {lab_cam(0), lab_cam(1)};
    FlangeMarker m = default_flange_marker();
    RayMap rays = make_ray_map(c[0].K, c[0].dist, c[0].width, c[0].height, 3);
    const tars::kin::JointVector q = planned_stops(6, 25, 80)[0];
    cv::Mat bgr;
    cv::cvtColor(film_marker(c[0], q, m, rays), bgr, cv::COLOR_GRAY2BGR);
    const cv::Mat blank(bgr.size(), CV_8UC3, cv::Scalar(90, 90, 90)); // the right eye: no marker
    auto good = std::make_shared<const RegistrationMonitor>(tars::kin::RobotModel::puma560(),
                                                            c[0], c[1], m);
    tars::render::CameraModel off = c[0];
    off.T_camera_base =
        Eigen::AngleAxisd(0.5 * M_PI / 180, Eigen::Vector3d::UnitY()) * off.T_camera_base;
    auto bad = std::make_shared<const RegistrationMonitor>(tars::kin::RobotModel::puma560(), off,
                                                           c[1], m);
    const RegistrationError want = good->measure(bgr, blank, q);
    ck_assert(want.eye[0].seen && !want.untrusted);

    tars::client::RegistrationWorker w(0);
    ck_assert(!w.latest().eye[0].seen); // nothing measured yet: nothing shown
    ck_assert(w.offer(good, bgr, blank, q));
    ck_assert(wait_measured(w, 1));
    RegistrationError got = w.latest();
    ck_assert(got.eye[0].seen && !got.untrusted);
    ck_assert_msg(std::abs(got.eye[0].mean_px - want.eye[0].mean_px) < 1e-9, "%.4f against %.4f",
                  got.eye[0].mean_px, want.eye[0].mean_px);
    // The images are copied: the caller draws its overlay into its own.
    cv::Mat mine = bgr.clone();
    ck_assert(w.offer(good, mine, blank, q));
    mine.setTo(cv::Scalar(0, 0, 0));
    ck_assert(wait_measured(w, 2));
    ck_assert(w.latest().eye[0].seen);

    // A nudged calibration: the old figure is gone at once, the new one
    // follows (and warns).
    ck_assert(w.offer(bad, bgr, blank, q));
    ck_assert(!w.latest().eye[0].seen);
    ck_assert(wait_measured(w, 3));
    ck_assert(w.latest().eye[0].seen && w.latest().untrusted);
    // A measurement still running when the calibration changes is not shown.
    ck_assert(w.offer(good, bgr, blank, q));
    ck_assert(!w.offer(bad, bgr, blank, q)); // busy: not taken, but now the newest
    ck_assert(wait_measured(w, 4));
    ck_assert(!w.latest().eye[0].seen && !w.latest().untrusted);

    // At most one measurement per interval.
    tars::client::RegistrationWorker slow(3600LL * 1000000);
    ck_assert(slow.offer(good, bgr, blank, q));
    ck_assert(wait_measured(slow, 1));
    ck_assert(!slow.offer(good, bgr, blank, q));
    ck_assert_int_eq(slow.measured(), 1);

    // A marker in view but found in neither eye: looked for again only after
    // the miss interval, at once with a new calibration, and at the normal
    // rate once it is seen.
    tars::client::RegistrationWorker misses(0, 3600LL * 1000000);
    ck_assert(misses.offer(good, blank, blank, q));
    ck_assert(wait_measured(misses, 1));
    ck_assert(misses.latest().eye[0].predicted && !misses.latest().eye[0].seen);
    ck_assert(!misses.offer(good, bgr, blank, q)); // within the miss interval
    ck_assert(misses.offer(bad, bgr, blank, q));   // a nudge looks at once
    ck_assert(wait_measured(misses, 2));
    ck_assert(misses.latest().eye[0].seen);
    ck_assert(misses.offer(bad, bgr, blank, q)); // seen: the normal interval (0)
    ck_assert(wait_measured(misses, 3));
}
END_TEST

START_TEST(imports_opencv)
{
    std::string d = make_tmpdir();
    cv::Mat M1 = (cv::Mat_<double>(3, 3) << 532.8, 0, 342.5, 0, 532.9, 233.9, 0, 0, 1);
    cv::Mat M2 = (cv::Mat_<double>(3, 3) << 537.4, 0, 327.7, 0, 536.8, 248.9, 0, 0, 1);
    cv::Mat D1 = (cv::Mat_<double>(1, 8) << -0.28, 0.09, 0.0012, -0.0003, 0, 0, 0, 0);
    cv::Mat D2 = (cv::Mat_<double>(1, 5) << -0.27, 0.07, -0.0002, 0.0004, 0.01);
    cv::Mat R = cv::Mat::eye(3, 3, CV_64F), T = (cv::Mat_<double>(3, 1) << -3.33, 0.04, -0.01);
    {
        // As samples/cpp/stereo_calib.cpp writes them.
        cv::FileStorage fs(d + "/intrinsics.yml", cv::FileStorage::WRITE);
        fs << "M1" << M1 << "D1" << D1 << "M2" << M2 << "D2" << D2;
        cv::FileStorage fe(d + "/extrinsics.xml", cv::FileStorage::WRITE);
        fe << "R" << R << "T" << T;
    }
    std::string out = d + "/out", text;
    int rc = calib_test::run({TARS_CALIB_BIN, "import", "opencv", d + "/intrinsics.yml",
                              d + "/extrinsics.xml", "--size", "640x480", "--out", out},
                             &text);
    ck_assert_msg(rc == 0, "exit %d: %s", rc, text.c_str());
    tars::render::CameraModel c;
    std::string err;
    ck_assert_msg(tars::render::load_camera_info(out + "/right.yaml", &c, &err), "%s", err.c_str());
    ck_assert(std::abs(c.K(0, 0) - 537.4) < 1e-9 && c.width == 640 &&
              std::abs(c.dist[4] - 0.01) < 1e-12);
    ck_assert_msg(std::abs(c.P(0, 3)) > 100, "P has no baseline term: %g", c.P(0, 3));
    std::string st = calib_test::slurp(out + "/stereo.yaml");
    ck_assert_msg(st.find("T_right_left") != std::string::npos &&
                      st.find("-3.33") != std::string::npos,
                  "%s", st.c_str());
    // A rational-model term cannot be carried: refused, nothing written.
    D1.at<double>(5) = 0.2;
    {
        cv::FileStorage fs(d + "/intrinsics.yml", cv::FileStorage::WRITE);
        fs << "M1" << M1 << "D1" << D1 << "M2" << M2 << "D2" << D2;
    }
    rc = calib_test::run({TARS_CALIB_BIN, "import", "opencv", d + "/intrinsics.yml",
                          d + "/extrinsics.xml", "--size", "640x480", "--out", d + "/out2"},
                         &text);
    ck_assert_msg(rc == 1 && text.find("D1: coefficient 5 is non-zero") != std::string::npos,
                  "%d %s", rc, text.c_str());
    ck_assert(!calib_test::exists(d + "/out2"));
    rc = calib_test::run({TARS_CALIB_BIN, "import", "opencv", d + "/missing.yml",
                          d + "/extrinsics.xml", "--size", "640x480", "--out", d + "/out3"},
                         &text);
    ck_assert_msg(rc == 1 && text.find("missing.yml") != std::string::npos, "%s", text.c_str());
}
END_TEST

START_TEST(imports_kalibr)
{
    std::string d = make_tmpdir(), text;
    int rc = calib_test::run(
        {TARS_CALIB_BIN, "import", "kalibr", kData + "/calib/camchain.yaml", "--out", d + "/k"},
        &text);
    ck_assert_msg(rc == 0, "exit %d: %s", rc, text.c_str());
    tars::render::CameraModel c0, c1;
    std::string err;
    ck_assert(tars::render::load_camera_info(d + "/k/left.yaml", &c0, &err));
    ck_assert(tars::render::load_camera_info(d + "/k/right.yaml", &c1, &err));
    ck_assert(c0.width == 752 && c0.height == 480);
    ck_assert(std::abs(c0.K(0, 0) - 458.654) < 1e-9 && std::abs(c0.K(1, 2) - 248.375) < 1e-9);
    ck_assert(std::abs(c1.dist[0] + 0.2837) < 1e-12 && c1.dist[4] == 0.0);
    std::string st = calib_test::slurp(d + "/k/stereo.yaml");
    ck_assert_msg(st.find("-0.1101") != std::string::npos, "%s", st.c_str());
    rc = calib_test::run({TARS_CALIB_BIN, "import", "kalibr",
                          kData + "/calib/camchain_equidistant.yaml", "--out", d + "/e"},
                         &text);
    ck_assert_msg(rc == 1 && text.find("cam0.distortion_model: 'equidistant'") != std::string::npos,
                  "%s", text.c_str());
    ck_assert(!calib_test::exists(d + "/e"));
    ck_assert_int_eq(calib_test::run({TARS_CALIB_BIN, "import", "kalibr"}, &text), 2);
}
END_TEST

int main()
{
    Suite *s = suite_create("calib_register");
    TCase *t = tcase_create("solve");
    tcase_set_timeout(t, 120);
    tcase_add_test(t, solve_recovers_synthetic_truth);
    tcase_add_test(t, solve_refuses_ill_conditioned);
    tcase_add_test(t, solve_survives_outlier_corner_sets);
    tcase_add_test(t, plans_are_gentle);
    tcase_add_test(t, registration_plan_is_well_conditioned);
    tcase_add_test(t, marker_corner_order_and_live_error);
    tcase_add_test(t, registration_worker_shows_newest_calibration);
    suite_add_tcase(s, t);
    TCase *i = tcase_create("import");
    tcase_set_timeout(i, 60);
    tcase_add_test(i, imports_opencv);
    tcase_add_test(i, imports_kalibr);
    suite_add_tcase(s, i);
    return tars_check_run(s);
}
