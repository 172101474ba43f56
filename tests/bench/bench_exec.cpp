// bench_exec: latencies of the control path, measured where they matter —
// on the controller's side of the serial line. The controller is
// tars-puma-emu on a pty (at SCHED_FIFO 50 when we may: it stands for a
// controller with a CPU of its own) with its --log, the emulator's own
// record of every STATE, applied SETPOINT, refused command (NAK) and event
// (stop, enable) with its CLOCK_MONOTONIC time; a real tars-server --key
// drives it, over real multicast (tests/bench/run_bench.sh provides the
// network namespace). The figures come from that log after the run:
//
//   command_to_motion_ms  signed plan published -> the emulator applied its
//                         first SETPOINT (p50, p99 and max over 100 plans)
//   stop_latency_ms       signed STOP published -> the emulator's "stop"
//   setpoints_after_stop  SETPOINTs that reached the emulator (applied or
//                         refused) after any STOP and before the next ENABLE,
//                         over the whole run (the server's own stops too)
//   exec_plans_missing    plans that produced no setpoint (refused: a loaded
//                         machine's state older than its limit, ...)
//   robot_state_hz        TARS_JOINT_STATE messages per second seen by a client
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>
#include <vector>

#include <fcntl.h>
#include <lcm/lcm.h>
#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include "auth.h"
#include "tars_time.h"
#include "plan.h"
#include "proc_util.h"
#include "tars_command_t.h"
#include "tars_joint_state_t.h"
#include "tars_plan_t.h"
extern "C" {
#include "wire.h" // C header without its own extern "C" guard
}

#ifndef TARS_BIN_DIR
#error "TARS_BIN_DIR must be defined by the build"
#endif

namespace
{

[[noreturn]] void die(const char *what)
{
    std::fprintf(stderr, "bench_exec: %s\n", what);
    std::exit(1);
}

struct Client {
    lcm_t *lcm = nullptr;
    auth_key_t key{};
    auth_clock_t clock{};
    int64_t joint_states = 0;
    double q[6] = {0};
};

void on_joints(const lcm_recv_buf_t *, const char *, const tars_joint_state_t *m, void *u)
{
    auto *c = static_cast<Client *>(u);
    c->joint_states++;
    if (m->num_joints == 6)
        std::memcpy(c->q, m->q, sizeof c->q);
}

void command(Client &c, int8_t what)
{
    tars_command_t m{};
    m.sender = const_cast<char *>("bench");
    m.command = what;
    auth_stamp(&c.clock, &m.counter, &m.sign_utime);
    auth_sign_command(&c.key, "TARS_COMMAND", &m);
    tars_command_t_publish(c.lcm, "TARS_COMMAND", &m);
}

void send_plan(Client &c, const double from[6], double dq, int64_t id)
{
    plan_t *p = plan_create(6, 2);
    std::snprintf(p->robot, sizeof p->robot, "puma560");
    p->plan_id = id;
    p->t[0] = 0;
    p->t[1] = 1.0;
    for (int j = 0; j < 6; ++j)
        plan_q(p, 0)[j] = plan_q(p, 1)[j] = from[j];
    plan_q(p, 1)[0] += dq;
    double *rows[2];
    tars_plan_t m{};
    plan_to_msg(p, rows, &m);
    m.sender = const_cast<char *>("bench");
    auth_stamp(&c.clock, &m.counter, &m.sign_utime);
    auth_sign_plan(&c.key, "TARS_PLAN", &m);
    tars_plan_t_publish(c.lcm, "TARS_PLAN", &m);
    plan_destroy(p);
}

// Serves LCM (and the heartbeat) until `until` (monotonic µs).
void serve(Client &c, int64_t until, int64_t *next_hb)
{
    while (tars_mono_us() < until) {
        int64_t t = tars_mono_us();
        if (next_hb && t >= *next_hb) {
            command(c, TARS_COMMAND_T_HEARTBEAT);
            *next_hb = t + 50000;
        }
        pollfd p = {lcm_get_fileno(c.lcm), POLLIN, 0};
        int64_t wait = std::min<int64_t>(until, next_hb ? *next_hb : until) - tars_mono_us();
        if (poll(&p, 1, int(std::max<int64_t>(0, wait) / 1000) + 1) > 0)
            lcm_handle(c.lcm);
    }
}

// One line of the emulator's --log that matters here.
struct Rec {
    char kind; // 's' applied setpoint, 'n' refused setpoint, 'S' stop, 'E' enable
    int64_t t; // CLOCK_MONOTONIC µs, the emulator's
};

std::vector<Rec> read_log(const std::string &path)
{
    std::vector<Rec> out;
    FILE *f = std::fopen(path.c_str(), "r");
    if (!f)
        die("cannot read the emulator's log");
    char line[256];
    while (std::fgets(line, sizeof line, f)) {
        long long t;
        unsigned seq, type, status;
        char text[96];
        if (std::sscanf(line, "sp %lld", &t) == 1)
            out.push_back({'s', t});
        else if (std::sscanf(line, "nak %lld %u %x %u", &t, &seq, &type, &status) == 4 &&
                 type == WIRE_MSG_SETPOINT)
            out.push_back({'n', t});
        else if (std::sscanf(line, "ev %lld %95[^\n]", &t, text) == 2 && !std::strcmp(text, "stop"))
            out.push_back({'S', t});
        else if (std::sscanf(line, "ev %lld %95[^\n]", &t, text) == 2 &&
                 !std::strcmp(text, "enable"))
            out.push_back({'E', t});
    }
    std::fclose(f);
    return out;
}

double pct(std::vector<double> v, double p)
{
    if (v.empty())
        return NAN;
    std::sort(v.begin(), v.end());
    size_t i = size_t(std::ceil(p / 100.0 * double(v.size()))) - 1;
    return v[std::min(i, v.size() - 1)];
}

} // namespace

int main(int argc, char **argv)
{
    if (argc > 1) {
        std::printf("usage: bench_exec\n  Prints a JSON object: command_to_motion_ms_p50/p99/max, "
                    "stop_latency_ms_p50/p99/max, setpoints_after_stop, robot_state_hz, "
                    "exec_plans_missing.\n"
                    "  Needs loopback multicast (tests/bench/run_bench.sh provides it).\n");
        return 0;
    }
    const int iterations = 100; // p99 of 100 is the second largest, not the max
    char dir[] = "/tmp/tars-bench-exec-XXXXXX";
    if (!mkdtemp(dir))
        die("mkdtemp failed");
    std::string key_path = std::string(dir) + "/key";
    Client c;
    char err[256];
    if (tars_key_generate(1, &c.key) < 0 ||
        tars_key_save(key_path.c_str(), &c.key, false, err, sizeof err) < 0)
        die("cannot write a key");

    // The controller: tars-puma-emu with its log.
    std::string log_path = std::string(dir) + "/emu.log";
    test_proc_t emu;
    bool rt = std::system("chrt -f 50 true 2>/dev/null") == 0;
    char *eargv_rt[] = {const_cast<char *>("/usr/bin/chrt"),
                        const_cast<char *>("-f"),
                        const_cast<char *>("50"),
                        const_cast<char *>(TARS_BIN_DIR "/tars-puma-emu"),
                        const_cast<char *>("--log"),
                        const_cast<char *>(log_path.c_str()),
                        nullptr};
    char **eargv = rt ? eargv_rt : eargv_rt + 3;
    char line[256], pty[128];
    if (test_proc_start(&emu, eargv, nullptr, TEST_PROC_STDOUT) < 0 ||
        test_proc_wait_line(&emu, "pty ", 5000, line, sizeof line) < 0 ||
        std::sscanf(line, "pty %127s", pty) != 1)
        die("tars-puma-emu did not start");
    std::string spec = std::string("serial:") + pty;

    const char *url = "udpm://239.255.76.67:7741?ttl=0";
    c.lcm = lcm_create(url);
    if (!c.lcm)
        die("lcm_create failed (no multicast route? run via tests/bench/run_bench.sh)");
    tars_joint_state_t_subscribe(c.lcm, "TARS_JOINT_STATE", on_joints, &c);

    test_proc_t srv;
    char *sargv[] = {const_cast<char *>(TARS_BIN_DIR "/tars-server"),
                     const_cast<char *>("--robot"),
                     const_cast<char *>(spec.c_str()),
                     const_cast<char *>("--lcm"),
                     const_cast<char *>(url),
                     const_cast<char *>("--key"),
                     const_cast<char *>(key_path.c_str()),
                     nullptr};
    // The server's log goes to our stderr (not a pipe nobody drains).
    if (test_proc_start(&srv, sargv, nullptr, 0) < 0)
        die("cannot start tars-server");
    serve(c, tars_mono_us() + 1500000, nullptr);
    if (c.joint_states == 0)
        die("no TARS_JOINT_STATE from the server");

    std::vector<int64_t> t_plan, t_stop;
    int64_t states0 = c.joint_states, t_states0 = tars_mono_us();
    int64_t hb = tars_mono_us();
    for (int i = 0; i < iterations; ++i) {
        double from[6];
        std::memcpy(from, c.q, sizeof from);
        t_plan.push_back(tars_mono_us());
        send_plan(c, from, (i % 2) ? -0.2 : 0.2, 100 * (i + 1));
        serve(c, t_plan.back() + 300000, &hb); // in motion
        t_stop.push_back(tars_mono_us());
        command(c, TARS_COMMAND_T_STOP);
        serve(c, t_stop.back() + 400000, &hb); // stopped, at rest for the next plan
    }
    double hz = double(c.joint_states - states0) / ((tars_mono_us() - t_states0) / 1e6);
    test_proc_stop(&srv, 2000);
    serve(c, tars_mono_us() + 300000, nullptr); // what the server's exit STOP did
    test_proc_stop(&emu, 2000);                 // flushes its log

    std::vector<Rec> log = read_log(log_path);
    std::vector<double> motion_ms, stop_ms;
    int missing = 0;
    for (int i = 0; i < iterations; ++i) {
        int64_t end = i + 1 < iterations ? t_plan[i + 1] : INT64_MAX;
        int64_t sp = 0, st = 0;
        for (const Rec &r : log) {
            if (!sp && r.kind == 's' && r.t >= t_plan[i] && r.t < t_stop[i])
                sp = r.t;
            if (!st && r.kind == 'S' && r.t >= t_stop[i] && r.t < end)
                st = r.t;
        }
        if (sp)
            motion_ms.push_back((sp - t_plan[i]) / 1000.0);
        else
            missing++;
        if (st)
            stop_ms.push_back((st - t_stop[i]) / 1000.0);
    }
    if (stop_ms.size() < size_t(iterations) / 2)
        die("fewer than half the STOPs reached the emulator");
    // Over the whole run: any setpoint that reached the controller while a
    // STOP was latched (the server's own STOP on connect and on exit too).
    int after_stop = 0;
    bool latched = false;
    for (const Rec &r : log) {
        if (r.kind == 'S')
            latched = true;
        else if (r.kind == 'E')
            latched = false;
        else if (latched)
            after_stop++;
    }
    std::string rm = std::string("rm -rf '") + dir + "'";
    if (std::system(rm.c_str())) {
    }
    std::printf("{\"command_to_motion_ms_p50\": %.3f, \"command_to_motion_ms_p99\": %.3f, "
                "\"command_to_motion_ms_max\": %.3f, "
                "\"stop_latency_ms_p50\": %.3f, \"stop_latency_ms_p99\": %.3f, "
                "\"stop_latency_ms_max\": %.3f, "
                "\"setpoints_after_stop\": %d, \"robot_state_hz\": %.1f, "
                "\"exec_plans_missing\": %d}\n",
                pct(motion_ms, 50), pct(motion_ms, 99), pct(motion_ms, 100), pct(stop_ms, 50),
                pct(stop_ms, 99), pct(stop_ms, 100), after_stop, hz, missing);
    return 0;
}
