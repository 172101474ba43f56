/* End to end plan execution with real processes: tars-puma-emu on a pty,
 * tars-server --key, tars-plan send/stop, over real UDP multicast (run it
 * from tests/run_all.sh, which provides a private network namespace with
 * loopback multicast). The test watches TARS_JOINT_STATE and
 * TARS_PLAN_STATUS itself, captures and re-publishes raw plan bytes, and
 * after `kill -9` of the server reads the emulator through its own
 * robot_link on the pty the dead server let go of.
 *
 * No test asserts a duration (docs/conventions.md); the heartbeat test
 * prints the measured stop delay. bench_exec measures latencies. */
#include <check.h>
#include <errno.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <lcm/lcm.h>

#include "auth.h"
#include "tars_time.h"
#include "proc_util.h"
#include "puma_ctl.h"
#include "robot_link.h"
#include "tars_joint_state_t.h"
#include "tars_plan_status_t.h"
#include "wire.h"

#if !defined(TARS_BIN_DIR) || !defined(TARS_PUMA_EMU)
#error "TARS_BIN_DIR and TARS_PUMA_EMU must be defined by the build"
#endif

#define DEG (M_PI / 180.0)
static const double QN[6] = {0, 45 * DEG, -180 * DEG, 0, 45 * DEG, 0}; /* emulator start */
static const double QA[6] = {0.5, 55 * DEG, -170 * DEG, 0.2, 35 * DEG, 0.4};

static char dir[128], key_path[192], url[128], pty[128], ctl_path[108];
static test_proc_t emu, srv;
static lcm_t *lcm;
static int ctl_fd = -1; /* the emulator's --control socket: its own counters */

static bool arm_still_ms(int ms);

/* Every setpoint that reached the controller, applied or refused (the
 * emulator's count, not the server's word). */
static long long emu_setpoints(void)
{
    return puma_ctl_stat(ctl_fd, "setpoints_applied") + puma_ctl_stat(ctl_fd, "refused_other") +
           puma_ctl_stat(ctl_fd, "refused_jump") + puma_ctl_stat(ctl_fd, "refused_limit");
}

/* After a STOP or an abort: once the emulator has taken one STOP more than
 * `stops_before` (frames before it in the pty are then all read), not one
 * setpoint more reaches it while the arm is seen standing still. */
static void no_setpoint_after_the_stop(long long stops_before)
{
    int64_t end = tars_mono_us() + 3000000;
    while (puma_ctl_stat(ctl_fd, "stops") <= stops_before && tars_mono_us() < end)
        usleep(10000);
    ck_assert_int_gt(puma_ctl_stat(ctl_fd, "stops"), stops_before);
    long long n = emu_setpoints();
    ck_assert(arm_still_ms(600));
    ck_assert_int_eq(emu_setpoints(), n);
}

/* ------------------------------------------------------------ observers */

static struct {
    double q[6];
    int64_t n;
    uint32_t flags;
} joints;

static struct {
    int8_t state;
    int16_t code;
    int64_t plan_id;
    char reason[320];
    int64_t n;
    int accepted_seen;
    int64_t last_seq;
    int out_of_order;    /* a status numbered at or below one already seen */
    int executing_early; /* EXECUTING of a plan before its ACCEPTED */
    int64_t accepted_plan;
} status;

static struct {
    uint8_t bytes[65536];
    size_t len;
} captured;

static void on_joints(const lcm_recv_buf_t *rb, const char *ch, const tars_joint_state_t *m,
                      void *u)
{
    if (m->num_joints != 6)
        return;
    memcpy(joints.q, m->q, sizeof joints.q);
    joints.flags = (uint32_t)m->flags;
    joints.n++;
}

static void on_status(const lcm_recv_buf_t *rb, const char *ch, const tars_plan_status_t *m,
                      void *u)
{
    status.state = m->state;
    status.code = m->reason_code;
    status.plan_id = m->plan_id;
    snprintf(status.reason, sizeof status.reason, "%s", m->reason ? m->reason : "");
    status.n++;
    if (m->seq <= status.last_seq)
        status.out_of_order++;
    status.last_seq = m->seq;
    if (m->state == TARS_PLAN_STATUS_T_ACCEPTED) {
        status.accepted_seen++;
        status.accepted_plan = m->plan_id;
    }
    if (m->state == TARS_PLAN_STATUS_T_EXECUTING && status.accepted_plan != m->plan_id)
        status.executing_early++;
}

/* Every TARS_COMMAND datagram (heartbeats, stops), whoever sent it. */
static long commands_seen;
static void on_command_raw(const lcm_recv_buf_t *rb, const char *ch, void *u)
{
    commands_seen++;
}

/* Raw: keeps the first TARS_PLAN datagram exactly as it was on the wire. */
static void on_plan_raw(const lcm_recv_buf_t *rb, const char *ch, void *u)
{
    if (captured.len == 0 && rb->data_size <= sizeof captured.bytes) {
        memcpy(captured.bytes, rb->data, rb->data_size);
        captured.len = rb->data_size;
    }
}

static void pump(int ms)
{
    int64_t end = tars_mono_us() + (int64_t)ms * 1000;
    for (;;) {
        int64_t left = end - tars_mono_us();
        if (left <= 0)
            return;
        struct pollfd p = {.fd = lcm_get_fileno(lcm), .events = POLLIN};
        if (poll(&p, 1, (int)(left / 1000) + 1) > 0)
            lcm_handle(lcm);
    }
}

/* Pumps until a status with this state (and code, if non-zero) arrives. */
static bool wait_status(int8_t state, int16_t code, int ms)
{
    int64_t end = tars_mono_us() + (int64_t)ms * 1000;
    int64_t seen = status.n;
    while (tars_mono_us() < end) {
        pump(10);
        if (status.n != seen && status.state == state && (!code || status.code == code))
            return true;
        seen = status.n;
    }
    return false;
}

static double dist(const double a[6], const double b[6])
{
    double d = 0;
    for (int j = 0; j < 6; j++)
        d = fmax(d, fabs(a[j] - b[j]));
    return d;
}

/* ------------------------------------------------------------ processes */

static void write_plan(const char *name, int64_t id, const double from[6], const double to[6],
                       double seconds)
{
    char path[256];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    FILE *f = fopen(path, "w");
    ck_assert_ptr_nonnull(f);
    fprintf(f, "robot: puma560\nplan_id: %lld\nwaypoints:\n", (long long)id);
    const double *q[2] = {from, to};
    for (int k = 0; k < 2; k++)
        fprintf(f, "  - {q: [%.9f, %.9f, %.9f, %.9f, %.9f, %.9f], t: %.3f}\n", q[k][0], q[k][1],
                q[k][2], q[k][3], q[k][4], q[k][5], k ? seconds : 0.0);
    fclose(f);
}

static void start_plan_send(test_proc_t *p, const char *plan, const char *extra)
{
    static char path[256], timeout[16];
    snprintf(path, sizeof path, "%s/%s", dir, plan);
    snprintf(timeout, sizeof timeout, "%s", extra ? extra : "5");
    char *argv[] = {TARS_BIN_DIR "/tars-plan",
                    "send",
                    "--key",
                    key_path,
                    "--lcm",
                    url,
                    "--timeout",
                    timeout,
                    path,
                    NULL};
    ck_assert_int_eq(test_proc_start(p, argv, NULL, TEST_PROC_STDOUT | TEST_PROC_MERGE_STDERR), 0);
}

/* Runs tars-plan send to the end; returns its exit code, output in out. */
static int plan_send(const char *plan, char *out, size_t outlen)
{
    test_proc_t p;
    start_plan_send(&p, plan, NULL);
    size_t off = 0;
    out[0] = 0;
    char line[512];
    while (test_proc_wait_line(&p, "", 15000, line, sizeof line) == 0 && off < outlen)
        off += (size_t)snprintf(out + off, outlen - off, "%s\n", line);
    return test_proc_wait(&p, 5000);
}

static void setup_port_emu(int port, char *const emu_extra[]);

static void setup_port(int port)
{
    setup_port_emu(port, NULL);
}

/* The emulator, tars-server --key on it and this test's LCM observers;
 * emu_extra: more tars-puma-emu flags (NULL-terminated) or NULL. */
static void setup_port_emu(int port, char *const emu_extra[])
{
    snprintf(dir, sizeof dir, "/tmp/tars-exec-e2e-XXXXXX");
    ck_assert_ptr_nonnull(mkdtemp(dir));
    snprintf(key_path, sizeof key_path, "%s/key", dir);
    auth_key_t k;
    char err[256];
    ck_assert_int_eq(tars_key_generate(1, &k), 0);
    ck_assert_msg(tars_key_save(key_path, &k, false, err, sizeof err) == 0, "%s", err);
    snprintf(url, sizeof url, "udpm://239.255.76.67:%d?ttl=0&recv_buf_size=4194304", port);

    snprintf(ctl_path, sizeof ctl_path, "/tmp/tars-exec-e2e-ctl-%d-%d", (int)getpid(), port);
    char *eargv[8] = {TARS_PUMA_EMU, "--control", ctl_path, NULL};
    for (int i = 0, at = 3; emu_extra && emu_extra[i] && at < 7; i++)
        eargv[at++] = emu_extra[i];
    char line[256];
    ck_assert_int_eq(test_proc_start(&emu, eargv, NULL, TEST_PROC_STDOUT), 0);
    ck_assert_int_eq(test_proc_wait_line(&emu, "pty ", 5000, line, sizeof line), 0);
    ck_assert_int_eq(sscanf(line, "pty %127s", pty), 1);
    ctl_fd = puma_ctl_connect(ctl_path);

    lcm = lcm_create(url);
    ck_assert_msg(lcm != NULL, "lcm_create %s (multicast route? run via tests/run_all.sh)", url);
    tars_joint_state_t_subscribe(lcm, "TARS_JOINT_STATE", on_joints, NULL);
    tars_plan_status_t_subscribe(lcm, "TARS_PLAN_STATUS", on_status, NULL);
    lcm_subscribe(lcm, "TARS_PLAN", on_plan_raw, NULL);
    lcm_subscribe(lcm, "TARS_COMMAND", on_command_raw, NULL);

    static char spec[160];
    snprintf(spec, sizeof spec, "serial:%s", pty);
    char *sargv[] = {
        TARS_BIN_DIR "/tars-server", "--robot", spec, "--lcm", url, "--key", key_path, NULL};
    ck_assert_int_eq(test_proc_start(&srv, sargv, NULL, TEST_PROC_STDOUT | TEST_PROC_MERGE_STDERR),
                     0);
    ck_assert_msg(test_proc_wait_line(&srv, "link ok", 5000, line, sizeof line) == 0,
                  "tars-server did not reach the emulator");
    int64_t n = joints.n;
    pump(300);
    ck_assert_msg(joints.n > n, "no TARS_JOINT_STATE on %s", url);
    ck_assert_double_le(dist(joints.q, QN), 1e-5);
}

static void teardown(void)
{
    if (ctl_fd >= 0)
        close(ctl_fd);
    ctl_fd = -1;
    if (srv.pid > 0)
        test_proc_stop(&srv, 2000);
    if (emu.pid > 0)
        test_proc_stop(&emu, 2000);
    if (lcm)
        lcm_destroy(lcm);
    lcm = NULL;
    char cmd[256];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    if (dir[0] && system(cmd)) { /* best effort */
    }
}

/* The arm stops moving: two readings 300 ms apart agree, both the server's
 * TARS_JOINT_STATE (and new samples did arrive in between: a server that
 * stopped publishing must not pass) and the emulator's own true pose (its
 * --control "pose": not the server's word for it). */
static bool arm_still(void)
{
    return arm_still_ms(600);
}

static bool arm_still_ms(int ms)
{
    double a[6], truth_a[6], truth_b[6];
    pump(ms / 2);
    memcpy(a, joints.q, sizeof a);
    puma_ctl_pose(ctl_fd, truth_a);
    int64_t n = joints.n;
    pump(ms / 2);
    puma_ctl_pose(ctl_fd, truth_b);
    ck_assert_msg(joints.n > n, "no new TARS_JOINT_STATE in %d ms", ms / 2);
    return dist(a, joints.q) < 1e-4 && dist(truth_a, truth_b) < 1e-4;
}

/* ------------------------------------------------------------ tests */

START_TEST(plan_completes_at_the_final_waypoint)
{
    setup_port(7731);
    write_plan("a.yaml", 5, QN, QA, 1.5);
    char out[4096];
    pump(100);
    commands_seen = 0;
    int rc = plan_send("a.yaml", out, sizeof out);
    ck_assert_msg(rc == 0, "tars-plan send exit %d:\n%s", rc, out);
    ck_assert_ptr_nonnull(strstr(out, "ACCEPTED"));
    ck_assert_ptr_nonnull(strstr(out, "COMPLETED"));
    pump(200);
    /* The same counter sees the heartbeats of an accepted plan (20 Hz for
     * 1.5 s; UDP may drop a few). */
    ck_assert_msg(commands_seen >= 10, "only %ld heartbeats seen", commands_seen);
    ck_assert_msg(dist(joints.q, QA) < 0.01, "arm %.4f rad from the final waypoint",
                  dist(joints.q, QA));
    /* Every status in publication order, ACCEPTED before EXECUTING. */
    ck_assert_int_gt(status.n, 3);
    ck_assert_int_eq(status.out_of_order, 0);
    ck_assert_int_eq(status.executing_early, 0);
}
END_TEST

/* A controller whose STATE frames reach the server in pieces (a UART a
 * byte at a time, a USB-serial adapter's short reads; QEMU's USART does
 * this): the server must still send one setpoint per STATE, not one per
 * piece. It sent one per wake of its robot thread, 2-3x the controller's
 * rate, more than a 115200-baud line carries (docs/serial_protocol.md). */
START_TEST(setpoints_keep_the_controllers_rate_when_frames_come_in_pieces)
{
    char *extra[] = {"--tx-pieces", "3", NULL};
    setup_port_emu(7729, extra);
    write_plan("p.yaml", 9, QN, QA, 2.0);
    pump(100);
    long long sp0 = emu_setpoints(), st0 = puma_ctl_stat(ctl_fd, "tx_frames");
    char out[4096];
    int rc = plan_send("p.yaml", out, sizeof out);
    long long sp = emu_setpoints() - sp0, st = puma_ctl_stat(ctl_fd, "tx_frames") - st0;
    ck_assert_msg(rc == 0 && strstr(out, "COMPLETED"), "tars-plan send exit %d:\n%s", rc, out);
    /* About 2 s of plan in the window: ~400 STATE frames at 200 Hz. */
    ck_assert_int_gt(sp, 200);
    printf("test_exec_e2e: STATE in 3 pieces: %lld setpoints for %lld STATE frames\n", sp, st);
    ck_assert_msg(sp <= st * 11 / 10, "%lld setpoints for %lld STATE frames", sp, st);
    pump(300);
    ck_assert_msg(dist(joints.q, QA) < 0.01, "arm %.4f rad from the final waypoint",
                  dist(joints.q, QA));
}
END_TEST

/* Issue 14, as a new user met it: a second `tars-plan send --sender bob` of
 * the same file is refused (LEASE_HELD); the first send must not take that
 * rejection for its own, and its plan runs to the end. */
START_TEST(another_senders_rejection_does_not_end_a_running_send)
{
    setup_port(7738);
    write_plan("long.yaml", 9, QN, QA, 3.0);
    test_proc_t p;
    start_plan_send(&p, "long.yaml", NULL);
    char line[512];
    ck_assert_int_eq(test_proc_wait_line(&p, "EXECUTING", 5000, line, sizeof line), 0);
    static char path[256];
    snprintf(path, sizeof path, "%s/long.yaml", dir);
    char *argv[] = {TARS_BIN_DIR "/tars-plan",
                    "send",
                    "--key",
                    key_path,
                    "--lcm",
                    url,
                    "--sender",
                    "bob",
                    path,
                    NULL};
    test_proc_t bob;
    ck_assert_int_eq(test_proc_start(&bob, argv, NULL, TEST_PROC_STDOUT | TEST_PROC_MERGE_STDERR),
                     0);
    ck_assert_msg(test_proc_wait_line(&bob, "LEASE_HELD", 5000, line, sizeof line) == 0,
                  "bob's plan was not refused with LEASE_HELD");
    ck_assert_int_eq(test_proc_wait(&bob, 5000), 1);
    /* The first send saw none of it: it goes on to COMPLETED, exit 0. */
    int got = test_proc_wait_line(&p, "COMPLETED", 10000, line, sizeof line);
    if (got != 0) {
        char said[2048] = "";
        size_t off = 0;
        while (off < sizeof said && test_proc_wait_line(&srv, "exec: plan", 500, line,
                                                        sizeof line) == 0)
            off += (size_t)snprintf(said + off, sizeof said - off, "%s\n", line);
        ck_abort_msg("the first send did not reach COMPLETED (%d); the server said:\n%s", got,
                     said);
    }
    ck_assert_int_eq(test_proc_wait(&p, 5000), 0);
    pump(200);
    ck_assert_double_le(dist(joints.q, QA), 0.01);
}
END_TEST

START_TEST(rejected_plan_exits_1_with_the_reason)
{
    setup_port(7732);
    double zero[6] = {0, 0, 0, 0, 0, 0}, to[6] = {0.2, 0, 0, 0, 0, 0};
    write_plan("z.yaml", 6, zero, to, 1.0);
    char out[4096];
    long long sp0 = emu_setpoints();
    pump(100);
    commands_seen = 0;
    int rc = plan_send("z.yaml", out, sizeof out);
    ck_assert_msg(rc == 1, "exit %d:\n%s", rc, out);
    ck_assert_msg(strstr(out, "REJECTED") && strstr(out, "START_STATE"), "%s", out);
    /* A refused plan is answered before the first heartbeat is due: the
     * sender sends none (the server would log a heartbeat for no plan). */
    pump(300);
    ck_assert_msg(commands_seen == 0, "%ld TARS_COMMAND sent for a rejected plan", commands_seen);
    ck_assert(arm_still());
    ck_assert_int_eq(emu_setpoints(), sp0); /* the controller got nothing */
    ck_assert_double_le(dist(joints.q, QN), 1e-5);
}
END_TEST

START_TEST(replayed_and_cross_channel_bytes_are_rejected)
{
    setup_port(7733);
    write_plan("there.yaml", 1, QN, QA, 1.0);
    write_plan("back.yaml", 2, QA, QN, 1.0);
    char out[4096];
    ck_assert_int_eq(plan_send("there.yaml", out, sizeof out), 0);
    pump(200);                          /* drain what the socket queued while tars-plan ran */
    ck_assert_uint_gt(captured.len, 0); /* "there" as it was on the wire */
    ck_assert_int_eq(plan_send("back.yaml", out, sizeof out), 0);
    pump(100);
    ck_assert_double_le(dist(joints.q, QN), 0.01);
    /* The arm is back where "there" starts: only replay protection can
     * refuse its bytes now. */
    int accepted = status.accepted_seen;
    ck_assert(arm_still());
    long long sp0 = emu_setpoints();
    ck_assert_int_eq(lcm_publish(lcm, "TARS_PLAN", captured.bytes, (unsigned)captured.len), 0);
    char line[512];
    ck_assert_msg(test_proc_wait_line(&srv, "REPLAY", 3000, line, sizeof line) == 0,
                  "no REPLAY in the server log");
    ck_assert_ptr_nonnull(strstr(line, "TARS_PLAN"));
    ck_assert_int_eq(lcm_publish(lcm, "TARS_COMMAND", captured.bytes, (unsigned)captured.len), 0);
    ck_assert_msg(test_proc_wait_line(&srv, "WRONG_CHANNEL", 3000, line, sizeof line) == 0,
                  "no WRONG_CHANNEL in the server log");
    ck_assert(arm_still());
    ck_assert_double_le(dist(joints.q, QN), 0.01);
    ck_assert_int_eq(status.accepted_seen, accepted);
    ck_assert_int_eq(emu_setpoints(), sp0); /* neither replay moved anything */
}
END_TEST

START_TEST(heartbeat_loss_mid_motion_stops_the_arm)
{
    setup_port(7734);
    write_plan("long.yaml", 3, QN, QA, 4.0);
    test_proc_t p;
    start_plan_send(&p, "long.yaml", NULL);
    char line[512];
    ck_assert_int_eq(test_proc_wait_line(&p, "EXECUTING", 5000, line, sizeof line), 0);
    pump(500);
    long long stops = puma_ctl_stat(ctl_fd, "stops");
    ck_assert_int_eq(kill(p.pid, SIGSTOP), 0);
    int64_t t0 = tars_mono_us();
    ck_assert(wait_status(TARS_PLAN_STATUS_T_ABORTED, 104 /* HEARTBEAT_LOST */, 3000));
    fprintf(stderr, "heartbeat loss: ABORTED %.0f ms after SIGSTOP of tars-plan\n",
            (tars_mono_us() - t0) / 1000.0);
    no_setpoint_after_the_stop(stops);
    ck_assert_double_gt(dist(joints.q, QA), 0.05); /* it did not finish */
    kill(p.pid, SIGCONT);
    ck_assert_int_eq(test_proc_wait(&p, 5000), 1);
}
END_TEST

START_TEST(link_cut_mid_motion_aborts_and_stays_stopped)
{
    setup_port(7735);
    write_plan("long.yaml", 4, QN, QA, 4.0);
    test_proc_t p;
    start_plan_send(&p, "long.yaml", NULL);
    char line[512];
    ck_assert_int_eq(test_proc_wait_line(&p, "EXECUTING", 5000, line, sizeof line), 0);
    pump(500);
    ck_assert_int_eq(kill(emu.pid, SIGSTOP), 0);
    ck_assert(wait_status(TARS_PLAN_STATUS_T_ABORTED, 106 /* LINK_FAULT */, 3000));
    ck_assert_int_eq(kill(emu.pid, SIGCONT), 0);
    ck_assert_int_eq(test_proc_wait_line(&srv, "STOP sent", 3000, line, sizeof line), 0);
    /* After the reconnect: no setpoints, the arm stays where it stopped. */
    pump(500);
    ck_assert(arm_still());
    ck_assert(arm_still());
    ck_assert_double_gt(dist(joints.q, QA), 0.05);
    ck_assert_int_eq(test_proc_wait(&p, 5000), 1);
}
END_TEST

START_TEST(kill_9_of_the_server_leaves_the_emulator_watchdog_to_stop)
{
    setup_port(7736);
    write_plan("long.yaml", 5, QN, QA, 4.0);
    test_proc_t p;
    start_plan_send(&p, "long.yaml", "1");
    char line[512];
    ck_assert_int_eq(test_proc_wait_line(&p, "EXECUTING", 5000, line, sizeof line), 0);
    pump(800);
    double before[6];
    memcpy(before, joints.q, sizeof before);
    ck_assert_double_gt(dist(before, QN), 0.01); /* it was moving */
    ck_assert_int_eq(kill(srv.pid, SIGKILL), 0);
    ck_assert_int_eq(test_proc_wait(&srv, 3000), 128 + SIGKILL);
    srv.pid = 0;
    /* The server's pty end is closed now: look at the controller ourselves. */
    char spec[160], err[256];
    snprintf(spec, sizeof spec, "serial:%s", pty);
    robot_link_t *l = robot_link_create(spec, err, sizeof err);
    ck_assert_msg(l != NULL, "%s", err);
    robot_state_t st[64], first = {0}, last = {0};
    int have = 0;
    /* Frames written before the kill may still sit in the pty: judge only
     * what the controller says after the first 200 ms. */
    int64_t begin = tars_mono_us() + 200000, end = begin + 500000;
    while (tars_mono_us() < end) {
        struct pollfd pf = {.fd = robot_link_fd(l), .events = POLLIN};
        int got = 0;
        if (poll(&pf, 1, 20) > 0 && robot_link_on_readable(l, st, 64, &got) == 0 && got &&
            tars_mono_us() >= begin) {
            if (!have++)
                first = st[got - 1];
            last = st[got - 1];
        }
    }
    robot_link_destroy(l);
    ck_assert_int_gt(have, 0);
    ck_assert_msg(last.flags & WIRE_FLAG_HOLD, "emulator not holding (flags 0x%x)", last.flags);
    ck_assert_double_le(dist(first.q, last.q), 1e-4);
    ck_assert_double_gt(dist(last.q, QA), 0.05);
    ck_assert_int_eq(test_proc_wait(&p, 5000), 3); /* no status: timeout */
}
END_TEST

/* A clean shutdown mid-plan (SIGTERM, as systemd stops the service) sends
 * STOP itself: the server says so, exits 0, and the controller it let go of
 * is holding, short of the plan's end. */
START_TEST(sigterm_mid_plan_sends_stop)
{
    setup_port(7739);
    write_plan("long.yaml", 6, QN, QA, 4.0);
    test_proc_t p;
    start_plan_send(&p, "long.yaml", "1");
    char line[512];
    ck_assert_int_eq(test_proc_wait_line(&p, "EXECUTING", 5000, line, sizeof line), 0);
    pump(800);
    ck_assert_double_gt(dist(joints.q, QN), 0.01); /* it was moving */
    ck_assert_int_eq(kill(srv.pid, SIGTERM), 0);
    ck_assert_msg(test_proc_wait_line(&srv, "shutting down during a plan: STOP sent", 5000, line,
                                      sizeof line) == 0,
                  "no STOP on shutdown in the server log");
    ck_assert_int_eq(test_proc_wait(&srv, 5000), 0);
    srv.pid = 0;
    char spec[160], err[256];
    snprintf(spec, sizeof spec, "serial:%s", pty);
    robot_link_t *l = robot_link_create(spec, err, sizeof err);
    ck_assert_msg(l != NULL, "%s", err);
    robot_state_t st[64], first = {0}, last = {0};
    int have = 0;
    int64_t begin = tars_mono_us() + 200000, end = begin + 500000;
    while (tars_mono_us() < end) {
        struct pollfd pf = {.fd = robot_link_fd(l), .events = POLLIN};
        int got = 0;
        if (poll(&pf, 1, 20) > 0 && robot_link_on_readable(l, st, 64, &got) == 0 && got &&
            tars_mono_us() >= begin) {
            if (!have++)
                first = st[got - 1];
            last = st[got - 1];
        }
    }
    robot_link_destroy(l);
    ck_assert_int_gt(have, 0);
    ck_assert_msg(last.flags & WIRE_FLAG_HOLD, "emulator not holding (flags 0x%x)", last.flags);
    ck_assert_double_le(dist(first.q, last.q), 1e-4);
    ck_assert_double_gt(dist(last.q, QA), 0.05);
    ck_assert_int_ne(test_proc_wait(&p, 5000), 0); /* the send did not complete */
}
END_TEST

START_TEST(stop_from_another_client_wins)
{
    setup_port(7737);
    write_plan("long.yaml", 8, QN, QA, 4.0);
    test_proc_t p;
    start_plan_send(&p, "long.yaml", NULL);
    char line[512];
    ck_assert_int_eq(test_proc_wait_line(&p, "EXECUTING", 5000, line, sizeof line), 0);
    long long stops = puma_ctl_stat(ctl_fd, "stops");
    test_proc_t s;
    char *argv[] = {TARS_BIN_DIR "/tars-plan", "stop", "--key", key_path, "--lcm", url, NULL};
    ck_assert_int_eq(test_proc_start(&s, argv, NULL, TEST_PROC_STDOUT | TEST_PROC_MERGE_STDERR), 0);
    ck_assert_int_eq(test_proc_wait_line(&s, "STOPPED", 5000, line, sizeof line), 0);
    ck_assert_int_eq(test_proc_wait(&s, 5000), 0);
    ck_assert_int_eq(test_proc_wait_line(&p, "STOP_COMMAND", 5000, line, sizeof line), 0);
    ck_assert_int_eq(test_proc_wait(&p, 5000), 1);
    no_setpoint_after_the_stop(stops);
    ck_assert_double_gt(dist(joints.q, QA), 0.05);
}
END_TEST

START_TEST(server_refuses_a_key_readable_by_others)
{
    snprintf(dir, sizeof dir, "/tmp/tars-exec-e2e-XXXXXX");
    ck_assert_ptr_nonnull(mkdtemp(dir));
    snprintf(key_path, sizeof key_path, "%s/key", dir);
    auth_key_t k;
    char err[256], line[512];
    tars_key_generate(1, &k);
    ck_assert_int_eq(tars_key_save(key_path, &k, false, err, sizeof err), 0);
    ck_assert_int_eq(chmod(key_path, 0644), 0);
    char *argv[] = {
        TARS_BIN_DIR "/tars-server", "--robot", "serial:/dev/null", "--key", key_path, NULL};
    /* The key is checked before the robot device is opened. */
    test_proc_t p;
    ck_assert_int_eq(test_proc_start(&p, argv, NULL, TEST_PROC_STDOUT | TEST_PROC_MERGE_STDERR), 0);
    ck_assert_int_eq(test_proc_wait_line(&p, key_path, 5000, line, sizeof line), 0);
    ck_assert_ptr_nonnull(strstr(line, "chmod 600"));
    ck_assert_int_ne(test_proc_wait(&p, 5000), 0);
    char missing[256];
    snprintf(missing, sizeof missing, "%s/nope", dir);
    argv[4] = missing;
    ck_assert_int_eq(test_proc_start(&p, argv, NULL, TEST_PROC_STDOUT | TEST_PROC_MERGE_STDERR), 0);
    ck_assert_int_eq(test_proc_wait_line(&p, missing, 5000, line, sizeof line), 0);
    ck_assert_int_ne(test_proc_wait(&p, 5000), 0);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("exec_e2e");
    TCase *t = tcase_create("processes");
    tcase_add_checked_fixture(t, NULL, teardown);
    tcase_set_timeout(t, 60);
    tcase_add_test(t, plan_completes_at_the_final_waypoint);
    tcase_add_test(t, setpoints_keep_the_controllers_rate_when_frames_come_in_pieces);
    tcase_add_test(t, another_senders_rejection_does_not_end_a_running_send);
    tcase_add_test(t, rejected_plan_exits_1_with_the_reason);
    tcase_add_test(t, replayed_and_cross_channel_bytes_are_rejected);
    tcase_add_test(t, heartbeat_loss_mid_motion_stops_the_arm);
    tcase_add_test(t, link_cut_mid_motion_aborts_and_stays_stopped);
    tcase_add_test(t, kill_9_of_the_server_leaves_the_emulator_watchdog_to_stop);
    tcase_add_test(t, sigterm_mid_plan_sends_stop);
    tcase_add_test(t, stop_from_another_client_wins);
    tcase_add_test(t, server_refuses_a_key_readable_by_others);
    suite_add_tcase(s, t);
    SRunner *sr = srunner_create(s);
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed ? 1 : 0;
}
