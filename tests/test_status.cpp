// TARS_STATUS shows what happens to the cameras, over real multicast:
// tars-lab with a right camera that is unplugged after 45 frames and comes
// back 1.5 s later, and that flags every 10th buffer as an error. A client
// must see the camera GONE with its device named, then streaming again with
// pairs resuming, and the error frames counted.
#include <lcm/lcm-cpp.hpp>

#include <cstdio>
#include <cstring>
#include <ctime>
#include <string>

#include "proc_util.h"
#include "tars/joint_state_t.hpp"
#include "tars/master_arm_t.hpp"
#include "tars/server_status_t.hpp"
#include "tars/stereo_frame_t.hpp"

#include <check.h> // last: its macros clash with the C++ library
#include "check_main.h"

#ifndef TARS_BIN_DIR
#error "TARS_BIN_DIR must name build/bin"
#endif

namespace {

int64_t mono_ms()
{
    timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<int64_t>(ts.tv_sec) * 1000 + ts.tv_nsec / 1000000;
}

struct Watch {
    bool saw_gone = false, saw_fault_named = false, streaming_after_gone = false;
    int64_t error_frames_right = 0, pairs_after_back = 0, last_pairs_at_back = -1;
    long statuses = 0, stereo_after_back = 0, robot_ok = 0;
    std::string fault;

    void on_status(const lcm::ReceiveBuffer *, const std::string &, const tars::server_status_t *m)
    {
        statuses++;
        robot_ok += m->robot_link == tars::joint_state_t::LINK_OK;
        if (m->num_cameras != 2)
            return;
        const auto &right = m->cameras[1];
        if (right.state == tars::camera_status_t::STATE_GONE)
            saw_gone = true;
        for (const auto &f : m->faults) {
            if (f.find("/dev/video1") != std::string::npos && f.find("unplugged") != std::string::npos) {
                saw_fault_named = true;
                fault = f;
            }
        }
        if (saw_gone && right.state == tars::camera_status_t::STATE_STREAMING) {
            if (!streaming_after_gone)
                last_pairs_at_back = m->pairs;
            streaming_after_gone = true;
            pairs_after_back = m->pairs - last_pairs_at_back;
        }
        error_frames_right = right.error_frames;
    }
    void on_stereo(const lcm::ReceiveBuffer *, const std::string &, const tars::stereo_frame_t *)
    {
        if (streaming_after_gone)
            stereo_after_back++;
    }
};

} // namespace

START_TEST(unplug_replug_and_error_frames_in_status)
{
    const char *url = "udpm://239.255.76.67:7751?ttl=0&recv_buf_size=4194304";
    lcm::LCM lcm(url);
    ck_assert(lcm.good());
    Watch w;
    lcm.subscribe("TARS_STATUS", &Watch::on_status, &w);
    lcm.subscribe("TARS_STEREO", &Watch::on_stereo, &w);
    std::string lab = std::string(TARS_BIN_DIR) + "/tars-lab";
    std::string cams = "/dev/video0?fps=30&name=left;"
                       "/dev/video1?fps=30&name=right&phase_us=4000&error_every=10"
                       "&unplug_after=45&replug_after_ms=1500";
    char *argv[] = {lab.data(), const_cast<char *>("--lcm"), const_cast<char *>(url),
                    const_cast<char *>("--cameras"), cams.data(), nullptr};
    test_proc_t p;
    ck_assert_int_eq(test_proc_start(&p, argv, nullptr, TEST_PROC_STDOUT), 0);
    char line[256];
    if (test_proc_wait_line(&p, "ready", 15000, line, sizeof line) != 0) {
        test_proc_stop(&p, 3000);
        ck_abort_msg("tars-lab did not become ready");
    }
    // Status at 2 Hz: gone after ~1.5 s, back ~1.5 s later plus the reopen
    // backoff; then at least a second of pairs.
    int64_t deadline = mono_ms() + 15000;
    while (mono_ms() < deadline && !(w.streaming_after_gone && w.pairs_after_back >= 15 &&
                                      w.stereo_after_back >= 15))
        lcm.handleTimeout(100);
    int rc = test_proc_stop(&p, 5000);
    std::printf("status: %ld messages; gone %d, fault '%s', back %d with %lld pairs "
                "(%ld received), right error frames %lld\n",
                w.statuses, w.saw_gone, w.fault.c_str(), w.streaming_after_gone,
                static_cast<long long>(w.pairs_after_back), w.stereo_after_back,
                static_cast<long long>(w.error_frames_right));
    ck_assert_int_eq(rc, 0);
    ck_assert_msg(w.saw_gone, "the right camera was never reported GONE");
    ck_assert_msg(w.saw_fault_named, "no fault naming /dev/video1 as unplugged");
    ck_assert_msg(w.streaming_after_gone, "the right camera never came back");
    ck_assert_int_ge(w.pairs_after_back, 15);
    ck_assert_int_ge(w.stereo_after_back, 15);
    // Every 10th buffer flagged: 4 of the first 45, then more after replug.
    ck_assert_int_ge(w.error_frames_right, 4);
    // The lab's emulated controller is reported as a working robot link.
    ck_assert_int_ge(w.robot_ok, w.statuses / 2);
}
END_TEST

// The operator site: tars-server reading the emulated master-arm DAQ board
// (umockdev under the real libusb) publishes every sample on TARS_MASTER_ARM
// and reports the link on TARS_STATUS.
struct MasterWatch {
    long samples = 0, seq_breaks = 0, seq_backwards = 0, statuses = 0, master_ok = 0;
    int64_t last_seq = -1;
    int64_t back_from = 0, back_to = 0, back_sample_us = 0; // the first backward step
    int joints = 0;
    void on_master(const lcm::ReceiveBuffer *, const std::string &, const tars::master_arm_t *m)
    {
        // A held sample (a late USB transfer on a loaded machine) repeats the
        // board's seq, and the board may skip one meanwhile; it never goes back.
        if (last_seq >= 0 && m->seq > last_seq + 1)
            seq_breaks++;
        if (last_seq >= 0 && m->seq < last_seq && seq_backwards++ == 0) {
            back_from = last_seq;
            back_to = m->seq;
            back_sample_us = m->sample_us;
        }
        last_seq = m->seq;
        joints = m->num_joints;
        samples++;
    }
    void on_status(const lcm::ReceiveBuffer *, const std::string &, const tars::server_status_t *m)
    {
        statuses++;
        master_ok += m->master_link == tars::master_arm_t::LINK_OK;
    }
};

START_TEST(master_arm_published_by_the_server)
{
    const char *url = "udpm://239.255.76.67:7752?ttl=0";
    lcm::LCM lcm(url);
    ck_assert(lcm.good());
    MasterWatch w;
    lcm.subscribe("TARS_MASTER_ARM", &MasterWatch::on_master, &w);
    lcm.subscribe("TARS_STATUS", &MasterWatch::on_status, &w);
    std::string emu = std::string(TARS_BIN_DIR) + "/tars-master-emu";
    std::string server = std::string(TARS_BIN_DIR) + "/tars-server";
    char *argv[] = {emu.data(), const_cast<char *>("--press"), const_cast<char *>("--"),
                    server.data(), const_cast<char *>("--master"),
                    const_cast<char *>("usb:1209:0001"), const_cast<char *>("--lcm"),
                    const_cast<char *>(url), nullptr};
    test_proc_t p;
    ck_assert_int_eq(test_proc_start(&p, argv, nullptr, 0), 0);
    // 200 samples and two statuses, however long a loaded machine takes (the
    // board's 250 samples/s is its own; what matters here is that every
    // sample arrives in order, held ones repeating the board's seq).
    int64_t give_up = mono_ms() + 30000;
    while ((w.samples < 200 || w.statuses < 2) && mono_ms() < give_up)
        lcm.handleTimeout(50);
    long in_window = w.samples;
    int rc = test_proc_stop(&p, 5000);
    std::printf("master arm: %ld samples, %ld sequence breaks, %ld/%ld statuses OK\n",
                in_window, w.seq_breaks, w.master_ok, w.statuses);
    ck_assert_int_eq(rc, 0);
    ck_assert_int_eq(w.joints, 6);
    ck_assert_int_ge(in_window, 200);
    ck_assert_msg(w.seq_backwards == 0,
                  "%ld backward steps of seq, the first %lld -> %lld (sample_us %lld)",
                  w.seq_backwards, (long long)w.back_from, (long long)w.back_to,
                  (long long)w.back_sample_us);
    ck_assert_int_le(w.seq_breaks, in_window / 20);
    ck_assert_int_ge(w.statuses, 2);
    ck_assert_int_eq(w.master_ok, w.statuses);
}
END_TEST

int main()
{
    Suite *s = suite_create("status");
    TCase *tc = tcase_create("cameras");
    tcase_set_timeout(tc, 60);
    tcase_add_test(tc, unplug_replug_and_error_frames_in_status);
    tcase_add_test(tc, master_arm_published_by_the_server);
    suite_add_tcase(s, tc);
    return tars_check_run(s);
}
