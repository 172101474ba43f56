// tars-point and the headless client's --point / --occlusion / --obstacles
// end to end:
// tars-lab --video scene (the filmed lab with its table, box and post)
// over real LCM multicast, the tools as a user runs them, the answers
// checked against the lab's ground truth (docs/stereo.md).
#include "window_test_support.hpp"

extern "C" {
#include "lab_scene.h"
}

#include "depth/raycast.hpp"
#include "kin/arm_geometry.hpp"
#include "render/camera_model.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include <check.h>

#include "check_main.h"

namespace
{

const char *kUrl = "udpm://239.255.76.67:7689?ttl=0&recv_buf_size=4194304";
const std::string kLab = TARS_LAB_CALIB;

// The truth: the base-frame point under left pixel (u, v) with the arm at
// the lab's start pose (tars-puma-emu's qn), from libtars_lab_scene.
Eigen::Vector3d truth_point(int u, int v, double *range)
{
    const std::string calib = kLab + "/left.yaml", pose = kLab + "/left_pose.yaml",
                      objects = kLab + "/lab_objects.yaml";
    tars_lab_scene_cfg cfg{};
    cfg.calib = calib.c_str();
    cfg.pose = pose.c_str();
    cfg.truth = "/tars-test-point-cli-none";
    cfg.scene = objects.c_str();
    cfg.width = 640;
    cfg.height = 480;
    char err[512];
    tars_lab_scene *s = tars_lab_scene_create(&cfg, err, sizeof err);
    ck_assert_msg(s, "%s", err);
    std::vector<float> z(640 * 480);
    std::vector<uint8_t> id(640 * 480);
    const double q[6] = {0, 45 * M_PI / 180, -M_PI, 0, 45 * M_PI / 180, 0};
    ck_assert_int_eq(tars_lab_scene_truth_at_pose(s, q, 0, z.data(), id.data()), 0);
    tars_lab_scene_destroy(s);
    tars::render::CameraModel cam;
    std::string e;
    ck_assert(tars::render::load_camera(calib, pose, &cam, &e));
    std::vector<cv::Point2d> in{cv::Point2d(u, v)}, out;
    cv::Matx33d K;
    for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++)
            K(a, b) = cam.K(a, b);
    cv::Mat D(1, 5, CV_64F);
    for (int k = 0; k < 5; k++)
        D.at<double>(k) = cam.dist[k];
    cv::undistortPoints(
        in, out, K, D, cv::noArray(), cv::noArray(),
        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 1e-12));
    const double zz = z[static_cast<size_t>(v) * 640 + u];
    const Eigen::Vector3d pc(out[0].x * zz, out[0].y * zz, zz);
    *range = pc.norm();
    return cam.T_camera_base.inverse() * pc;
}

// The left camera's true depth of the lab at qn (the arm included).
cv::Mat1f truth_depth()
{
    const std::string calib = kLab + "/left.yaml", pose = kLab + "/left_pose.yaml",
                      objects = kLab + "/lab_objects.yaml";
    tars_lab_scene_cfg cfg{};
    cfg.calib = calib.c_str();
    cfg.pose = pose.c_str();
    cfg.truth = "/tars-test-point-cli-none";
    cfg.scene = objects.c_str();
    cfg.width = 640;
    cfg.height = 480;
    char err[512];
    tars_lab_scene *s = tars_lab_scene_create(&cfg, err, sizeof err);
    ck_assert_msg(s, "%s", err);
    cv::Mat1f z(480, 640);
    cv::Mat1b id(480, 640);
    const double q[6] = {0, 45 * M_PI / 180, -M_PI, 0, 45 * M_PI / 180, 0};
    ck_assert_int_eq(
        tars_lab_scene_truth_at_pose(s, q, 0, reinterpret_cast<float *>(z.data), id.data), 0);
    tars_lab_scene_destroy(s);
    return z;
}

} // namespace

START_TEST(tars_point_prints_the_point_and_refuses_where_there_is_no_depth)
{
    wt::Lab lab;
    ck_assert_msg(lab.start(kUrl, {"--video", "scene"}), "tars-lab did not start");
    // The box on the table, as the left camera sees it at qn.
    const int u = 346, v = 413; // the middle of its front face
    double range = 0;
    const Eigen::Vector3d want = truth_point(u, v, &range);
    std::string out;
    const std::string cmd = wt::bin("tars-point") + " --lcm '" + kUrl + "' --calib " + kLab +
                            " --pixel " + std::to_string(u) + "," + std::to_string(v) +
                            " --timeout 20";
    int rc = wt::sh(cmd + " 2>/dev/null", &out);
    ck_assert_msg(rc == 0, "tars-point exit %d: %s", rc, out.c_str());
    std::istringstream is(out);
    double x, y, z;
    ck_assert_msg(static_cast<bool>(is >> x >> y >> z), "output '%s' is not 'x y z'", out.c_str());
    const double err = (Eigen::Vector3d(x, y, z) - want).norm();
    std::printf("test_point_cli: tars-point %d,%d: %.4f %.4f %.4f, truth %.4f %.4f %.4f: %.1f mm "
                "at %.2f m (%.3f %%)\n",
                u, v, x, y, z, want.x(), want.y(), want.z(), 1000 * err, range, 100 * err / range);
    ck_assert_msg(err <= 0.005 * range, "%.1f mm off at %.2f m", 1000 * err, range);
    // The band at the left edge has no match: exit 1, with the reason.
    rc = wt::sh(wt::bin("tars-point") + " --lcm '" + kUrl + "' --calib " + kLab +
                    " --pixel 20,240 --timeout 20 2>&1",
                &out);
    ck_assert_msg(rc != 0 && out.find("no valid depth") != std::string::npos, "exit %d: %s", rc,
                  out.c_str());
    // A calibration with a baseline of 0 is refused (exit 2).
    const std::string bad = wt::make_tmpdir();
    wt::sh("cp " + kLab + "/*.yaml " + bad + " && cp " + kLab + "/left_pose.yaml " + bad +
           "/right_pose.yaml");
    rc = wt::sh(wt::bin("tars-point") + " --lcm '" + kUrl + "' --calib " + bad +
                    " --pixel 346,413 2>&1",
                &out);
    ck_assert_msg(rc == 2 && out.find("baseline of 0") != std::string::npos, "exit %d: %s", rc,
                  out.c_str());
    wt::sh("rm -rf " + bad);
    lab.stop();
}
END_TEST

START_TEST(headless_client_points_and_hides_the_phantom_behind_the_box)
{
    wt::Lab lab;
    ck_assert_msg(lab.start(kUrl, {"--video", "scene"}), "tars-lab did not start");
    const std::string dir = wt::make_tmpdir();
    std::string out;
    // The phantom lowered behind the box; occlusion on; two points (a tape).
    const std::string cmd =
        wt::bin("tars-client") + " --headless --lcm '" + kUrl + "' --calib " + kLab + " --out " +
        dir +
        " --phantom 0,0.349,-2.793,0,1.396,0 --occlusion on"
        " --point 346,413 --point 160,400 --count 4 --save-raw --timeout 20 2>&1";
    int rc = wt::sh(cmd, &out);
    ck_assert_msg(rc == 0, "tars-client exit %d: %s", rc, out.c_str());
    ck_assert_msg(out.find("tars-client: point 346,413:") != std::string::npos &&
                      out.find("tars-client: tape:") != std::string::npos,
                  "%s", out.c_str());
    double x, y, z;
    const size_t at = out.find("tars-client: point 346,413:");
    ck_assert(
        std::sscanf(out.c_str() + at, "tars-client: point 346,413: %lf %lf %lf", &x, &y, &z) == 3);
    double range;
    const Eigen::Vector3d want = truth_point(346, 413, &range);
    const double miss = (Eigen::Vector3d(x, y, z) - want).norm();
    ck_assert_msg(miss < 0.005 * range, "point 346,413: %.4f %.4f %.4f, truth %.4f %.4f %.4f: %.1f mm at %.2f m\n%s",
                  x, y, z, want.x(), want.y(), want.z(), 1000 * miss, range, out.c_str());
    // The written pair against its raw video (--save-raw): where the truth
    // puts the box in front of the phantom, the phantom is faint (the
    // composite stays near the video); where it is in front, it is drawn.
    std::string names;
    wt::sh("ls " + dir + " | grep '_left.png$' | tail -1", &names);
    while (!names.empty() && names.back() == '\n')
        names.pop_back();
    ck_assert_msg(!names.empty(), "no pair written in %s", dir.c_str());
    const std::string stem = names.substr(0, names.size() - std::string("_left.png").size());
    cv::Mat img = cv::imread(dir + "/" + names),
            raw = cv::imread(dir + "/" + stem + "_left_raw.png");
    ck_assert_msg(!img.empty() && !raw.empty(), "%s: no composite or raw image", stem.c_str());
    tars::render::CameraModel cam;
    std::string e;
    ck_assert(tars::render::load_camera(kLab + "/left.yaml", kLab + "/left_pose.yaml", &cam, &e));
    const auto robot = tars::kin::RobotModel::puma560();
    tars::kin::JointVector qp, qn;
    qp << 0, 0.349, -2.793, 0, 1.396, 0;
    qn << 0, 45 * M_PI / 180, -M_PI, 0, 45 * M_PI / 180, 0;
    tars::depth::PixelRays rays;
    ck_assert(tars::depth::make_pixel_rays(cam, 640, 480, &rays, &e));
    tars::depth::ModelDepth md;
    cv::Mat1f zp, za;
    md.set(tars::kin::arm_geometry(robot, qp, 0.5), cam.T_camera_base);
    md.render(rays, &zp);
    md.set(tars::kin::arm_geometry(robot, qn, 0.5), cam.T_camera_base);
    md.render(rays, &za);
    const cv::Mat1f zt = truth_depth();
    // Away from the edges (3 px), where a soft edge blends the two.
    cv::Mat1b front = (zp < za - 0.01f) & (zp < 1e6f);
    cv::Mat1b hidden = front & (zt < zp - 0.05f), shown = front & (zt > zp + 0.05f);
    cv::erode(hidden, hidden, cv::Mat(), cv::Point(-1, -1), 3);
    cv::erode(shown, shown, cv::Mat(), cv::Point(-1, -1), 3);
    ck_assert_msg(cv::countNonZero(hidden) > 200 && cv::countNonZero(shown) > 200,
                  "the test phantom must be partly behind the box: %d hidden, %d shown px",
                  cv::countNonZero(hidden), cv::countNonZero(shown));
    cv::Mat d3, d;
    cv::absdiff(img, raw, d3);
    cv::transform(d3, d, cv::Matx13f(1, 1, 1));
    const double in_hidden = cv::mean(d, hidden)[0], in_shown = cv::mean(d, shown)[0];
    std::printf("test_point_cli: %s: composite - video %.1f where the box hides the phantom, "
                "%.1f where the phantom is in front\n",
                stem.c_str(), in_hidden, in_shown);
    ck_assert_msg(in_hidden < in_shown / 2.5, "hidden %.1f, shown %.1f", in_hidden, in_shown);
    wt::sh("rm -rf " + dir);
    lab.stop();
}
END_TEST

namespace
{

// The end of a client's output for a failure message (the test prints the
// whole of it first): Check refuses a message over 4 KB ("Message string
// too long"), which then hid the reason behind an error.
std::string last_lines(const std::string &out, int n = 12)
{
    size_t at = out.size();
    for (int i = 0; i <= n && at != std::string::npos && at > 0; i++)
        at = out.rfind('\n', at - 1);
    return "(the whole output is printed above; its end:)\n" +
           (at == std::string::npos ? out : out.substr(at + 1)).substr(0, 2500);
}

// A headless operator session on the lab over LCM: --plan FILE loaded,
// --obstacles on, and a script that waits for Send, sends, confirms and
// waits for the plan to be done. Returns the client's whole output.
std::string plan_session(const std::string &dir, const std::string &objects, int *rc)
{
    const std::string key = dir + "/key";
    std::string out;
    ck_assert_int_eq(wt::sh(wt::bin("tars-keygen") + " --force --out " + key + " 2>&1", &out), 0);
    {
        FILE *f = std::fopen((dir + "/send.script").c_str(), "w");
        ck_assert(f);
        std::fprintf(f, "0.2 wait send-gate 15\n"
                        "0.2 action send\n"
                        "0.2 action confirm\n"
                        "0.5 wait plan-done 30\n"
                        "0.5 quit\n");
        std::fclose(f);
    }
    wt::Lab lab;
    ck_assert_msg(lab.start(kUrl, {"--video", "scene", "--key", key, "--objects", objects}),
                  "tars-lab did not start");
    const std::string cmd = wt::bin("tars-client") + " --headless --lcm '" + kUrl + "' --calib " +
                            kLab + " --out " + dir + " --every 100000 --key " + key + " --plan " +
                            TARS_TEST_DATA + "/plans/through_the_box.yaml" + " --script " + dir +
                            "/send.script --obstacles on --timeout 20 2>&1";
    *rc = wt::sh(cmd, &out);
    lab.stop();
    return out;
}

} // namespace

// Unknown obstacles in the live plan check, end to end: the same plan, whose
// arm swings down through where the box stands on the table, is refused by
// the client (the failing segment named, Send kept disabled, nothing sent)
// while tars-lab films the box, and sent and executed when it films the lab
// without it. The client's scene file knows of neither: only stereo does.
START_TEST(stereo_obstacle_refuses_a_plan_through_the_box_and_not_without_it)
{
    const std::string dir = wt::make_tmpdir();
    int rc = 0;
    std::string out = plan_session(dir, kLab + "/lab_objects.yaml", &rc);
    std::printf("test_point_cli: with the box:\n%s\n", out.c_str());
    ck_assert_msg(out.find("stereo obstacles in the plan check:") != std::string::npos, "%s",
                  last_lines(out).c_str());
    ck_assert_msg(out.find("plan check FAILS: obstacle seen by stereo") != std::string::npos,
                  "not refused: %s", last_lines(out).c_str());
    const size_t seg = out.find("plan check: segment ");
    ck_assert_msg(seg != std::string::npos &&
                      out.find("drawn red: obstacle seen by stereo", seg) != std::string::npos,
                  "no failing segment named: %s", last_lines(out).c_str());
    ck_assert_msg(out.find("send disabled: plan invalid: obstacle seen by stereo") !=
                      std::string::npos,
                  "%s", last_lines(out).c_str());
    ck_assert_msg(out.find("' sent as '") == std::string::npos &&
                      out.find(" sent as '") == std::string::npos,
                  "a plan was sent: %s", last_lines(out).c_str());
    // The lab without the box (the table and the post stay).
    const std::string no_box = dir + "/no_box.yaml";
    {
        FILE *f = std::fopen(no_box.c_str(), "w");
        ck_assert(f);
        std::fprintf(f, "objects:\n"
                        "  - {type: box, id: 30, size: [0.40, 0.60, 0.04], position: [0.85, "
                        "-0.25, 0.33]}\n"
                        "  - {type: cylinder, id: 34, radius: 0.02, p0: [0.67, -0.53, 0.0], p1: "
                        "[0.67, -0.53, 0.31]}\n"
                        "  - {type: cylinder, id: 38, radius: 0.02, p0: [1.03, -0.53, 0.0], p1: "
                        "[1.03, -0.53, 0.31]}\n"
                        "  - {type: cylinder, id: 42, radius: 0.02, p0: [0.67, 0.03, 0.0], p1: "
                        "[0.67, 0.03, 0.31]}\n"
                        "  - {type: cylinder, id: 46, radius: 0.02, p0: [1.03, 0.03, 0.0], p1: "
                        "[1.03, 0.03, 0.31]}\n"
                        "  - {type: cylinder, id: 35, radius: 0.035, p0: [1.15, -0.24, 0.0], p1: "
                        "[1.15, -0.24, 1.3]}\n");
        std::fclose(f);
    }
    out = plan_session(dir, no_box, &rc);
    std::printf("test_point_cli: without the box:\n%s\n", out.c_str());
    ck_assert_msg(out.find("stereo obstacles in the plan check:") != std::string::npos, "%s",
                  last_lines(out).c_str());
    ck_assert_msg(out.find("obstacle seen by stereo") == std::string::npos, "false obstacle: %s",
                  last_lines(out).c_str());
    ck_assert_msg(out.find(" sent as '") != std::string::npos, "not sent: %s",
                  last_lines(out).c_str());
    ck_assert_msg(out.find("waited ") != std::string::npos &&
                      out.find("for plan-done") != std::string::npos &&
                      out.find("gave up waiting for plan-done") == std::string::npos,
                  "the plan did not finish: %s", last_lines(out).c_str());
    // Completed (on a loaded machine the server may abort it: LINK_FAULT),
    // the arm stands at the plan's end: the plan is shown as run, not
    // judged (and drawn red) for starting elsewhere.
    const size_t done = out.find(" COMPLETED");
    if (done == std::string::npos)
        std::printf("test_point_cli: the plan did not complete here; its display after "
                    "completion is not checked\n");
    else {
        ck_assert_msg(out.find("START_STATE", done) == std::string::npos,
                      "the run plan was judged from the arm's new pose: %s",
                      last_lines(out).c_str());
        // The gate's first reason may be stale video on a loaded machine;
        // never that the plan is invalid.
        ck_assert_msg(out.find("plan invalid", done) == std::string::npos, "%s",
                      last_lines(out).c_str());
    }
    ck_assert_msg(rc == 0, "tars-client exit %d", rc);
    wt::sh("rm -rf " + dir);
}
END_TEST

static Suite *suite()
{
    Suite *s = suite_create("point_cli");
    TCase *t = tcase_create("lab");
    tcase_set_timeout(t, 240);
    tcase_add_test(t, tars_point_prints_the_point_and_refuses_where_there_is_no_depth);
    tcase_add_test(t, headless_client_points_and_hides_the_phantom_behind_the_box);
    tcase_add_test(t, stereo_obstacle_refuses_a_plan_through_the_box_and_not_without_it);
    suite_add_tcase(s, t);
    return s;
}

int main(void)
{
    return tars_check_run(suite());
}
