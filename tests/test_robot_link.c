/* Check suite of server/robot: the robot link against the PUMA controller
 * emulator (firmware_shims/puma_emu, started as a child on a fresh pty per
 * test), the link state machine under SIGSTOP/SIGCONT, bad device specs,
 * and robot_history interpolation and thread safety.
 *
 * The emulator child is stopped in every test's teardown, and it also dies
 * with the forked test process (PR_SET_PDEATHSIG in proc_util.c), so a
 * failing assertion leaves nothing running. */
#include <check.h>
#include <errno.h>
#include <math.h>
#include <poll.h>
#include <pthread.h>
#include <stdatomic.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "proc_util.h"
#include "tars_time.h"
#include "robot_history.h"
#include "robot_link.h"
#include "wire.h"
#include "check_main.h"

#ifndef TARS_PUMA_EMU
#error "TARS_PUMA_EMU (path of the built tars-puma-emu) must be defined by the build"
#endif

#define DEG (M_PI / 180.0)
static const double QN[6] = {0, 45 * DEG, -180 * DEG, 0, 45 * DEG, 0}; /* emulator default */

/* ------------------------------------------------------------ fixture */

static test_proc_t emu;
static char pty_path[128];
static robot_link_t *link_;

/* Starts the emulator with extra arguments and opens the link on its pty. */
static void start_emu(const char *const *args)
{
    char *argv[16] = {TARS_PUMA_EMU};
    int n = 1;
    char line[256];
    for (; args && *args && n < 15; args++)
        argv[n++] = (char *)*args;
    argv[n] = NULL;
    ck_assert_int_eq(test_proc_start(&emu, argv, NULL, TEST_PROC_STDOUT), 0);
    ck_assert_int_eq(test_proc_wait_line(&emu, "pty ", 5000, line, sizeof(line)), 0);
    ck_assert_int_eq(sscanf(line, "pty %127s", pty_path), 1);
    ck_assert_msg(strncmp(pty_path, "/dev/pts/", 9) == 0, "odd pty line '%s'", line);
}

static void open_link(void)
{
    char spec[160], err[256] = "";
    snprintf(spec, sizeof(spec), "serial:%s?baud=115200", pty_path);
    link_ = robot_link_create(spec, err, sizeof(err));
    ck_assert_msg(link_ != NULL, "robot_link_create: %s", err);
}

static void teardown(void)
{
    robot_link_destroy(link_);
    link_ = NULL;
    if (emu.pid > 0)
        test_proc_stop(&emu, 2000);
}

/* Collected states of one pump() call. */
typedef struct {
    robot_state_t s[4096];
    int n;
} states_t;

/* Runs the caller's poll loop for `ms`, collecting states (if `out`) and
 * ticking the state machine; stops early when `until_flags_set` bits are all
 * set in a state (0: never), returning true then. */
static bool pump(int ms, states_t *out, uint32_t until_flags_set)
{
    int64_t end = tars_mono_us() + (int64_t)ms * 1000;
    for (;;) {
        int64_t left = end - tars_mono_us();
        if (left <= 0)
            return false;
        struct pollfd p = {.fd = robot_link_fd(link_), .events = POLLIN};
        int n = poll(&p, 1, (int)(left / 1000) + 1);
        robot_state_t st[64];
        int got = 0;
        if (n > 0)
            ck_assert_int_eq(robot_link_on_readable(link_, st, 64, &got), 0);
        robot_link_tick(link_, tars_mono_us());
        for (int i = 0; i < got; i++) {
            if (out && out->n < 4096)
                out->s[out->n++] = st[i];
            if (until_flags_set && (st[i].flags & until_flags_set) == until_flags_set)
                return true;
        }
    }
}

static robot_state_t latest(void)
{
    static states_t buf;
    buf.n = 0;
    while (buf.n == 0)
        pump(30, &buf, 0);
    return buf.s[buf.n - 1];
}

/* Streams setpoint q at ~100 Hz for ms, collecting states. */
static void stream_setpoint(const double q[6], int ms, states_t *out)
{
    for (int t = 0; t < ms; t += 10) {
        ck_assert_int_eq(robot_link_send_setpoint(link_, q, 0.5), 0);
        pump(10, out, 0);
    }
}

/* Streams a ramp from the arm's current pose towards goal for ms, each
 * joint at `speed` x its velocity limit, like a planner would (the
 * controller refuses setpoints that jump further than a joint can go:
 * WIRE_STATUS_JUMP). Steps are capped at 20 ms worth of motion so a stalled
 * test process never sends a jump. Returns the last setpoint sent in q. */
static void stream_ramp(const double goal[6], double speed, int ms, states_t *out,
                        double q[6])
{
    static const double vmax[6] = {1.5, 1.5, 1.5, 3.0, 3.0, 3.0};
    robot_state_t s = latest();
    memcpy(q, s.q, sizeof(s.q));
    int64_t end = tars_mono_us() + (int64_t)ms * 1000, last = tars_mono_us();
    while (tars_mono_us() < end) {
        int64_t now = tars_mono_us();
        double dt = fmin((double)(now - last) * 1e-6, 0.02);
        last = now;
        for (int j = 0; j < 6; j++) {
            double step = speed * vmax[j] * dt;
            q[j] += fmax(-step, fmin(step, goal[j] - q[j]));
        }
        ck_assert_int_eq(robot_link_send_setpoint(link_, q, 0.5), 0);
        pump(10, out, 0);
    }
}

/* ------------------------------------------------------------ specs */

static void expect_err(const char *spec, const char *want)
{
    char err[256] = "";
    robot_link_t *l = robot_link_create(spec, err, sizeof(err));
    ck_assert_msg(l == NULL, "%s: opened", spec);
    ck_assert_str_eq(err, want);
}

START_TEST(bad_specs_name_device_and_operation)
{
    expect_err("serial:", "serial:: missing device path (want serial:PATH[?baud=N])");
    expect_err("serial:?baud=115200",
               "serial:?baud=115200: missing device path (want serial:PATH[?baud=N])");
    expect_err("serial:/dev/tars-no-such-tty",
               "serial:/dev/tars-no-such-tty: open: No such file or directory");
    expect_err("serial:/dev/null", "serial:/dev/null: not a tty: Inappropriate ioctl for device");
    expect_err("usb:1234:5678",
               "usb:1234:5678: unknown scheme 'usb' (want serial:PATH[?baud=N])");
    expect_err("/dev/ttyUSB0", "/dev/ttyUSB0: missing scheme (want serial:PATH[?baud=N])");
    expect_err("serial:/dev/null?baud=12345",
               "serial:/dev/null?baud=12345: baud=12345: not a supported rate "
               "(9600..4000000, standard rates)");
    expect_err("serial:/dev/null?parity=odd",
               "serial:/dev/null?parity=odd: unknown option 'parity' (want baud=N)");
}
END_TEST

/* ------------------------------------------------------------ emulator */

START_TEST(states_arrive_at_the_configured_rate)
{
    static states_t got;
    start_emu((const char *[]){"--rate", "200", NULL});
    open_link();
    ck_assert_int_eq(robot_link_state(link_), ROBOT_LINK_CONNECTING);
    /* 100 states, however long a loaded machine takes to deliver them (the
     * rate is bench material); the exact check is on what the controller
     * claims: its timestamps are 5 ms apart. */
    pump(1000, &got, 0);
    for (int i = 0; i < 100 && got.n < 100; i++)
        pump(100, &got, 0);
    ck_assert_int_ge(got.n, 100);
    int64_t d[4096];
    int nd = 0;
    for (int i = 1; i < got.n; i++) {
        ck_assert_int_gt(got.s[i].seq, got.s[i - 1].seq);
        ck_assert_int_ge(got.s[i].host_us, got.s[i - 1].host_us);
        d[nd++] = got.s[i].controller_us - got.s[i - 1].controller_us;
    }
    int small = 0;
    for (int i = 0; i < nd; i++)
        small += d[i] >= 4000 && d[i] <= 6000;
    ck_assert_msg(small * 2 > nd, "only %d of %d state spacings near 5 ms", small, nd);
    ck_assert_int_eq(robot_link_state(link_), ROBOT_LINK_OK);

    robot_state_t s = got.s[got.n - 1];
    for (int j = 0; j < 6; j++)
        ck_assert_double_eq_tol(s.q[j], QN[j], 2e-6);
    ck_assert_uint_eq(s.flags & WIRE_FLAG_ENABLED, WIRE_FLAG_ENABLED);
    ck_assert_uint_eq(s.flags & WIRE_FLAG_MOVING, 0);

    robot_link_stats_t st;
    robot_link_stats(link_, &st);
    ck_assert_uint_eq(st.firmware, 0x0100); /* our HELLO got its VERSION */
    ck_assert_uint_eq(st.state_rate_hz, 200);
    ck_assert_uint_eq(st.crc_errors, 0);
    ck_assert_uint_eq(st.states, (uint64_t)got.n);
}
END_TEST

START_TEST(setpoints_converge_within_vel_and_acc_limits)
{
    static states_t got;
    start_emu(NULL);
    open_link();
    double q[6];
    memcpy(q, QN, sizeof(q));
    q[0] += 0.8;  /* joint 1: vmax 1.5 rad/s, amax 3 rad/s^2 */
    q[1] -= 0.3;
    q[5] -= 1.0;  /* joint 6: vmax 3 rad/s, amax 6 rad/s^2 */
    /* setpoints run ahead at 1.3 x vmax: the servo must cap them */
    double sent[6];
    stream_ramp(q, 1.3, 2500, &got, sent);
    ck_assert_int_gt(got.n, 50);
    robot_state_t s = got.s[got.n - 1];
    for (int j = 0; j < 6; j++)
        ck_assert_msg(fabs(s.q[j] - q[j]) < 1e-3, "joint %d at %f, setpoint %f", j + 1, s.q[j],
                      q[j]);
    ck_assert_uint_eq(s.flags & WIRE_FLAG_MOVING, 0);
    /* The controller reports having applied one of our recent setpoints. */
    ck_assert_int_le((uint16_t)(robot_link_next_seq(link_) - s.setpoint_seq), 3);

    double vpk[6] = {0}, apk[6] = {0};
    for (int i = 1; i < got.n; i++) {
        double dt = (got.s[i].controller_us - got.s[i - 1].controller_us) * 1e-6;
        for (int j = 0; j < 6; j++) {
            vpk[j] = fmax(vpk[j], fabs(got.s[i].qd[j]));
            if (dt > 0.002)
                apk[j] = fmax(apk[j], fabs(got.s[i].qd[j] - got.s[i - 1].qd[j]) / dt);
        }
    }
    /* joint 1 must actually use its speed (0.8 rad is enough to reach 1.2) */
    ck_assert_double_gt(vpk[0], 1.0);
    ck_assert_double_le(vpk[0], 1.5 * 1.02);
    ck_assert_double_le(vpk[5], 3.0 * 1.02);
    /* 1 mrad/s quantisation over 5 ms, and on a loaded machine the state's
     * stamp and the servo step it reports can be a tick apart: 20 %. An
     * uncapped servo would show the setpoint ramp's jumps, many times more. */
    ck_assert_double_le(apk[0], 3.0 * 1.2);
    ck_assert_double_le(apk[5], 6.0 * 1.2);
    ck_assert_double_lt(vpk[2], 1e-3); /* untouched joint stays put */
}
END_TEST

START_TEST(watchdog_holds_when_setpoints_stop)
{
    start_emu(NULL);
    open_link();
    double q[6];
    memcpy(q, QN, sizeof(q));
    q[0] += 0.2; /* as far as one setpoint may reach from rest (WIRE_STATUS_JUMP) */
    latest();    /* link OK: setpoints are refused before */
    ck_assert_int_eq(robot_link_send_setpoint(link_, q, 0.0), 0);
    /* one setpoint, then silence: the arm must halt well short of it */
    ck_assert_msg(pump(3000, NULL, WIRE_FLAG_HOLD), "no HOLD after setpoints stopped");
    robot_state_t s;
    do
        s = latest();
    while (s.flags & WIRE_FLAG_MOVING);
    ck_assert_uint_eq(s.flags & WIRE_FLAG_HOLD, WIRE_FLAG_HOLD);
    ck_assert_double_lt(fabs(s.q[0] - QN[0]), 0.1);
    ck_assert_double_gt(fabs(s.q[0] - QN[0]), 1e-4); /* it did start moving */
    /* stays held: nothing creeps on towards the stale target */
    pump(300, NULL, 0);
    robot_state_t later = latest();
    ck_assert_double_eq_tol(later.q[0], s.q[0], 1e-5);
    /* a fresh setpoint stream clears HOLD */
    stream_setpoint(later.q, 100, NULL);
    ck_assert_uint_eq(latest().flags & WIRE_FLAG_HOLD, 0);
}
END_TEST

START_TEST(stop_latches_until_enable)
{
    start_emu(NULL);
    open_link();
    double q[6];
    memcpy(q, QN, sizeof(q));
    q[3] += 1.0;
    double sent[6];
    stream_ramp(q, 1.0, 200, NULL, sent);
    ck_assert_int_eq(robot_link_send_stop(link_), 0);
    ck_assert(pump(2000, NULL, WIRE_FLAG_HOLD));
    robot_state_t s;
    do
        s = latest();
    while (s.flags & WIRE_FLAG_MOVING);
    stream_setpoint(sent, 300, NULL); /* refused while latched */
    robot_state_t after = latest();
    ck_assert_double_eq_tol(after.q[3], s.q[3], 1e-5);
    ck_assert_double_gt(fabs(after.q[3] - q[3]), 0.1);
    robot_link_stats_t st;
    robot_link_stats(link_, &st);
    ck_assert_uint_ge(st.acks, 1);
    ck_assert_uint_ge(st.naks, 1);
    ck_assert_uint_eq(st.last_nak_status, WIRE_STATUS_STOPPED);
    /* ENABLE re-arms; only new setpoints move the arm again */
    ck_assert_int_eq(robot_link_send_enable(link_, true), 0);
    pump(100, NULL, 0);
    ck_assert_double_eq_tol(latest().q[3], s.q[3], 1e-5);
    stream_ramp(q, 1.0, 1500, NULL, sent);
    stream_setpoint(q, 300, NULL);
    ck_assert_double_eq_tol(latest().q[3], q[3], 1e-3);
}
END_TEST

START_TEST(disabled_controller_refuses_setpoints)
{
    start_emu((const char *[]){"--disabled", NULL});
    open_link();
    ck_assert_uint_eq(latest().flags & WIRE_FLAG_ENABLED, 0);
    double q[6];
    memcpy(q, QN, sizeof(q));
    q[0] += 0.5;
    stream_setpoint(q, 300, NULL);
    ck_assert_double_eq_tol(latest().q[0], QN[0], 1e-6);
    robot_link_stats_t st;
    robot_link_stats(link_, &st);
    ck_assert_uint_eq(st.last_nak_status, WIRE_STATUS_NOT_ENABLED);
    ck_assert_int_eq(robot_link_send_enable(link_, true), 0);
    ck_assert(pump(1000, NULL, WIRE_FLAG_ENABLED));
    /* out-of-limit setpoints are refused too (joint 2 beyond 225 deg) */
    q[1] = 230 * DEG;
    stream_setpoint(q, 200, NULL);
    robot_link_stats(link_, &st);
    ck_assert_uint_eq(st.last_nak_status, WIRE_STATUS_LIMIT);
    ck_assert_double_eq_tol(latest().q[1], QN[1], 1e-6);
}
END_TEST

START_TEST(link_faults_on_sigstop_and_recovers)
{
    start_emu(NULL);
    open_link();
    pump(300, NULL, 0);
    ck_assert_int_eq(robot_link_state(link_), ROBOT_LINK_OK);
    /* 200 Hz is faster than the floor: 3 x 10 ms */
    ck_assert_int_eq(robot_link_timeout_us(link_), 50000); /* max(3 x 5 ms, 50 ms floor) */
    ck_assert_int_eq(kill(emu.pid, SIGSTOP), 0);
    int64_t end = tars_mono_us() + 3000000;
    while (robot_link_state(link_) != ROBOT_LINK_FAULT && tars_mono_us() < end)
        pump(10, NULL, 0);
    ck_assert_int_eq(robot_link_state(link_), ROBOT_LINK_FAULT);
    pump(100, NULL, 0);
    ck_assert_int_eq(robot_link_state(link_), ROBOT_LINK_FAULT); /* stays faulted */
    ck_assert_int_eq(kill(emu.pid, SIGCONT), 0);
    end = tars_mono_us() + 3000000;
    while (robot_link_state(link_) != ROBOT_LINK_OK && tars_mono_us() < end)
        pump(10, NULL, 0);
    ck_assert_int_eq(robot_link_state(link_), ROBOT_LINK_OK);
}
END_TEST

START_TEST(emulator_survives_host_reopen_and_link_symlink)
{
    char path[64];
    struct stat stbuf;
    snprintf(path, sizeof(path), "/tmp/tars-test-puma-%d", (int)getpid());
    start_emu((const char *[]){"--link", path, NULL});
    ck_assert_int_eq(lstat(path, &stbuf), 0);
    ck_assert(S_ISLNK(stbuf.st_mode));
    snprintf(pty_path, sizeof(pty_path), "%s", path); /* open through the symlink */
    for (int round = 0; round < 3; round++) {
        open_link();
        robot_state_t s = latest();
        ck_assert_int_eq(robot_link_state(link_), ROBOT_LINK_OK);
        ck_assert_double_eq_tol(s.q[1], QN[1], 1e-5);
        robot_link_destroy(link_);
        link_ = NULL;
        usleep(50000);
    }
    ck_assert_int_eq(test_proc_stop(&emu, 2000), 0); /* clean exit on SIGTERM */
    ck_assert_int_eq(lstat(path, &stbuf), -1);      /* symlink removed */
}
END_TEST

START_TEST(controller_gone_reports_eio)
{
    start_emu(NULL);
    open_link();
    latest();
    ck_assert_int_eq(test_proc_stop(&emu, 2000), 0);
    /* The pty master closed: the slave reports hangup, which is what an
     * unplugged USB adapter looks like too. The caller must see an error,
     * not an endless stream of empty reads. */
    int rc = 0;
    for (int i = 0; i < 100 && rc == 0; i++) {
        struct pollfd p = {.fd = robot_link_fd(link_), .events = POLLIN};
        robot_state_t st[8];
        int n;
        poll(&p, 1, 20);
        rc = robot_link_on_readable(link_, st, 8, &n);
    }
    ck_assert_int_eq(rc, -EIO);
    robot_link_tick(link_, tars_mono_us() + 1000000);
    ck_assert_int_eq(robot_link_state(link_), ROBOT_LINK_FAULT);
}
END_TEST

START_TEST(demo_motion_moves_within_limits)
{
    static states_t got;
    start_emu((const char *[]){"--motion", "demo", NULL});
    open_link();
    pump(1500, &got, 0);
    ck_assert_int_gt(got.n, 50);
    double span[6] = {0};
    static const double lo[6] = {-160, -45, -225, -110, -100, -266};
    static const double hi[6] = {160, 225, 45, 170, 100, 266};
    for (int i = 0; i < got.n; i++)
        for (int j = 0; j < 6; j++) {
            ck_assert_double_ge(got.s[i].q[j], lo[j] * DEG);
            ck_assert_double_le(got.s[i].q[j], hi[j] * DEG);
            span[j] = fmax(span[j], fabs(got.s[i].q[j] - got.s[0].q[j]));
        }
    ck_assert_double_gt(span[0], 0.05); /* visibly moving: ~3 deg in 1.5 s at least */
    ck_assert_double_gt(span[4], 0.05);
    ck_assert_double_lt(span[3], 1e-6); /* joint 4 is not part of the demo */
}
END_TEST

START_TEST(emulator_help_and_bad_arguments)
{
    char *help[] = {TARS_PUMA_EMU, "--help", NULL};
    char line[256];
    ck_assert_int_eq(test_proc_start(&emu, help, NULL, TEST_PROC_STDOUT), 0);
    ck_assert_int_eq(test_proc_wait_line(&emu, "usage:", 5000, line, sizeof(line)), 0);
    ck_assert_int_eq(test_proc_wait(&emu, 5000), 0);
    char *bad[] = {TARS_PUMA_EMU, "--start", "0,0,90,0,0,0", NULL};
    ck_assert_int_eq(test_proc_start(&emu, bad, NULL, TEST_PROC_STDOUT | TEST_PROC_MERGE_STDERR),
                     0);
    ck_assert_int_eq(test_proc_wait_line(&emu, "tars-puma-emu: --start", 5000, line,
                                         sizeof(line)), 0);
    ck_assert_ptr_nonnull(strstr(line, "joint limits"));
    ck_assert_int_eq(test_proc_wait(&emu, 5000), 2);
}
END_TEST

/* ------------------------------------------------------------ history */

static robot_state_t hs(int64_t t, double q)
{
    robot_state_t s = {.host_us = t, .gripper = q / 10, .seq = (uint32_t)t};
    for (int j = 0; j < 6; j++)
        s.q[j] = q * (j + 1);
    return s;
}

static int push_hs(robot_history_t *h, int64_t t, double q)
{
    robot_state_t s = hs(t, q);
    return robot_history_push(h, &s);
}

START_TEST(history_interpolates_between_bracketing_states)
{
    robot_history_t *h = robot_history_create(4);
    robot_state_t out;
    ck_assert_ptr_nonnull(h);
    ck_assert_int_eq(robot_history_sample(h, 0, &out), -EAGAIN);
    ck_assert_int_eq(push_hs(h, 1000, 0.0), 0);
    ck_assert_int_eq(push_hs(h, 2000, 1.0), 0);
    ck_assert_int_eq(push_hs(h, 4000, 3.0), 0);

    ck_assert_int_eq(robot_history_sample(h, 1250, &out), 0);
    ck_assert_double_eq_tol(out.q[0], 0.25, 1e-12);
    ck_assert_double_eq_tol(out.q[5], 1.5, 1e-12);
    ck_assert_double_eq_tol(out.gripper, 0.025, 1e-12);
    ck_assert_int_eq(out.host_us, 1250);
    ck_assert_uint_eq(out.seq, 1000); /* discrete fields from the nearer state */
    ck_assert_int_eq(robot_history_sample(h, 3500, &out), 0);
    ck_assert_double_eq_tol(out.q[0], 2.5, 1e-12);
    ck_assert_uint_eq(out.seq, 4000);
    ck_assert_int_eq(robot_history_sample(h, 2000, &out), 0);
    ck_assert_double_eq_tol(out.q[0], 1.0, 1e-12);

    /* nearest at the ends, with the real timestamp so staleness shows */
    ck_assert_int_eq(robot_history_sample(h, 10, &out), 0);
    ck_assert_double_eq(out.q[0], 0.0);
    ck_assert_int_eq(out.host_us, 1000);
    ck_assert_int_eq(robot_history_sample(h, 9000, &out), 0);
    ck_assert_double_eq(out.q[0], 3.0);
    ck_assert_int_eq(out.host_us, 4000);

    /* out of order is refused; the ring drops its oldest when full */
    ck_assert_int_eq(push_hs(h, 3000, 9.0), -EINVAL);
    ck_assert_int_eq(push_hs(h, 5000, 4.0), 0);
    ck_assert_int_eq(push_hs(h, 6000, 5.0), 0);
    ck_assert_int_eq(robot_history_count(h), 4);
    ck_assert_int_eq(robot_history_sample(h, 0, &out), 0);
    ck_assert_int_eq(out.host_us, 2000);
    ck_assert_int_eq(robot_history_sample(h, 5500, &out), 0);
    ck_assert_double_eq_tol(out.q[0], 4.5, 1e-12);
    robot_history_destroy(h);
    robot_history_destroy(NULL);
    ck_assert_ptr_null(robot_history_create(0));
}
END_TEST

typedef struct {
    robot_history_t *h;
    atomic_int done;
} writer_arg_t;

static void *writer(void *p)
{
    writer_arg_t *w = p;
    for (int64_t t = 1; t <= 200000; t++)
        push_hs(w->h, t * 10, (double)t);
    w->done = 1;
    return NULL;
}

START_TEST(history_concurrent_reads_are_never_torn)
{
    /* The capture thread samples while the robot thread pushes. Every
     * stored state has q[j] = t * (j+1), so any interpolation of two whole
     * states keeps q[5] == 6 * q[0]; a torn read breaks that. */
    writer_arg_t w = {.h = robot_history_create(64)};
    pthread_t th;
    ck_assert_int_eq(pthread_create(&th, NULL, writer, &w), 0);
    long samples = 0;
    while (!w.done) {
        robot_state_t out;
        if (robot_history_sample(w.h, (int64_t)(samples % 2000000), &out) == 0) {
            ck_assert_double_eq_tol(out.q[5], 6.0 * out.q[0], 1e-6 * (1 + fabs(out.q[5])));
            ck_assert_double_eq_tol(out.q[2], 3.0 * out.q[0], 1e-6 * (1 + fabs(out.q[2])));
        }
        samples++;
    }
    pthread_join(th, NULL);
    ck_assert_int_eq(robot_history_count(w.h), 64);
    robot_history_destroy(w.h);
    ck_assert_int_gt(samples, 0);
}
END_TEST

static Suite *robot_suite(void)
{
    Suite *s = suite_create("robot_link");
    TCase *c = tcase_create("spec");
    tcase_add_test(c, bad_specs_name_device_and_operation);
    suite_add_tcase(s, c);

    c = tcase_create("emulator");
    tcase_add_checked_fixture(c, NULL, teardown);
    tcase_set_timeout(c, 30);
    tcase_add_test(c, states_arrive_at_the_configured_rate);
    tcase_add_test(c, setpoints_converge_within_vel_and_acc_limits);
    tcase_add_test(c, watchdog_holds_when_setpoints_stop);
    tcase_add_test(c, stop_latches_until_enable);
    tcase_add_test(c, disabled_controller_refuses_setpoints);
    tcase_add_test(c, link_faults_on_sigstop_and_recovers);
    tcase_add_test(c, emulator_survives_host_reopen_and_link_symlink);
    tcase_add_test(c, controller_gone_reports_eio);
    tcase_add_test(c, demo_motion_moves_within_limits);
    tcase_add_test(c, emulator_help_and_bad_arguments);
    suite_add_tcase(s, c);

    c = tcase_create("history");
    tcase_set_timeout(c, 30);
    tcase_add_test(c, history_interpolates_between_bracketing_states);
    tcase_add_test(c, history_concurrent_reads_are_never_torn);
    suite_add_tcase(s, c);
    return s;
}

int main(void)
{
    return tars_check_run(robot_suite());
}
