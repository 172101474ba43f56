// bench_exec: latencies of the control path, measured where they matter —
// on the controller's side of the serial line. The bench IS the controller:
// it opens a pty, speaks the wire protocol (STATE at 200 Hz, tracks
// SETPOINTs perfectly, latches STOP until ENABLE) and runs a real
// tars-server --key on the other end, over real multicast (run it from
// tests/bench/run_bench.sh, which provides the network namespace).
//
//   command_to_motion_ms  signed plan published -> first SETPOINT on the wire
//   stop_latency_ms       signed STOP published -> STOP frame on the wire
//                         (and no SETPOINT after it: setpoints_after_stop)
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

// The emulated controller on the pty master.
struct Controller {
    int fd = -1;
    wire_decoder_t dec{};
    uint8_t buf[WIRE_MAX_BODY];
    uint16_t seq = 0, setpoint_seq = 0;
    double q[6] = {0, 0.785398, -3.141593, 0, 0.785398, 0};
    bool latched = false;
    int64_t next_state_us = 0, t0 = 0;
    // Events seen since the last reset by the bench.
    int64_t first_setpoint_us = 0, stop_us = 0;
    int setpoints_after_stop = 0;

    void send(wire_msg_t &m)
    {
        uint8_t frame[WIRE_MAX_FRAME];
        size_t n;
        m.seq = seq++;
        if (wire_encode(&m, frame, sizeof frame, &n) == 0 && write(fd, frame, n) < 0) {
            // host not reading yet: drop, like a UART
        }
    }
    void state()
    {
        wire_msg_t m{};
        m.type = WIRE_MSG_STATE;
        m.u.state.controller_us = uint32_t(tars_mono_us() - t0);
        m.u.state.setpoint_seq = setpoint_seq;
        m.u.state.flags = WIRE_FLAG_ENABLED | (latched ? WIRE_FLAG_HOLD : 0);
        for (int j = 0; j < 6; ++j)
            m.u.state.q_urad[j] = wire_rad_to_urad(q[j]);
        m.u.state.gripper = 0;
        send(m);
    }
    void on_msg(const wire_msg_t &m, int64_t t)
    {
        if (m.type == WIRE_MSG_SETPOINT) {
            if (stop_us)
                ++setpoints_after_stop;
            if (latched)
                return; // a real controller NAKs; the count above is what matters
            if (!first_setpoint_us)
                first_setpoint_us = t;
            for (int j = 0; j < 6; ++j)
                q[j] = wire_urad_to_rad(m.u.setpoint.q_urad[j]);
            setpoint_seq = m.seq;
        } else if (m.type == WIRE_MSG_STOP) {
            latched = true;
            if (!stop_us)
                stop_us = t;
        } else if (m.type == WIRE_MSG_ENABLE) {
            latched = false;
        } else if (m.type == WIRE_MSG_HELLO) {
            wire_msg_t v{};
            v.type = WIRE_MSG_VERSION;
            v.u.version.firmware = 0x0100;
            v.u.version.num_joints = 6;
            v.u.version.state_rate_hz = 200;
            std::snprintf(v.u.version.model, sizeof v.u.version.model, "PUMA560");
            send(v);
        }
    }
    void readable()
    {
        uint8_t in[512];
        ssize_t n = read(fd, in, sizeof in);
        int64_t t = tars_mono_us();
        size_t off = 0, used;
        wire_msg_t m;
        while (n > 0 && off < size_t(n)) {
            if (wire_decoder_feed(&dec, in + off, size_t(n) - off, &used, &m) == 1)
                on_msg(m, t);
            off += used;
        }
    }
};

struct Client {
    lcm_t *lcm = nullptr;
    auth_key_t key{};
    auth_clock_t clock{};
    int64_t joint_states = 0;
};

void on_joints(const lcm_recv_buf_t *, const char *, const tars_joint_state_t *, void *u)
{
    static_cast<Client *>(u)->joint_states++;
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

// Serves the controller and LCM until `until` (monotonic µs) or `done()`.
template <class F> void serve(Controller &ctl, Client &c, int64_t until, F done, int64_t *next_hb)
{
    while (tars_mono_us() < until && !done()) {
        int64_t t = tars_mono_us();
        if (t >= ctl.next_state_us) {
            ctl.state();
            ctl.next_state_us += 5000;
            if (ctl.next_state_us < t)
                ctl.next_state_us = t + 5000;
        }
        if (next_hb && t >= *next_hb) {
            command(c, TARS_COMMAND_T_HEARTBEAT);
            *next_hb = t + 50000;
        }
        pollfd p[2] = {{ctl.fd, POLLIN, 0}, {lcm_get_fileno(c.lcm), POLLIN, 0}};
        int64_t wait = std::max<int64_t>(0, std::min(ctl.next_state_us, until) - tars_mono_us());
        if (poll(p, 2, int(wait / 1000)) > 0) {
            if (p[0].revents & POLLIN)
                ctl.readable();
            if (p[1].revents & POLLIN)
                lcm_handle(c.lcm);
        }
    }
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
        std::printf("usage: bench_exec\n  Prints a JSON object: command_to_motion_ms_p50/p99, "
                    "stop_latency_ms_p50/p99, setpoints_after_stop, robot_state_hz.\n"
                    "  Needs loopback multicast (tests/bench/run_bench.sh provides it).\n");
        return 0;
    }
    const int iterations = 40;
    char dir[] = "/tmp/tars-bench-exec-XXXXXX";
    if (!mkdtemp(dir))
        die("mkdtemp failed");
    std::string key_path = std::string(dir) + "/key";
    Client c;
    char err[256];
    if (tars_key_generate(1, &c.key) < 0 ||
        tars_key_save(key_path.c_str(), &c.key, false, err, sizeof err) < 0)
        die("cannot write a key");

    Controller ctl;
    ctl.fd = posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK);
    if (ctl.fd < 0 || grantpt(ctl.fd) < 0 || unlockpt(ctl.fd) < 0)
        die("posix_openpt failed");
    std::string spec = std::string("serial:") + ptsname(ctl.fd);
    wire_decoder_init(&ctl.dec, ctl.buf, sizeof ctl.buf);
    ctl.t0 = ctl.next_state_us = tars_mono_us();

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
    serve(
        ctl, c, tars_mono_us() + 1500000, [] { return false; }, nullptr);

    std::vector<double> motion_ms, stop_ms;
    int after_stop = 0, retries = 0;
    int64_t states0 = c.joint_states, t_states0 = tars_mono_us();
    int64_t hb = tars_mono_us();
    for (int i = 0; i < iterations; ++i) {
        ctl.first_setpoint_us = ctl.stop_us = 0;
        ctl.setpoints_after_stop = 0;
        double from[6];
        std::memcpy(from, ctl.q, sizeof from);
        // A plan can be refused for a reason of the moment (the server's
        // latest state older than its limit on a loaded machine): try again
        // a few times, and count it, before calling the run broken.
        int64_t t_plan = 0;
        for (int attempt = 0; attempt < 3 && !ctl.first_setpoint_us; attempt++) {
            if (attempt)
                retries++;
            t_plan = tars_mono_us();
            send_plan(c, from, (i % 2) ? -0.2 : 0.2, 100 * (i + 1) + attempt);
            serve(
                ctl, c, t_plan + 2000000, [&] { return ctl.first_setpoint_us != 0; }, &hb);
        }
        if (!ctl.first_setpoint_us)
            die("no setpoint within 2 s of a plan, 3 times (see the tars-server log above)");
        motion_ms.push_back((ctl.first_setpoint_us - t_plan) / 1000.0);
        serve(
            ctl, c, tars_mono_us() + 150000, [] { return false; }, &hb); // in motion
        int64_t t_stop = tars_mono_us();
        command(c, TARS_COMMAND_T_STOP);
        serve(
            ctl, c, t_stop + 2000000, [&] { return ctl.stop_us != 0; }, &hb);
        if (!ctl.stop_us)
            die("no STOP on the wire within 2 s of the STOP command");
        stop_ms.push_back((ctl.stop_us - t_stop) / 1000.0);
        serve(
            ctl, c, tars_mono_us() + 100000, [] { return false; }, &hb);
        after_stop += ctl.setpoints_after_stop;
    }
    double hz = double(c.joint_states - states0) / ((tars_mono_us() - t_states0) / 1e6);
    test_proc_stop(&srv, 2000);
    std::string rm = std::string("rm -rf '") + dir + "'";
    if (std::system(rm.c_str())) {
    }
    std::printf("{\"command_to_motion_ms_p50\": %.3f, \"command_to_motion_ms_p99\": %.3f, "
                "\"stop_latency_ms_p50\": %.3f, \"stop_latency_ms_p99\": %.3f, "
                "\"setpoints_after_stop\": %d, \"robot_state_hz\": %.1f, "
                "\"exec_plan_retries\": %d}\n",
                pct(motion_ms, 50), pct(motion_ms, 99), pct(stop_ms, 50), pct(stop_ms, 99),
                after_stop, hz, retries);
    return 0;
}
