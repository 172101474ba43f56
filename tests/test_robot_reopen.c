/* Check suite of the robot tty going away and coming back: an unplugged
 * USB-serial adapter (the emulator's "unplug on|off": its pty closes and a
 * new one appears behind the same --link path, as udev's by-id link does),
 * and a controller whose pty vanishes with the process and returns with a
 * new one. First the link in this process (server/robot/), then the real
 * tars-server over real multicast: TARS_STATUS reports the link state, the
 * fault and the reconnect count, a plan running at the unplug is aborted,
 * and after the reopen the arm stays where it stopped.
 *
 * Ground truth comes from the emulator: its --control "stats" and --log. */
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

#include "tars_time.h"
#include "auth.h"
#include "proc_util.h"
#include "puma_ctl.h"
#include "robot_link.h"
#include "tars_joint_state_t.h"
#include "tars_plan_status_t.h"
#include "tars_server_status_t.h"
#include "wire.h"
#include "check_main.h"

#if !defined(TARS_BIN_DIR) || !defined(TARS_PUMA_EMU)
#error "TARS_BIN_DIR and TARS_PUMA_EMU must be defined by the build"
#endif

#define DEG (M_PI / 180.0)
static const double QN[6] = {0, 45 * DEG, -180 * DEG, 0, 45 * DEG, 0}; /* emulator start */
static const double QA[6] = {0.5, 55 * DEG, -170 * DEG, 0.2, 35 * DEG, 0.4};

/* ------------------------------------------------------------ emulator */

static test_proc_t emu;
static char dir[64], link_path[128], ctl_path[108], log_path[128];
static int ctl_fd = -1;

static void make_dir(void)
{
    snprintf(dir, sizeof dir, "/tmp/tars-reopen-XXXXXX");
    ck_assert_ptr_nonnull(mkdtemp(dir));
    snprintf(link_path, sizeof link_path, "%s/ttyROBOT", dir);
    snprintf(ctl_path, sizeof ctl_path, "%s/ctl", dir);
    snprintf(log_path, sizeof log_path, "%s/log", dir);
}

/* The emulator behind the fixed link path, with --control and --log. */
static void start_emu(void)
{
    char *argv[] = {TARS_PUMA_EMU, "--link", link_path, "--control", ctl_path,
                    "--log",       log_path, NULL};
    char line[256];
    ck_assert_int_eq(test_proc_start(&emu, argv, NULL, TEST_PROC_STDOUT), 0);
    ck_assert_int_eq(test_proc_wait_line(&emu, "pty ", 5000, line, sizeof line), 0);
    if (ctl_fd >= 0)
        close(ctl_fd);
    ctl_fd = puma_ctl_connect(ctl_path);
}

static void ctl(const char *cmd, char *reply, size_t cap)
{
    puma_ctl(ctl_fd, cmd, reply, cap);
}

static long long emu_stat(const char *key)
{
    return puma_ctl_stat(ctl_fd, key);
}

/* The first event the emulator logged after `after` that is not a state
 * line, into next[cap]. */
static void event_after(const char *after, char *next, size_t cap)
{
    FILE *f = fopen(log_path, "r");
    char line[256];
    bool seen = false;
    ck_assert_ptr_nonnull(f);
    next[0] = '\0';
    while (fgets(line, sizeof line, f)) {
        long long t;
        char text[96];
        if (sscanf(line, "ev %lld %95[^\n]", &t, text) == 2) {
            if (seen) {
                snprintf(next, cap, "%s", text);
                break;
            }
            seen = strcmp(text, after) == 0;
        } else if (seen && strncmp(line, "sp ", 3) == 0) {
            snprintf(next, cap, "setpoint");
            break;
        }
    }
    fclose(f);
    ck_assert_msg(seen, "no '%s' in the emulator log", after);
}

static void teardown(void);

/* ------------------------------------------------------------ the link here */

static robot_link_t *link_;

/* Polls the link for ms; returns the number of read errors seen. */
static int pump_link(int ms, robot_state_t *last, int *n_states)
{
    int errors = 0;
    int64_t end = tars_mono_us() + (int64_t)ms * 1000;
    while (tars_mono_us() < end) {
        struct pollfd p = {.fd = robot_link_fd(link_), .events = POLLIN};
        robot_state_t st[64];
        int got = 0;
        if (poll(&p, 1, 5) > 0 && p.revents) {
            int rc = robot_link_on_readable(link_, st, 64, &got);
            errors += rc < 0;
            ck_assert_msg(rc == 0 || rc == -EIO, "read: %s", strerror(-rc));
        }
        robot_link_tick(link_, tars_mono_us());
        if (got && last)
            *last = st[got - 1];
        if (n_states)
            *n_states += got;
    }
    return errors;
}

static bool wait_link(int state, int ms)
{
    int64_t end = tars_mono_us() + (int64_t)ms * 1000;
    while (robot_link_state(link_) != state && tars_mono_us() < end)
        pump_link(5, NULL, NULL);
    return robot_link_state(link_) == state;
}

static void open_link(void)
{
    char spec[256], err[256] = "";
    snprintf(spec, sizeof spec, "serial:%s?baud=115200", link_path);
    link_ = robot_link_create(spec, err, sizeof err);
    ck_assert_msg(link_ != NULL, "robot_link_create: %s", err);
    ck_assert(wait_link(ROBOT_LINK_OK, 3000));
}

/* Streams setpoints towards QA on joint 1 for ms (the arm moves). */
static void stream(int ms, double q[6])
{
    int64_t end = tars_mono_us() + (int64_t)ms * 1000;
    while (tars_mono_us() < end) {
        q[0] += 0.005; /* 1 rad/s at 200 Hz, within joint 1's 1.5 */
        int rc = robot_link_send_setpoint(link_, q, 0.5);
        ck_assert_msg(rc == 0 || rc == -EAGAIN, "setpoint: %s", strerror(-rc));
        pump_link(5, NULL, NULL);
    }
}

START_TEST(unplugged_adapter_faults_at_once_reopens_and_stops_first)
{
    make_dir();
    start_emu();
    open_link();
    robot_state_t s;
    int n = 0;
    pump_link(100, &s, &n);
    ck_assert_int_gt(n, 0);
    double q[6];
    memcpy(q, s.q, sizeof q);
    stream(300, q);
    int fd_before = robot_link_fd(link_);
    robot_link_take_events(link_);

    ctl("unplug on", NULL, 0);
    ck_assert_int_gt(pump_link(300, NULL, NULL), 0); /* the hangup was seen */
    ck_assert_int_eq(robot_link_state(link_), ROBOT_LINK_FAULT);
    unsigned ev = robot_link_take_events(link_);
    ck_assert_uint_eq(ev & (ROBOT_LINK_EV_GONE | ROBOT_LINK_EV_FAULT),
                      ROBOT_LINK_EV_GONE | ROBOT_LINK_EV_FAULT);
    ck_assert_int_eq(robot_link_fd(link_), -1);
    ck_assert_int_eq(robot_link_send_setpoint(link_, q, 0.5), -ENOLINK);
    ck_assert_int_eq(robot_link_send_stop(link_), -ENOLINK);
    robot_link_stats_t st;
    /* away long enough for a few reopen attempts: the node is missing */
    pump_link(800, NULL, NULL);
    robot_link_stats(link_, &st);
    ck_assert(st.device_gone);
    ck_assert_uint_eq(st.unplugs, 1);
    ck_assert_uint_ge(st.reopen_failures, 2);
    /* with backoff (100, 200, 400, 800 ms ...): a handful of attempts in the
     * ~1.1 s away, not one per 5 ms tick */
    ck_assert_uint_le(st.reopen_failures, 6);
    ck_assert_int_eq(st.last_error, ENOENT);
    ck_assert_str_eq(st.last_error_op, "open");
    ck_assert_uint_eq(st.reopens, 0);

    ctl("unplug off", NULL, 0);
    ck_assert(wait_link(ROBOT_LINK_OK, 5000)); /* same link object, no restart */
    ev = robot_link_take_events(link_);
    ck_assert_uint_eq(ev & ROBOT_LINK_EV_REOPENED, ROBOT_LINK_EV_REOPENED);
    ck_assert_int_ge(robot_link_fd(link_), 0);
    robot_link_stats(link_, &st);
    ck_assert(!st.device_gone);
    ck_assert_uint_eq(st.reopens, 1);
    ck_assert_uint_eq(st.faults, 1);
    /* we had been commanding motion: the STOP went out before anything else */
    pump_link(200, &s, NULL);
    robot_link_stats(link_, &st);
    ck_assert_uint_eq(st.reconnect_stops, 1);
    ev |= robot_link_take_events(link_);
    ck_assert_uint_eq(ev & ROBOT_LINK_EV_RECONNECT_STOP, ROBOT_LINK_EV_RECONNECT_STOP);
    char next[96];
    event_after("unplug off", next, sizeof next);
    ck_assert_str_eq(next, "stop");
    ck_assert_int_eq(emu_stat("stops"), 1);
    /* latched: the old stream does not move the arm again */
    robot_state_t a;
    pump_link(200, &a, NULL);
    for (int i = 0; i < 30; i++) {
        q[0] += 0.005;
        ck_assert_int_eq(robot_link_send_setpoint(link_, q, 0.5), 0);
        pump_link(10, NULL, NULL);
    }
    pump_link(200, &s, NULL);
    ck_assert_double_eq_tol(s.q[0], a.q[0], 2e-5);
    robot_link_stats(link_, &st);
    ck_assert_uint_eq(st.last_nak_status, WIRE_STATUS_STOPPED);
    ck_assert_int_ge(fd_before, 0);
}
END_TEST

/* The controller process with its pty goes away and another comes back
 * behind the same path: the link reopens it by itself. Nothing had been
 * commanded, so no STOP is owed (a STOP would latch a controller for
 * nothing). */
START_TEST(pty_that_goes_away_and_comes_back_is_reopened)
{
    make_dir();
    start_emu();
    open_link();
    ck_assert_int_eq(test_proc_stop(&emu, 2000), 0); /* closes the pty, removes the link */
    ck_assert(wait_link(ROBOT_LINK_FAULT, 2000));
    pump_link(500, NULL, NULL);
    robot_link_stats_t st;
    robot_link_stats(link_, &st);
    ck_assert(st.device_gone);
    start_emu();
    ck_assert(wait_link(ROBOT_LINK_OK, 5000));
    robot_state_t s;
    int n = 0;
    pump_link(200, &s, &n);
    ck_assert_int_gt(n, 10);
    ck_assert_double_le(fabs(s.q[0] - QN[0]), 1e-5);
    robot_link_stats(link_, &st);
    ck_assert_uint_eq(st.reopens, 1);
    ck_assert_uint_eq(st.reconnect_stops, 0);
    ck_assert_int_eq(emu_stat("stops"), 0);
    ck_assert_int_eq(robot_link_state(link_), ROBOT_LINK_OK);
}
END_TEST

/* A link opened on /dev/pts/N itself is not reopened: when that pty goes,
 * the kernel gives N to the next pty opened on the machine, which is not
 * our controller. */
START_TEST(a_pts_number_is_never_reopened)
{
    make_dir();
    start_emu();
    char target[128], spec[160], err[256] = "";
    ssize_t n = readlink(link_path, target, sizeof target - 1);
    ck_assert_int_gt(n, 0);
    target[n] = '\0';
    ck_assert_int_eq(strncmp(target, "/dev/pts/", 9), 0);
    snprintf(spec, sizeof spec, "serial:%s", target);
    link_ = robot_link_create(spec, err, sizeof err);
    ck_assert_msg(link_ != NULL, "%s", err);
    ck_assert(wait_link(ROBOT_LINK_OK, 3000));
    ck_assert_int_eq(test_proc_stop(&emu, 2000), 0);
    ck_assert(wait_link(ROBOT_LINK_FAULT, 2000));
    pump_link(600, NULL, NULL);
    robot_link_stats_t st;
    robot_link_stats(link_, &st);
    ck_assert(st.device_gone);
    ck_assert(!st.reopening);
    ck_assert_uint_eq(st.reopen_failures, 0); /* no attempt at all */
    ck_assert_uint_eq(st.reopens, 0);
    ck_assert_int_eq(robot_link_fd(link_), -1);
}
END_TEST

/* ------------------------------------------------------------ tars-server */

static test_proc_t srv;
static lcm_t *lcm;
static char key_path[192], url[128];

static struct {
    int8_t robot_link;
    int32_t reconnects;
    char faults[4][300];
    int num_faults;
    int64_t n;
} status;

static struct {
    double q[6];
    int64_t n;
} joints;

static struct {
    int8_t state;
    int16_t code;
    int64_t n;
} plan;

static void on_status(const lcm_recv_buf_t *rb, const char *ch, const tars_server_status_t *m,
                      void *u)
{
    status.robot_link = m->robot_link;
    status.reconnects = m->robot_reconnects;
    status.num_faults = m->num_faults < 4 ? m->num_faults : 4;
    for (int i = 0; i < status.num_faults; i++)
        snprintf(status.faults[i], sizeof status.faults[i], "%s", m->faults[i]);
    status.n++;
}

static void on_joints(const lcm_recv_buf_t *rb, const char *ch, const tars_joint_state_t *m,
                      void *u)
{
    if (m->num_joints == 6)
        memcpy(joints.q, m->q, sizeof joints.q);
    joints.n++;
}

static void on_plan(const lcm_recv_buf_t *rb, const char *ch, const tars_plan_status_t *m,
                    void *u)
{
    plan.state = m->state;
    plan.code = m->reason_code;
    plan.n++;
}

static void pump_lcm(int ms)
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

static bool has_fault(const char *needle)
{
    for (int i = 0; i < status.num_faults; i++)
        if (strstr(status.faults[i], needle))
            return true;
    return false;
}

/* Pumps until a TARS_STATUS with this robot link state (and, when needle,
 * a fault containing it) arrives, up to ms. */
static bool wait_robot_status(int8_t link, const char *needle, int ms)
{
    int64_t end = tars_mono_us() + (int64_t)ms * 1000;
    while (tars_mono_us() < end) {
        int64_t seen = status.n;
        pump_lcm(20);
        if (status.n != seen && status.robot_link == link && (!needle || has_fault(needle)))
            return true;
    }
    return false;
}

static bool arm_still(void)
{
    double a[6], d = 0;
    pump_lcm(300);
    memcpy(a, joints.q, sizeof a);
    pump_lcm(300);
    for (int j = 0; j < 6; j++)
        d = fmax(d, fabs(a[j] - joints.q[j]));
    return d < 1e-4;
}

static void start_server(int port)
{
    auth_key_t k;
    char err[256], line[512];
    snprintf(key_path, sizeof key_path, "%s/key", dir);
    ck_assert_int_eq(tars_key_generate(1, &k), 0);
    ck_assert_msg(tars_key_save(key_path, &k, false, err, sizeof err) == 0, "%s", err);
    snprintf(url, sizeof url, "udpm://239.255.76.67:%d?ttl=0", port);
    lcm = lcm_create(url);
    ck_assert_msg(lcm != NULL, "lcm_create %s (multicast route? run via tests/run_all.sh)", url);
    tars_server_status_t_subscribe(lcm, "TARS_STATUS", on_status, NULL);
    tars_joint_state_t_subscribe(lcm, "TARS_JOINT_STATE", on_joints, NULL);
    tars_plan_status_t_subscribe(lcm, "TARS_PLAN_STATUS", on_plan, NULL);
    static char spec[256];
    snprintf(spec, sizeof spec, "serial:%s", link_path);
    char *argv[] = {TARS_BIN_DIR "/tars-server", "--robot", spec, "--lcm", url, "--key",
                    key_path, "--status-hz", "10", NULL};
    ck_assert_int_eq(test_proc_start(&srv, argv, NULL, TEST_PROC_STDOUT | TEST_PROC_MERGE_STDERR),
                     0);
    ck_assert_msg(test_proc_wait_line(&srv, "link ok", 5000, line, sizeof line) == 0,
                  "tars-server did not reach the emulator");
}

static void start_plan(test_proc_t *p)
{
    static char path[256];
    snprintf(path, sizeof path, "%s/long.yaml", dir);
    FILE *f = fopen(path, "w");
    ck_assert_ptr_nonnull(f);
    fprintf(f, "robot: puma560\nplan_id: 9\nwaypoints:\n");
    const double *q[2] = {QN, QA};
    for (int k = 0; k < 2; k++)
        fprintf(f, "  - {q: [%.9f, %.9f, %.9f, %.9f, %.9f, %.9f], t: %.3f}\n", q[k][0], q[k][1],
                q[k][2], q[k][3], q[k][4], q[k][5], k ? 4.0 : 0.0);
    fclose(f);
    char *argv[] = {TARS_BIN_DIR "/tars-plan", "send", "--key", key_path, "--lcm", url,
                    "--timeout", "5", path, NULL};
    ck_assert_int_eq(test_proc_start(p, argv, NULL, TEST_PROC_STDOUT | TEST_PROC_MERGE_STDERR), 0);
}

START_TEST(server_status_shows_a_cut_cable_then_ok_without_reopen)
{
    make_dir();
    start_emu();
    start_server(7761);
    ck_assert(wait_robot_status(TARS_JOINT_STATE_T_LINK_OK, NULL, 3000));
    ck_assert_int_eq(status.reconnects, 0);
    ctl("cut on", NULL, 0);
    ck_assert(wait_robot_status(TARS_JOINT_STATE_T_LINK_FAULT, "no valid state", 3000));
    ctl("cut off", NULL, 0);
    ck_assert(wait_robot_status(TARS_JOINT_STATE_T_LINK_OK, NULL, 3000));
    ck_assert_int_eq(status.num_faults, 0);
    ck_assert_int_eq(status.reconnects, 0); /* the tty itself never went away */
}
END_TEST

START_TEST(server_reopens_an_unplugged_tty_and_no_motion_restarts)
{
    make_dir();
    start_emu();
    start_server(7762);
    ck_assert(wait_robot_status(TARS_JOINT_STATE_T_LINK_OK, NULL, 3000));
    test_proc_t p;
    char line[512];
    start_plan(&p);
    ck_assert_int_eq(test_proc_wait_line(&p, "EXECUTING", 5000, line, sizeof line), 0);
    pump_lcm(600);

    ctl("unplug on", NULL, 0);
    ck_assert_int_eq(test_proc_wait_line(&srv, "reopening", 3000, line, sizeof line), 0);
    ck_assert(wait_robot_status(TARS_JOINT_STATE_T_LINK_FAULT, "tty gone", 3000));
    ck_assert_int_eq(test_proc_wait(&p, 8000), 1); /* tars-plan: the plan did not complete */
    pump_lcm(500);
    ck_assert_int_eq(plan.state, TARS_PLAN_STATUS_T_ABORTED);
    ck_assert_int_eq(plan.code, 106 /* LINK_FAULT */);

    ctl("unplug off", NULL, 0);
    ck_assert_int_eq(test_proc_wait_line(&srv, "reopened (reconnect 1)", 5000, line, sizeof line),
                     0);
    ck_assert(wait_robot_status(TARS_JOINT_STATE_T_LINK_OK, NULL, 5000));
    ck_assert_int_eq(status.reconnects, 1);
    ck_assert_int_eq(status.num_faults, 0);
    /* the controller heard STOP first, and the arm stays where it stopped */
    char next[96];
    event_after("unplug off", next, sizeof next);
    ck_assert_str_eq(next, "stop");
    int64_t n = joints.n;
    ck_assert(arm_still());
    ck_assert(arm_still());
    ck_assert_int_gt(joints.n, n + 50); /* states flow again */
    double d = 0;
    for (int j = 0; j < 6; j++)
        d = fmax(d, fabs(joints.q[j] - QA[j]));
    ck_assert_double_gt(d, 0.05); /* it did not go on to the plan's end */
    ck_assert_int_eq(emu_stat("setpoints_applied") > 0, 1);
    long long applied = emu_stat("setpoints_applied");
    pump_lcm(500);
    ck_assert_int_eq(emu_stat("setpoints_applied"), applied); /* no setpoint since */
}
END_TEST

static void teardown(void)
{
    robot_link_destroy(link_);
    link_ = NULL;
    if (srv.pid > 0)
        test_proc_stop(&srv, 2000);
    if (lcm)
        lcm_destroy(lcm);
    lcm = NULL;
    if (ctl_fd >= 0)
        close(ctl_fd);
    ctl_fd = -1;
    if (emu.pid > 0)
        test_proc_stop(&emu, 2000);
    char cmd[256];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    if (dir[0] && system(cmd)) { /* best effort */
    }
}

int main(void)
{
    Suite *s = suite_create("robot_reopen");
    TCase *c = tcase_create("link");
    tcase_add_checked_fixture(c, NULL, teardown);
    tcase_set_timeout(c, 60);
    tcase_add_test(c, unplugged_adapter_faults_at_once_reopens_and_stops_first);
    tcase_add_test(c, pty_that_goes_away_and_comes_back_is_reopened);
    tcase_add_test(c, a_pts_number_is_never_reopened);
    suite_add_tcase(s, c);
    c = tcase_create("server");
    tcase_add_checked_fixture(c, NULL, teardown);
    tcase_set_timeout(c, 60);
    tcase_add_test(c, server_status_shows_a_cut_cable_then_ok_without_reopen);
    tcase_add_test(c, server_reopens_an_unplugged_tty_and_no_motion_restarts);
    suite_add_tcase(s, c);
    return tars_check_run(s);
}
