// tars-latency: the clock-offset estimator (against a deliberately skewed
// fake clock, direct and behind an asymmetric tars-netem), the stage
// arithmetic on synthetic pairs, and stage accounting on the emulated lab
// with delays injected by the camera emulator (late_us) and by tars-netem.
// Times are never asserted as speeds: only as bounds the injected delays
// guarantee (a stage is at least its injected delay).
#include <lcm/lcm.h>

#include <opencv2/core.hpp>
#include <opencv2/core/persistence.hpp>
#include <opencv2/imgcodecs.hpp>

#include <atomic>
#include <cmath>
#include <cstdint>
#include <unistd.h>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/stat.h>
#include <thread>
#include <vector>

#include "clock_pong.h"
#include "clock_sync.hpp"
#include "proc_util.h"
#include "stage_stats.hpp"

#include "lab_test_support.hpp"
#include <check.h>
#include "check_main.h"

#ifndef TARS_LCM_BIN
#error "TARS_LCM_BIN must name the pinned LCM's bin directory"
#endif
#ifndef TARS_BIN_DIR
#error "TARS_BIN_DIR must name build/bin"
#endif
#ifndef TARS_LAB_CALIB
#error "TARS_LAB_CALIB must name firmware_shims/lab"
#endif

namespace {

using labtest::bin;
using labtest::lcm_tool;
using labtest::Proc;
using labtest::url;

std::string make_tmpdir() { return labtest::make_tmpdir("latency"); }

// A fake server clock: the real monotonic clock plus a skew the test picks.
std::atomic<int64_t> g_skew_us{0};
int64_t skewed_now_us()
{
    timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<int64_t>(ts.tv_sec) * 1000000 + ts.tv_nsec / 1000 + g_skew_us.load();
}

// Answers clock pings on `port` with the skewed clock, on its own thread.
struct FakeServer {
    lcm_t *lcm;
    clock_pong_t *pong;
    std::atomic<bool> stop{false};
    std::thread t;
    explicit FakeServer(int port)
    {
        lcm = lcm_create(url(port).c_str());
        ck_assert_ptr_nonnull(lcm);
        pong = clock_pong_create(lcm, skewed_now_us);
        ck_assert_ptr_nonnull(pong);
        ck_assert_int_eq(clock_pong_subscribe(pong, lcm), 0);
        t = std::thread([this] {
            while (!stop)
                lcm_handle_timeout(lcm, 20);
        });
    }
    ~FakeServer()
    {
        stop = true;
        t.join();
        clock_pong_destroy(pong);
        lcm_destroy(lcm);
    }
};

struct Stage {
    bool present = false;
    double p50 = 0, p90 = 0, p99 = 0, max = 0, min = 0;
    int n = 0;
};

Stage stage(const cv::FileStorage &fs, const char *name)
{
    Stage s;
    cv::FileNode n = fs[name];
    if (n.empty())
        return s;
    s.present = true;
    s.p50 = n["p50"].real();
    s.p90 = n["p90"].real();
    s.p99 = n["p99"].real();
    s.max = n["max"].real();
    s.min = n["min"].real();
    s.n = static_cast<int>(n["n"]);
    return s;
}

double clock_field(const cv::FileStorage &fs, const char *key)
{
    cv::FileNode c = fs["clock"];
    ck_assert_msg(!c.empty(), "no \"clock\" object in the JSON");
    return c[key].real();
}

tars::stereo_frame_t frame(int64_t id, int64_t cap)
{
    tars::stereo_frame_t f{};
    f.pair_id = id;
    f.left.capture_us = cap;
    f.right.capture_us = cap + 200;
    f.left.dequeue_us = cap + 1000;
    f.right.dequeue_us = cap + 1500;
    f.paired_us = cap + 2000;
    f.publish_us = cap + 3500;
    return f;
}

} // namespace

START_TEST(test_estimator_bounds_hold_for_asymmetric_paths)
{
    // True offset (ours - server) 123456 us; paths with different delays.
    const int64_t theta = 123456;
    tars::latency::OffsetEstimator est(8);
    int64_t up[] = {900, 5000, 300, 12000}, down[] = {4000, 100, 2500, 50}, proc = 40;
    for (int i = 0; i < 4; i++) {
        int64_t t1 = 1000000 + i * 250000;
        int64_t t2 = t1 - theta + up[i], t3 = t2 + proc, t4 = t3 + theta + down[i];
        est.add(t1, t2, t3, t4);
        auto e = est.estimate();
        ck_assert(e.valid);
        ck_assert_msg(std::llabs(e.offset_us - theta) <= e.uncertainty_us,
                      "estimate %lld +- %lld, true %lld", static_cast<long long>(e.offset_us),
                      static_cast<long long>(e.uncertainty_us), static_cast<long long>(theta));
    }
    // The tightest exchange (300 + 2500 us) wins: uncertainty ~1.4 ms.
    auto e = est.estimate();
    ck_assert_int_le(e.uncertainty_us, (300 + 2500) / 2 + 2);
    // An impossible sample (answer before question) is ignored.
    est.add(5000000, 0, 10, 4000000);
    ck_assert_int_eq(est.estimate().samples, 4);
    tars::latency::OffsetEstimator none;
    ck_assert(!none.estimate().valid);
}
END_TEST

START_TEST(test_stage_arithmetic_and_absent_stages)
{
    std::string dir = make_tmpdir();
    tars::latency::StageStats st;
    for (int i = 0; i < 10; i++) {
        auto f = frame(i, 1000000 + i * 33333);
        st.add_frame(f);
        tars::latency_stamps_t s{};
        s.client = "test:1";
        s.pair_id = i;
        s.capture_us = f.right.capture_us;
        s.publish_us = f.publish_us;
        // Client clock 5 s ahead of the server's; known to +-10 us.
        const int64_t off = 5000000;
        s.received_us = f.publish_us + off + 2000;
        s.decoded_us = s.received_us + 500;
        s.rendered_us = s.decoded_us + 3000;
        s.composited_us = s.rendered_us + 700;
        s.code_capture_us = f.left.capture_us;
        s.clock_offset_us = off;
        s.clock_uncertainty_us = 10;
        st.add_stamps(s);
    }
    tars::latency_stamps_t unsynced{};
    unsynced.client = "other:2";
    unsynced.capture_us = 1, unsynced.received_us = 5, unsynced.composited_us = 9;
    unsynced.clock_uncertainty_us = -1;
    st.add_stamps(unsynced);
    std::string err, path = dir + "/lat.json";
    tars::latency::OffsetEstimate own;
    ck_assert_msg(st.write_json(path, own, &err), "%s", err.c_str());
    cv::FileStorage fs(path, cv::FileStorage::READ | cv::FileStorage::FORMAT_JSON);
    ck_assert(fs.isOpened());
    struct {
        const char *name;
        double ms;
        int n;
    } want[] = {{"capture_to_dequeue_ms", 1.3, 10},     {"dequeue_to_paired_ms", 0.5, 10},
                {"paired_to_publish_ms", 1.5, 10},      {"capture_to_publish_ms", 3.3, 10},
                {"publish_to_received_ms", 2.0, 10},    {"received_to_decoded_ms", 0.5, 10},
                {"decoded_to_rendered_ms", 3.0, 10},    {"rendered_to_composited_ms", 0.7, 10},
                {"capture_to_received_ms", 5.3, 10},    {"capture_to_composited_ms", 9.5, 10},
                {"code_to_composited_ms", 9.7, 10},     {"received_to_composited_ms", 4.2, 11}};
    for (const auto &w : want) {
        Stage s = stage(fs, w.name);
        ck_assert_msg(s.present, "%s missing", w.name);
        ck_assert_int_eq(s.n, w.n);
        if (w.n == 10)
            ck_assert_msg(std::fabs(s.p50 - w.ms) < 1e-6 && std::fabs(s.p99 - w.ms) < 1e-6 &&
                              std::fabs(s.max - w.ms) < 1e-6,
                          "%s: p50 %.4f, want %.4f", w.name, s.p50, w.ms);
    }
    // No window client: no displayed stage at all (absent, never zero).
    ck_assert(!stage(fs, "composited_to_displayed_ms").present);
    ck_assert(!stage(fs, "capture_to_displayed_ms").present);
    ck_assert(!stage(fs, "code_to_displayed_ms").present);
    ck_assert_int_eq(static_cast<int>(fs["counts"]["unsynchronised"]), 1);
    ck_assert(fs["clock"].empty()); // tars-latency had no estimate of its own
    fs.release();
    std::string rm = "rm -rf '" + dir + "'";
    ck_assert_int_eq(std::system(rm.c_str()), 0);
}
END_TEST

START_TEST(test_clock_offset_against_skewed_server)
{
    g_skew_us = 7654321; // the fake server's clock runs 7.65 s ahead
    FakeServer srv(7831);
    std::string dir = make_tmpdir(), json = dir + "/lat.json";
    Proc lat({bin("tars-latency"), "--lcm", url(7831), "--duration", "2", "--json", json,
              "--no-frames", "--quiet"});
    ck_assert_int_eq(lat.wait(15000), 0);
    cv::FileStorage fs(json, cv::FileStorage::READ | cv::FileStorage::FORMAT_JSON);
    double off = clock_field(fs, "offset_us"), unc = clock_field(fs, "uncertainty_us");
    ck_assert_int_ge(static_cast<int>(clock_field(fs, "samples")), 3);
    // Ours - server = -skew, within the reported uncertainty.
    ck_assert_msg(std::fabs(off + 7654321) <= unc, "offset %.0f +- %.0f us, skew -7654321", off,
                  unc);
    ck_assert(unc > 0);
    ck_assert_int_gt(clock_pong_answered(srv.pong), 3);
}
END_TEST

START_TEST(test_clock_offset_behind_asymmetric_relay)
{
    // Answers cross tars-netem with 150 ms added on the way back only: the
    // estimate is off by ~75 ms and the uncertainty must say so.
    g_skew_us = -2500000;
    FakeServer srv(7832);
    Proc netem({bin("tars-netem"), "--in", url(7832), "--out", url(7833), "--delay-ms", "150",
                "--direction", "a-to-b"},
               TEST_PROC_STDOUT, "ready");
    std::string dir = make_tmpdir(), json = dir + "/lat.json";
    Proc lat({bin("tars-latency"), "--lcm", url(7833), "--duration", "3", "--json", json,
              "--no-frames", "--quiet"});
    ck_assert_int_eq(lat.wait(20000), 0);
    cv::FileStorage fs(json, cv::FileStorage::READ | cv::FileStorage::FORMAT_JSON);
    double off = clock_field(fs, "offset_us"), unc = clock_field(fs, "uncertainty_us");
    ck_assert_msg(std::fabs(off - 2500000) <= unc, "offset %.0f +- %.0f us, true +2500000", off,
                  unc);
    ck_assert(unc >= 75000); // half the added round trip at least
}
END_TEST

START_TEST(test_stages_on_the_lab_with_injected_delays)
{
    // Cameras that deliver each frame 25 ms after its timestamp; the lab
    // behind tars-netem adding 120 ms each way; a headless client and
    // tars-latency on the far side.
    std::string dir = make_tmpdir(), json = dir + "/lat.json", png = dir + "/lat.png";
    Proc lab({bin("tars-lab"), "--lcm", url(7834), "--cameras",
              "/dev/video0?name=left&late_us=25000;/dev/video1?name=right&late_us=25000"},
             TEST_PROC_STDOUT, "ready");
    Proc netem({bin("tars-netem"), "--in", url(7834), "--out", url(7835), "--delay-ms", "120"},
               TEST_PROC_STDOUT, "ready");
    Proc client({bin("tars-client"), "--headless", "--lcm", url(7835), "--calib", TARS_LAB_CALIB,
                 "--out", dir + "/client", "--every", "1000000", "--duration", "12"});
    Proc lat({bin("tars-latency"), "--lcm", url(7835), "--duration", "8", "--json", json,
              "--plot", png, "--quiet"});
    ck_assert_int_eq(lat.wait(30000), 0);
    cv::FileStorage fs(json, cv::FileStorage::READ | cv::FileStorage::FORMAT_JSON);
    ck_assert(fs.isOpened());
    const char *all[] = {"capture_to_dequeue_ms", "dequeue_to_paired_ms", "paired_to_publish_ms",
                         "capture_to_publish_ms", "publish_to_received_ms",
                         "received_to_decoded_ms", "decoded_to_rendered_ms",
                         "rendered_to_composited_ms", "capture_to_received_ms",
                         "capture_to_composited_ms", "code_to_composited_ms"};
    for (const char *name : all) {
        Stage s = stage(fs, name);
        ck_assert_msg(s.present && s.n >= 10, "%s: %d samples", name, s.n);
        ck_assert_msg(s.p50 <= s.p90 && s.p90 <= s.p99 && s.p99 <= s.max, "%s not ordered", name);
    }
    // The emulator's 25 ms: no frame dequeued sooner after its timestamp.
    ck_assert_msg(stage(fs, "capture_to_dequeue_ms").min >= 25.0 - 0.5,
                  "capture_to_dequeue min %.2f ms with late_us=25000",
                  stage(fs, "capture_to_dequeue_ms").min);
    // The relay's 120 ms on the way to the client, seen through the
    // client's clock estimate (itself through the relay both ways: its
    // uncertainty is >= 120 ms, but symmetric paths leave the estimate near
    // 0). The offset error is bounded by the uncertainty the client reports.
    cv::FileNode clients = fs["clients"];
    ck_assert_int_eq(static_cast<int>(clients.size()), 1);
    cv::FileNode c = *clients.begin();
    double unc = c["uncertainty_us"].real() / 1000.0;
    ck_assert_msg(unc >= 120, "client clock uncertainty %.1f ms behind a 2 x 120 ms relay", unc);
    ck_assert_msg(stage(fs, "publish_to_received_ms").min >= 120 - unc,
                  "publish_to_received min %.1f ms (uncertainty %.1f)",
                  stage(fs, "publish_to_received_ms").min, unc);
    ck_assert_msg(stage(fs, "capture_to_received_ms").p50 >= 145 - unc,
                  "capture_to_received p50 %.1f ms", stage(fs, "capture_to_received_ms").p50);
    // Glass to glass: the code read back from nearly every composited image.
    ck_assert_int_ge(static_cast<int>(c["codes"]), static_cast<int>(c["stamps"]) * 9 / 10);
    fs.release();
    cv::Mat plot = cv::imread(png);
    ck_assert_msg(!plot.empty() && plot.rows > 11 * 100, "plot %s has %d rows", png.c_str(),
                  plot.rows);
    std::string rm = "rm -rf '" + dir + "'";
    ck_assert_int_eq(std::system(rm.c_str()), 0);
}
END_TEST

START_TEST(test_log_file_input)
{
    // lcm-logger records the lab, the client's stamps and the pings; the
    // log then gives the same stages without any network.
    std::string dir = make_tmpdir(), log = dir + "/session.lcm", json = dir + "/log.json";
    {
        Proc lab({bin("tars-lab"), "--lcm", url(7836)}, TEST_PROC_STDOUT, "ready");
        Proc logger({lcm_tool("lcm-logger"), "--lcm-url=" + url(7836), "--channel=TARS_.*", "-f", log});
        Proc client({bin("tars-client"), "--headless", "--lcm", url(7836), "--calib",
                     TARS_LAB_CALIB, "--out", dir + "/client", "--every", "1000000",
                     "--duration", "5"});
        ck_assert_int_eq(client.wait(20000), 0);
    }
    Proc lat({bin("tars-latency"), "--log", log, "--json", json, "--quiet"});
    ck_assert_int_eq(lat.wait(30000), 0);
    cv::FileStorage fs(json, cv::FileStorage::READ | cv::FileStorage::FORMAT_JSON);
    for (const char *name : {"capture_to_publish_ms", "capture_to_composited_ms",
                             "received_to_decoded_ms", "code_to_composited_ms"}) {
        Stage s = stage(fs, name);
        ck_assert_msg(s.present && s.n >= 10, "%s from the log: %d samples", name, s.n);
    }
    ck_assert_int_ge(static_cast<int>(fs["counts"]["frames"]), 50);
    fs.release();
    std::string rm = "rm -rf '" + dir + "'";
    ck_assert_int_eq(std::system(rm.c_str()), 0);
}
END_TEST

START_TEST(test_cli)
{
    auto run = [](std::vector<std::string> args) {
        args.insert(args.begin(), bin("tars-latency"));
        Proc p(args);
        return p.wait(20000);
    };
    ck_assert_int_eq(run({"--help"}), 0);
    ck_assert_int_eq(run({"--lcm", url(7837), "--duration", "1"}), 2);           // no --json
    ck_assert_int_eq(run({"--lcm", url(7837), "--json", "/tmp/x.json"}), 2);     // no --duration
    ck_assert_int_eq(run({"--lcm", url(7837), "--log", "x", "--json", "/tmp/x.json"}), 2);
    ck_assert_int_eq(run({"--lcm", url(7837), "--duration", "-1", "--json", "/tmp/x.json"}), 2);
    ck_assert_int_eq(run({"--log", "/nonexistent.lcm", "--json", "/tmp/x.json"}), 1);
    // Nothing on the bus: nothing measured, exit 1; the JSON has no stage.
    std::string dir = make_tmpdir(), json = dir + "/empty.json";
    ck_assert_int_eq(run({"--lcm", url(7837), "--duration", "1", "--json", json, "--quiet"}), 1);
    cv::FileStorage fs(json, cv::FileStorage::READ | cv::FileStorage::FORMAT_JSON);
    ck_assert(fs.isOpened());
    ck_assert(fs["capture_to_publish_ms"].empty());
    fs.release();
    std::string rm = "rm -rf '" + dir + "'";
    ck_assert_int_eq(std::system(rm.c_str()), 0);
}
END_TEST

int main()
{
    Suite *s = suite_create("latency");
    TCase *u = tcase_create("unit");
    tcase_add_test(u, test_estimator_bounds_hold_for_asymmetric_paths);
    tcase_add_test(u, test_stage_arithmetic_and_absent_stages);
    suite_add_tcase(s, u);
    TCase *t = tcase_create("live");
    tcase_set_timeout(t, 90);
    tcase_add_test(t, test_cli);
    tcase_add_test(t, test_clock_offset_against_skewed_server);
    tcase_add_test(t, test_clock_offset_behind_asymmetric_relay);
    tcase_add_test(t, test_stages_on_the_lab_with_injected_delays);
    tcase_add_test(t, test_log_file_input);
    suite_add_tcase(s, t);
    return tars_check_run(s);
}
