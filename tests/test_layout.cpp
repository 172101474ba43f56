// test_layout: stereo output layouts and the HUD (client/render/layout,
// client/render/hud), and the client's draw roles on top of the renderer
// (client/app/stereo_overlay: actual / phantom / limit highlight / scene).
// Layouts are checked pixel by pixel on synthetic gradients, so a swapped
// eye, an off-by-one row or a swapped channel shows up as a wrong value.
#include "render/hud.hpp"
#include "render/layout.hpp"
#include "render/renderer.hpp"
#include "stereo_overlay.hpp"

#include "kin/arm_geometry.hpp"
#include "kin/forward.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdlib>
#include <string>

// Last: check.h defines macros (fail, ...) that clash with the C++ library.
#include <check.h>
#include "check_main.h"

#ifndef TARS_TEST_DATA
#error "TARS_TEST_DATA must name tests/data"
#endif

using tars::render::HudState;
using tars::render::Layout;

namespace {

constexpr int kW = 7, kH = 5; // odd sizes: an interlace off-by-one cannot hide

// Every pixel distinct within an eye and between eyes (left B < 100 <= right B).
cv::Vec3b left_px(int x, int y) { return {uchar(10 + x), uchar(20 + y), uchar(30 + x + y)}; }
cv::Vec3b right_px(int x, int y)
{
    return {uchar(200 + x), uchar(100 + y), uchar(50 + 2 * x + y)};
}

cv::Mat make_eye(bool right, int w = kW, int h = kH)
{
    cv::Mat m(h, w, CV_8UC3);
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++)
            m.at<cv::Vec3b>(y, x) = right ? right_px(x, y) : left_px(x, y);
    return m;
}

bool eq(const cv::Vec3b &a, const cv::Vec3b &b) { return a == b; }

// Largest channel difference between m and a constant colour.
double max_diff(const cv::Mat &m, const cv::Scalar &c)
{
    return cv::norm(m, cv::Mat(m.size(), m.type(), c), cv::NORM_INF);
}

} // namespace

START_TEST(names_parse_and_sizes)
{
    for (Layout l : {Layout::Separate, Layout::SideBySide, Layout::AboveBelow, Layout::Interlaced,
                     Layout::Anaglyph}) {
        Layout back = Layout::Separate;
        ck_assert(tars::render::parse_layout(tars::render::layout_name(l), &back));
        ck_assert(back == l);
    }
    Layout keep = Layout::Anaglyph;
    ck_assert(!tars::render::parse_layout("sbs", &keep));
    ck_assert(!tars::render::parse_layout("", &keep));
    ck_assert(keep == Layout::Anaglyph);
    cv::Size eye(640, 480);
    ck_assert(tars::render::layout_size(Layout::SideBySide, eye) == cv::Size(1280, 480));
    ck_assert(tars::render::layout_size(Layout::AboveBelow, eye) == cv::Size(640, 960));
    ck_assert(tars::render::layout_size(Layout::Interlaced, eye) == eye);
    ck_assert(tars::render::layout_size(Layout::Anaglyph, eye) == eye);
    ck_assert(tars::render::layout_size(Layout::Separate, eye) == eye);
}
END_TEST

START_TEST(side_by_side_pixels)
{
    cv::Mat L = make_eye(false), R = make_eye(true), out;
    std::string err;
    ck_assert_msg(tars::render::side_by_side(L, R, &out, &err), "%s", err.c_str());
    ck_assert_int_eq(out.cols, 2 * kW);
    ck_assert_int_eq(out.rows, kH);
    ck_assert_int_eq(out.type(), CV_8UC3);
    for (int y = 0; y < kH; y++)
        for (int x = 0; x < kW; x++) {
            ck_assert(eq(out.at<cv::Vec3b>(y, x), left_px(x, y)));
            ck_assert(eq(out.at<cv::Vec3b>(y, kW + x), right_px(x, y)));
        }
    // The inputs are not modified.
    ck_assert_int_eq(cv::norm(L, make_eye(false), cv::NORM_INF), 0);
    ck_assert_int_eq(cv::norm(R, make_eye(true), cv::NORM_INF), 0);
}
END_TEST

START_TEST(above_below_pixels)
{
    cv::Mat L = make_eye(false), R = make_eye(true), out;
    std::string err;
    ck_assert_msg(tars::render::above_below(L, R, &out, &err), "%s", err.c_str());
    ck_assert_int_eq(out.cols, kW);
    ck_assert_int_eq(out.rows, 2 * kH);
    for (int y = 0; y < kH; y++)
        for (int x = 0; x < kW; x++) {
            ck_assert(eq(out.at<cv::Vec3b>(y, x), left_px(x, y)));      // L on top
            ck_assert(eq(out.at<cv::Vec3b>(kH + y, x), right_px(x, y))); // R below
        }
}
END_TEST

START_TEST(interlaced_rows)
{
    cv::Mat L = make_eye(false), R = make_eye(true), out;
    std::string err;
    ck_assert_msg(tars::render::interlace_rows(L, R, &out, &err), "%s", err.c_str());
    ck_assert_int_eq(out.cols, kW);
    ck_assert_int_eq(out.rows, kH);
    for (int y = 0; y < kH; y++)
        for (int x = 0; x < kW; x++) {
            // Row 0 (the top row) is the left eye's row 0; row 1 the right's row 1.
            cv::Vec3b want = y % 2 == 0 ? left_px(x, y) : right_px(x, y);
            ck_assert_msg(eq(out.at<cv::Vec3b>(y, x), want), "row %d col %d", y, x);
        }
}
END_TEST

START_TEST(anaglyph_channels)
{
    // Constant eyes first: the example values of the docs.
    cv::Mat L(3, 4, CV_8UC3, cv::Scalar(10, 20, 30)), R(3, 4, CV_8UC3, cv::Scalar(200, 100, 50));
    cv::Mat out;
    std::string err;
    ck_assert_msg(tars::render::anaglyph_red_cyan(L, R, &out, &err), "%s", err.c_str());
    ck_assert_int_eq(out.cols, 4);
    ck_assert_int_eq(out.rows, 3);
    // BGR: blue and green from the right eye (200, 100), red from the left (30).
    ck_assert(eq(out.at<cv::Vec3b>(1, 2), cv::Vec3b(200, 100, 30)));
    ck_assert_int_eq(max_diff(out, cv::Scalar(200, 100, 30)), 0);
    // Gradients: every pixel takes its channels from the same position.
    L = make_eye(false);
    R = make_eye(true);
    ck_assert(tars::render::anaglyph_red_cyan(L, R, &out, &err));
    for (int y = 0; y < kH; y++)
        for (int x = 0; x < kW; x++) {
            cv::Vec3b p = out.at<cv::Vec3b>(y, x);
            ck_assert_int_eq(p[0], right_px(x, y)[0]);
            ck_assert_int_eq(p[1], right_px(x, y)[1]);
            ck_assert_int_eq(p[2], left_px(x, y)[2]);
        }
}
END_TEST

START_TEST(dispatch_matches_direct_calls)
{
    cv::Mat L = make_eye(false), R = make_eye(true), a, b;
    std::string err;
    ck_assert(tars::render::combine_stereo(L, R, Layout::SideBySide, &a, &err));
    ck_assert(tars::render::side_by_side(L, R, &b, &err));
    ck_assert_int_eq(cv::norm(a, b, cv::NORM_INF), 0);
    ck_assert(tars::render::combine_stereo(L, R, Layout::AboveBelow, &a, &err));
    ck_assert(tars::render::above_below(L, R, &b, &err));
    ck_assert_int_eq(cv::norm(a, b, cv::NORM_INF), 0);
    ck_assert(tars::render::combine_stereo(L, R, Layout::Interlaced, &a, &err));
    ck_assert(tars::render::interlace_rows(L, R, &b, &err));
    ck_assert_int_eq(cv::norm(a, b, cv::NORM_INF), 0);
    ck_assert(tars::render::combine_stereo(L, R, Layout::Anaglyph, &a, &err));
    ck_assert(tars::render::anaglyph_red_cyan(L, R, &b, &err));
    ck_assert_int_eq(cv::norm(a, b, cv::NORM_INF), 0);
    cv::Mat untouched;
    ck_assert(!tars::render::combine_stereo(L, R, Layout::Separate, &untouched, &err));
    ck_assert(err.find("separate") != std::string::npos);
    ck_assert(untouched.empty());
}
END_TEST

START_TEST(mismatch_errors)
{
    using Fn = bool (*)(const cv::Mat &, const cv::Mat &, cv::Mat *, std::string *);
    const Fn fns[] = {tars::render::side_by_side, tars::render::above_below,
                      tars::render::interlace_rows, tars::render::anaglyph_red_cyan};
    const char *names[] = {"side-by-side", "above-below", "interlaced", "anaglyph"};
    cv::Mat L = make_eye(false), R = make_eye(true);
    cv::Mat wide = make_eye(true, kW + 1, kH), grey(kH, kW, CV_8UC1, cv::Scalar(7));
    cv::Mat bgra(kH, kW, CV_8UC4, cv::Scalar(1, 2, 3, 4)), empty;
    for (int k = 0; k < 4; k++) {
        cv::Mat out(2, 2, CV_8UC3, cv::Scalar(9, 9, 9));
        std::string err;
        ck_assert(!fns[k](L, wide, &out, &err));
        ck_assert_msg(err.find(names[k]) != std::string::npos && err.find("7x5") != std::string::npos &&
                          err.find("8x5") != std::string::npos,
                      "size error: %s", err.c_str());
        err.clear();
        ck_assert(!fns[k](grey, R, &out, &err));
        ck_assert_msg(err.find("left") != std::string::npos && err.find("CV_8UC1") != std::string::npos,
                      "type error: %s", err.c_str());
        err.clear();
        ck_assert(!fns[k](L, bgra, &out, &err));
        ck_assert_msg(err.find("right") != std::string::npos && err.find("CV_8UC4") != std::string::npos,
                      "type error: %s", err.c_str());
        err.clear();
        ck_assert(!fns[k](empty, R, &out, &err));
        ck_assert_msg(err.find("empty") != std::string::npos, "empty error: %s", err.c_str());
        // *out untouched on every failure.
        ck_assert_int_eq(out.cols, 2);
        ck_assert_int_eq(max_diff(out, cv::Scalar(9, 9, 9)), 0);
    }
}
END_TEST

namespace {

HudState sample_hud()
{
    HudState s;
    s.pair_id = 1234;
    s.age_ms = 41.5;
    s.have_joints = true;
    s.actual_q = {0.1, -0.2, 0.3, 0.0, 0.5, -1.0};
    s.link = tars::render::HudLink::Ok;
    s.enabled = true;
    return s;
}

// Noise, so that any change (even darkening a dark pixel) is visible.
cv::Mat noise_frame(int w = 640, int h = 480)
{
    cv::Mat m(h, w, CV_8UC3);
    cv::RNG rng(42);
    rng.fill(m, cv::RNG::UNIFORM, 30, 256);
    return m;
}

std::string all_text(const HudState &s)
{
    std::string t;
    for (const auto &l : tars::render::hud_lines(s))
        t += l.text + "\n";
    return t;
}

} // namespace

START_TEST(hud_text_content)
{
    HudState s = sample_hud();
    std::string t = all_text(s);
    ck_assert_msg(t.find("ACTUAL") != std::string::npos, "%s", t.c_str());
    ck_assert(t.find("PHANTOM") == std::string::npos);
    ck_assert(t.find("pair 1234") != std::string::npos);
    ck_assert(t.find("41.5 ms") != std::string::npos);
    ck_assert(t.find("link OK") != std::string::npos);
    // Degrees: 0.1 rad = 5.7 deg, -1 rad = -57.3 deg.
    ck_assert_msg(t.find("5.7") != std::string::npos && t.find("-57.3") != std::string::npos,
                  "%s", t.c_str());
    ck_assert(t.find("LIMIT") == std::string::npos);

    s.phantom_fixed = true;
    s.phantom_q = {0, 0, 0, 0, 2.0, 0};
    s.phantom_out = {false, false, false, false, true, false};
    s.link = tars::render::HudLink::Fault;
    s.estop = true;
    auto lines = tars::render::hud_lines(s);
    ck_assert_uint_eq(lines.size(), 3);
    ck_assert(lines[0].text.find("PHANTOM") == 0);
    ck_assert(lines[0].text.find("link FAULT") != std::string::npos);
    ck_assert(lines[0].text.find("E-STOP") != std::string::npos);
    ck_assert(lines[0].bgr != lines[1].bgr); // link trouble stands out
    ck_assert_msg(lines[2].text.find("114.6") != std::string::npos &&
                      lines[2].text.find("LIMIT J5") != std::string::npos,
                  "%s", lines[2].text.c_str());
    ck_assert(lines[2].bgr[2] > 200 && lines[2].bgr[1] < 100); // red
    ck_assert(lines[1].bgr != lines[2].bgr);

    s.have_joints = false;
    s.age_ms = NAN;
    t = all_text(s);
    ck_assert(t.find("no joint state") != std::string::npos);
    ck_assert(t.find("age ?") != std::string::npos);
}
END_TEST

START_TEST(hud_only_inside_its_box)
{
    HudState s = sample_hud();
    s.phantom_fixed = true;
    s.phantom_q = {1, 1, 1, 1, 1, 1};
    cv::Mat before = noise_frame(), frame = before.clone();
    cv::Rect box;
    std::string err;
    ck_assert_msg(tars::render::draw_hud(frame, s, &box, &err), "%s", err.c_str());
    ck_assert(box == tars::render::hud_box(s, frame.size()));
    ck_assert_msg(box.width > 100 && box.height > 30 && box.x >= 0 && box.y >= 0 &&
                      box.br().x <= frame.cols && box.br().y <= frame.rows / 2,
                  "box %dx%d at (%d,%d)", box.width, box.height, box.x, box.y);
    cv::Mat diff;
    cv::absdiff(frame, before, diff);
    cv::Mat outside = diff.clone();
    outside(box).setTo(cv::Scalar::all(0));
    ck_assert_int_eq(cv::countNonZero(outside.reshape(1)), 0);
    // Inside: every pixel changed (darkened or written), and dark on average
    // so that white text is readable on any video.
    cv::Mat d1;
    cv::cvtColor(diff(box), d1, cv::COLOR_BGR2GRAY);
    ck_assert_int_eq(cv::countNonZero(d1), box.area());
    cv::Scalar in = cv::mean(frame(box)), was = cv::mean(before(box));
    ck_assert_msg(in[0] + in[1] + in[2] < 0.6 * (was[0] + was[1] + was[2]), "box not dark");
    // Text is there: some pixels in the box are brighter than any darkened
    // video pixel can be (0.35 * 255 = 89).
    cv::Mat g;
    cv::cvtColor(frame(box), g, cv::COLOR_BGR2GRAY);
    ck_assert_int_gt(cv::countNonZero(g > 150), 50);
}
END_TEST

START_TEST(hud_changes_with_values)
{
    HudState s = sample_hud();
    cv::Mat base = noise_frame(), a = base.clone(), b = base.clone(), c = base.clone();
    std::string err;
    ck_assert(tars::render::draw_hud(a, s, nullptr, &err));
    HudState t = s;
    t.actual_q[0] += 0.2 * M_PI / 180; // 5.7 -> 5.9 deg
    ck_assert(all_text(s) != all_text(t));
    ck_assert(tars::render::draw_hud(b, t, nullptr, &err));
    ck_assert_int_gt(cv::norm(a, b, cv::NORM_L1), 0);
    HudState u = s;
    u.pair_id = 1235;
    ck_assert(tars::render::draw_hud(c, u, nullptr, &err));
    ck_assert_int_gt(cv::norm(a, c, cv::NORM_L1), 0);
    // Same state, same pixels.
    cv::Mat d = base.clone();
    ck_assert(tars::render::draw_hud(d, s, nullptr, &err));
    ck_assert_int_eq(cv::norm(a, d, cv::NORM_INF), 0);
}
END_TEST

START_TEST(hud_small_frame_and_bad_type)
{
    HudState s = sample_hud();
    cv::Mat before = noise_frame(60, 20), frame = before.clone();
    cv::Rect box;
    std::string err;
    ck_assert_msg(tars::render::draw_hud(frame, s, &box, &err), "%s", err.c_str());
    ck_assert(box == (box & cv::Rect(0, 0, 60, 20))); // clipped to the frame
    ck_assert(!box.empty());
    cv::Mat diff;
    cv::absdiff(frame, before, diff);
    diff(box).setTo(cv::Scalar::all(0));
    ck_assert_int_eq(cv::countNonZero(diff.reshape(1)), 0);
    cv::Mat grey(480, 640, CV_8UC1, cv::Scalar(0));
    ck_assert(!tars::render::draw_hud(grey, s, &box, &err));
    ck_assert_msg(err.find("CV_8UC1") != std::string::npos, "%s", err.c_str());
    cv::Mat empty;
    ck_assert(!tars::render::draw_hud(empty, s, &box, &err));
}
END_TEST

// --- draw roles: StereoOverlay over black frames with the fixture camera ---

namespace {

const std::string kCams = std::string(TARS_TEST_DATA) + "/cameras/";
constexpr double kDeg = M_PI / 180;

tars::render::CameraModel fixture_camera()
{
    tars::render::CameraModel cam;
    std::string err;
    ck_assert_msg(tars::render::load_camera(kCams + "left.yaml", kCams + "left_pose.yaml", &cam,
                                            &err),
                  "%s", err.c_str());
    return cam;
}

cv::Point project(const tars::render::CameraModel &c, const Eigen::Vector3d &p_base)
{
    Eigen::Vector3d p = c.T_camera_base * p_base;
    std::vector<cv::Point3d> obj{{p.x(), p.y(), p.z()}};
    std::vector<cv::Point2d> img;
    cv::Mat K(3, 3, CV_64F), dist(1, 5, CV_64F);
    for (int r = 0; r < 3; r++)
        for (int k = 0; k < 3; k++)
            K.at<double>(r, k) = c.K(r, k);
    for (int k = 0; k < 5; k++)
        dist.at<double>(0, k) = c.dist[static_cast<size_t>(k)];
    cv::projectPoints(obj, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, dist, img);
    return {static_cast<int>(std::lround(img[0].x)), static_cast<int>(std::lround(img[0].y))};
}

enum Hue { kBlack, kRed, kOrange, kBlue, kGreen, kOther };

// Classifies a pixel composited over black by which role colour made it.
Hue hue(const cv::Vec3b &p)
{
    int b = p[0], g = p[1], r = p[2];
    if (b + g + r < 30)
        return kBlack;
    if (r > 40 && g < 0.3 * r && b < 0.3 * r)
        return kRed;
    if (r > 40 && g > 0.4 * r && g < 0.8 * r && b < 0.3 * r)
        return kOrange;
    if (b > r && b > g)
        return kBlue;
    if (g > r && g > b)
        return kGreen;
    return kOther;
}

int count_hue(const cv::Mat &m, Hue h)
{
    int n = 0;
    for (int y = 0; y < m.rows; y++)
        for (int x = 0; x < m.cols; x++)
            n += hue(m.at<cv::Vec3b>(y, x)) == h;
    return n;
}

struct Drawn {
    cv::Mat left, right;
};

Drawn compose(const tars::client::OverlayOptions &opt, const tars::kin::JointVector &q)
{
    auto cam = fixture_camera();
    std::string err;
    auto ov = tars::client::StereoOverlay::create(tars::kin::RobotModel::puma560(), cam, cam, opt,
                                                  &err);
    ck_assert_msg(ov != nullptr, "%s", err.c_str());
    Drawn d{cv::Mat(cam.height, cam.width, CV_8UC3, cv::Scalar::all(0)),
            cv::Mat(cam.height, cam.width, CV_8UC3, cv::Scalar::all(0))};
    ck_assert_msg(ov->compose(q, 0.5, d.left, d.right, &err), "%s", err.c_str());
    // Same camera in both eyes: same pixels.
    ck_assert_int_eq(cv::norm(d.left, d.right, cv::NORM_INF), 0);
    return d;
}

tars::kin::JointVector joints(double q1, double q2, double q3)
{
    tars::kin::JointVector q;
    q << q1, q2, q3, 0, 0.3, 0;
    return q;
}

} // namespace

START_TEST(limits_per_joint)
{
    auto robot = tars::kin::RobotModel::puma560();
    auto out = tars::client::joints_out_of_limits(robot, joints(0, -60 * kDeg, 0));
    ck_assert(out[1] && !out[0] && !out[2] && !out[3] && !out[4] && !out[5]);
    tars::kin::JointVector q = joints(170 * kDeg, 0, 0);
    q[4] = NAN;
    out = tars::client::joints_out_of_limits(robot, q);
    ck_assert(out[0] && out[4] && !out[1]);
    // Exactly at a limit is inside.
    out = tars::client::joints_out_of_limits(robot, joints(160 * kDeg, -45 * kDeg, 45 * kDeg));
    for (bool b : out)
        ck_assert(!b);

    tars::SceneGeometry g = tars::kin::arm_geometry(robot, joints(0, 0, 0), 0), hot;
    size_t total = g.cylinders.size() + g.boxes.size() + g.spheres.size();
    std::array<bool, 6> which{false, true, false, false, false, true};
    tars::client::split_violating_links(&g, which, &hot);
    ck_assert_uint_eq(g.cylinders.size() + g.boxes.size() + g.spheres.size() +
                          hot.cylinders.size() + hot.boxes.size() + hot.spheres.size(),
                      total);
    for (const auto &c : hot.cylinders)
        ck_assert(c.id == 2 || c.id == 6);
    for (const auto &s : hot.spheres)
        ck_assert(s.id == 2 || s.id == 6);
    ck_assert_uint_eq(hot.boxes.size(), 3); // the gripper rides on link 6
    for (const auto &c : g.cylinders)
        ck_assert(c.id != 2 && c.id != 6);
    ck_assert(!hot.cylinders.empty());
}
END_TEST

START_TEST(phantom_out_of_limits_drawn_red_not_clamped)
{
    auto robot = tars::kin::RobotModel::puma560();
    tars::client::OverlayOptions opt;
    // In limits: orange phantom only, no red.
    Drawn ok = compose(opt, joints(0, -30 * kDeg, 0));
    ck_assert_int_gt(count_hue(ok.left, kOrange), 2000);
    ck_assert_int_eq(count_hue(ok.left, kRed), 0);
    ck_assert_int_eq(count_hue(ok.left, kBlue), 0);

    // q2 = -60 deg, limit -45: link 2 (the upper arm) turns red, the rest
    // stays orange, and it is drawn at -60, not at the clamped -45.
    tars::kin::JointVector q = joints(0, -60 * kDeg, 0);
    Drawn bad = compose(opt, q);
    ck_assert_int_gt(count_hue(bad.left, kRed), 500);
    ck_assert_int_gt(count_hue(bad.left, kOrange), 500);
    auto cam = fixture_camera();
    auto f = tars::kin::link_frames(robot, q);
    // Middle of link 2's a2 segment (frame 1 -> frame 2), at -60 deg.
    Eigen::Vector3d mid = 0.5 * (f[1].translation() + f[2].translation());
    cv::Point px = project(cam, mid);
    ck_assert_msg(hue(bad.left.at<cv::Vec3b>(px)) == kRed, "link 2 middle (%d, %d) is not red",
                  px.x, px.y);
    Drawn clamped = compose(opt, joints(0, -45 * kDeg, 0));
    // The clamped pose puts the elbow elsewhere: the images differ by much.
    cv::Mat diff;
    cv::absdiff(bad.left, clamped.left, diff);
    cv::cvtColor(diff, diff, cv::COLOR_BGR2GRAY);
    ck_assert_int_gt(cv::countNonZero(diff > 30), 1000);
}
END_TEST

START_TEST(actual_phantom_and_scene_roles)
{
    auto robot = tars::kin::RobotModel::puma560();
    tars::client::OverlayOptions opt;
    opt.phantom = joints(90 * kDeg, -20 * kDeg, 0); // turned away from the actual arm
    tars::SceneGeometry scene;
    Eigen::Vector3d ball(0.55, 0.35, 0.1);
    scene.spheres.push_back({ball, 0.06, 20});
    opt.scene = scene;
    tars::kin::JointVector q = joints(-40 * kDeg, -20 * kDeg, 0);
    Drawn d = compose(opt, q);
    ck_assert_int_gt(count_hue(d.left, kBlue), 1000);   // the actual arm
    ck_assert_int_gt(count_hue(d.left, kOrange), 1000); // the phantom
    ck_assert_int_gt(count_hue(d.left, kGreen), 100);   // the scene
    ck_assert_int_eq(count_hue(d.left, kRed), 0);
    auto cam = fixture_camera();
    ck_assert(hue(d.left.at<cv::Vec3b>(project(cam, ball))) == kGreen);
    auto fa = tars::kin::link_frames(robot, q);
    auto fp = tars::kin::link_frames(robot, *opt.phantom);
    cv::Point pa = project(cam, 0.5 * (fa[1].translation() + fa[2].translation()));
    cv::Point pp = project(cam, 0.5 * (fp[1].translation() + fp[2].translation()));
    ck_assert_msg(hue(d.left.at<cv::Vec3b>(pa)) == kBlue, "actual upper arm (%d, %d)", pa.x,
                  pa.y);
    ck_assert_msg(hue(d.left.at<cv::Vec3b>(pp)) == kOrange, "phantom upper arm (%d, %d)", pp.x,
                  pp.y);
    // A non-finite phantom is refused at creation, naming the joint.
    opt.phantom = joints(0, NAN, 0);
    std::string err;
    auto none = tars::client::StereoOverlay::create(robot, cam, cam, opt, &err);
    ck_assert(none == nullptr);
    ck_assert_msg(err.find("joint 2") != std::string::npos, "%s", err.c_str());
}
END_TEST

int main()
{
    Suite *s = suite_create("layout");
    TCase *lay = tcase_create("layouts");
    tcase_add_test(lay, names_parse_and_sizes);
    tcase_add_test(lay, side_by_side_pixels);
    tcase_add_test(lay, above_below_pixels);
    tcase_add_test(lay, interlaced_rows);
    tcase_add_test(lay, anaglyph_channels);
    tcase_add_test(lay, dispatch_matches_direct_calls);
    tcase_add_test(lay, mismatch_errors);
    suite_add_tcase(s, lay);
    TCase *hud = tcase_create("hud");
    tcase_add_test(hud, hud_text_content);
    tcase_add_test(hud, hud_only_inside_its_box);
    tcase_add_test(hud, hud_changes_with_values);
    tcase_add_test(hud, hud_small_frame_and_bad_type);
    suite_add_tcase(s, hud);
    TCase *roles = tcase_create("roles");
    tcase_set_timeout(roles, 60);
    tcase_add_test(roles, limits_per_joint);
    tcase_add_test(roles, phantom_out_of_limits_drawn_red_not_clamped);
    tcase_add_test(roles, actual_phantom_and_scene_roles);
    suite_add_tcase(s, roles);
    return tars_check_run(s);
}
