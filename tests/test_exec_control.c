/* server/app/exec_control.c: a STOP the tty refuses (-EAGAIN, its output
 * buffer full because the controller stopped reading) is kept and retried
 * first on every later call, and reaches the wire once there is room.
 *
 * The robot link runs on a real pty; the test holds the master end, fills
 * the slave's output until the kernel says EAGAIN, asks the control for a
 * STOP (the link's transition into OK always sends one), then reads the
 * master empty and looks for the STOP frame among what arrives next. */
#include <check.h>
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <lcm/lcm.h>

#include "auth.h"
#include "check_main.h"
#include "exec_control.h"
#include "clock_pong.h"
#include "tars_clock_ping_t.h"
#include "tars_clock_pong_t.h"
#include "tars_command_t.h"
#include "tars_plan_status_t.h"
#include "tars_plan_t.h"
#include "robot/robot_link.h"
#include "tars_time.h"
#include "wire.h"

/* The types of the host's frames on the wire, in order (HELLO, STOP,
 * ENABLE, SETPOINT...), up to max; the count read. */
static int frame_types_in(int master, uint8_t *types, int max)
{
    static uint8_t dbuf[4096];
    wire_decoder_t d;
    wire_decoder_init(&d, dbuf, sizeof dbuf);
    uint8_t buf[4096];
    int n_types = 0;
    for (;;) {
        ssize_t n = read(master, buf, sizeof buf);
        if (n <= 0)
            break;
        size_t off = 0, used;
        while (off < (size_t)n) {
            wire_msg_t m;
            if (wire_decoder_feed(&d, buf + off, (size_t)n - off, &used, &m) == 1 && n_types < max)
                types[n_types++] = m.type;
            off += used;
        }
    }
    return n_types;
}

static int stop_frames_in(int master)
{
    static uint8_t types[4096];
    const int n = frame_types_in(master, types, 4096);
    int stops = 0;
    for (int i = 0; i < n; i++)
        stops += types[i] == WIRE_MSG_STOP;
    return stops;
}

/* The controller stops reading: writes to the tty until the kernel refuses
 * even one byte, twice in a row after a pause (the kernel moves data from
 * the tty's flip buffers into the line buffer in the background, which
 * frees room again for a while). The bytes written. */
static size_t fill_tty(int fd)
{
    int fl = fcntl(fd, F_GETFL);
    ck_assert_int_eq(fcntl(fd, F_SETFL, fl | O_NONBLOCK), 0);
    static uint8_t junk[1024];
    memset(junk, 0x55, sizeof junk); /* no 0x00: no frame delimiter */
    size_t filled = 0;
    for (int full = 0, i = 0; full < 2 && i < 1000; i++) {
        int wrote = 0;
        for (size_t chunk = sizeof junk; chunk > 0; chunk /= 2) {
            for (;;) {
                ssize_t w = write(fd, junk, chunk);
                if (w <= 0) {
                    ck_assert_int_eq(errno, EAGAIN);
                    break;
                }
                filled += (size_t)w;
                wrote = 1;
            }
        }
        full = wrote ? 0 : full + 1;
        usleep(50000);
    }
    return filled;
}

static int pending_says(const control_pending_t *p, const char *what)
{
    for (int i = 0; i < p->n_notes; i++)
        if (strstr(p->notes[i], what))
            return 1;
    return 0;
}

START_TEST(a_refused_stop_is_retried_until_it_is_on_the_wire)
{
    int master = posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK);
    ck_assert_int_ge(master, 0);
    ck_assert_int_eq(grantpt(master), 0);
    ck_assert_int_eq(unlockpt(master), 0);
    char spec[128], err[256];
    snprintf(spec, sizeof spec, "serial:%s", ptsname(master));
    robot_link_t *link = robot_link_create(spec, err, sizeof err);
    ck_assert_msg(link, "%s", err);
    lcm_t *pub = lcm_create("memq://");
    ck_assert_ptr_nonnull(pub);
    exec_config_t cfg;
    exec_config_default(&cfg);
    control_t *c = control_create(pub, "memq://", link, &cfg, err, sizeof err);
    ck_assert_msg(c, "%s", err);
    stop_frames_in(master); /* the link's HELLO */

    /* The controller stops reading: fill the tty until the kernel refuses. */
    ck_assert_uint_gt(fill_tty(robot_link_fd(link)), 0);

    /* The link comes up: the executor asks for STOP, the tty refuses it. */
    control_pending_t pend = {0};
    control_lock(c);
    control_robot_locked(c, NULL, 0, ROBOT_LINK_OK, tars_mono_us(), &pend);
    control_unlock(c);
    ck_assert_msg(pending_says(&pend, "send STOP") && pending_says(&pend, "retrying"),
                  "no refused STOP noted (%d notes: %s)", pend.n_notes,
                  pend.n_notes ? pend.notes[0] : "");
    control_flush(c, &pend);
    /* Still full: every later call tries again, and says so. */
    for (int k = 0; k < 3; k++) {
        control_pending_t p2 = {0};
        control_lock(c);
        control_robot_locked(c, NULL, 0, ROBOT_LINK_OK, tars_mono_us(), &p2);
        control_unlock(c);
        ck_assert_msg(pending_says(&p2, "send STOP"), "call %d did not retry the STOP", k);
        control_flush(c, &p2);
    }
    ck_assert_int_eq(stop_frames_in(master), 0); /* read the junk; no STOP among it */

    /* Room again: the next call puts the STOP on the wire, once. */
    control_pending_t p3 = {0};
    control_lock(c);
    control_robot_locked(c, NULL, 0, ROBOT_LINK_OK, tars_mono_us(), &p3);
    control_unlock(c);
    ck_assert(!pending_says(&p3, "send STOP"));
    control_flush(c, &p3);
    usleep(50000);
    ck_assert_int_eq(stop_frames_in(master), 1);
    /* and no more after it: nothing is outstanding */
    control_pending_t p4 = {0};
    control_lock(c);
    control_robot_locked(c, NULL, 0, ROBOT_LINK_OK, tars_mono_us(), &p4);
    control_unlock(c);
    control_flush(c, &p4);
    usleep(50000);
    ck_assert_int_eq(stop_frames_in(master), 0);

    control_destroy(c);
    lcm_destroy(pub);
    robot_link_destroy(link);
    close(master);
}
END_TEST

/* ------------------------------------------------- motion behind a STOP */

static int g_executing; /* TARS_PLAN_STATUS EXECUTING of plan 7 seen */
static int g_state_of_8 = -1; /* plan 8's last state */
static char g_reason_of_8[256];
static void on_status(const lcm_recv_buf_t *rb, const char *ch, const tars_plan_status_t *m,
                      void *u)
{
    if (m->plan_id == 7 && m->state == TARS_PLAN_STATUS_T_EXECUTING)
        g_executing = 1;
    if (m->plan_id == 8) {
        g_state_of_8 = m->state;
        snprintf(g_reason_of_8, sizeof g_reason_of_8, "%s", m->reason ? m->reason : "");
    }
}

/* The controller's side of the pty: it still sends its STATE (q = 0,
 * drives enabled) while it does not read what the host sends. */
static void controller_sends_state(int master)
{
    static uint16_t seq;
    wire_msg_t m;
    memset(&m, 0, sizeof m);
    m.type = WIRE_MSG_STATE;
    m.seq = seq++;
    m.u.state.controller_us = (uint32_t)tars_mono_us();
    m.u.state.flags = WIRE_FLAG_ENABLED;
    uint8_t frame[WIRE_MAX_FRAME + 1];
    size_t n;
    ck_assert_int_eq(wire_encode(&m, frame, sizeof frame, &n), 0);
    ck_assert_int_eq(write(master, frame, n), (ssize_t)n);
}

/* One turn of tars-server's robot thread (server/app/main.c): the
 * controller's STATE is read, the link ticks, and the control runs the
 * executor on the state. 1 if it had to retry a refused STOP (its notes,
 * read before the flush; they are rate-limited). */
static int tick(control_t *c, robot_link_t *link, int master)
{
    controller_sends_state(master);
    usleep(2000);
    robot_state_t st[8];
    int got = 0;
    robot_link_on_readable(link, st, 8, &got);
    const int64_t now = tars_mono_us();
    const int link_state = robot_link_tick(link, now);
    control_pending_t p;
    memset(&p, 0, sizeof p);
    control_lock(c);
    control_robot_locked(c, st, got, link_state, now, &p);
    control_unlock(c);
    const int retried = pending_says(&p, "send STOP");
    control_flush(c, &p);
    return retried;
}

/* alice's signed command (HEARTBEAT, STOP) for plan 7; her counter goes up
 * with every message she signs. */
static int64_t g_counter;
static void command(lcm_t *pub, const auth_key_t *k, int8_t what)
{
    tars_command_t cmd;
    memset(&cmd, 0, sizeof cmd);
    cmd.counter = ++g_counter;
    cmd.sign_utime = tars_wall_us();
    cmd.sender = "alice";
    cmd.command = what;
    cmd.plan_id = 7;
    ck_assert_int_eq(auth_sign_command(k, "TARS_COMMAND", &cmd), 0);
    ck_assert_int_eq(tars_command_t_publish(pub, "TARS_COMMAND", &cmd), 0);
}

/* A control on a real pty link and real multicast (run_all.sh's
 * namespace), with alice's key: what tars-server's main sets up. */
typedef struct {
    char dir[40], keyfile[96];
    auth_key_t k;
    int master;
    robot_link_t *link;
    lcm_t *pub;
    control_t *c;
} rig_t;

static void rig_open(rig_t *R, clock_pong_t *(*clock)(lcm_t *pub))
{
    char err[256];
    snprintf(R->dir, sizeof R->dir, "/tmp/tars-exec-control-XXXXXX");
    ck_assert_ptr_nonnull(mkdtemp(R->dir));
    snprintf(R->keyfile, sizeof R->keyfile, "%s/key", R->dir);
    ck_assert_int_eq(tars_key_generate(1, &R->k), 0);
    ck_assert_msg(tars_key_save(R->keyfile, &R->k, false, err, sizeof err) == 0, "%s", err);
    R->master = posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK);
    ck_assert_int_ge(R->master, 0);
    ck_assert_int_eq(grantpt(R->master), 0);
    ck_assert_int_eq(unlockpt(R->master), 0);
    char spec[128];
    snprintf(spec, sizeof spec, "serial:%s", ptsname(R->master));
    R->link = robot_link_create(spec, err, sizeof err);
    ck_assert_msg(R->link, "%s", err);
    const char *url = "udpm://239.255.76.67:7797?ttl=0&recv_buf_size=4194304";
    R->pub = lcm_create(url);
    ck_assert_msg(R->pub, "LCM %s (multicast route? run via tests/run_all.sh)", url);
    tars_plan_status_t_subscribe(R->pub, "TARS_PLAN_STATUS", on_status, NULL);
    exec_config_t cfg;
    exec_config_default(&cfg);
    R->c = control_create(R->pub, url, R->link, &cfg, err, sizeof err);
    ck_assert_msg(R->c, "%s", err);
    ck_assert_msg(control_add_key(R->c, R->keyfile, err, sizeof err) == 0, "%s", err);
    if (clock)
        ck_assert_int_eq(control_take_clock(R->c, clock(R->pub)), 1);
    ck_assert_int_eq(control_start(R->c), 0);
    stop_frames_in(R->master); /* the link's HELLO */
}

static void rig_close(rig_t *R)
{
    control_destroy(R->c);
    lcm_destroy(R->pub);
    robot_link_destroy(R->link);
    close(R->master);
    unlink(R->keyfile);
    rmdir(R->dir);
}

/* alice's plan `id` of n points (unsigned; the arrays stay the caller's). */
static tars_plan_t alice_plan(int64_t id, int n, double *t, double **rows, double *grip)
{
    tars_plan_t m;
    memset(&m, 0, sizeof m);
    m.counter = ++g_counter;
    m.sign_utime = tars_wall_us();
    m.sender = "alice";
    m.plan_id = id;
    m.robot = "puma560";
    m.num_joints = 6;
    m.num_points = n;
    m.t = t;
    m.q = rows;
    m.gripper = grip;
    return m;
}

/* A STOP still outstanding is not overtaken by motion (exec_control.c's
 * apply_out: STOP, DISABLE, ENABLE, setpoint). The controller stops reading,
 * so the operator's STOP is refused by the tty and kept; a signed plan then
 * arrives and the executor runs it, producing a setpoint every tick. While
 * the tty is full nothing at all can be written (the kernel refuses), so
 * what this pins is the other half: the setpoints and the plan's ENABLE are
 * held, not lost or reordered, and once the controller reads again the wire
 * carries the STOP first, then the ENABLE, then the plan's motion. Two
 * things keep that order: apply_out retries the STOP before anything else,
 * and the first apply_out of each robot tick (the link's) carries no motion;
 * the ENABLE and setpoint guards on stop_pending add a third. The link's own
 * owed STOP (robot_link.c stop_due) is not involved: it is only set on a
 * reconnect, and the link-up STOP here went out. A change that drops the
 * retry, or lets motion go before it on the first call, fails here. */
START_TEST(a_plan_accepted_behind_a_refused_stop_moves_only_after_it)
{
    rig_t R;
    rig_open(&R, NULL);
    control_t *c = R.c;
    robot_link_t *link = R.link;
    lcm_t *pub = R.pub;
    int master = R.master;
    const auth_key_t k = R.k;

    /* The link comes up with the tty empty: its reconnect STOP and the
     * executor's link-up STOP both go out. */
    for (int i = 0; i < 5; i++)
        tick(c, link, master);
    uint8_t types[4096];
    int n = frame_types_in(master, types, 4096);
    ck_assert_msg(n >= 1 && types[0] == WIRE_MSG_STOP, "%d frames at link-up", n);

    /* The controller stops reading; alice's STOP is refused by the tty and
     * kept by the control (the link itself owes none: only the control's
     * guard stands between the plan below and the wire). */
    ck_assert_uint_gt(fill_tty(robot_link_fd(link)), 0);
    g_counter = 0;
    command(pub, &k, TARS_COMMAND_T_STOP);
    int retried = 0;
    for (int i = 0; i < 100 && !retried; i++) {
        lcm_handle_timeout(pub, 10);
        retried = tick(c, link, master);
    }
    ck_assert_msg(retried, "alice's STOP was not refused by the full tty");

    /* alice's plan: 2 s from q = 0, joint 1 to 0.1 rad. */
    double t[2] = {0.0, 2.0}, q0[6] = {0}, q1[6] = {0.1, 0, 0, 0, 0, 0}, grip[2] = {1, 1};
    double *rows[2] = {q0, q1};
    tars_plan_t m = alice_plan(7, 2, t, rows, grip);
    ck_assert_int_eq(auth_sign_plan(&k, "TARS_PLAN", &m), 0);
    g_executing = 0;
    ck_assert_int_eq(tars_plan_t_publish(pub, "TARS_PLAN", &m), 0);
    /* The robot thread goes on at 100 Hz: the plan is accepted and runs. */
    int ticks = 0;
    for (int64_t end = tars_mono_us() + 5000000; !g_executing && tars_mono_us() < end; ticks++) {
        tick(c, link, master);
        if (ticks % 5 == 0)
            command(pub, &k, TARS_COMMAND_T_HEARTBEAT);
        lcm_handle_timeout(pub, 10);
    }
    ck_assert_msg(g_executing, "plan 7 never reached EXECUTING");
    for (int i = 0; i < 30; i++) { /* 300 ms of execution, every tick a setpoint */
        tick(c, link, master);     /* (its retry notes are rate-limited: the wire is the judge) */
        if (i % 5 == 0)
            command(pub, &k, TARS_COMMAND_T_HEARTBEAT); /* 20 Hz: the plan lives */
        usleep(10000);
    }
    n = frame_types_in(master, types, 4096); /* the junk, and nothing else */
    ck_assert_msg(n == 0, "%d frames (first 0x%02x) went out while the STOP was outstanding", n,
                  n ? types[0] : 0);

    /* The controller reads again: STOP, then ENABLE, then motion. */
    for (int i = 0; i < 20; i++) {
        tick(c, link, master);
        if (i % 5 == 0)
            command(pub, &k, TARS_COMMAND_T_HEARTBEAT);
        usleep(10000);
    }
    usleep(50000);
    n = frame_types_in(master, types, 4096);
    int first_enable = -1, first_setpoint = -1, setpoints = 0;
    for (int i = 0; i < n; i++) {
        if (types[i] == WIRE_MSG_ENABLE && first_enable < 0)
            first_enable = i;
        if (types[i] == WIRE_MSG_SETPOINT) {
            setpoints++;
            if (first_setpoint < 0)
                first_setpoint = i;
        }
    }
    ck_assert_msg(n > 0 && types[0] == WIRE_MSG_STOP, "the first frame is 0x%02x, not STOP",
                  n ? types[0] : 0);
    char seen[256] = "";
    for (int i = 0, o = 0; i < n && i < 40 && o < 240; i++)
        o += snprintf(seen + o, sizeof seen - (size_t)o, " %02x", types[i]);
    ck_assert_msg(first_enable > 0, "no ENABLE after the STOP (frames:%s)", seen);
    ck_assert_msg(setpoints > 0 && first_setpoint > first_enable,
                  "%d setpoints, the first at %d, the ENABLE at %d", setpoints, first_setpoint,
                  first_enable);

    rig_close(&R);
}
END_TEST

/* ------------------------------------------- the inbound socket's others */

static clock_pong_t *g_pong;
static clock_pong_t *make_pong(lcm_t *pub)
{
    g_pong = clock_pong_create(pub, NULL);
    ck_assert_ptr_nonnull(g_pong);
    return g_pong;
}

static int64_t g_pong_seq = -1;
static void on_pong(const lcm_recv_buf_t *rb, const char *ch, const tars_clock_pong_t *m, void *u)
{
    if (strcmp(m->sender, "test:1") == 0)
        g_pong_seq = m->seq;
}

/* Everything tars-server takes in now comes off the control's one socket
 * (cmd_rx.h): a signed 3000-point plan, 192 KB, that LCM sends in three
 * fragments, is reassembled, verified and executed; the same plan with one
 * joint value changed after signing is refused (its MAC), and a clock ping
 * is answered by the control's thread while a lying one (a string length
 * the bytes do not hold) is refused, not decoded. */
START_TEST(a_long_plan_and_the_clock_come_off_the_same_socket)
{
    rig_t R;
    rig_open(&R, make_pong);
    tars_clock_pong_t_subscribe(R.pub, "TARS_CLOCK_PONG", on_pong, NULL);
    for (int i = 0; i < 5; i++)
        tick(R.c, R.link, R.master);

    enum { N = 3000 };
    static double t[N], q[N][6], grip[N];
    static double *rows[N];
    for (int i = 0; i < N; i++) {
        t[i] = i * 0.005;
        memset(q[i], 0, sizeof q[i]);
        q[i][0] = 0.05 * i / (N - 1);
        grip[i] = 1;
        rows[i] = q[i];
    }
    tars_plan_t m = alice_plan(8, N, t, rows, grip);
    ck_assert_int_eq(auth_sign_plan(&R.k, "TARS_PLAN", &m), 0);
    ck_assert_int_gt(tars_plan_t_encoded_size(&m), 2 * 65536); /* three fragments */
    /* First the forgery: signed, then a joint changed. */
    q[N / 2][0] += 0.01;
    g_state_of_8 = -1;
    ck_assert_int_eq(tars_plan_t_publish(R.pub, "TARS_PLAN", &m), 0);
    uint64_t counts[AUTH_NUM_CODES];
    for (int i = 0; i < 200; i++) {
        control_counts(R.c, counts);
        if (counts[AUTH_BAD_MAC] > 0)
            break;
        tick(R.c, R.link, R.master);
    }
    ck_assert_uint_eq(counts[AUTH_BAD_MAC], 1);
    ck_assert_int_eq(g_state_of_8, -1); /* refused unheard of: no status */
    q[N / 2][0] -= 0.01;
    m.counter = ++g_counter;
    ck_assert_int_eq(auth_sign_plan(&R.k, "TARS_PLAN", &m), 0);
    ck_assert_int_eq(tars_plan_t_publish(R.pub, "TARS_PLAN", &m), 0);
    for (int i = 0; i < 300 && g_state_of_8 != TARS_PLAN_STATUS_T_EXECUTING; i++) {
        tick(R.c, R.link, R.master);
        if (i % 5 == 0)
            command(R.pub, &R.k, TARS_COMMAND_T_HEARTBEAT);
        lcm_handle_timeout(R.pub, 5);
    }
    ck_assert_msg(g_state_of_8 == TARS_PLAN_STATUS_T_EXECUTING,
                  "the 3000-point plan: state %d (%s)", g_state_of_8, g_reason_of_8);
    command(R.pub, &R.k, TARS_COMMAND_T_STOP);

    /* The clock: an honest ping is answered, a lying one is refused. */
    tars_clock_ping_t ping = {.utime = tars_wall_us(), .sender = "test:1", .seq = 41,
                              .t1_us = tars_mono_us()};
    uint8_t lie[64];
    int n = tars_clock_ping_t_encode(lie, 0, sizeof lie, &ping);
    ck_assert_int_gt(n, 20);
    lie[16] = 0x7f; /* the sender's length: 2 GB */
    ck_assert_int_eq(lcm_publish(R.pub, "TARS_CLOCK_PING", lie, (unsigned)n), 0);
    ck_assert_int_eq(tars_clock_ping_t_publish(R.pub, "TARS_CLOCK_PING", &ping), 0);
    for (int i = 0; i < 200 && g_pong_seq != 41; i++)
        lcm_handle_timeout(R.pub, 10);
    ck_assert_int_eq(g_pong_seq, 41);
    ck_assert_int_eq(clock_pong_answered(g_pong), 1);
    ck_assert_int_eq(clock_pong_malformed(g_pong), 1);
    rig_close(&R);
    clock_pong_destroy(g_pong);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("exec_control");
    TCase *t = tcase_create("stop_retry");
    tcase_set_timeout(t, 30);
    tcase_add_test(t, a_refused_stop_is_retried_until_it_is_on_the_wire);
    tcase_add_test(t, a_plan_accepted_behind_a_refused_stop_moves_only_after_it);
    tcase_add_test(t, a_long_plan_and_the_clock_come_off_the_same_socket);
    suite_add_tcase(s, t);
    return tars_check_run(s);
}
