// End to end over real UDP multicast on loopback (tests/run_all.sh runs us in
// a private network namespace): tars-lab (PUMA emulator on a pty, two
// emulated V4L2 cameras, tars-server) -> LCM -> tars-client --headless.
// The oracle shares none of the client's code: the arm's pose is the
// emulator's own ground-truth log (tars-lab --robot-log) at each frame's
// capture time, its geometry the standard-DH PUMA 560 of DESIGN.md written
// out below, the calibration read here with yaml-cpp and points projected
// with cv::projectPoints.
// Also: the one-line errors a user gets for bad devices, files and URLs.
#include <yaml-cpp/yaml.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/stat.h>
#include <vector>

#include <Eigen/Geometry>

#include <array>
#include "lab_test_support.hpp"
#include "proc_util.h"

// Last: check.h defines macros (fail, ...) that clash with the C++ library.
#include <check.h>
#include "check_main.h"

#ifndef TARS_BIN_DIR
#error "TARS_BIN_DIR must name build/bin"
#endif
#ifndef TARS_LAB_CALIB
#error "TARS_LAB_CALIB must name firmware_shims/lab"
#endif

namespace
{

const char *kUrl = "udpm://239.255.76.67:7711?ttl=0&recv_buf_size=4194304";

using labtest::bin;

std::string make_tmpdir()
{
    return labtest::make_tmpdir("it");
}

struct Camera {
    cv::Mat K, dist, rvec, tvec;
    int width = 0, height = 0;
};

std::vector<double> yaml_data(const YAML::Node &n, size_t count)
{
    std::vector<double> v = n["data"].as<std::vector<double>>();
    ck_assert_uint_eq(v.size(), count);
    return v;
}

Camera load_camera(const std::string &eye)
{
    Camera c;
    YAML::Node info = YAML::LoadFile(std::string(TARS_LAB_CALIB) + "/" + eye + ".yaml");
    YAML::Node pose = YAML::LoadFile(std::string(TARS_LAB_CALIB) + "/" + eye + "_pose.yaml");
    c.width = info["image_width"].as<int>();
    c.height = info["image_height"].as<int>();
    c.K = cv::Mat(yaml_data(info["camera_matrix"], 9), true).reshape(1, 3);
    c.dist = cv::Mat(yaml_data(info["distortion_coefficients"], 5), true).reshape(1, 1);
    std::vector<double> T = yaml_data(pose["T_camera_base"], 16);
    cv::Mat R = (cv::Mat_<double>(3, 3) << T[0], T[1], T[2], T[4], T[5], T[6], T[8], T[9], T[10]);
    cv::Rodrigues(R, c.rvec);
    c.tvec = (cv::Mat_<double>(3, 1) << T[3], T[7], T[11]);
    return c;
}

cv::Point2d project(const Camera &c, const Eigen::Vector3d &p_base)
{
    std::vector<cv::Point3d> obj{{p_base.x(), p_base.y(), p_base.z()}};
    std::vector<cv::Point2d> img;
    cv::projectPoints(obj, c.rvec, c.tvec, c.K, c.dist, img);
    return img[0];
}

using Joints = std::array<double, 6>;

// Frame `upto` (0 base .. 4 wrist centre .. 6 flange) of the standard-DH PUMA
// 560 of DESIGN.md: A_i = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i), no offsets.
Eigen::Vector3d dh_origin(const Joints &q, int upto)
{
    static const double a[6] = {0, 0.4318, 0.0203, 0, 0, 0};
    static const double d[6] = {0.67183, 0, 0.15005, 0.4318, 0, 0};
    static const double alpha[6] = {M_PI / 2, 0, -M_PI / 2, M_PI / 2, -M_PI / 2, 0};
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    for (int i = 0; i < upto; i++)
        T = T * Eigen::AngleAxisd(q[i], Eigen::Vector3d::UnitZ()) *
            Eigen::Translation3d(a[i], 0, d[i]) *
            Eigen::AngleAxisd(alpha[i], Eigen::Vector3d::UnitX());
    return T.translation();
}

// tars-puma-emu's ground-truth log: 'st T FLAGS MOVING q1..q6' (CLOCK_MONOTONIC
// us, urad) at 50 Hz, the servo's true joint angles.
struct TruthLog {
    std::vector<long long> t;
    std::vector<Joints> q;
    explicit TruthLog(const std::string &path)
    {
        std::ifstream f(path);
        ck_assert_msg(f.good(), "cannot open the robot log %s", path.c_str());
        std::string line;
        while (std::getline(f, line)) {
            if (line.compare(0, 3, "st ") != 0)
                continue;
            std::istringstream ss(line.substr(3));
            long long ts;
            std::string flags;
            int moving;
            long urad[6];
            if (!(ss >> ts >> flags >> moving >> urad[0] >> urad[1] >> urad[2] >> urad[3] >>
                  urad[4] >> urad[5]))
                continue;
            t.push_back(ts);
            Joints j;
            for (int i = 0; i < 6; i++)
                j[i] = urad[i] * 1e-6;
            q.push_back(j);
        }
        ck_assert_msg(t.size() > 10, "%s: only %zu state lines", path.c_str(), t.size());
    }
    // The true joints at time ts, linear between the two samples around it.
    Joints at(long long ts) const
    {
        ck_assert_msg(ts >= t.front() && ts <= t.back(),
                      "capture time %lld outside the robot log (%lld..%lld)", ts, t.front(),
                      t.back());
        size_t k = 1;
        while (t[k] < ts)
            k++;
        const double w = t[k] == t[k - 1] ? 0 : double(ts - t[k - 1]) / double(t[k] - t[k - 1]);
        Joints j;
        for (int i = 0; i < 6; i++)
            j[i] = q[k - 1][i] + w * (q[k][i] - q[k - 1][i]);
        return j;
    }
};

double max_gap(const Joints &a, const Joints &b)
{
    double g = 0;
    for (int i = 0; i < 6; i++)
        g = std::max(g, std::fabs(a[i] - b[i]));
    return g;
}

// The rows of DIR/pairs.csv whose PNG files were written (last column png=1).
std::vector<std::vector<std::string>> read_csv(const std::string &path)
{
    std::ifstream f(path);
    ck_assert_msg(f.good(), "cannot open %s", path.c_str());
    std::vector<std::vector<std::string>> rows;
    std::string line;
    std::getline(f, line); // header
    while (std::getline(f, line)) {
        std::vector<std::string> cols;
        std::stringstream ss(line);
        std::string cell;
        while (std::getline(ss, cell, ','))
            cols.push_back(cell);
        ck_assert_msg(cols.size() == 20, "%s: %zu columns in '%s'", path.c_str(), cols.size(),
                      line.c_str());
        if (cols.back() == "1")
            rows.push_back(cols);
    }
    return rows;
}

// Sum over channels of |composited - raw| at one pixel.
int pixel_change(const cv::Mat &a, const cv::Mat &b, int x, int y)
{
    cv::Vec3b p = a.at<cv::Vec3b>(y, x), q = b.at<cv::Vec3b>(y, x);
    return std::abs(p[0] - q[0]) + std::abs(p[1] - q[1]) + std::abs(p[2] - q[2]);
}

// Starts tars-lab (arm moving, its ground truth logged to OUT/robot.log) on
// url, runs tars-client --headless with the lab's calibration, out and extra
// arguments until it exits, stops the lab; both must exit 0 (the lab on
// SIGTERM).
void run_lab_and_client(const char *url, const std::string &out,
                        std::vector<std::string> client_args)
{
    test_proc_t lab, client;
    std::vector<std::string> lab_args = {
        bin("tars-lab"), "--lcm", url, "--motion", "demo", "--robot-log", out + "/robot.log"};
    std::vector<char *> lab_argv;
    for (auto &a : lab_args)
        lab_argv.push_back(a.data());
    lab_argv.push_back(nullptr);
    ck_assert_int_eq(test_proc_start(&lab, lab_argv.data(), nullptr, TEST_PROC_STDOUT), 0);
    char line[512];
    int rc = test_proc_wait_line(&lab, "ready", 15000, line, sizeof line);
    if (rc != 0) {
        test_proc_stop(&lab, 3000);
        ck_abort_msg("tars-lab did not become ready: %s", std::strerror(-rc));
    }
    std::vector<std::string> args = {bin("tars-client"), "--headless",   "--lcm", url,
                                     "--calib",          TARS_LAB_CALIB, "--out", out};
    args.insert(args.end(), client_args.begin(), client_args.end());
    std::vector<char *> argv;
    for (auto &a : args)
        argv.push_back(a.data());
    argv.push_back(nullptr);
    ck_assert_int_eq(test_proc_start(&client, argv.data(), nullptr, 0), 0);
    int client_rc = test_proc_wait(&client, 60000);
    if (client_rc == -ETIMEDOUT)
        test_proc_stop(&client, 2000);
    int lab_rc = test_proc_stop(&lab, 5000);
    ck_assert_msg(client_rc == 0, "tars-client exit %d", client_rc);
    ck_assert_msg(lab_rc == 0, "tars-lab did not stop cleanly on SIGTERM: %d", lab_rc);
}

} // namespace

START_TEST(lab_to_client_wrist_centre_on_drawn_arm)
{
    std::string out = make_tmpdir();
    run_lab_and_client(kUrl, out, {"--count", "4", "--every", "8", "--save-raw"});

    auto rows = read_csv(out + "/pairs.csv");
    ck_assert_uint_eq(rows.size(), 4);
    const TruthLog truth(out + "/robot.log");
    Camera cams[2] = {load_camera("left"), load_camera("right")};
    const char *eyes[2] = {"left", "right"};
    std::vector<Joints> qs;
    double worst_gap = 0;
    for (const auto &r : rows) {
        ck_assert_uint_eq(r.size(), 20); // with reg_left_px, reg_right_px
        ck_assert_msg(!r[10].empty(), "pair %s has no joint state", r[0].c_str());
        long long cap_l = std::stoll(r[1]), cap_r = std::stoll(r[2]);
        long long paired = std::stoll(r[6]), publish = std::stoll(r[7]),
                  composited = std::stoll(r[8]);
        // The stages happen in order on one clock (one host).
        ck_assert(std::max(cap_l, cap_r) <= paired);
        ck_assert(paired <= publish);
        ck_assert(publish <= composited);
        // Paired within half a frame period at 30 fps.
        ck_assert_int_le(std::llabs(std::stoll(r[5])), 1000000 / 30 / 2);
        // What the client drew with (the server's state at left capture)
        // agrees with what the emulated arm really did then, to 0.02 rad:
        // a 30 ms slip of the state's timing at the demo's fastest joint
        // (0.66 rad/s) or a unit or order mistake is more (measured: 1e-4
        // rad at load 8).
        Joints q_client, q_true = truth.at(cap_l);
        for (int i = 0; i < 6; i++)
            q_client[i] = std::stod(r[10 + i]);
        worst_gap = std::max(worst_gap, max_gap(q_client, q_true));
        ck_assert_msg(max_gap(q_client, q_true) < 0.02,
                      "pair %s: the client's joints are %.4f rad from the emulator's truth",
                      r[0].c_str(), max_gap(q_client, q_true));
        qs.push_back(q_true);
        Eigen::Vector3d wrist = dh_origin(q_true, 4);
        for (int e = 0; e < 2; e++) {
            char name[96];
            std::snprintf(name, sizeof name, "/pair_%06lld_%s", std::stoll(r[0]), eyes[e]);
            cv::Mat comp = cv::imread(out + name + ".png", cv::IMREAD_COLOR);
            cv::Mat raw = cv::imread(out + name + "_raw.png", cv::IMREAD_COLOR);
            ck_assert_msg(!comp.empty() && !raw.empty(), "missing %s PNGs", name);
            ck_assert_int_eq(comp.cols, cams[e].width);
            ck_assert_int_eq(comp.rows, cams[e].height);
            cv::Point2d px = project(cams[e], wrist);
            int x = static_cast<int>(std::lround(px.x)), y = static_cast<int>(std::lround(px.y));
            ck_assert_msg(x >= 1 && y >= 1 && x < comp.cols - 1 && y < comp.rows - 1,
                          "%s: wrist projects outside the image at (%.1f, %.1f)", name, px.x, px.y);
            // The wrist centre and its 8 neighbours are covered by the drawn arm.
            int covered = 0;
            for (int dy = -1; dy <= 1; dy++)
                for (int dx = -1; dx <= 1; dx++)
                    covered += pixel_change(comp, raw, x + dx, y + dy) > 24;
            ck_assert_msg(covered == 9,
                          "%s: only %d of 9 pixels around the wrist (%d, %d) "
                          "show the arm",
                          name, covered, x, y);
            // ...and the arm is an overlay, not a repaint of the whole frame.
            cv::Mat diff;
            cv::absdiff(comp, raw, diff);
            cv::cvtColor(diff, diff, cv::COLOR_BGR2GRAY);
            double changed = cv::countNonZero(diff > 8) / double(diff.total());
            ck_assert_msg(changed > 0.002 && changed < 0.4, "%s: %.1f%% of pixels changed", name,
                          100 * changed);
        }
    }
    // The emulated robot moves (--motion demo) and the overlay follows it.
    ck_assert_msg(max_gap(qs.back(), qs.front()) > 1e-3, "the arm did not move across %zu pairs",
                  qs.size());
    std::printf("integration: client joints vs emulator truth at capture: max %.4f rad\n",
                worst_gap);
    std::string cmd = "rm -rf '" + out + "'";
    ck_assert_int_eq(std::system(cmd.c_str()), 0);
}
END_TEST

// --layout side-by-side --scene: one 1280x480 PNG per pair whose halves carry
// the same geometry as the separate layout (the wrist-centre check on each
// half against that eye's raw image), the scene sphere drawn where
// cv::projectPoints puts it, and the HUD darkening the top-left corner of
// each half but not the raw images.
START_TEST(lab_to_client_side_by_side_with_scene)
{
    const char *url = "udpm://239.255.76.67:7712?ttl=0&recv_buf_size=4194304";
    std::string out = make_tmpdir();
    // tests/data/scenes/lab_objects.yaml, found from the lab calibration dir
    // (firmware_shims/lab) so the suite needs no extra build definition.
    std::string scene = std::string(TARS_LAB_CALIB) + "/../../tests/data/scenes/lab_objects.yaml";
    const Eigen::Vector3d sphere(0.55, -0.45, 0.35); // objects[0] of that file
    run_lab_and_client(url, out,
                       {"--count", "2", "--every", "8", "--layout", "side-by-side", "--scene",
                        scene, "--save-raw"});

    auto rows = read_csv(out + "/pairs.csv");
    ck_assert_uint_eq(rows.size(), 2);
    const TruthLog truth(out + "/robot.log");
    Camera cams[2] = {load_camera("left"), load_camera("right")};
    const char *eyes[2] = {"left", "right"};
    for (const auto &r : rows) {
        ck_assert_uint_eq(r.size(), 20); // with reg_left_px, reg_right_px
        ck_assert_msg(!r[10].empty(), "pair %s has no joint state", r[0].c_str());
        Eigen::Vector3d wrist = dh_origin(truth.at(std::stoll(r[1])), 4);
        char name[96];
        std::snprintf(name, sizeof name, "/pair_%06lld", std::stoll(r[0]));
        cv::Mat sbs = cv::imread(out + name + "_side-by-side.png", cv::IMREAD_COLOR);
        ck_assert_msg(!sbs.empty(), "missing %s_side-by-side.png", name);
        ck_assert_int_eq(sbs.cols, 2 * cams[0].width);
        ck_assert_int_eq(sbs.rows, cams[0].height);
        ck_assert_int_eq(sbs.cols, 1280);
        ck_assert_int_eq(sbs.rows, 480);
        // The separate files are not written in a combined layout.
        struct stat st;
        ck_assert(stat((out + name + "_left.png").c_str(), &st) != 0);
        for (int e = 0; e < 2; e++) {
            cv::Mat raw = cv::imread(out + name + "_" + eyes[e] + "_raw.png", cv::IMREAD_COLOR);
            ck_assert_msg(!raw.empty(), "missing %s_%s_raw.png", name, eyes[e]);
            cv::Mat half = sbs(cv::Rect(e * cams[e].width, 0, cams[e].width, cams[e].height));
            ck_assert_int_eq(raw.cols, half.cols);
            ck_assert_int_eq(raw.rows, half.rows);
            cv::Point2d px = project(cams[e], wrist);
            int x = static_cast<int>(std::lround(px.x)), y = static_cast<int>(std::lround(px.y));
            ck_assert_msg(x >= 1 && y >= 80 && x < half.cols - 1 && y < half.rows - 1,
                          "%s %s: wrist projects at (%.1f, %.1f), outside the image or under "
                          "the HUD",
                          name, eyes[e], px.x, px.y);
            int covered = 0;
            for (int dy = -1; dy <= 1; dy++)
                for (int dx = -1; dx <= 1; dx++)
                    covered += pixel_change(half, raw, x + dx, y + dy) > 24;
            ck_assert_msg(covered == 9,
                          "%s %s half: only %d of 9 pixels around the wrist "
                          "(%d, %d) show the arm",
                          name, eyes[e], covered, x, y);
            // The scene sphere (r = 7 cm, ~15 px) around its projected centre.
            cv::Point2d sp = project(cams[e], sphere);
            int sx = static_cast<int>(std::lround(sp.x)), sy = static_cast<int>(std::lround(sp.y));
            ck_assert_msg(sx >= 2 && sy >= 80 && sx < half.cols - 2 && sy < half.rows - 2,
                          "%s %s: sphere projects at (%.1f, %.1f)", name, eyes[e], sp.x, sp.y);
            covered = 0;
            for (int dy = -2; dy <= 2; dy++)
                for (int dx = -2; dx <= 2; dx++)
                    covered += pixel_change(half, raw, sx + dx, sy + dy) > 24;
            ck_assert_msg(covered == 25,
                          "%s %s half: only %d of 25 pixels around the scene "
                          "sphere (%d, %d) changed",
                          name, eyes[e], covered, sx, sy);
            // HUD (on by default): the box's padding at (8, 8) is the video
            // darkened to 35%; the raw image there is the plain video.
            cv::Vec3b h = half.at<cv::Vec3b>(8, 8), v = raw.at<cv::Vec3b>(8, 8);
            for (int c = 0; c < 3; c++)
                ck_assert_msg(std::abs(h[c] - std::lround(0.35 * v[c])) <= 2,
                              "%s %s: HUD corner %d vs raw %d", name, eyes[e], h[c], v[c]);
            cv::Mat diff;
            cv::absdiff(half, raw, diff);
            cv::cvtColor(diff, diff, cv::COLOR_BGR2GRAY);
            double changed = cv::countNonZero(diff > 8) / double(diff.total());
            ck_assert_msg(changed > 0.002 && changed < 0.5, "%s %s: %.1f%% of pixels changed", name,
                          eyes[e], 100 * changed);
        }
    }
    std::string cmd = "rm -rf '" + out + "'";
    ck_assert_int_eq(std::system(cmd.c_str()), 0);
}
END_TEST

// Runs a binary that must fail: exit status non-zero, its output one line
// (or more) containing every needle.
static void expect_error(std::vector<std::string> args, std::vector<std::string> needles)
{
    std::vector<char *> argv;
    for (auto &a : args)
        argv.push_back(a.data());
    argv.push_back(nullptr);
    test_proc_t p;
    ck_assert_int_eq(
        test_proc_start(&p, argv.data(), nullptr, TEST_PROC_STDOUT | TEST_PROC_MERGE_STDERR), 0);
    std::string all;
    char line[1024];
    while (test_proc_wait_line(&p, "", 10000, line, sizeof line) == 0)
        all += std::string(line) + "\n";
    int rc = test_proc_wait(&p, 10000);
    if (rc == -ETIMEDOUT)
        test_proc_stop(&p, 1000);
    ck_assert_msg(rc > 0 && rc < 128, "%s exited %d (want a non-zero exit): %s", args[0].c_str(),
                  rc, all.c_str());
    for (const auto &n : needles)
        ck_assert_msg(all.find(n) != std::string::npos, "%s: output lacks '%s': %s",
                      args[0].c_str(), n.c_str(), all.c_str());
}

// --plan and --rectify end to end: the video is rectified (equal to our own
// undistortion of the raw eye wherever no overlay is drawn), and the plan's
// magenta trail markers sit at the PINHOLE projection (no distortion) of
// the waypoints' flange positions.
START_TEST(lab_to_client_plan_rectified)
{
    const char *url = "udpm://239.255.76.67:7713?ttl=0&recv_buf_size=4194304";
    std::string out = make_tmpdir();
    std::string plan = std::string(TARS_LAB_CALIB) + "/../../tests/data/plans/good.yaml";
    run_lab_and_client(url, out,
                       {"--count", "1", "--plan", plan, "--rectify", "--no-hud", "--save-raw"});
    auto rows = read_csv(out + "/pairs.csv");
    ck_assert_uint_eq(rows.size(), 1);
    // good.yaml's waypoints.
    const Joints wp[3] = {
        {0, 0, 0, 0, 0, 0}, {0.6, 0.2, -0.3, 0.0, 0.4, 0.0}, {1.2, 0.0, 0.0, 0.0, 0.0, 0.5}};
    const char *eyes[2] = {"left", "right"};
    char name[96];
    std::snprintf(name, sizeof name, "/pair_%06lld", std::stoll(rows[0][0]));
    for (int e = 0; e < 2; e++) {
        Camera c = load_camera(eyes[e]);
        cv::Mat img = cv::imread(out + name + "_" + eyes[e] + ".png", cv::IMREAD_COLOR);
        cv::Mat raw = cv::imread(out + name + "_" + eyes[e] + "_raw.png", cv::IMREAD_COLOR);
        ck_assert(!img.empty() && !raw.empty());
        cv::Mat m1, m2, rect;
        cv::initUndistortRectifyMap(c.K, c.dist, cv::Mat(), c.K, raw.size(), CV_16SC2, m1, m2);
        cv::remap(raw, rect, m1, m2, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
        cv::Mat same_rect, same_raw;
        cv::compare(img, rect, same_rect, cv::CMP_EQ);
        cv::compare(img, raw, same_raw, cv::CMP_EQ);
        cv::cvtColor(same_rect, same_rect, cv::COLOR_BGR2GRAY);
        cv::cvtColor(same_raw, same_raw, cv::COLOR_BGR2GRAY);
        const double f_rect = cv::countNonZero(same_rect == 255) / double(img.total());
        const double f_raw = cv::countNonZero(same_raw == 255) / double(img.total());
        ck_assert_msg(f_rect > 0.6 && f_rect > f_raw + 0.05,
                      "%s: %.1f%% pixels equal the rectified raw eye, %.1f%% the raw eye", eyes[e],
                      100 * f_rect, 100 * f_raw);
        // Trail pixels: magenta in the output, not in the (rectified) video.
        // By hue (the trail is lit, so shaded parts are dark magenta): red
        // and blue well above green.
        auto magenta = [](const cv::Vec3b &p) {
            return p[2] > 90 && p[0] > 70 && 2 * p[1] < p[2] && 2 * p[1] < p[0] + 20;
        };
        int found = 0;
        for (const auto &q : wp) {
            std::vector<cv::Point3d> obj;
            const Eigen::Vector3d f = dh_origin(q, 6);
            obj.emplace_back(f.x(), f.y(), f.z());
            std::vector<cv::Point2d> px;
            cv::projectPoints(obj, c.rvec, c.tvec, c.K, cv::noArray(), px);
            int hits = 0;
            // The marker (r = 12 mm, ~5 px) sits inside the ghost's wrist
            // sphere, whose wires cover part of it.
            for (int dy = -3; dy <= 3; dy++)
                for (int dx = -3; dx <= 3; dx++) {
                    const int x = static_cast<int>(std::lround(px[0].x)) + dx;
                    const int y = static_cast<int>(std::lround(px[0].y)) + dy;
                    if (x >= 0 && y >= 0 && x < img.cols && y < img.rows &&
                        magenta(img.at<cv::Vec3b>(y, x)) && !magenta(rect.at<cv::Vec3b>(y, x)))
                        hits++;
                }
            found += hits >= 3;
        }
        // One marker may be hidden (the moving actual arm, or the right eye's
        // waypoint 1 lies on the video's magenta stripe); two must show.
        ck_assert_msg(found >= 2,
                      "%s: %d of 3 trail waypoint markers at their pinhole "
                      "projections",
                      eyes[e], found);
    }
    // A bad plan file is named with its line and field.
    expect_error({bin("tars-client"), "--headless", "--calib", TARS_LAB_CALIB, "--plan",
                  std::string(TARS_LAB_CALIB) + "/../../tests/data/plans/bad_q_count.yaml"},
                 {"--plan", "bad_q_count.yaml:", "waypoints[1].q"});
    std::string cmd = "rm -rf '" + out + "'";
    ck_assert_int_eq(std::system(cmd.c_str()), 0);
}
END_TEST

START_TEST(server_missing_camera_named)
{
    expect_error({bin("tars-server"), "--left", "v4l2:/dev/video97", "--right", "v4l2:/dev/video98",
                  "--lcm", kUrl},
                 {"/dev/video97"});
}
END_TEST

START_TEST(server_bad_specs_named)
{
    expect_error({bin("tars-server"), "--left", "usb:/dev/video0", "--right", "v4l2:/dev/video1"},
                 {"left", "usb:/dev/video0"});
    expect_error({bin("tars-server"), "--left", "v4l2:/dev/video0"}, {"--right"});
    expect_error({bin("tars-server"), "--robot", "serial:/dev/ttyUSB97", "--lcm", kUrl},
                 {"/dev/ttyUSB97"});
    expect_error({bin("tars-server"), "--robot", "serial:/dev/null", "--lcm", "bogus://x"},
                 {"bogus://x"});
    expect_error({bin("tars-server"), "--fps", "abc", "--robot", "serial:/dev/null"}, {"fps"});
}
END_TEST

START_TEST(server_config_file_errors_named)
{
    std::string dir = make_tmpdir(), path = dir + "/server.conf";
    {
        std::ofstream f(path);
        f << "# a server config\nleft = v4l2:/dev/video0\nright = v4l2:/dev/video1\n"
             "fsp = 30\n";
    }
    expect_error({bin("tars-server"), "--config", path}, {path + ":4", "fsp"});
    expect_error({bin("tars-server"), "--config", dir + "/missing.conf"},
                 {dir + "/missing.conf", "No such file"});
    std::string cmd = "rm -rf '" + dir + "'";
    ck_assert_int_eq(std::system(cmd.c_str()), 0);
}
END_TEST

START_TEST(client_bad_calibration_named)
{
    std::string dir = make_tmpdir();
    std::string calib = TARS_LAB_CALIB;
    {
        std::ofstream f(dir + "/left.yaml");
        f << "image_width: 640\nimage_height: 480\ncamera_matrix: {rows: 3, cols: 3, "
             "data: [600, 0, 320, 0, 600]}\n";
    }
    expect_error({bin("tars-client"), "--headless", "--left-camera", dir + "/left.yaml",
                  "--left-pose", calib + "/left_pose.yaml", "--right-camera", calib + "/right.yaml",
                  "--right-pose", calib + "/right_pose.yaml"},
                 {dir + "/left.yaml", "camera_matrix"});
    expect_error({bin("tars-client"), "--headless", "--calib", dir + "/nowhere"},
                 {dir + "/nowhere/left.yaml"});
    expect_error(
        {bin("tars-client"), "--headless", "--calib", calib, "--lcm", "udpm://1.2.3.4:7667"},
        {"1.2.3.4"});
    std::string cmd = "rm -rf '" + dir + "'";
    ck_assert_int_eq(std::system(cmd.c_str()), 0);
}
END_TEST

START_TEST(lab_bad_option_named)
{
    expect_error({bin("tars-lab"), "--motion", "dance"}, {"--motion", "dance"});
}
END_TEST

int main()
{
    Suite *s = suite_create("integration");
    TCase *lab = tcase_create("lab_to_client");
    tcase_set_timeout(lab, 120);
    tcase_add_test(lab, lab_to_client_wrist_centre_on_drawn_arm);
    tcase_add_test(lab, lab_to_client_side_by_side_with_scene);
    tcase_add_test(lab, lab_to_client_plan_rectified);
    suite_add_tcase(s, lab);
    TCase *bad = tcase_create("bad_input");
    tcase_set_timeout(bad, 60);
    tcase_add_test(bad, server_missing_camera_named);
    tcase_add_test(bad, server_bad_specs_named);
    tcase_add_test(bad, server_config_file_errors_named);
    tcase_add_test(bad, client_bad_calibration_named);
    tcase_add_test(bad, lab_bad_option_named);
    suite_add_tcase(s, bad);
    return tars_check_run(s);
}
