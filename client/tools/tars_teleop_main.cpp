// tars-teleop: direct teleoperation, the real-arm side of the master-arm
// switch (thesis §6.3, items 1 and 4). It follows TARS_MASTER_ARM and
// streams each sample as a signed teleop_t target on TARS_TELEOP while the
// master arm's dead-man switch (BUTTON_ENABLE) is held, with HEARTBEATs at
// 20 Hz; tars-server's streaming executor (server/exec/stream.h) checks,
// smooths and executes it (docs/safety.md, "Direct teleoperation").
//
// Sessions: each press of the dead-man starts a new session (id = wall
// clock µs, so always above the last); a release ends it (the server
// stops). When the server ends a session (STOP, stale stream, breach...)
// nothing restarts until the operator releases and presses again. A
// release is sent three times, 20 ms apart (one lost datagram must not
// leave the arm streaming), and master samples older than --max-age-ms
// (their utime against our wall clock) are never streamed.
#include "checked_sub.hpp"
#include "plan_link.hpp"
#include "tars_time.h"

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include <lcm/lcm.h>
#include <poll.h>

#include "tars_master_arm_t.h"
#include "tars_plan_status_t.h"

namespace
{

volatile sig_atomic_t g_quit = 0;

void on_signal(int)
{
    g_quit = 1;
}

void usage(FILE *f)
{
    std::fprintf(f, "usage: tars-teleop --key KEYFILE [--lcm URL] [--sender NAME] [--rate HZ]\n"
                    "                   [--master-channel NAME] [--max-age-ms MS]\n"
                    "  Drives the real arm from the master arm: streams TARS_MASTER_ARM samples\n"
                    "  as signed targets on TARS_TELEOP while the dead-man switch is held, with\n"
                    "  HEARTBEATs at 20 Hz. The server enforces the envelope (docs/safety.md).\n"
                    "  --rate HZ   at most this many targets a second (default 100, 1..400)\n"
                    "  --max-age-ms MS  master samples older than this (utime) are not sent\n"
                    "              (default 250, 1..10000; the server refuses old targets too)\n"
                    "  Runs until SIGINT/SIGTERM, then sends STOP. Exit 0; 1 LCM failure;\n"
                    "  2 usage, key or sender error.\n");
}

struct Teleop {
    tars::plan::PlanLink link;
    int64_t min_gap_us = 10000;
    int64_t max_age_us = 250000;
    long dropped_old = 0;
    int releases_left = 0; // repeats of the last release still to send
    double release_q[6] = {0, 0, 0, 0, 0, 0};
    double release_gripper = 1.0;
    bool in_session = false;
    bool need_release = false; // the server ended our session while the dead-man was held
    int64_t session = 0, seq = 0;
    int64_t last_sent_us = 0, last_hb_us = 0, last_release_us = 0;
    int8_t last_state = -100;
    long targets = 0;
};

void on_master(const lcm_recv_buf_t *, const char *, const tars_master_arm_t *m, void *user)
{
    auto *t = static_cast<Teleop *>(user);
    if (m->num_joints != 6)
        return;
    int64_t now = tars_mono_us();
    bool old = tars_wall_us() - m->utime > t->max_age_us;
    bool ok = m->link_state == TARS_MASTER_ARM_T_LINK_OK && !m->holding;
    bool deadman = ok && (m->buttons & TARS_MASTER_ARM_T_BUTTON_ENABLE);
    double gripper = (m->buttons & TARS_MASTER_ARM_T_BUTTON_GRIPPER) ? 0.0 : 1.0;
    if (!deadman) {
        t->need_release = false;
        if (t->in_session) { // the release: the server stops the session
            t->link.send_teleop(t->session, ++t->seq, false, m->q, gripper, m->sample_us);
            t->releases_left = 2; // and twice more from the main loop
            std::memcpy(t->release_q, m->q, sizeof t->release_q);
            t->release_gripper = gripper;
            t->last_release_us = now;
            t->in_session = false;
            std::printf("teleop: session %lld: dead-man released\n",
                        static_cast<long long>(t->session));
            std::fflush(stdout);
        } else if (now - t->last_release_us >= 200000) {
            // Released, outside a session: tells the server the dead-man is
            // up (after a STOP it wants to see that before a new session).
            t->link.send_teleop(tars_wall_us(), 1, false, m->q, gripper, m->sample_us);
            t->last_release_us = now;
        }
        return;
    }
    if (t->need_release)
        return;
    if (old) { // a late sample is the master arm as it was, not as it is
        t->dropped_old++;
        return;
    }
    if (!t->in_session) {
        t->in_session = true;
        t->session = tars_wall_us();
        t->seq = 0;
        t->last_sent_us = 0;
        t->link.send_command(TARS_COMMAND_T_HEARTBEAT, 0);
        t->last_hb_us = now;
        std::printf("teleop: session %lld: dead-man pressed\n", static_cast<long long>(t->session));
        std::fflush(stdout);
    }
    if (now - t->last_sent_us < t->min_gap_us)
        return;
    t->last_sent_us = now;
    t->link.send_teleop(t->session, ++t->seq, true, m->q, gripper, m->sample_us);
    t->targets++;
}

void follow_statuses(Teleop &t)
{
    for (const tars::plan::PlanStatus &s : t.link.take_statuses()) {
        if (s.request_sender != t.link.sender() || s.plan_id != t.session)
            continue;
        if (s.state != t.last_state || s.code)
            std::printf("teleop: session %lld %s%s%s: %s\n", static_cast<long long>(s.plan_id),
                        tars::plan::plan_state_name(s.state), s.code ? " " : "",
                        s.code ? tars::plan::plan_reason_name(s.code) : "", s.reason.c_str());
        t.last_state = s.state;
        if (t.in_session && tars::plan::plan_state_final(s.state)) {
            t.in_session = false;
            t.need_release = true;
        }
    }
    std::fflush(stdout);
}

} // namespace

int main(int argc, char **argv)
{
    const char *key = nullptr, *url = nullptr, *channel = "TARS_MASTER_ARM";
    std::string sender = tars::plan::default_sender("tars-teleop");
    double rate = 100, max_age_ms = 250;
    for (int i = 1; i < argc; ++i) {
        std::string a = argv[i];
        auto value = [&]() -> const char * {
            if (i + 1 >= argc) {
                std::fprintf(stderr, "tars-teleop: %s needs a value\n", a.c_str());
                std::exit(2);
            }
            return argv[++i];
        };
        if (a == "-h" || a == "--help") {
            usage(stdout);
            return 0;
        } else if (a == "--key") {
            key = value();
        } else if (a == "--lcm") {
            url = value();
        } else if (a == "--sender") {
            sender = value();
        } else if (a == "--master-channel") {
            channel = value();
        } else if (a == "--max-age-ms") {
            const char *v = value();
            char *end = nullptr;
            double ms = std::strtod(v, &end);
            if (end == v || *end || !(ms >= 1 && ms <= 10000)) {
                std::fprintf(stderr, "tars-teleop: --max-age-ms %s: want 1..10000 ms\n", v);
                return 2;
            }
            max_age_ms = ms;
        } else if (a == "--rate") {
            const char *v = value();
            char *end = nullptr;
            rate = std::strtod(v, &end);
            if (end == v || *end || !(rate >= 1 && rate <= 400)) {
                std::fprintf(stderr, "tars-teleop: --rate %s: want 1..400 Hz\n", v);
                return 2;
            }
        } else {
            std::fprintf(stderr, "tars-teleop: unknown argument '%s'\n", a.c_str());
            usage(stderr);
            return 2;
        }
    }
    if (!key) {
        std::fprintf(stderr, "tars-teleop: --key KEYFILE is required\n");
        usage(stderr);
        return 2;
    }
    if (!tars::plan::sender_ok(sender)) {
        std::fprintf(stderr, "tars-teleop: --sender '%s': 1..63 printable characters, no spaces\n",
                     sender.c_str());
        return 2;
    }
    Teleop t;
    t.min_gap_us = int64_t(1e6 / rate);
    t.max_age_us = int64_t(max_age_ms * 1000);
    std::string err;
    if (!t.link.open_url(key, sender, url, &err)) {
        std::fprintf(stderr, "tars-teleop: %s\n", err.c_str());
        return err.find("LCM") != std::string::npos ? 1 : 2;
    }
    lcm_t *lcm = t.link.lcm();
    // Raw and counted (checked_sub.hpp): the typed subscription leaked what a
    // lying datagram made the generated decoder allocate.
    tars::plan::CheckedSub<tars_master_arm_t, tars_master_arm_t_decode,
                           tars_master_arm_t_decode_cleanup>
        master_sub;
    if (!master_sub.subscribe(lcm, channel, on_master, &t)) {
        std::fprintf(stderr, "tars-teleop: LCM: cannot subscribe to %s\n", channel);
        return 1;
    }
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    std::printf("tars-teleop: following %s as '%s', up to %.0f targets/s\n", channel,
                sender.c_str(), rate);
    std::fflush(stdout);
    while (!g_quit) {
        pollfd p{lcm_get_fileno(lcm), POLLIN, 0};
        int n = poll(&p, 1, 10);
        if (n > 0 && lcm_handle(lcm) < 0) {
            std::fprintf(stderr, "tars-teleop: LCM receive failed\n");
            return 1;
        }
        int64_t now = tars_mono_us();
        if (t.releases_left > 0 && !t.in_session && now - t.last_release_us >= 20000) {
            // The repeats of a release carry the ended session's id and the
            // next seq; the server takes any of them as the release.
            t.link.send_teleop(t.session, ++t.seq, false, t.release_q, t.release_gripper, 0);
            t.releases_left--;
            t.last_release_us = now;
        }
        if (t.in_session && now - t.last_hb_us >= tars::plan::kHeartbeatUs) {
            t.link.send_command(TARS_COMMAND_T_HEARTBEAT, 0);
            t.last_hb_us = now;
        }
        follow_statuses(t);
    }
    t.link.stop_burst(3, 20000);
    std::printf("tars-teleop: stopped (STOP sent); %ld targets streamed, %ld old master samples "
                "dropped\n",
                t.targets, t.dropped_old);
    return 0;
}
