// tars-plan send / stop / here over LCM. The plan is validated locally with
// the server's own C code, signed (tars_auth), published on TARS_PLAN, and
// followed on TARS_PLAN_STATUS by its plan_hash, while HEARTBEATs go out at
// 20 Hz (the server stops the arm when they are missing for 200 ms). The
// signing and publishing are PlanLink's (plan_link.hpp), shared with the
// operator's window.
#include "plan_net.hpp"
#include "tars_time.h"
#include "tars_parse.h"

#include "plan_file.hpp"
#include "plan_link.hpp"
#include "host_check.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>
#include <vector>

#include <lcm/lcm.h>
#include <poll.h>
#include <unistd.h>

#include "plan.h"
#include "tars_command_t.h"
#include "tars_joint_state_t.h"
#include "tars_plan_status_t.h"
#include "tars_plan_t.h"

namespace tars::plan
{
namespace
{

constexpr int64_t kSilentUs = 1000000; // no status at all for 1 s: stop heartbeating

volatile sig_atomic_t g_interrupted = 0;

void on_sigint(int)
{
    g_interrupted = 1;
}

// One sender name per role ("tars-plan@HOST", "tars-plan-stop@HOST"), so
// `stop` run next to a `send` never shares (and races) its counter sequence.

struct Common {
    const char *key_file = nullptr;
    const char *url = nullptr;
    std::string sender;
    double timeout_s = 5.0;
};

// Parses --key/--lcm/--sender/--timeout; true if argv[i] was one (i advanced).
bool common_option(int argc, char **argv, int &i, Common &c, bool *bad)
{
    std::string a = argv[i];
    auto value = [&]() -> const char * {
        if (i + 1 >= argc) {
            std::fprintf(stderr, "tars-plan: %s needs a value\n", a.c_str());
            *bad = true;
            return nullptr;
        }
        return argv[++i];
    };
    if (a == "--key") {
        c.key_file = value();
    } else if (a == "--lcm") {
        c.url = value();
    } else if (a == "--sender") {
        const char *v = value();
        if (v)
            c.sender = v;
    } else if (a == "--timeout") {
        const char *v = value();
        char *end = nullptr;
        if (v)
            c.timeout_s = std::strtod(v, &end);
        if (v && (end == v || *end || !(c.timeout_s > 0) || c.timeout_s > 3600)) {
            std::fprintf(stderr, "tars-plan: --timeout %s: want seconds, 0 < S <= 3600\n", v);
            *bad = true;
        }
    } else {
        return false;
    }
    return true;
}

bool open_link(const Common &c, PlanLink &l)
{
    std::string err;
    if (!l.open_url(c.key_file, c.sender, c.url, &err)) {
        std::fprintf(stderr, "tars-plan: %s\n", err.c_str());
        return false;
    }
    return true;
}

// Waits on the LCM fd until `until_us` (monotonic), dispatching messages.
void pump_until(lcm_t *lcm, int64_t until_us)
{
    for (;;) {
        int64_t left = until_us - tars_mono_us();
        if (left <= 0 || g_interrupted)
            return;
        pollfd p{lcm_get_fileno(lcm), POLLIN, 0};
        int n = poll(&p, 1, int((left + 999) / 1000));
        if (n > 0)
            lcm_handle(lcm);
        else if (n < 0 && errno != EINTR)
            return;
    }
}

using Status = PlanStatus;

// The statuses of one plan (hash; nullptr: any), in order (ACCEPTED and
// EXECUTING often arrive in one poll).
std::vector<Status> statuses_of(PlanLink &l, const uint8_t *hash)
{
    std::vector<Status> got;
    for (Status &st : l.take_statuses())
        if (!hash || std::memcmp(st.hash, hash, 32) == 0)
            got.push_back(std::move(st));
    return got;
}

void print_status(const Status &b)
{
    if (b.code)
        std::printf("plan %lld %s (code %d %s): %s\n", static_cast<long long>(b.plan_id),
                    plan_state_name(b.state), b.code, plan_reason_name(b.code), b.reason.c_str());
    else if (b.state == TARS_PLAN_STATUS_T_EXECUTING || b.state == TARS_PLAN_STATUS_T_PAUSED)
        std::printf("plan %lld %s %3.0f%% (segment %d)\n", static_cast<long long>(b.plan_id),
                    plan_state_name(b.state), b.progress * 100, b.waypoint);
    else
        std::printf("plan %lld %s: %s\n", static_cast<long long>(b.plan_id),
                    plan_state_name(b.state), b.reason.c_str());
    std::fflush(stdout);
}

void stop_burst(PlanLink &l, int n)
{
    l.stop_burst(n, 20000);
}

} // namespace

namespace
{

// Validates with the server's rules, signs, publishes, heartbeats and
// follows the plan until a final status (cmd_send after its file is read).
int send_plan(const Common &c, plan_t *plan, bool reduced, const char *what)
{
    plan_rules_t rules;
    plan_rules_default(&rules);
    rules.reduced_speed = reduced;
    robot_model_t model;
    robot_model_puma560(&model);
    plan_verdict_t v;
    if (plan_validate(&rules, &model, plan, nullptr, &v) != PLAN_OK) {
        std::printf("%s: rejected locally (code %d %s): %s\n", what, int(v.code),
                    plan_code_name(v.code), v.reason);
        return 1;
    }
    PlanLink l;
    if (!open_link(c, l))
        return 2;

    if (plan->plan_id == 0) {
        // No plan_id in the file: one the operator can tell apart in logs and
        // statuses (wall-clock seconds, increasing from run to run).
        plan->plan_id = static_cast<int64_t>(std::time(nullptr));
    }
    uint8_t hash[32];
    if (l.send_plan(plan, hash) < 0) {
        std::fprintf(stderr, "tars-plan: sign/publish TARS_PLAN failed\n");
        return 2;
    }
    std::signal(SIGINT, on_sigint);
    std::signal(SIGTERM, on_sigint);
    std::printf("plan %lld sent as '%s': %d waypoints, %.3f s\n",
                static_cast<long long>(plan->plan_id), l.sender().c_str(), plan->num_points,
                v.duration);
    std::fflush(stdout);

    const int64_t timeout_us = int64_t(c.timeout_s * 1e6);
    // The first heartbeat is due one period after the plan: a rejection
    // (answered in milliseconds) ends the send before any heartbeat goes out,
    // and an accepted plan has its first one well inside the server's 200 ms.
    int64_t now = tars_mono_us(), last_status = now, next_hb = now + kHeartbeatUs, last_print = 0;
    int8_t printed_state = -1;
    bool accepted = false, any_status = false;
    const int64_t sent_us = now;
    for (;;) {
        if (g_interrupted) {
            stop_burst(l, 3);
            std::printf("plan %lld: interrupted, STOP sent\n",
                        static_cast<long long>(plan->plan_id));
            return 130;
        }
        now = tars_mono_us();
        // Heartbeats keep an accepted plan alive; while the server has said
        // nothing for a second (a key it does not know, no server), they
        // would only fill its log.
        if (now >= next_hb && !any_status && now - sent_us >= kSilentUs)
            next_hb = now + kHeartbeatUs;
        else if (now >= next_hb) {
            l.send_command(TARS_COMMAND_T_HEARTBEAT, plan->plan_id);
            next_hb += kHeartbeatUs;
            if (next_hb < now) // we were stopped or starved: no burst of old beats
                next_hb = now + kHeartbeatUs;
        }
        pump_until(l.lcm(), next_hb);
        now = tars_mono_us();
        for (const Status &st : statuses_of(l, hash)) {
            last_status = now;
            any_status = true;
            accepted = accepted || st.state == TARS_PLAN_STATUS_T_ACCEPTED ||
                       st.state == TARS_PLAN_STATUS_T_EXECUTING;
            bool final = plan_state_final(st.state);
            if (final || st.state != printed_state || now - last_print >= 1000000) {
                print_status(st);
                printed_state = st.state;
                last_print = now;
            }
            if (final)
                return st.state == TARS_PLAN_STATUS_T_COMPLETED ? 0 : 1;
        }
        if (now - last_status > timeout_us) {
            if (accepted)
                stop_burst(l, 3); // the server went quiet mid-plan: ask it to stop anyway
            if (any_status)
                std::fprintf(stderr,
                             "tars-plan: plan %lld: no status from tars-server for "
                             "%.1f s (it went quiet during the plan%s)\n",
                             static_cast<long long>(plan->plan_id), c.timeout_s,
                             accepted ? "; STOP sent" : "");
            else
                std::fprintf(stderr,
                             "tars-plan: plan %lld: no status from tars-server for "
                             "%.1f s. Likely cause: the server does not know key id %d of %s "
                             "(its log says UNKNOWN_KEY; give it that key file with --key); "
                             "else it runs without --key, or on another LCM URL than '%s'\n",
                             static_cast<long long>(plan->plan_id), c.timeout_s, l.key_id(),
                             c.key_file, c.url ? c.url : "(LCM default)");
            return 3;
        }
    }
}

} // namespace

int cmd_send(int argc, char **argv)
{
    Common c;
    c.sender = default_sender("tars-plan");
    const char *file = nullptr;
    bool reduced = false, bad = false;
    for (int i = 0; i < argc && !bad; ++i) {
        std::string a = argv[i];
        if (common_option(argc, argv, i, c, &bad))
            continue;
        if (a == "--reduced-speed") {
            reduced = true;
        } else if (a == "--help" || a == "-h") {
            std::printf("usage: tars-plan send --key KEYFILE [--lcm URL] [--sender NAME] "
                        "[--timeout S] [--reduced-speed] PLAN.yaml\n"
                        "  Validates PLAN.yaml locally, signs it, publishes it on TARS_PLAN,\n"
                        "  sends HEARTBEAT at 20 Hz while it runs and prints its status lines.\n"
                        "  The first waypoint must be the robot's current pose (tars-plan here).\n"
                        "  Ctrl-C sends STOP. Exit: 0 COMPLETED, 1 REJECTED/ABORTED/STOPPED,\n"
                        "  2 usage/file/key error, 3 no status for S s (default 5), 130 Ctrl-C.\n");
            return 0;
        } else if (!a.empty() && a[0] == '-') {
            std::fprintf(stderr, "tars-plan: send: unknown option '%s'\n", a.c_str());
            return 2;
        } else if (file) {
            std::fprintf(stderr, "tars-plan: send: one plan file only (got '%s')\n", a.c_str());
            return 2;
        } else {
            file = argv[i];
        }
    }
    if (bad)
        return 2;
    if (!file) {
        std::fprintf(stderr, "tars-plan: send: no plan file (see tars-plan send --help)\n");
        return 2;
    }
    std::string err;
    plan_t *plan = load_plan_file(file, &err);
    if (!plan) {
        std::fprintf(stderr, "tars-plan: %s\n", err.c_str());
        return 2;
    }
    struct PlanGuard {
        plan_t *p;
        ~PlanGuard()
        {
            plan_destroy(p);
        }
    } guard{plan};
    return send_plan(c, plan, reduced, file);
}

int send_plan(const PlanSendOptions &o, plan_t *plan)
{
    Common c;
    c.key_file = o.key_file.c_str();
    c.url = o.url.empty() ? nullptr : o.url.c_str();
    c.sender = o.sender.empty() ? default_sender("tars-plan") : o.sender;
    c.timeout_s = o.timeout_s;
    return send_plan(c, plan, o.reduced_speed, "plan");
}

int cmd_stop(int argc, char **argv)
{
    Common c;
    c.sender = default_sender("tars-plan-stop");
    c.timeout_s = 2.0;
    bool bad = false;
    int count = 3;
    for (int i = 0; i < argc && !bad; ++i) {
        std::string a = argv[i];
        if (common_option(argc, argv, i, c, &bad))
            continue;
        if (a == "--count" && i + 1 < argc) {
            if (tars_parse_int(argv[++i], 1, 100, &count) < 0) {
                std::fprintf(stderr, "tars-plan: --count %s: want 1..100\n", argv[i]);
                return 2;
            }
        } else if (a == "--help" || a == "-h") {
            std::printf("usage: tars-plan stop --key KEYFILE [--lcm URL] [--sender NAME] "
                        "[--count N] [--timeout S]\n"
                        "  Sends a signed STOP N times (default 3, each with a fresh counter:\n"
                        "  UDP may drop one) and prints the STOPPED status the server answers.\n"
                        "  Any authenticated sender's STOP is honoured. Exit: 0 stopped,\n"
                        "  3 no STOPPED status within S s (default 2), 2 usage/key error.\n");
            return 0;
        } else {
            std::fprintf(stderr, "tars-plan: stop: unknown argument '%s'\n", a.c_str());
            return 2;
        }
    }
    if (bad)
        return 2;
    PlanLink l;
    if (!open_link(c, l))
        return 2;
    stop_burst(l, count);
    int64_t end = tars_mono_us() + int64_t(c.timeout_s * 1e6);
    while (tars_mono_us() < end) {
        pump_until(l.lcm(), std::min(end, tars_mono_us() + 50000));
        for (const Status &st : statuses_of(l, nullptr)) {
            if (st.state == TARS_PLAN_STATUS_T_STOPPED) {
                print_status(st);
                return 0;
            }
        }
    }
    std::fprintf(stderr,
                 "tars-plan: stop: no STOPPED status from tars-server within %.1f s "
                 "(STOP sent %d times)\n",
                 c.timeout_s, count);
    return 3;
}

namespace
{
struct JointBox {
    bool got = false;
    double q[6]{};
    double gripper = 0;
};

void on_joints(const lcm_recv_buf_t *, const char *, const tars_joint_state_t *m, void *user)
{
    auto *b = static_cast<JointBox *>(user);
    if (m->num_joints != 6)
        return;
    b->got = true;
    b->gripper = m->gripper;
    std::memcpy(b->q, m->q, sizeof b->q);
}
} // namespace

int cmd_here(int argc, char **argv)
{
    const char *url = nullptr;
    double timeout_s = 2.0;
    for (int i = 0; i < argc; ++i) {
        std::string a = argv[i];
        if (a == "--lcm" && i + 1 < argc) {
            url = argv[++i];
        } else if (a == "--timeout" && i + 1 < argc) {
            if (tars_parse_double(argv[++i], 0.001, 3600, &timeout_s) < 0) {
                std::fprintf(stderr, "tars-plan: --timeout %s: want seconds, 0 < S <= 3600\n",
                             argv[i]);
                return 2;
            }
        } else if (a == "--help" || a == "-h") {
            std::printf("usage: tars-plan here [--lcm URL] [--timeout S]\n"
                        "  Prints the robot's current joint state (TARS_JOINT_STATE) as a plan\n"
                        "  waypoint line at t 0, to start a plan file where the arm is:\n"
                        "    - {q: [q1, q2, q3, q4, q5, q6], t: 0.0, gripper: G}\n"
                        "  Exit: 0, or 3 when no state arrived within S s (default 2).\n");
            return 0;
        } else {
            std::fprintf(stderr, "tars-plan: here: unknown argument '%s'\n", a.c_str());
            return 2;
        }
    }
    char route_err[512];
    if (tars_lcm_route_check(url, route_err, sizeof route_err) < 0) {
        std::fprintf(stderr, "tars-plan: %s\n", route_err);
        return 1;
    }
    lcm_t *lcm = lcm_create(url);
    if (!lcm) {
        std::fprintf(stderr, "tars-plan: LCM URL '%s': cannot create\n", url ? url : "(default)");
        return 2;
    }
    JointBox b;
    CheckedSub<tars_joint_state_t, tars_joint_state_t_decode, tars_joint_state_t_decode_cleanup>
        sub;
    sub.subscribe(lcm, "TARS_JOINT_STATE", on_joints, &b);
    int64_t end = tars_mono_us() + int64_t(timeout_s * 1e6);
    while (!b.got && tars_mono_us() < end)
        pump_until(lcm, std::min(end, tars_mono_us() + 50000));
    sub.unsubscribe();
    lcm_destroy(lcm);
    if (!b.got) {
        std::fprintf(stderr, "tars-plan: no TARS_JOINT_STATE within %.1f s\n", timeout_s);
        return 3;
    }
    std::printf("  - {q: [%.6f, %.6f, %.6f, %.6f, %.6f, %.6f], t: 0.0, gripper: %.3f}\n", b.q[0],
                b.q[1], b.q[2], b.q[3], b.q[4], b.q[5], std::fmin(1.0, std::fmax(0.0, b.gripper)));
    return 0;
}

} // namespace tars::plan
