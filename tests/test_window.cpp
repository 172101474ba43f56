// The operator's window end to end under Xvfb: tars-lab (filmed emulated
// lab, arm holding still) -> LCM multicast -> tars-client's SDL/ImGui
// window; real key presses through the X server (xdotool), screenshots of
// the X screen (ImageMagick import). The oracles: the screen's pixels, the
// plan file the window writes (read here with yaml-cpp, not the client's
// parser), and the plan statuses the server publishes.
#include <yaml-cpp/yaml.h>

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <array>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <thread>

#include "window_test_support.hpp"

#include <check.h>
#include "check_main.h"

using namespace wt;

namespace {

const char *kUrl = "udpm://239.255.76.68:7712?ttl=0&recv_buf_size=4194304";
// The video's area on the 1280x800 screen: left of the 430 px panel column,
// under the 64 px HUD bar and the stale banner's band, above the messages.
const cv::Rect kVideo(0, 120, 840, 580);

bool have_tools()
{
    return sh("command -v Xvfb xdotool import xdpyinfo >/dev/null 2>&1") == 0;
}

std::vector<std::string> client_args(const std::vector<std::string> &extra)
{
    std::vector<std::string> a = {bin("tars-client"), "--lcm", kUrl, "--calib", TARS_LAB_CALIB};
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
}

std::vector<std::string> times(const char *key, int n)
{
    return std::vector<std::string>(static_cast<size_t>(n), key);
}

struct Rig {
    Xvfb x;
    Lab lab;
    Client client;
    std::string dir;
    void up(const std::vector<std::string> &lab_extra, const std::vector<std::string> &extra)
    {
        dir = make_tmpdir();
        ck_assert_msg(x.start(), "Xvfb did not start");
        ck_assert_msg(lab.start(kUrl, lab_extra), "tars-lab did not become ready");
        ck_assert(client.start(client_args(extra), x.name()));
        ck_assert_msg(client.wait_for("first pair shown", 30000), "no video in the window: %s",
                      client.log.c_str());
    }
    void down()
    {
        int rc = client.stop();
        lab.stop();
        x.stop();
        ck_assert_msg(rc == 0, "tars-client exit %d on SIGTERM: %s", rc, client.log.c_str());
        std::system(("rm -rf '" + dir + "'").c_str());
    }
};

} // namespace

START_TEST(window_shows_video_f1_moves_phantom_insert_save)
{
    ck_assert_msg(have_tools(), "Xvfb, xdotool, xdpyinfo or ImageMagick missing (make deps)");
    Rig r;
    const std::string plan = make_tmpdir() + "/rehearsal.yaml";
    r.up({}, {"--plan", plan});
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    cv::Mat a = screenshot(r.x.name(), r.dir + "/a.png");
    std::this_thread::sleep_for(std::chrono::milliseconds(700));
    cv::Mat b = screenshot(r.x.name(), r.dir + "/b.png");
    ck_assert(!a.empty() && !b.empty());
    ck_assert_int_eq(a.cols, 1280);
    // The window shows the lab's video: the video area is not one flat colour.
    cv::Scalar mean, dev;
    cv::meanStdDev(a(kVideo), mean, dev);
    ck_assert_msg(dev[0] + dev[1] + dev[2] > 30, "the video area is flat (std %.1f)",
                  dev[0] + dev[1] + dev[2]);
    const int still = changed_pixels(a, b, kVideo, 90);
    // F1 x 15: the phantom's first joint turns 15 degrees.
    ck_assert(press_keys(r.x.name(), times("F1", 15)));
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    cv::Mat c = screenshot(r.x.name(), r.dir + "/c.png");
    const int moved = changed_pixels(b, c, kVideo, 90);
    ck_assert_msg(moved > 2000 && moved > 5 * still,
                  "F1 changed %d video pixels; %d change with no key", moved, still);
    // Insert, Ctrl+S: the plan file, read with yaml-cpp.
    ck_assert(press_keys(r.x.name(), {"Insert", "ctrl+s"}));
    ck_assert_msg(r.client.wait_for("saved 2 waypoints", 10000), "%s", r.client.log.c_str());
    YAML::Node y = YAML::LoadFile(plan);
    ck_assert_str_eq(y["robot"].as<std::string>().c_str(), "puma560");
    ck_assert_uint_eq(y["waypoints"].size(), 2);
    auto q0 = y["waypoints"][0]["q"].as<std::vector<double>>();
    auto q1 = y["waypoints"][1]["q"].as<std::vector<double>>();
    for (int i = 0; i < 6; i++)
        ck_assert_double_eq_tol(q1[static_cast<size_t>(i)] - q0[static_cast<size_t>(i)],
                                i == 0 ? 15 * M_PI / 180 : 0.0, 1e-9);
    ck_assert(y["waypoints"][1]["t"].as<double>() > 0);
    r.down();
}
END_TEST

START_TEST(window_send_executes_and_stop_stops)
{
    ck_assert_msg(have_tools(), "Xvfb, xdotool, xdpyinfo or ImageMagick missing (make deps)");
    const std::string keydir = make_tmpdir(), key = keydir + "/key";
    ck_assert_int_eq(sh(bin("tars-keygen") + " --out " + key + " >/dev/null 2>&1"), 0);
    Rig r;
    // The test pattern: cheap for the lab on a loaded machine, so the video
    // stays fresh (Send needs it).
    r.up({"--key", key, "--video", "pattern"}, {"--key", key, "--plan", keydir + "/p.yaml"});
    // Send disabled while the plan has one waypoint.
    ck_assert(press_keys(r.x.name(), {"ctrl+Return"}));
    ck_assert_msg(r.client.wait_for("send disabled:", 5000), "%s", r.client.log.c_str());
    // 60 degrees on J1 at 20 % speed: several seconds to stop it in.
    ck_assert(press_keys(r.x.name(), times("F1", 60)));
    ck_assert(press_keys(r.x.name(), {"Insert"}));
    ck_assert(r.client.wait_for("waypoint 1 inserted", 5000));
    std::this_thread::sleep_for(std::chrono::milliseconds(600)); // revalidated
    // A moment of stale video on a loaded machine closes the gate (and the
    // confirmation): then the operator tries again, and so do we.
    bool sent = false;
    for (int attempt = 0; attempt < 5 && !sent; attempt++) {
        ck_assert(press_keys(r.x.name(), {"ctrl+Return"}));
        std::this_thread::sleep_for(std::chrono::milliseconds(300));
        ck_assert(press_keys(r.x.name(), {"Return"}));
        sent = r.client.wait_for("sent as", 3000);
    }
    ck_assert_msg(sent, "%s", r.client.log.c_str());
    ck_assert_msg(r.client.wait_for("EXECUTING", 5000), "the server did not execute: %s",
                  r.client.log.c_str());
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    ck_assert(press_keys(r.x.name(), {"Escape"}));
    ck_assert_msg(r.client.wait_for("STOPPED", 5000), "STOP did not stop the plan: %s",
                  r.client.log.c_str());
    ck_assert(r.client.log.find("COMPLETED") == std::string::npos);
    r.down();
    std::system(("rm -rf '" + keydir + "'").c_str());
}
END_TEST

// The registration nudge (thesis: fine-aligning the graphics to the video)
// and its save: hold X, Home x 25 moves the drawn arm 50 mm along the base
// X axis (the overlay moves on the screen, the video does not), and
// Ctrl+Shift+S writes both eyes' T_camera_base into the --calib directory,
// read back here with yaml-cpp: calibration * Translation(0.05, 0, 0).
START_TEST(window_registration_nudge_saved)
{
    ck_assert_msg(have_tools(), "Xvfb, xdotool, xdpyinfo or ImageMagick missing (make deps)");
    const std::string calib = make_tmpdir();
    ck_assert_int_eq(sh("cp " TARS_LAB_CALIB "/left.yaml " TARS_LAB_CALIB "/right.yaml " +
                        std::string(TARS_LAB_CALIB) + "/left_pose.yaml " TARS_LAB_CALIB
                        "/right_pose.yaml " + calib),
                     0);
    using M4 = std::array<double, 16>; // row-major, as the files hold it
    auto pose = [](const std::string &path) {
        YAML::Node y = YAML::LoadFile(path);
        auto d = y["T_camera_base"]["data"].as<std::vector<double>>();
        ck_assert_uint_eq(d.size(), 16);
        M4 m;
        std::copy(d.begin(), d.end(), m.begin());
        return m;
    };
    const M4 before[2] = {pose(calib + "/left_pose.yaml"), pose(calib + "/right_pose.yaml")};
    Rig r;
    // Hold still: the phantom (a few degrees off the actual arm) and the
    // video are the same between the screenshots but for the nudge.
    // The test pattern (a still picture): only the overlay moves.
    r.up({"--video", "pattern"}, {"--calib", calib, "--phantom", "0.3,0.2,-0.2,0,0.5,0"});
    // The saved poses below are the check: on the test pattern (whose code
    // and stripes move) a screenshot difference could not tell the nudge
    // from the pattern's own motion (36,000 pixels change with no key);
    // test_operator checks the nudge's arithmetic, and the reload below that
    // the saved calibration is the one the client draws with.
    ck_assert(chord_keys(r.x.name(), "x", times("Home", 25)));
    ck_assert_msg(r.client.wait_for("registration X +2.0 mm", 5000), "%s", r.client.log.c_str());
    ck_assert(press_keys(r.x.name(), {"ctrl+shift+s"}));
    ck_assert_msg(r.client.wait_for("registration saved", 5000), "%s", r.client.log.c_str());
    const char *eyes[2] = {"/left_pose.yaml", "/right_pose.yaml"};
    for (int e = 0; e < 2; e++) {
        const M4 after = pose(calib + eyes[e]);
        // before * Translation(0.05, 0, 0): the rotation unchanged, the
        // translation moved by 0.05 * the first column.
        double err = 0, change = 0;
        for (int row = 0; row < 4; row++)
            for (int col = 0; col < 4; col++) {
                const size_t k = static_cast<size_t>(4 * row + col);
                const double want =
                    before[e][k] + (col == 3 ? 0.050 * before[e][static_cast<size_t>(4 * row)] : 0.0);
                err = std::max(err, std::fabs(after[k] - want));
                change = std::max(change, std::fabs(after[k] - before[e][k]));
            }
        ck_assert_msg(err < 1e-9, "%s: saved pose is %.3g off calibration * 50 mm along X",
                      eyes[e], err);
        ck_assert(change > 0.01);
    }
    // The saved directory is a calibration the client loads again.
    r.down();
    Client again;
    ck_assert(again.start({bin("tars-client"), "--headless", "--calib", calib, "--lcm", kUrl,
                           "--out", calib + "/out", "--duration", "1"},
                          ""));
    again.wait_for("no such line", 8000); // reads what it says until it exits
    const int rc = test_proc_wait(&again.proc, 20000);
    ck_assert_msg(rc != 2 && again.log.find("_pose.yaml") == std::string::npos,
                  "the saved calibration does not load: exit %d: %s", rc, again.log.c_str());
    std::system(("rm -rf '" + calib + "'").c_str());
}
END_TEST

// issue 14: a plan that tars-plan validate rejects is said with the same
// reason and drawn red over the video; a new plan (Ctrl+N) draws no red.
START_TEST(window_rejected_plan_said_and_red)
{
    ck_assert_msg(have_tools(), "Xvfb, xdotool, xdpyinfo or ImageMagick missing (make deps)");
    const std::string dir = make_tmpdir(), plan = dir + "/reject_limit.yaml";
    ck_assert_int_eq(sh("cp " TARS_TEST_DATA "/plans/reject_limit.yaml " + plan), 0);
    std::string verdict;
    ck_assert_int_eq(sh(bin("tars-plan") + " validate " + plan, &verdict), 1);
    const size_t at = verdict.find("): ");
    ck_assert_msg(at != std::string::npos, "%s", verdict.c_str());
    std::string reason = verdict.substr(at + 3);
    reason.erase(reason.find_last_not_of("\n") + 1);
    ck_assert_msg(reason.rfind("JOINT_LIMIT: ", 0) == 0, "%s", reason.c_str());
    Rig r;
    r.up({}, {"--plan", plan});
    ck_assert_msg(r.client.wait_for("plan check FAILS: " + reason, 5000),
                  "tars-plan says '%s'; the client: %s", reason.c_str(), r.client.log.c_str());
    ck_assert_msg(r.client.wait_for("segment 0 (waypoint 0 -> 1) drawn red", 2000), "%s",
                  r.client.log.c_str());
    auto red = [](const cv::Mat &m) {
        int n = 0;
        for (int y = 0; y < m.rows; y++)
            for (int x = 0; x < m.cols; x++) {
                const cv::Vec3b p = m.at<cv::Vec3b>(y, x);
                n += p[2] > 180 && p[1] < 90 && p[0] < 90; // not the dark-red stale banner
            }
        return n;
    };
    std::this_thread::sleep_for(std::chrono::milliseconds(1000));
    const int red_bad = red(screenshot(r.x.name(), r.dir + "/bad.png")(kVideo));
    ck_assert(press_keys(r.x.name(), {"ctrl+n"}));
    ck_assert(r.client.wait_for("new plan", 5000));
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    const int red_new = red(screenshot(r.x.name(), r.dir + "/new.png")(kVideo));
    ck_assert_msg(red_bad > 150 && red_bad > 4 * red_new + 50,
                  "%d red video pixels with the rejected plan, %d with a new one", red_bad,
                  red_new);
    r.down();
    std::system(("rm -rf '" + dir + "'").c_str());
}
END_TEST

START_TEST(window_bad_input)
{
    ck_assert_msg(have_tools(), "Xvfb, xdotool, xdpyinfo or ImageMagick missing (make deps)");
    // No display: a clear error that names --headless.
    Client nd;
    ck_assert(nd.start(client_args({}), ""));
    nd.wait_for("--headless", 20000);
    int rc = test_proc_wait(&nd.proc, 20000);
    ck_assert_msg(rc == 2 && nd.log.find("DISPLAY") != std::string::npos &&
                  nd.log.find("--headless") != std::string::npos, "exit %d: %s", rc,
                  nd.log.c_str());
    // A bad calibration directory: named, exit 2 (a file the command line
    // names is configuration, docs/conventions.md).
    Client bc;
    ck_assert(bc.start({bin("tars-client"), "--lcm", kUrl, "--calib", "/nonexistent/calib"}, ":0"));
    bc.wait_for("/nonexistent/calib/left.yaml", 20000);
    rc = test_proc_wait(&bc.proc, 20000);
    ck_assert_msg(rc == 2 && bc.log.find("/nonexistent/calib/left.yaml") != std::string::npos,
                  "exit %d: %s", rc, bc.log.c_str());
    // An unparsable plan: said, and the window runs on (a new plan instead).
    Rig r;
    r.up({}, {"--plan", std::string(TARS_TEST_DATA) + "/plans/bad_q_count.yaml"});
    ck_assert_msg(r.client.log.find("bad_q_count.yaml:") != std::string::npos &&
                  r.client.log.find("current plan kept") != std::string::npos, "%s",
                  r.client.log.c_str());
    // No --key: Send is disabled and says why.
    ck_assert(press_keys(r.x.name(), {"F2", "F2", "Insert", "ctrl+Return"}));
    ck_assert_msg(r.client.wait_for("send disabled: no --key given", 5000), "%s",
                  r.client.log.c_str());
    // A resize, then the LCM stream lost: stale, and nothing crashes.
    ck_assert(resize_window(r.x.name(), 900, 600));
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    r.lab.stop();
    ck_assert_msg(r.client.wait_for("video stale", 5000), "%s", r.client.log.c_str());
    cv::Mat s = screenshot(r.x.name(), r.dir + "/stale.png");
    ck_assert(!s.empty());
    ck_assert_int_eq(test_proc_wait(&r.client.proc, 500), -ETIMEDOUT); // still running
    rc = r.client.stop();
    r.x.stop();
    ck_assert_msg(rc == 0, "exit %d: %s", rc, r.client.log.c_str());
}
END_TEST

int main()
{
    Suite *s = suite_create("window");
    TCase *t = tcase_create("xvfb");
    tcase_set_timeout(t, 180);
    tcase_add_test(t, window_shows_video_f1_moves_phantom_insert_save);
    tcase_add_test(t, window_send_executes_and_stop_stops);
    tcase_add_test(t, window_registration_nudge_saved);
    tcase_add_test(t, window_rejected_plan_said_and_red);
    tcase_add_test(t, window_bad_input);
    suite_add_tcase(s, t);
    return tars_check_run(s);
}
