// test_calib_live: tars-calib stereo --lcm URL, fed over real LCM multicast
// by this process with stereo pairs of a board rendered through a known rig
// (TARS_STEREO, GREY images): a pair is kept only when the board is steady
// and the coverage improves, the progress line shows coverage and views, the
// run ends at --views N and calibrates what it kept (close to the truth),
// Ctrl+C with too few views writes nothing, no frames is an error.
#include "calib_test_support.hpp"

#include "proc_util.h"
#include "tars/stereo_frame_t.hpp"

#include <lcm/lcm-cpp.hpp>
#include <opencv2/imgcodecs.hpp>
#include <yaml-cpp/yaml.h>

#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <string>
#include <vector>

#include <signal.h>

#include <opencv2/imgproc.hpp>

#include <check.h>
#include "check_main.h"

using namespace calib_test;

namespace {

const char *kUrl = "udpm://239.255.76.67:7723?ttl=0&recv_buf_size=8388608";
const std::string kBin = TARS_CALIB_BIN;

struct Shots {
    std::vector<cv::Mat> grey[2];
};

// The capture set of the default rig, 9x6 board, as images.
Shots render_set(std::vector<Eigen::Isometry3d> *poses_out = nullptr)
{
    tars::calib::Board b;
    b.cols = 9, b.rows = 6, b.square = 0.025;
    Rig rig = default_rig();
    auto poses = capture_poses(b, rig);
    std::string dir = make_tmpdir();
    render_pairs(rig, b, poses, dir, 2.0, 7);
    Shots s;
    for (size_t k = 0; k < poses.size(); ++k)
        for (int e = 0; e < 2; ++e) {
            char name[64];
            std::snprintf(name, sizeof name, "/%s%02zu.png", e ? "right" : "left", k + 1);
            s.grey[e].push_back(cv::imread(dir + name, cv::IMREAD_GRAYSCALE));
            ck_assert(!s.grey[e].back().empty());
        }
    if (poses_out)
        *poses_out = poses;
    return s;
}

tars::image_t image(const cv::Mat &g, int64_t us, int seq)
{
    tars::image_t im{};
    im.capture_us = im.dequeue_us = us;
    im.sequence = seq;
    im.width = int16_t(g.cols);
    im.height = int16_t(g.rows);
    im.stride = g.cols;
    im.format = tars::image_t::FORMAT_GREY;
    im.size = g.cols * g.rows;
    im.data.assign(g.data, g.data + im.size);
    return im;
}

void publish(lcm::LCM &lcm, const Shots &s, size_t k, int64_t *id)
{
    tars::stereo_frame_t f{};
    f.pair_id = ++*id;
    f.left = image(s.grey[0][k], *id * 100000, int(*id));
    f.right = image(s.grey[1][k], *id * 100000, int(*id));
    f.joints.num_joints = 6;
    f.joints.q.assign(6, 0.0);
    f.joints.qd.assign(6, 0.0);
    ck_assert_int_eq(lcm.publish("TARS_STEREO", &f), 0);
}

struct Calib {
    test_proc_t p;
    std::string text;
    ~Calib()
    {
        test_proc_stop(&p, 3000);
    }
    void start(std::vector<std::string> a)
    {
        std::vector<char *> argv;
        for (auto &x : a)
            argv.push_back(x.data());
        argv.push_back(nullptr);
        ck_assert_int_eq(test_proc_start(&p, argv.data(), nullptr, TEST_PROC_STDOUT | TEST_PROC_MERGE_STDERR), 0);
    }
    // Reads what arrived within ms; returns the number of "kept" lines.
    int read(int ms, bool *closed = nullptr)
    {
        int kept = 0;
        char line[4096];
        int rc;
        while ((rc = test_proc_wait_line(&p, "", ms, line, sizeof line)) == 0) {
            text += line;
            text += "\n";
            kept += std::string(line).find(" kept (") != std::string::npos;
            ms = 0;
        }
        if (closed)
            *closed = rc == -EPIPE;
        return kept;
    }
};

} // namespace

START_TEST(live_keeps_steady_new_views_until_the_target)
{
    Shots s = render_set();
    const size_t n = s.grey[0].size();
    ck_assert_uint_ge(n, 18);
    lcm::LCM lcm(kUrl);
    ck_assert(lcm.good());
    std::string out = make_tmpdir() + "/live";
    Calib c;
    c.start({kBin, "stereo", "--lcm", kUrl, "--views", "12", "--board", "9x6", "--square", "0.025",
             "--out", out});
    c.read(1500);
    int64_t id = 0;
    // The first view, held until kept and then until the status line says
    // the same view gives no new coverage: kept once.
    int kept = 0;
    for (int i = 0; i < 300 && kept == 0; ++i) {
        publish(lcm, s, 0, &id);
        kept += c.read(100);
    }
    ck_assert_msg(kept == 1, "the held first view was not kept in 30 s:\n%s", c.text.c_str());
    size_t kept_at = c.text.size();
    // Held until that status shows (printed into a pipe at most every 5 s,
    // and each pair takes a detection: up to 20 s on a loaded machine).
    for (int i = 0; i < 200 && c.text.find("no new coverage", kept_at) == std::string::npos; ++i) {
        publish(lcm, s, 0, &id);
        kept += c.read(100);
    }
    ck_assert_msg(kept == 1, "the held first view was kept %d times:\n%s", kept, c.text.c_str());
    ck_assert_msg(c.text.find("no new coverage", kept_at) != std::string::npos,
                  "no 'no new coverage' status while the kept view was held:\n%s", c.text.c_str());
    // A moving board (the next view, 3 px further in every pair) is never
    // kept.
    Shots moving;
    for (int i = 0; i < 30; ++i)
        for (int e = 0; e < 2; ++e) {
            cv::Mat m, shift = (cv::Mat_<double>(2, 3) << 1, 0, 3 * i - 45, 0, 1, 0);
            cv::warpAffine(s.grey[e][1], m, shift, s.grey[e][1].size(), cv::INTER_LINEAR,
                           cv::BORDER_CONSTANT, cv::Scalar(110));
            moving.grey[e].push_back(m);
        }
    for (int i = 0; i < 30; ++i) {
        publish(lcm, moving, size_t(i), &id);
        kept += c.read(100);
    }
    ck_assert_msg(kept == 1, "a moving board was kept:\n%s", c.text.c_str());
    // The rest of the set, each view held until kept (at most 15 s).
    bool closed = false;
    for (size_t k = 1; k < n && !closed; ++k) {
        int before = kept;
        for (int i = 0; i < 150 && kept == before && !closed; ++i) {
            publish(lcm, s, k, &id);
            kept += c.read(100, &closed);
        }
    }
    while (!closed)
        c.read(2000, &closed);
    int rc = test_proc_wait(&c.p, 120000);
    std::printf("%s", c.text.c_str());
    std::fflush(stdout);
    ck_assert_msg(rc == 0, "exit %d", rc);
    ck_assert_int_eq(kept, 12);
    ck_assert_msg(c.text.find("views 12/12") != std::string::npos && c.text.find("coverage") != std::string::npos &&
                      c.text.find("[#") != std::string::npos,
                  "no progress bar with coverage and views");
    ck_assert_msg(c.text.find("12 pairs kept") != std::string::npos, "no summary");
    for (const char *f : {"left.yaml", "right.yaml", "stereo.yaml", "report.json", "report.png", "left01.png",
                          "right12.png"})
        ck_assert_msg(exists(out + "/" + f), "%s/%s missing", out.c_str(), f);
    ck_assert(!exists(out + "/left13.png"));
    YAML::Node rep = YAML::LoadFile(out + "/report.json");
    ck_assert_int_eq(rep["views_used"].as<int>(), 12);
    // The kept pairs calibrate the rig: the focal length within 1 %.
    Rig rig = default_rig();
    YAML::Node l = YAML::LoadFile(out + "/left.yaml");
    double fx = l["camera_matrix"]["data"][0].as<double>();
    std::printf("  live: fx %.2f (truth %.2f)\n", fx, rig.cam[0].K(0, 0));
    ck_assert_msg(std::abs(fx - rig.cam[0].K(0, 0)) < 0.01 * rig.cam[0].K(0, 0), "fx %.2f", fx);
    // The saved pairs are the images the calibration used: they calibrate
    // offline to the same result.
    std::string out2 = make_tmpdir() + "/again", text;
    ck_assert_int_eq(run({kBin, "stereo", "--left", out + "/left*.png", "--right", out + "/right*.png", "--board",
                          "9x6", "--square", "0.025", "--out", out2},
                         &text),
                     0);
    ck_assert_str_eq(slurp(out2 + "/left.yaml").c_str(), slurp(out + "/left.yaml").c_str());
}
END_TEST

START_TEST(live_ctrl_c_with_too_few_views_writes_nothing)
{
    Shots s = render_set();
    lcm::LCM lcm(kUrl);
    ck_assert(lcm.good());
    std::string out = make_tmpdir() + "/never";
    Calib c;
    c.start({kBin, "stereo", "--lcm", kUrl, "--board", "9x6", "--square", "0.025", "--out", out});
    c.read(1500);
    int64_t id = 0;
    int kept = 0;
    for (int v = 0; v < 2; ++v)
        for (int i = 0; i < 300 && kept == v; ++i) {
            publish(lcm, s, size_t(v), &id);
            kept += c.read(100);
        }
    ck_assert_msg(kept == 2, "kept %d:\n%s", kept, c.text.c_str());
    ck_assert_int_eq(kill(c.p.pid, SIGINT), 0);
    bool closed = false;
    while (!closed)
        c.read(2000, &closed);
    int rc = test_proc_wait(&c.p, 30000);
    std::printf("%s", c.text.c_str());
    ck_assert_msg(rc == 1, "exit %d", rc);
    ck_assert_msg(c.text.find("2 pairs kept (interrupted)") != std::string::npos &&
                      c.text.find("only 2 pairs kept, --min-views is 6") != std::string::npos &&
                      c.text.find("nothing written") != std::string::npos,
                  "%s", c.text.c_str());
    ck_assert(!exists(out));
}
END_TEST

START_TEST(live_bad_input)
{
    std::string out = make_tmpdir() + "/never", text;
    // No frames at all: exit 1 after --timeout, nothing written.
    int rc = run({kBin, "stereo", "--lcm", kUrl, "--timeout", "1", "--board", "9x6", "--square", "0.025", "--out",
                  out},
                 &text);
    ck_assert_msg(rc == 1 && text.find("no TARS_STEREO frame") != std::string::npos &&
                      text.find("nothing written") != std::string::npos,
                  "exit %d: %s", rc, text.c_str());
    ck_assert(!exists(out));
    // --lcm with photographs, a bad --views: usage errors.
    ck_assert_int_eq(run({kBin, "stereo", "--lcm", kUrl, "--left", "a*.png", "--board", "9x6", "--square", "0.025",
                          "--out", out},
                         &text),
                     2);
    ck_assert_msg(text.find("--left/--right") != std::string::npos, "%s", text.c_str());
    ck_assert_int_eq(run({kBin, "stereo", "--lcm", kUrl, "--views", "0", "--board", "9x6", "--square", "0.025",
                          "--out", out},
                         &text),
                     2);
    ck_assert_msg(text.find("--views") != std::string::npos, "%s", text.c_str());
}
END_TEST

int main()
{
    Suite *s = suite_create("calib_live");
    TCase *t = tcase_create("live");
    tcase_set_timeout(t, 400);
    tcase_add_test(t, live_keeps_steady_new_views_until_the_target);
    tcase_add_test(t, live_ctrl_c_with_too_few_views_writes_nothing);
    tcase_add_test(t, live_bad_input);
    suite_add_tcase(s, t);
    return tars_check_run(s);
}
