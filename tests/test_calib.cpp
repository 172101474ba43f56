// test_calib: tars-calib stereo on synthetic boards rendered through known
// lenses (result against the truth), every bad input (clear error, nothing
// written), outliers, ChArUco, and the real OpenCV sample photographs
// (stereo RMS against OpenCV's own detector pipeline on the same images).
#include "calib_test_support.hpp"

#include "calib/stereo_calib.hpp"
#include "render/camera_model.hpp"

#include <opencv2/calib3d.hpp>
#include <yaml-cpp/yaml.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>

// Last: check.h defines macros that clash with the C++ library.
#include <check.h>
#include "check_main.h"

using namespace calib_test;
using tars::calib::Board;

namespace {

const std::string kBin = TARS_CALIB_BIN;

Board chessboard(int c, int r, double s)
{
    Board b;
    b.cols = c, b.rows = r, b.square = s;
    return b;
}

std::string stereo(const std::string &dir, const std::string &out, std::vector<std::string> extra,
                   int *rc, const std::string &board = "9x6", const std::string &square = "0.025")
{
    std::vector<std::string> a = {kBin,  "stereo", "--left",   dir + "/left*.png",
                                  "--right", dir + "/right*.png", "--board", board,
                                  "--square", square, "--out", out};
    a.insert(a.end(), extra.begin(), extra.end());
    std::string text;
    *rc = run(a, &text);
    return text;
}

Eigen::Isometry3d load_T(const std::string &path, const std::string &key)
{
    std::string e;
    YAML::Node n = YAML::LoadFile(path);
    std::vector<double> m;
    for (auto v : n[key]["data"])
        m.push_back(v.as<double>());
    ck_assert_uint_eq(m.size(), 16);
    Eigen::Isometry3d T;
    ck_assert_msg(tars::render::rigid_from_rowmajor(m.data(), &T, &e), "%s: %s", path.c_str(), e.c_str());
    return T;
}

double rot_deg(const Eigen::Isometry3d &a, const Eigen::Isometry3d &b)
{
    return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle() * 180 / M_PI;
}

// The written camera against the truth. Tolerances: each of fx, fy, cx, cy
// within 3 standard deviations of what the view set determines (report.json's
// std_dev: calibrateCamera's covariance for that camera), and the set good
// enough that those deviations are small (sigma_f / f < f_tol / 3, sigma_c <
// c_tol / 3). A fixed tolerance on cx alone failed a correct solve: on
// test_calib's 12-view set sigma_cx is 1.0 px, and a noise-free render of
// the same set gives the same cx (docs/calibration.md, "Synthetic sets").
void check_cam(const std::string &yaml, const std::string &report, const char *side,
               const Cam &truth, double f_tol, double c_tol, double k_tol)
{
    tars::render::CameraModel m;
    std::string e;
    ck_assert_msg(tars::render::load_camera_info(yaml, &m, &e), "%s", e.c_str());
    ck_assert_int_eq(m.width, truth.w);
    YAML::Node rep = YAML::LoadFile(report);
    std::vector<double> sd;
    for (auto v : rep[side]["std_dev"])
        sd.push_back(v.as<double>());
    ck_assert_msg(sd.size() == 8, "%s: %s.std_dev has %zu values, want 8", report.c_str(), side,
                  sd.size());
    std::printf("  %s: fx %.3f (%.3f, sd %.3f) fy %.3f (%.3f, sd %.3f) cx %.3f (%.3f, sd %.3f) "
                "cy %.3f (%.3f, sd %.3f) k1 %.4f (%.4f) k2 %.4f (%.4f)\n",
                yaml.c_str(), m.K(0, 0), truth.K(0, 0), sd[0], m.K(1, 1), truth.K(1, 1), sd[1],
                m.K(0, 2), truth.K(0, 2), sd[2], m.K(1, 2), truth.K(1, 2), sd[3], m.dist[0],
                truth.dist[0], m.dist[1], truth.dist[1]);
    const double est[4] = {m.K(0, 0), m.K(1, 1), m.K(0, 2), m.K(1, 2)};
    const double tru[4] = {truth.K(0, 0), truth.K(1, 1), truth.K(0, 2), truth.K(1, 2)};
    const char *name[4] = {"fx", "fy", "cx", "cy"};
    for (int i = 0; i < 4; ++i) {
        const double set_tol = i < 2 ? f_tol * tru[i] : c_tol;
        ck_assert_msg(sd[size_t(i)] > 0 && 3 * sd[size_t(i)] < set_tol,
                      "%s: the view set leaves %s at sd %.3f (want 3 sd < %.3f)", side, name[i],
                      sd[size_t(i)], set_tol);
        ck_assert_msg(std::abs(est[i] - tru[i]) < 3 * sd[size_t(i)],
                      "%s: %s %.3f vs the truth %.3f: more than 3 sd (%.3f) off", side, name[i],
                      est[i], tru[i], sd[size_t(i)]);
    }
    ck_assert_msg(std::abs(m.dist[0] - truth.dist[0]) < k_tol, "k1 %.4f vs %.4f", m.dist[0], truth.dist[0]);
    // P and R of the rectified pair are filled: P's focal length is set.
    ck_assert_msg(m.P(0, 0) > 100 && std::abs(m.R_rect.determinant() - 1) < 1e-6, "R/P not filled");
}

// A good synthetic set, made once per test (fork mode: each test its own).
std::string good_set(int n = 12, unsigned seed = 7)
{
    std::string dir = make_tmpdir();
    Rig rig = default_rig();
    Board b = chessboard(9, 6, 0.025);
    render_pairs(rig, b, board_poses(b, n, seed), dir, 2.0, seed);
    return dir;
}

} // namespace

START_TEST(synthetic_stereo_recovers_truth)
{
    // The set a lab is told to capture (capture_poses): the 12 random views
    // of good_set() left cx at sd ~1 px and T_right_left 0.1 deg off.
    std::string dir = make_tmpdir();
    Rig rig = default_rig();
    Board b = chessboard(9, 6, 0.025);
    auto poses = capture_poses(b, rig);
    const int n = int(poses.size());
    ck_assert_msg(n >= 18, "capture_poses: only %d views fit both eyes", n);
    render_pairs(rig, b, poses, dir, 2.0, 7);
    const std::string all = std::to_string(n);
    std::string out = make_tmpdir() + "/calib";
    int rc;
    std::string text = stereo(dir, out, {}, &rc);
    ck_assert_msg(rc == 0, "exit %d: %s", rc, text.c_str());
    ck_assert_msg(text.find("[" + all + "/" + all + "]") != std::string::npos, "no progress lines: %s", text.c_str());
    check_cam(out + "/left.yaml", out + "/report.json", "left", rig.cam[0], 0.006, 4.5, 0.01);
    check_cam(out + "/right.yaml", out + "/report.json", "right", rig.cam[1], 0.006, 4.5, 0.01);
    Eigen::Isometry3d T = load_T(out + "/stereo.yaml", "T_right_left");
    double dt = (T.translation() - rig.T_right_left.translation()).norm() * 1e3;
    double dr = rot_deg(T, rig.T_right_left);
    std::printf("  T_right_left: %.3f mm, %.4f deg from the truth\n", dt, dr);
    ck_assert_msg(dt < 1.0 && dr < 0.05, "T_right_left off by %.3f mm, %.4f deg", dt, dr);
    std::string rep = slurp(out + "/report.json");
    ck_assert_msg(rep.find("\"views_used\": " + all) != std::string::npos, "%s", rep.c_str());
    ck_assert_msg(rep.find("\"rms_left_px\"") != std::string::npos, "no per-view errors");
    // Tilted ~45 deg: nothing to advise.
    ck_assert_msg(rep.find("\"notes\": []") != std::string::npos &&
                      text.find("note:") == std::string::npos,
                  "%s", text.c_str());
    cv::Mat png = cv::imread(out + "/report.png");
    ck_assert_msg(png.cols == 1280 && png.rows == 900, "report.png missing or wrong size");
    // Stereo RMS of a 2-grey-level-noise set stays well below a pixel.
    ck_assert_msg(rep.find("\"stereo\": {\"rms_px\": 0.") != std::string::npos, "%s", rep.c_str());
}
END_TEST

// A set of flat views (all tilted under 25 deg) calibrates, and the tool
// says which views to add: the principal point needs steep ones.
START_TEST(flat_views_get_a_note)
{
    Rig rig = default_rig();
    Board b = chessboard(9, 6, 0.025);
    std::vector<Eigen::Isometry3d> flat;
    for (const auto &T : board_poses(b, 60, 3, rig))
        if (std::acos(std::abs(T.linear()(2, 2))) * 180 / M_PI < 25 && flat.size() < 10)
            flat.push_back(T);
    ck_assert_int_eq(flat.size(), 10);
    std::string dir = make_tmpdir(), out = make_tmpdir() + "/calib";
    render_pairs(rig, b, flat, dir, 2.0, 9);
    int rc;
    std::string text = stereo(dir, out, {}, &rc);
    ck_assert_msg(rc == 0, "exit %d: %s", rc, text.c_str());
    ck_assert_msg(text.find("note: 0 of 10 views are tilted 40 deg or more") != std::string::npos &&
                      text.find("add about 4 more tilted ~45 deg") != std::string::npos,
                  "%s", text.c_str());
    std::string rep = slurp(out + "/report.json");
    ck_assert_msg(rep.find("\"notes\": [\"0 of 10 views are tilted") != std::string::npos &&
                      rep.find("\"tilt_deg\"") != std::string::npos,
                  "%s", rep.c_str());
}
END_TEST

START_TEST(synthetic_charuco)
{
    // ChArUco corners are found to ~0.12 px (cornerSubPix in a window kept
    // clear of the markers) against the SB chessboard detector's ~0.06 px,
    // and a 6x4 board has 24 of them over a small area: with the capture set
    // it left fx at sd 2.5 px and cx at 4.5 px (docs/calibration.md,
    // "ChArUco corners"). A 9x7-square board (48 corners) with two tilts at
    // each position (30 views) determines the lens as well as the chessboard
    // set does, at the same limits.
    std::string dir = make_tmpdir();
    Board b;
    b.kind = Board::Kind::charuco;
    b.cols = 8, b.rows = 6, b.square = 0.035, b.marker = 0.026, b.dictionary = 0;
    Rig rig = default_rig();
    auto poses = capture_poses(b, rig, 2);
    ck_assert_msg(poses.size() >= 24, "capture_poses: only %zu views fit both eyes", poses.size());
    render_pairs(rig, b, poses, dir, 1.5, 3);
    std::string out = make_tmpdir() + "/c";
    int rc;
    std::string text = stereo(dir, out, {"--charuco", "0.026"}, &rc, "8x6", "0.035");
    ck_assert_msg(rc == 0, "exit %d: %s", rc, text.c_str());
    ck_assert_msg(text.find("charuco") != std::string::npos, "%s", text.c_str());
    check_cam(out + "/left.yaml", out + "/report.json", "left", rig.cam[0], 0.009, 6.0, 0.02);
    check_cam(out + "/right.yaml", out + "/report.json", "right", rig.cam[1], 0.009, 6.0, 0.02);
    Eigen::Isometry3d T = load_T(out + "/stereo.yaml", "T_right_left");
    double dt = (T.translation() - rig.T_right_left.translation()).norm() * 1e3;
    std::printf("  ChArUco T_right_left: %.3f mm, %.4f deg from the truth\n", dt,
                rot_deg(T, rig.T_right_left));
    ck_assert_msg(dt < 1.5, "T_right_left off by %.3f mm", dt);
}
END_TEST

START_TEST(outlier_reported_and_dropped_only_when_asked)
{
    std::string dir = good_set(10, 11);
    // Pair 4's right image through another lens (pincushion instead of
    // barrel): no board pose can absorb that, so the view stands out.
    Rig bad = default_rig();
    bad.cam[1].dist[0] = 0.15;
    Board b = chessboard(9, 6, 0.025);
    auto poses = board_poses(b, 10, 11);
    std::string tmp = make_tmpdir();
    render_pairs(bad, b, {poses[3]}, tmp, 2.0, 5);
    ck_assert_int_eq(std::rename((tmp + "/right01.png").c_str(), (dir + "/right04.png").c_str()), 0);
    int rc;
    std::string out1 = make_tmpdir() + "/o1", out2 = make_tmpdir() + "/o2";
    std::string text = stereo(dir, out1, {}, &rc);
    ck_assert_msg(rc == 0, "exit %d: %s", rc, text.c_str());
    ck_assert_msg(text.find("outlier views") != std::string::npos &&
                      text.find("left04.png/right04.png") != std::string::npos &&
                      text.find("kept") != std::string::npos,
                  "%s", text.c_str());
    std::string rep = slurp(out1 + "/report.json");
    ck_assert_msg(rep.find("\"views_used\": 10") != std::string::npos &&
                      rep.find("\"outliers_dropped\": false") != std::string::npos,
                  "%s", rep.c_str());
    text = stereo(dir, out2, {"--drop-outliers"}, &rc);
    ck_assert_msg(rc == 0, "exit %d: %s", rc, text.c_str());
    rep = slurp(out2 + "/report.json");
    ck_assert_msg(rep.find("\"views_used\": 9") != std::string::npos &&
                      rep.find("\"outliers_dropped\": true") != std::string::npos &&
                      rep.find("\"left04.png/right04.png\"") != std::string::npos,
                  "%s", rep.c_str());
}
END_TEST

// Every bad input: exit non-zero, one line naming the cause, OUT not made.
void expect_bad(const std::string &dir, std::vector<std::string> extra, int want_rc,
                std::vector<std::string> needles, const std::string &board = "9x6")
{
    std::string out = make_tmpdir() + "/never";
    int rc;
    std::string text = stereo(dir, out, extra, &rc, board);
    ck_assert_msg(rc == want_rc, "exit %d (want %d): %s", rc, want_rc, text.c_str());
    for (const auto &n : needles)
        ck_assert_msg(text.find(n) != std::string::npos, "'%s' not in: %s", n.c_str(), text.c_str());
    ck_assert_msg(text.find("nothing written") != std::string::npos, "%s", text.c_str());
    ck_assert_msg(!exists(out), "%s was created", out.c_str());
}

START_TEST(bad_sizes_differ)
{
    std::string dir = good_set(7, 2);
    cv::Mat m = cv::imread(dir + "/right03.png", cv::IMREAD_GRAYSCALE), s;
    cv::resize(m, s, cv::Size(320, 240));
    cv::imwrite(dir + "/right03.png", s);
    expect_bad(dir, {}, 1, {"right03.png is 320x240", "one size"});
}
END_TEST

START_TEST(bad_board_in_no_image)
{
    std::string dir = make_tmpdir();
    for (int k = 1; k <= 3; ++k)
        for (const char *s : {"left", "right"})
            cv::imwrite(dir + "/" + s + "0" + std::to_string(k) + ".png",
                        cv::Mat(480, 640, CV_8U, cv::Scalar(90 + 20 * k)));
    expect_bad(dir, {}, 1, {"found in none of the 6 images", "left01.png", "right03.png"});
}
END_TEST

START_TEST(bad_too_few_views)
{
    std::string dir = good_set(4, 9);
    expect_bad(dir, {}, 1, {"only 4 of 4 pairs", "--min-views is 6"});
}
END_TEST

START_TEST(bad_counts_differ)
{
    std::string dir = good_set(7, 4);
    ck_assert_int_eq(std::remove((dir + "/right05.png").c_str()), 0);
    expect_bad(dir, {}, 1, {"--left matches 7 files but --right 6"});
}
END_TEST

START_TEST(bad_board_fits_no_image)
{
    std::string dir = make_tmpdir();
    for (const char *s : {"left", "right"})
        cv::imwrite(dir + "/" + s + "01.png", cv::Mat(120, 160, CV_8U, cv::Scalar(128)));
    expect_bad(dir, {}, 2, {"--board 40x30 cannot fit in 160x120 images"}, "40x30");
}
END_TEST

START_TEST(bad_unreadable_file)
{
    std::string dir = good_set(7, 6);
    std::ofstream(dir + "/left02.png") << "this is not a PNG";
    expect_bad(dir, {}, 1, {"left02.png: cannot read as an image"});
}
END_TEST

START_TEST(bad_usage_and_existing_out_untouched)
{
    std::string text;
    ck_assert_int_eq(run({kBin, "stereo", "--left", "x"}, &text), 2);
    ck_assert_msg(text.find("--right GLOB is required") != std::string::npos, "%s", text.c_str());
    ck_assert_int_eq(run({kBin, "stereo", "--board", "9by6"}, &text), 2);
    ck_assert_int_eq(run({kBin, "--help"}, &text), 0);
    ck_assert_int_eq(run({kBin, "stereo", "--help"}, &text), 0);
    // A failing run into an existing directory leaves what was there.
    std::string dir = good_set(4, 9), out = make_tmpdir();
    std::ofstream(out + "/left.yaml") << "old\n";
    int rc;
    stereo(dir, out, {}, &rc);
    ck_assert_int_eq(rc, 1);
    ck_assert_str_eq(slurp(out + "/left.yaml").c_str(), "old\n");
}
END_TEST

// OpenCV's stereo_calib sample photographs (opencv-doc): our detector
// against OpenCV's own on the same 13 pairs, with one calibration model.
namespace {

struct SampleRms {
    double left = 0, right = 0, stereo = 0;
};

SampleRms opencv_pipeline(bool sb)
{
    const std::string d = TARS_OPENCV_SAMPLES;
    std::vector<std::vector<cv::Point3f>> obj;
    std::vector<std::vector<cv::Point2f>> img[2];
    cv::Size size;
    for (int k = 1; k <= 14; ++k) {
        if (k == 10)
            continue; // the set has no pair 10
        std::vector<cv::Point2f> c[2];
        bool ok = true;
        for (int s = 0; s < 2 && ok; ++s) {
            char name[64];
            std::snprintf(name, sizeof name, "/%s%02d.jpg", s ? "right" : "left", k);
            cv::Mat g = cv::imread(d + name, cv::IMREAD_GRAYSCALE);
            if (g.empty()) {
                ok = false;
                break;
            }
            size = g.size();
            if (sb) {
                ok = cv::findChessboardCornersSB(g, {9, 6}, c[s], 0);
            } else {
                // samples/cpp/stereo_calib.cpp, as shipped.
                ok = cv::findChessboardCorners(g, {9, 6}, c[s],
                                               cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE);
                if (ok)
                    cv::cornerSubPix(g, c[s], {11, 11}, {-1, -1},
                                     cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 30, 0.01));
            }
        }
        if (!ok)
            continue;
        std::vector<cv::Point3f> o;
        for (int i = 0; i < 54; ++i)
            o.emplace_back(float(i % 9) * 0.025f, float(i / 9) * 0.025f, 0.f);
        obj.push_back(o);
        img[0].push_back(c[0]);
        img[1].push_back(c[1]);
    }
    SampleRms r;
    cv::Mat K[2], D[2], R, T, E, F;
    std::vector<cv::Mat> rv, tv;
    cv::TermCriteria tc(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 200, 1e-12);
    r.left = cv::calibrateCamera(obj, img[0], size, K[0], D[0], rv, tv, cv::CALIB_FIX_K3, tc);
    r.right = cv::calibrateCamera(obj, img[1], size, K[1], D[1], rv, tv, cv::CALIB_FIX_K3, tc);
    r.stereo = cv::stereoCalibrate(obj, img[0], img[1], K[0], D[0], K[1], D[1], size, R, T, E, F,
                                   cv::CALIB_USE_INTRINSIC_GUESS | cv::CALIB_FIX_K3, tc);
    std::printf("  OpenCV %s: %zu pairs, RMS left %.4f right %.4f stereo %.4f px\n",
                sb ? "findChessboardCornersSB (default flags)" : "stereo_calib sample (classic + cornerSubPix 11x11)",
                obj.size(), r.left, r.right, r.stereo);
    return r;
}

} // namespace

START_TEST(real_photos_opencv_sample_set)
{
    const std::string d = TARS_OPENCV_SAMPLES;
    ck_assert_msg(exists(d + "/left01.jpg"), "%s/left01.jpg missing: install opencv-doc (make deps)",
                  d.c_str());
    std::string out = make_tmpdir() + "/real";
    std::string text;
    int rc = run({kBin, "stereo", "--left", d + "/left[0-9]*.jpg", "--right", d + "/right[0-9]*.jpg",
                  "--board", "9x6", "--square", "0.025", "--out", out},
                 &text);
    ck_assert_msg(rc == 0, "exit %d: %s", rc, text.c_str());
    tars::calib::StereoResult r;
    std::string rep = slurp(out + "/report.json");
    double ours = -1;
    size_t at = rep.find("\"stereo\": {\"rms_px\": ");
    ck_assert(at != std::string::npos);
    ours = std::atof(rep.c_str() + at + 21);
    std::printf("  tars-calib: %s", text.substr(text.rfind("tars-calib: wrote")).c_str());
    SampleRms classic = opencv_pipeline(false), sb = opencv_pipeline(true);
    std::printf("  stereo RMS: tars-calib %.4f, OpenCV sample %.4f, OpenCV SB %.4f px\n", ours,
                classic.stereo, sb.stereo);
    ck_assert_msg(ours <= classic.stereo + 1e-6 && ours <= sb.stereo + 1e-6,
                  "tars-calib %.4f px is worse than OpenCV (%.4f classic, %.4f SB)", ours,
                  classic.stereo, sb.stereo);
}
END_TEST

Suite *calib_suite()
{
    Suite *s = suite_create("calib");
    TCase *t = tcase_create("stereo");
    tcase_set_timeout(t, 300);
    tcase_add_test(t, synthetic_stereo_recovers_truth);
    tcase_add_test(t, synthetic_charuco);
    tcase_add_test(t, flat_views_get_a_note);
    tcase_add_test(t, outlier_reported_and_dropped_only_when_asked);
    tcase_add_test(t, real_photos_opencv_sample_set);
    suite_add_tcase(s, t);
    TCase *b = tcase_create("bad_input");
    tcase_set_timeout(b, 120);
    tcase_add_test(b, bad_sizes_differ);
    tcase_add_test(b, bad_board_in_no_image);
    tcase_add_test(b, bad_too_few_views);
    tcase_add_test(b, bad_counts_differ);
    tcase_add_test(b, bad_board_fits_no_image);
    tcase_add_test(b, bad_unreadable_file);
    tcase_add_test(b, bad_usage_and_existing_out_untouched);
    suite_add_tcase(s, b);
    return s;
}

int main()
{
    return tars_check_run(calib_suite());
}
