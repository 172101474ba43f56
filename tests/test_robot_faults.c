/* Check suite of the robot link under injected faults: the PUMA emulator
 * (firmware_shims/puma_emu) with line noise, dropped bytes, latency, a stuck
 * joint, a cut cable, the e-stop input, and a host killed with SIGKILL mid
 * motion. Ground truth comes from the emulator itself: its --log (every
 * applied setpoint with its wire values, the arm's angles at 50 Hz, events)
 * and its --control socket ("stats", "estop on", "cut on", ...).
 *
 * The emulator dies with the forked test process (PR_SET_PDEATHSIG), and
 * the teardown stops it, so a failing assertion leaves nothing running. */
#include <check.h>
#include <errno.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/prctl.h>
#include <sys/mman.h>
#include <sys/wait.h>
#include <unistd.h>

#include "proc_util.h"
#include "tars_time.h"
#include "puma_ctl.h"
#include "robot_link.h"
#include "wire.h"
#include "check_main.h"

#ifndef TARS_PUMA_EMU
#error "TARS_PUMA_EMU (path of the built tars-puma-emu) must be defined by the build"
#endif

#define DEG (M_PI / 180.0)
static const double QN[6] = {0, 45 * DEG, -180 * DEG, 0, 45 * DEG, 0}; /* emulator default */
static const double VMAX[6] = {1.5, 1.5, 1.5, 3.0, 3.0, 3.0};

/* ------------------------------------------------------------ fixture */

static test_proc_t emu;
static char pty_path[128], ctl_path[108], log_path[128];
static robot_link_t *link_;
static int ctl_fd = -1;

/* Starts the emulator with --control and --log plus extra arguments. */
static void start_emu(const char *const *args)
{
    char *argv[24] = {TARS_PUMA_EMU, "--control", ctl_path, "--log", log_path};
    int n = 5;
    char line[256];
    snprintf(ctl_path, sizeof(ctl_path), "/tmp/tars-test-puma-ctl-%d", (int)getpid());
    snprintf(log_path, sizeof(log_path), "/tmp/tars-test-puma-log-%d", (int)getpid());
    for (; args && *args && n < 23; args++)
        argv[n++] = (char *)*args;
    argv[n] = NULL;
    ck_assert_int_eq(test_proc_start(&emu, argv, NULL, TEST_PROC_STDOUT), 0);
    ck_assert_int_eq(test_proc_wait_line(&emu, "pty ", 5000, line, sizeof(line)), 0);
    ck_assert_int_eq(sscanf(line, "pty %127s", pty_path), 1);
    ctl_fd = puma_ctl_connect(ctl_path);
}

static void open_link(void)
{
    char spec[160], err[256] = "";
    snprintf(spec, sizeof(spec), "serial:%s", pty_path);
    link_ = robot_link_create(spec, err, sizeof(err));
    ck_assert_msg(link_ != NULL, "robot_link_create: %s", err);
}

/* Stops the emulator (SIGTERM: it closes its log cleanly). */
static void stop_emu(void)
{
    if (emu.pid > 0)
        ck_assert_int_eq(test_proc_stop(&emu, 2000), 0);
}

static void teardown(void)
{
    robot_link_destroy(link_);
    link_ = NULL;
    if (ctl_fd >= 0)
        close(ctl_fd);
    ctl_fd = -1;
    if (emu.pid > 0)
        test_proc_stop(&emu, 2000);
    unlink(log_path);
}

static void ctl(const char *cmd, char *reply, size_t cap)
{
    puma_ctl(ctl_fd, cmd, reply, cap);
}

static long long emu_stat(const char *key)
{
    return puma_ctl_stat(ctl_fd, key);
}

/* ------------------------------------------------------------ host loop */

typedef struct {
    robot_state_t s[8192];
    int n;
} states_t;

/* Polls the link for ms, collecting states, ticking the state machine. */
static void pump(int ms, states_t *out)
{
    int64_t end = tars_mono_us() + (int64_t)ms * 1000;
    for (;;) {
        int64_t left = end - tars_mono_us();
        if (left <= 0)
            return;
        struct pollfd p = {.fd = robot_link_fd(link_), .events = POLLIN};
        int n = poll(&p, 1, (int)(left / 1000) + 1);
        robot_state_t st[64];
        int got = 0;
        if (n > 0)
            ck_assert_int_eq(robot_link_on_readable(link_, st, 64, &got), 0);
        robot_link_tick(link_, tars_mono_us());
        for (int i = 0; i < got && out; i++)
            if (out->n < 8192)
                out->s[out->n++] = st[i];
    }
}

static robot_state_t latest(void)
{
    static states_t buf;
    buf.n = 0;
    for (int i = 0; i < 200 && buf.n == 0; i++)
        pump(20, &buf);
    ck_assert_msg(buf.n > 0, "no STATE from the emulator");
    return buf.s[buf.n - 1];
}

/* Pumps until the link is in `state` or 3 s passed. */
static bool wait_link(int state)
{
    int64_t end = tars_mono_us() + 3000000;
    while (robot_link_state(link_) != state && tars_mono_us() < end)
        pump(5, NULL);
    return robot_link_state(link_) == state;
}

/* Pumps until a state has all `flags` set (or, with want_clear, all clear). */
static bool wait_flags(uint32_t flags, bool want_clear, int ms, robot_state_t *at)
{
    static states_t buf;
    int64_t end = tars_mono_us() + (int64_t)ms * 1000;
    while (tars_mono_us() < end) {
        buf.n = 0;
        pump(10, &buf);
        for (int i = 0; i < buf.n; i++)
            if (want_clear ? !(buf.s[i].flags & flags) : (buf.s[i].flags & flags) == flags) {
                if (at)
                    *at = buf.s[i];
                return true;
            }
    }
    return false;
}

/* Every setpoint the host sent, by seq, in wire units: what the emulator
 * applied must be one of these, bit for bit. */
typedef struct {
    bool valid[65536];
    int32_t q[65536][6];
    uint8_t g[65536];
    int n;
} sent_t;

static int send_sp(sent_t *sent, const double q[6], double grip)
{
    uint16_t seq = robot_link_next_seq(link_);
    int rc = robot_link_send_setpoint(link_, q, grip);
    if (rc == 0 && sent) {
        sent->valid[seq] = true;
        for (int j = 0; j < 6; j++)
            sent->q[seq][j] = wire_rad_to_urad(q[j]);
        sent->g[seq] = wire_gripper_to_u8(grip);
        sent->n++;
    }
    return rc;
}

/* Streams a ramp from the current pose towards goal at speed x vmax, every
 * ~period_ms, for ms (see test_robot_link.c: steps capped at 20 ms of
 * motion). Setpoints refused by the link (-ENOLINK) are skipped. The last
 * setpoint is left in q. Returns how many were sent. */
static int ramp(const double goal[6], double speed, int ms, int period_ms, sent_t *sent,
                states_t *out, double q[6])
{
    robot_state_t s = latest();
    int n = 0;
    memcpy(q, s.q, sizeof(s.q));
    int64_t end = tars_mono_us() + (int64_t)ms * 1000, last = tars_mono_us();
    while (tars_mono_us() < end) {
        int64_t now = tars_mono_us();
        double dt = fmin((double)(now - last) * 1e-6, 0.02);
        last = now;
        for (int j = 0; j < 6; j++) {
            double step = speed * VMAX[j] * dt;
            q[j] += fmax(-step, fmin(step, goal[j] - q[j]));
        }
        int rc = send_sp(sent, q, 0.5);
        ck_assert_msg(rc == 0 || rc == -ENOLINK, "send_setpoint: %s", strerror(-rc));
        n += rc == 0;
        pump(period_ms, out);
    }
    return n;
}

/* ------------------------------------------------------------ the log */

typedef struct {
    char kind[4];
    long long t;
    unsigned a, b, c;  /* sp: seq; st: flags, moving; nak: seq, type, status */
    int32_t q[6];
    unsigned g;
    char text[96];     /* ev */
} rec_t;

/* Reads the emulator's --log into recs; returns the count. */
static int read_log(rec_t *recs, int max)
{
    FILE *f = fopen(log_path, "r");
    char line[256];
    int n = 0;
    ck_assert_msg(f != NULL, "%s: %s", log_path, strerror(errno));
    while (n < max && fgets(line, sizeof(line), f)) {
        rec_t *r = &recs[n];
        memset(r, 0, sizeof(*r));
        int k = 0;
        if (strncmp(line, "sp ", 3) == 0)
            k = sscanf(line, "sp %lld %u %d %d %d %d %d %d %u", &r->t, &r->a, &r->q[0], &r->q[1],
                       &r->q[2], &r->q[3], &r->q[4], &r->q[5], &r->g) == 9;
        else if (strncmp(line, "st ", 3) == 0)
            k = sscanf(line, "st %lld %x %u %d %d %d %d %d %d", &r->t, &r->a, &r->b, &r->q[0],
                       &r->q[1], &r->q[2], &r->q[3], &r->q[4], &r->q[5]) == 9;
        else if (strncmp(line, "nak ", 4) == 0)
            k = sscanf(line, "nak %lld %u %x %u", &r->t, &r->a, &r->b, &r->c) == 4;
        else if (strncmp(line, "ev ", 3) == 0)
            k = sscanf(line, "ev %lld %95[^\n]", &r->t, r->text) == 2;
        else
            continue; /* comment, or the partial last line of a killed run */
        if (!k)
            continue;
        memcpy(r->kind, line, 3);
        r->kind[strcspn(r->kind, " ")] = '\0';
        n++;
    }
    fclose(f);
    return n;
}

static rec_t recs[200000];

/* Every applied setpoint in the log is one the host sent, unchanged.
 * Returns how many were applied. */
static int verify_applied(const sent_t *sent)
{
    int n = read_log(recs, 200000), applied = 0, bad = 0;
    for (int i = 0; i < n; i++) {
        if (strcmp(recs[i].kind, "sp") != 0)
            continue;
        applied++;
        unsigned seq = recs[i].a & 0xFFFF;
        bool same = sent->valid[seq] && recs[i].g == sent->g[seq];
        for (int j = 0; j < 6 && same; j++)
            same = recs[i].q[j] == sent->q[seq][j];
        if (!same && bad++ < 5)
            fprintf(stderr, "applied setpoint seq %u differs from what was sent\n", seq);
    }
    ck_assert_int_eq(bad, 0);
    return applied;
}

/* A gentle trajectory: joints 1 and 5 swing slowly around qn. */
static void wave(double t, double q[6])
{
    memcpy(q, QN, sizeof(QN));
    q[0] += 0.1 * sin(2 * M_PI * t / 3.0);
    q[4] += 0.1 * sin(2 * M_PI * t / 2.0);
}

/* Streams `count` setpoints of wave(), ~1 every period_ms. Returns sent. */
static int stream_wave(int count, int period_ms, sent_t *sent)
{
    double q[6];
    int64_t t0 = tars_mono_us();
    int ok = 0;
    for (int i = 0; i < count; i++) {
        wave((double)(tars_mono_us() - t0) * 1e-6, q);
        int rc = send_sp(sent, q, 0.25 + 0.5 * (i % 2));
        ck_assert_msg(rc == 0 || rc == -ENOLINK, "send_setpoint: %s", strerror(-rc));
        ok += rc == 0;
        pump(period_ms, NULL);
        /* A loaded test machine can stall either process past the 50 ms
         * FAULT timeout; the link then STOPs the arm on reconnect, and a
         * host that wants to go on must re-enable, as an executor would. */
        if (robot_link_take_events(link_) & ROBOT_LINK_EV_RECONNECT_STOP)
            ck_assert_int_eq(robot_link_send_enable(link_, true), 0);
    }
    return ok;
}

/* ------------------------------------------------------------ line noise */

START_TEST(ber_1e4_rejects_frames_and_applies_no_corrupted_setpoint)
{
    static sent_t sent;
    start_emu((const char *[]){"--ber", "1e-4", "--seed", "7", NULL});
    open_link();
    ck_assert(wait_link(ROBOT_LINK_OK));
    /* 4000 SETPOINTs of 33 bytes at BER 1e-4: ~2.6 % arrive corrupted. */
    int ok = stream_wave(4000, 1, &sent);
    ck_assert_int_ge(ok, 3900);
    pump(200, NULL);
    long long crc = emu_stat("rx_crc_errors"), flipped = emu_stat("rx_bits_flipped");
    long long applied_n = emu_stat("setpoints_applied");
    robot_link_stats_t st;
    robot_link_stats(link_, &st);
    fprintf(stderr, "BER 1e-4: sent %d, applied %lld, emulator CRC rejects %lld "
                    "(%lld bits flipped), host CRC rejects %llu of %llu states, jump NAKs %lld\n",
            ok, applied_n, crc, flipped, (unsigned long long)st.crc_errors,
            (unsigned long long)st.states, emu_stat("refused_jump"));
    ck_assert_int_gt(flipped, 0);
    ck_assert_int_gt(crc, 0);              /* corrupted setpoints were caught */
    ck_assert_uint_gt(st.crc_errors, 0);   /* and corrupted states, the other way */
    ck_assert_uint_gt(st.resyncs, 0);
    stop_emu();
    int applied = verify_applied(&sent);   /* zero corrupted setpoints acted on */
    ck_assert_int_eq(applied, applied_n);
    ck_assert_int_lt(applied, ok);         /* some were lost to the noise ... */
    ck_assert_int_gt(applied, ok * 9 / 10); /* ... but not most */
}
END_TEST

START_TEST(dropped_bytes_lose_frames_never_corrupt_them)
{
    static sent_t sent;
    start_emu((const char *[]){"--drop-bytes", "2e-3", "--seed", "3", NULL});
    open_link();
    ck_assert(wait_link(ROBOT_LINK_OK));
    int ok = stream_wave(1500, 1, &sent);
    pump(200, NULL);
    robot_link_stats_t st;
    robot_link_stats(link_, &st);
    ck_assert_int_gt(emu_stat("rx_bytes_dropped"), 0);
    ck_assert_int_gt(emu_stat("rx_resyncs"), 0);
    ck_assert_uint_gt(st.resyncs, 0);
    ck_assert_uint_gt(st.seq_gaps, 0); /* lost STATEs show as seq gaps */
    ck_assert_int_eq(robot_link_state(link_), ROBOT_LINK_OK);
    stop_emu();
    int applied = verify_applied(&sent);
    ck_assert_int_lt(applied, ok);
    ck_assert_int_gt(applied, ok * 9 / 10);
}
END_TEST

START_TEST(latency_delays_the_echo_both_ways)
{
    start_emu((const char *[]){"--latency-ms", "40", NULL});
    open_link();
    ck_assert(wait_link(ROBOT_LINK_OK));
    double q[6];
    memcpy(q, latest().q, sizeof(q));
    /* A setpoint needs 40 ms to arrive, its echo in STATE 40 ms to come
     * back: nothing can confirm it sooner than 80 ms after sending. */
    uint16_t seq = robot_link_next_seq(link_);
    int64_t t_sent = tars_mono_us();
    ck_assert_int_eq(send_sp(NULL, q, 0.5), 0);
    static states_t got;
    got.n = 0;
    int64_t t_echo = 0;
    for (int i = 0; i < 300 && !t_echo; i++) {
        int from = got.n;
        pump(10, &got);
        for (int k = from; k < got.n && !t_echo; k++)
            if (got.s[k].setpoint_seq == seq)
                t_echo = got.s[k].host_us;
    }
    ck_assert_msg(t_echo != 0, "setpoint %u never echoed", seq);
    ck_assert_int_ge(t_echo - t_sent, 80000);
    /* a steady 40 ms delay is not a gap: the link stays OK throughout */
    ck_assert_int_eq(robot_link_state(link_), ROBOT_LINK_OK);
    robot_link_stats_t st;
    robot_link_stats(link_, &st);
    ck_assert_uint_eq(st.faults, 0);
}
END_TEST

/* ------------------------------------------------------------ joints */

START_TEST(stuck_joint_shows_following_error_then_faults)
{
    static states_t got;
    start_emu((const char *[]){"--stuck-joint", "3", NULL});
    open_link();
    ck_assert(wait_link(ROBOT_LINK_OK));
    double goal[6], q[6];
    memcpy(goal, QN, sizeof(goal));
    goal[0] += 0.3;
    goal[2] += 0.5;
    ramp(goal, 0.5, 800, 5, NULL, &got, q);
    /* joint 3 never left its start while its setpoint ran away; joint 1
     * followed its own */
    bool saw_error = false, saw_fault = false;
    for (int i = 0; i < got.n; i++) {
        ck_assert_double_eq_tol(got.s[i].q[2], QN[2], 1e-5);
        saw_fault |= (got.s[i].flags & WIRE_FLAG_FAULT) != 0;
        if (!saw_fault && got.s[i].q[0] - QN[0] > 0.05)
            saw_error = true; /* moving on joint 1, no fault yet: error builds */
    }
    ck_assert(saw_error);
    ck_assert(saw_fault);
    robot_state_t s = latest();
    ck_assert_uint_eq(s.flags & (WIRE_FLAG_FAULT | WIRE_FLAG_ENABLED), WIRE_FLAG_FAULT);
    ck_assert_double_gt(fabs(q[2] - s.q[2]), 0.1); /* the following error */
    /* faulted: setpoints refused with FAULT until ENABLE */
    for (int i = 0; i < 30; i++) {
        ck_assert_int_eq(send_sp(NULL, s.q, 0.5), 0);
        pump(10, NULL);
    }
    robot_link_stats_t st;
    robot_link_stats(link_, &st);
    ck_assert_uint_eq(st.last_nak_status, WIRE_STATUS_FAULT);
    ck_assert_int_ge(emu_stat("faults"), 1);
}
END_TEST

START_TEST(implausible_setpoint_jump_is_refused)
{
    start_emu(NULL);
    open_link();
    ck_assert(wait_link(ROBOT_LINK_OK));
    robot_state_t s = latest();
    double q[6];
    memcpy(q, s.q, sizeof(q));
    /* what a corrupted-but-CRC-valid angle looks like: bit 19 of joint 2 */
    q[1] = wire_urad_to_rad(wire_rad_to_urad(q[1]) ^ (1 << 19));
    for (int i = 0; i < 20; i++) {
        ck_assert_int_eq(send_sp(NULL, q, 0.5), 0);
        pump(10, NULL);
    }
    robot_link_stats_t st;
    robot_link_stats(link_, &st);
    ck_assert_uint_eq(st.last_nak_status, WIRE_STATUS_JUMP);
    ck_assert_double_eq_tol(latest().q[1], s.q[1], 1e-6);
    ck_assert_int_eq(emu_stat("setpoints_applied"), 0);
    /* the same target approached at a joint's pace is fine */
    double got[6];
    ramp(q, 0.8, 800, 5, NULL, NULL, got);
    ck_assert_double_eq_tol(got[1], q[1], 1e-9);
    ck_assert_int_gt(emu_stat("setpoints_applied"), 50);
}
END_TEST

/* ------------------------------------------------------------ cut cable */

START_TEST(cut_link_faults_refuses_setpoints_and_stops_on_reconnect)
{
    start_emu(NULL);
    open_link();
    ck_assert(wait_link(ROBOT_LINK_OK));
    double goal[6], q[6];
    memcpy(goal, QN, sizeof(goal));
    goal[0] += 1.0;
    ramp(goal, 0.5, 300, 5, NULL, NULL, q);
    ck_assert_int_eq(robot_link_timeout_us(link_), 50000); /* max(3 x 5 ms, 50 ms floor) */
    robot_link_take_events(link_);
    ctl("cut on", NULL, 0);
    /* the host keeps trying, as an executor would */
    int64_t end = tars_mono_us() + 3000000;
    while (robot_link_state(link_) != ROBOT_LINK_FAULT && tars_mono_us() < end) {
        int rc = send_sp(NULL, q, 0.5);
        ck_assert(rc == 0 || rc == -ENOLINK);
        pump(5, NULL);
    }
    ck_assert_int_eq(robot_link_state(link_), ROBOT_LINK_FAULT);
    ck_assert_uint_eq(robot_link_take_events(link_), ROBOT_LINK_EV_FAULT);
    for (int i = 0; i < 20; i++) {
        ck_assert_int_eq(send_sp(NULL, q, 0.5), -ENOLINK);
        pump(10, NULL);
    }
    robot_link_stats_t st;
    robot_link_stats(link_, &st);
    ck_assert_uint_ge(st.setpoints_refused, 20);
    ck_assert_uint_eq(st.faults, 1);
    ck_assert_uint_eq(st.reconnect_stops, 0);

    ctl("cut off", NULL, 0);
    /* keep offering setpoints: none may overtake the STOP */
    end = tars_mono_us() + 3000000;
    while (robot_link_state(link_) != ROBOT_LINK_OK && tars_mono_us() < end) {
        int rc = send_sp(NULL, q, 0.5);
        ck_assert(rc == 0 || rc == -ENOLINK);
        pump(5, NULL);
    }
    ck_assert_int_eq(robot_link_state(link_), ROBOT_LINK_OK);
    ck_assert_uint_eq(robot_link_take_events(link_) & ROBOT_LINK_EV_RECONNECT_STOP,
                      ROBOT_LINK_EV_RECONNECT_STOP);
    robot_link_stats(link_, &st);
    ck_assert_uint_eq(st.reconnect_stops, 1);
    /* the controller latched it: HOLD, and setpoints are NAKed STOPPED */
    ck_assert(wait_flags(WIRE_FLAG_HOLD, false, 1000, NULL));
    ck_assert(wait_flags(WIRE_FLAG_MOVING, true, 2000, NULL)); /* braking done */
    robot_state_t s = latest();
    for (int i = 0; i < 30; i++) {
        ck_assert_int_eq(send_sp(NULL, s.q, 0.5), 0);
        pump(10, NULL);
    }
    robot_link_stats(link_, &st);
    ck_assert_uint_eq(st.last_nak_status, WIRE_STATUS_STOPPED);
    /* 20 µrad: the following lag's tail may still creep below MOVING's
     * threshold; a refused setpoint would move it by millirads */
    ck_assert_double_eq_tol(latest().q[0], s.q[0], 2e-5);
    ck_assert_int_eq(emu_stat("stops"), 1);
    ck_assert_int_ge(emu_stat("watchdog_holds"), 1); /* it held on its own during the cut */
    /* only an explicit ENABLE re-arms */
    ck_assert_int_eq(robot_link_send_enable(link_, true), 0);
    ck_assert(wait_flags(WIRE_FLAG_HOLD, true, 1000, NULL));
    double q2[6];
    ramp(goal, 0.5, 300, 5, NULL, NULL, q2);
    ck_assert_double_gt(latest().q[0], s.q[0] + 0.05);

    /* in the emulator's log, the first thing it heard after the cut was STOP */
    stop_emu();
    int n = read_log(recs, 200000), i = 0;
    while (i < n && !(strcmp(recs[i].kind, "ev") == 0 && strcmp(recs[i].text, "cut off") == 0))
        i++;
    ck_assert_int_lt(i, n);
    for (i++; i < n && strcmp(recs[i].kind, "st") == 0; i++)
        ;
    ck_assert_int_lt(i, n);
    ck_assert_str_eq(recs[i].kind, "ev");
    ck_assert_str_eq(recs[i].text, "stop");
}
END_TEST

START_TEST(cut_after_ms_option_cuts_the_cable)
{
    start_emu((const char *[]){"--cut-after-ms", "300", NULL});
    open_link();
    ck_assert(wait_link(ROBOT_LINK_OK));
    ck_assert(wait_link(ROBOT_LINK_FAULT));
    ck_assert_int_eq(emu_stat("cut"), 1);
    ctl("cut off", NULL, 0);
    ck_assert(wait_link(ROBOT_LINK_OK));
}
END_TEST

/* ------------------------------------------------------------ e-stop */

START_TEST(estop_brakes_reports_and_needs_enable)
{
    static states_t got;
    start_emu(NULL);
    open_link();
    ck_assert(wait_link(ROBOT_LINK_OK));
    double goal[6], q[6];
    memcpy(goal, QN, sizeof(goal));
    goal[0] += 1.0;
    ramp(goal, 0.8, 400, 5, NULL, NULL, q);
    ck_assert_uint_eq(latest().flags & WIRE_FLAG_MOVING, WIRE_FLAG_MOVING);
    ctl("estop on", NULL, 0);
    /* the host, unaware, keeps streaming */
    got.n = 0;
    ramp(goal, 0.8, 300, 5, NULL, &got, q);
    robot_state_t s = got.s[got.n - 1];
    ck_assert_uint_eq(s.flags & (WIRE_FLAG_ESTOP | WIRE_FLAG_ENABLED | WIRE_FLAG_MOVING),
                      WIRE_FLAG_ESTOP);
    robot_link_stats_t st;
    robot_link_stats(link_, &st);
    ck_assert_uint_eq(st.last_nak_status, WIRE_STATUS_ESTOP);
    ck_assert_double_lt(s.q[0], goal[0] - 0.3); /* stopped on the way */
    /* enable is refused while the button is down */
    ck_assert_int_eq(robot_link_send_enable(link_, true), 0);
    pump(100, NULL);
    robot_link_stats(link_, &st);
    ck_assert_uint_eq(st.last_nak_status, WIRE_STATUS_ESTOP);
    /* released: drives stay off, nothing moves by itself or on setpoints */
    ctl("estop off", NULL, 0);
    for (int i = 0; i < 40; i++) {
        ck_assert_int_eq(send_sp(NULL, s.q, 0.5), 0);
        pump(10, NULL);
    }
    robot_state_t r = latest();
    ck_assert_uint_eq(r.flags & (WIRE_FLAG_ESTOP | WIRE_FLAG_ENABLED), 0);
    ck_assert_double_eq_tol(r.q[0], s.q[0], 1e-6);
    robot_link_stats(link_, &st);
    ck_assert_uint_eq(st.last_nak_status, WIRE_STATUS_NOT_ENABLED);
    /* ENABLE, then a fresh stream, moves again */
    ck_assert_int_eq(robot_link_send_enable(link_, true), 0);
    ck_assert(wait_flags(WIRE_FLAG_ENABLED, false, 1000, NULL));
    ramp(goal, 0.8, 300, 5, NULL, NULL, q);
    ck_assert_double_gt(latest().q[0], s.q[0] + 0.05);
    ck_assert_int_eq(emu_stat("estops"), 1);
}
END_TEST

/* ------------------------------------------------------------ kill -9 */

/* The helper host: opens the link, waits for OK, then streams a ramp on
 * joint 1 until it is killed. Plain C, no Check calls (separate process). */
/* Setpoints the host child put on the tty whole (shared with the test). */
static _Atomic long *g_written;

static void host_child(void)
{
    char spec[160], err[256];
    prctl(PR_SET_PDEATHSIG, SIGKILL); /* a failed test must not leave it streaming */
    snprintf(spec, sizeof(spec), "serial:%s", pty_path);
    robot_link_t *l = robot_link_create(spec, err, sizeof(err));
    if (!l)
        _exit(3);
    double q[6];
    int64_t end = tars_mono_us() + 3000000;
    bool have = false;
    while (!have && tars_mono_us() < end) {
        struct pollfd p = {.fd = robot_link_fd(l), .events = POLLIN};
        robot_state_t st[16];
        int n = 0;
        poll(&p, 1, 10);
        robot_link_on_readable(l, st, 16, &n);
        if (n > 0) {
            memcpy(q, st[n - 1].q, sizeof(q));
            have = true;
        }
        robot_link_tick(l, tars_mono_us());
    }
    if (!have)
        _exit(4);
    for (;;) {
        q[0] += 1.0 * 0.005; /* 1 rad/s, within joint 1's 1.5 */
        if (robot_link_send_setpoint(l, q, 0.5) == 0)
            (*g_written)++;
        struct pollfd p = {.fd = robot_link_fd(l), .events = POLLIN};
        robot_state_t st[16];
        int n;
        poll(&p, 1, 5);
        robot_link_on_readable(l, st, 16, &n);
        robot_link_tick(l, tars_mono_us());
    }
}

START_TEST(kill9_of_host_mid_motion_emulator_holds_on_watchdog)
{
    start_emu(NULL);
    g_written = mmap(NULL, sizeof *g_written, PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS,
                     -1, 0);
    ck_assert_ptr_ne(g_written, MAP_FAILED);
    *g_written = 0;
    pid_t host = fork();
    ck_assert_int_ge(host, 0);
    if (host == 0)
        host_child();
    /* wait until the log shows the arm moving under the host's stream */
    int64_t end = tars_mono_us() + 5000000;
    bool moving = false;
    while (!moving && tars_mono_us() < end) {
        usleep(50000);
        int n = read_log(recs, 200000);
        for (int i = n - 1; i >= 0 && !moving; i--)
            moving = strcmp(recs[i].kind, "st") == 0 && recs[i].b == 1 &&
                     recs[i].q[0] > 50000; /* > 0.05 rad along */
    }
    ck_assert_msg(moving, "the host never got the arm moving");
    int64_t t_kill = tars_mono_us();
    ck_assert_int_eq(kill(host, SIGKILL), 0);
    int status;
    ck_assert_int_eq(waitpid(host, &status, 0), host);
    ck_assert(WIFSIGNALED(status));
    usleep(1500000);
    stop_emu();

    int n = read_log(recs, 200000);
    long long t_last_sp = 0, t_hold = 0;
    long logged = 0;
    for (int i = 0; i < n; i++) {
        if (strcmp(recs[i].kind, "sp") == 0) {
            t_last_sp = recs[i].t;
            logged++;
        }
        if (strcmp(recs[i].kind, "ev") == 0 && strcmp(recs[i].text, "watchdog hold") == 0)
            t_hold = recs[i].t;
    }
    /* Nothing arrived after the kill but what the host had put in the pty,
     * and all of that did (however late a loaded machine delivered it): the
     * setpoints the emulator logged are exactly those written whole, give
     * or take the one the kill may have cut. (How soon they stop is
     * bench_exec's to measure, not a test's.) */
    long written = *g_written;
    ck_assert_msg(logged <= written + 1 && logged >= written - 1,
                  "the emulator logged %ld setpoints, the host wrote %ld", logged, written);
    munmap((void *)g_written, sizeof *g_written);
    ck_assert_int_gt(t_hold, t_last_sp); /* the emulator's own watchdog acted */
    /* From 1 s after the kill on (watchdog + braking from 1 rad/s at 3 rad/s^2
     * take 0.43 s), the arm is still and stays exactly where it stopped. */
    int still = 0;
    int32_t q0 = 0;
    for (int i = 0; i < n; i++) {
        if (strcmp(recs[i].kind, "st") != 0 || recs[i].t < t_kill + 1000000)
            continue;
        if (!still++)
            q0 = recs[i].q[0];
        ck_assert_uint_eq(recs[i].b, 0);
        ck_assert_int_eq(recs[i].q[0], q0);
    }
    ck_assert_int_gt(still, 5);
}
END_TEST

START_TEST(fault_options_are_validated)
{
    static const char *bad[][3] = {{"--ber", "2", "--ber 2"},
                                   {"--drop-bytes", "x", "--drop-bytes x"},
                                   {"--latency-ms", "-1", "--latency-ms -1"},
                                   {"--stuck-joint", "7", "--stuck-joint 7"},
                                   {"--cut-after-ms", "soon", "--cut-after-ms soon"}};
    char line[256];
    for (size_t i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
        char *argv[] = {TARS_PUMA_EMU, (char *)bad[i][0], (char *)bad[i][1], NULL};
        ck_assert_int_eq(test_proc_start(&emu, argv, NULL,
                                         TEST_PROC_STDOUT | TEST_PROC_MERGE_STDERR), 0);
        ck_assert_int_eq(test_proc_wait_line(&emu, bad[i][2], 5000, line, sizeof(line)), 0);
        ck_assert_int_eq(test_proc_wait(&emu, 5000), 2);
    }
    /* and the control socket answers unknown commands with an error line */
    start_emu(NULL);
    char buf[256] = "";
    ck_assert_int_eq(write(ctl_fd, "warp 9\n", 7), 7);
    struct pollfd p = {.fd = ctl_fd, .events = POLLIN};
    ck_assert_int_eq(poll(&p, 1, 3000), 1);
    ck_assert_int_gt(read(ctl_fd, buf, sizeof(buf) - 1), 0);
    ck_assert_ptr_nonnull(strstr(buf, "error: bad command 'warp 9'"));
}
END_TEST

static Suite *faults_suite(void)
{
    Suite *s = suite_create("robot_faults");
    TCase *c = tcase_create("line");
    tcase_add_checked_fixture(c, NULL, teardown);
    tcase_set_timeout(c, 60);
    tcase_add_test(c, ber_1e4_rejects_frames_and_applies_no_corrupted_setpoint);
    tcase_add_test(c, dropped_bytes_lose_frames_never_corrupt_them);
    tcase_add_test(c, latency_delays_the_echo_both_ways);
    tcase_add_test(c, cut_link_faults_refuses_setpoints_and_stops_on_reconnect);
    tcase_add_test(c, cut_after_ms_option_cuts_the_cable);
    suite_add_tcase(s, c);

    c = tcase_create("controller");
    tcase_add_checked_fixture(c, NULL, teardown);
    tcase_set_timeout(c, 60);
    tcase_add_test(c, stuck_joint_shows_following_error_then_faults);
    tcase_add_test(c, implausible_setpoint_jump_is_refused);
    tcase_add_test(c, estop_brakes_reports_and_needs_enable);
    tcase_add_test(c, kill9_of_host_mid_motion_emulator_holds_on_watchdog);
    tcase_add_test(c, fault_options_are_validated);
    suite_add_tcase(s, c);
    return s;
}

int main(void)
{
    return tars_check_run(faults_suite());
}
