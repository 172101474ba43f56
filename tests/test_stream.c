/* Check suite of server/exec/stream.c: direct teleoperation's streaming
 * executor as a pure state machine, with the same rigour as test_exec.c.
 * Time is injected; the arm is a controller that reaches each setpoint at
 * once (the smoother's output is what is under test), so every stop, hold,
 * refusal and limit is exact (no threads, devices or LCM). */
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check_main.h"
#include "exec.h"
#include "stream.h"
#include "tars_plan_status_t.h"
#include "wire.h"

#define MS 1000LL
#define TICK_US (5 * MS) /* tars-server's 200 Hz control rate */
#define DEG (M_PI / 180.0)

/* The emulator's start pose (tests/test_exec_e2e.c), inside the default box. */
static const double QN[6] = {0, 45 * DEG, -180 * DEG, 0, 45 * DEG, 0};

/* ------------------------------------------------------------ fixture */

typedef struct {
    stream_t *s;
    stream_config_t cfg;
    int64_t now;
    robot_state_t st;
    int setpoints, stops, enables, statuses;
    int64_t session;
    int64_t seq;
    exec_out_t last;
    exec_status_t st_last;
    char sender[64];
    bool plan_active;
    const char *plan_holder;
    int64_t target_us; /* when the last target was taken */
} rig_t;

static rig_t R;

static void apply(const exec_out_t *o)
{
    R.last = *o;
    ck_assert_msg(!(o->stop && o->setpoint), "STOP and a setpoint in one output");
    if (o->status) {
        R.st_last = o->st;
        R.statuses++;
    }
    if (o->stop)
        R.stops++;
    if (o->enable)
        R.enables++;
    if (o->setpoint) {
        R.setpoints++;
        memcpy(R.st.q, o->q, sizeof R.st.q); /* a perfect controller */
    }
}

static void start_rig(const stream_config_t *cfg)
{
    R.cfg = *cfg;
    R.s = stream_create(cfg);
    ck_assert_ptr_nonnull(R.s);
    R.now = 1000000;
    R.st.flags = WIRE_FLAG_ENABLED;
    R.st.host_us = R.now;
    memcpy(R.st.q, QN, sizeof QN);
    snprintf(R.sender, sizeof R.sender, "op1");
    exec_out_t o;
    stream_on_link(R.s, ROBOT_LINK_OK, R.now, &o);
    apply(&o);
}

static void setup(void)
{
    memset(&R, 0, sizeof R);
    stream_config_t cfg;
    stream_config_default(&cfg);
    start_rig(&cfg);
}

static void teardown(void)
{
    stream_destroy(R.s);
}

static void tick_dt(int64_t dt_us)
{
    R.now += dt_us;
    R.st.host_us = R.now;
    exec_out_t o;
    stream_tick(R.s, R.now, &R.st, &o);
    apply(&o);
}

static void heartbeat(const char *who)
{
    tars_command_t c;
    memset(&c, 0, sizeof c);
    c.sender = (char *)who;
    c.command = TARS_COMMAND_T_HEARTBEAT;
    exec_out_t o;
    stream_on_command(R.s, &c, R.now, &o);
    apply(&o);
}

static void command(const char *who, int8_t what)
{
    tars_command_t c;
    memset(&c, 0, sizeof c);
    c.sender = (char *)who;
    c.command = what;
    exec_out_t o;
    stream_on_command(R.s, &c, R.now, &o);
    apply(&o);
}

static tars_teleop_t target_msg(const char *who, int64_t session, int64_t seq, const double q[6],
                                bool deadman)
{
    tars_teleop_t m;
    memset(&m, 0, sizeof m);
    m.sender = (char *)who;
    m.session_id = session;
    m.seq = seq;
    m.deadman = deadman;
    memcpy(m.q, q, sizeof m.q);
    m.gripper = 1.0;
    return m;
}

/* One target of the rig's own stream (next seq). Returns the code. */
static int send_q(const double q[6])
{
    tars_teleop_t m = target_msg(R.sender, R.session, ++R.seq, q, true);
    exec_out_t o;
    int rc = stream_on_target(R.s, &m, R.now, &R.st, R.plan_holder, R.plan_active, &o);
    apply(&o);
    if (rc == 0)
        R.target_us = R.now;
    return rc;
}

static int send_msg(const tars_teleop_t *m)
{
    exec_out_t o;
    int rc = stream_on_target(R.s, m, R.now, &R.st, R.plan_holder, R.plan_active, &o);
    apply(&o);
    return rc;
}

static void start_session(int64_t id)
{
    R.session = id;
    R.seq = 0;
    int rc = send_q(R.st.q);
    ck_assert_msg(rc == 0, "session refused: %s", R.last.note);
    ck_assert_int_eq(stream_state(R.s), EXEC_ACCEPTED);
    ck_assert_int_eq(R.st_last.state, EXEC_ACCEPTED);
}

/* Streams q_of(k) every 10 ms for ms, heartbeat every 50 ms, ticks at 5 ms. */
static void stream_for(int ms, void (*q_of)(int k, double q[6]))
{
    int k = 0;
    for (int64_t t = 0; t < ms * MS; t += TICK_US) {
        if (t % (50 * MS) == 0)
            heartbeat(R.sender);
        if (q_of && t % (10 * MS) == 0) {
            double q[6];
            q_of(k++, q);
            send_q(q);
        }
        tick_dt(TICK_US);
    }
}

static void run_heartbeats(int ms)
{
    stream_for(ms, NULL);
}

static double max_dist(const double *a, const double *b)
{
    double w = 0;
    for (int j = 0; j < 6; j++)
        w = fmax(w, fabs(a[j] - b[j]));
    return w;
}

/* ------------------------------------------------------------ streaming */

static void sine_j1(int k, double q[6])
{
    memcpy(q, QN, sizeof QN);
    q[0] = 0.3 * sin(2 * M_PI * 0.5 * k * 0.01);
}

START_TEST(session_streams_and_tracks)
{
    start_session(1);
    ck_assert_int_eq(R.enables, 1); /* link OK means a STOP went out: the session re-arms */
    stream_for(2000, sine_j1);
    ck_assert_int_eq(stream_state(R.s), EXEC_EXECUTING);
    ck_assert_int_eq(R.stops, 0);
    ck_assert_int_ge(R.setpoints, 390);
    /* It tracks: hold the last target and the arm arrives there. */
    double last[6];
    sine_j1(199, last);
    for (int i = 0; i < 40; i++) {
        heartbeat(R.sender);
        send_q(last);
        tick_dt(TICK_US);
        tick_dt(TICK_US);
    }
    ck_assert_msg(max_dist(R.st.q, last) < 1e-6, "arm %.6f from the target",
                  max_dist(R.st.q, last));
    ck_assert_str_eq(R.st_last.sender, "op1");
    ck_assert_int_eq(R.st_last.plan_id, 1);
}
END_TEST

/* Property: whatever the stream does (random steps, random tick spacing),
 * no setpoint step exceeds vel_max * dt and no velocity change acc_max * dt. */
START_TEST(setpoints_respect_velocity_and_acceleration)
{
    srand(1234 + (unsigned)_i);
    start_session(1);
    double q[6], good[6], prev_p[6], prev_v[6];
    memcpy(q, QN, sizeof q);
    memcpy(good, QN, sizeof good);
    stream_setpoint(R.s, prev_p, prev_v);
    double worst_v = 0, worst_a = 0;
    for (int k = 0; k < 3000; k++) {
        if (k % 10 == 0)
            heartbeat(R.sender);
        if (k % 3 == 0) {
            for (int j = 0; j < 6; j++) {
                double step = ((double)rand() / RAND_MAX * 2 - 1) * 0.19;
                double nq = q[j] + step;
                if (fabs(nq - QN[j]) < 0.3)
                    q[j] = nq;
            }
            /* A refusal keeps the last good target: step from it again. */
            if (send_q(q) == 0)
                memcpy(good, q, sizeof q);
            else
                memcpy(q, good, sizeof q);
        }
        int64_t dt_us = 3 * MS + rand() % (6 * MS);
        tick_dt(dt_us);
        ck_assert_msg(stream_active(R.s), "stopped: %s", R.last.note);
        double p[6], v[6];
        stream_setpoint(R.s, p, v);
        double dt = dt_us * 1e-6;
        for (int j = 0; j < 6; j++) {
            double vm = R.cfg.model.vel_max[j], am = R.cfg.model.acc_max[j];
            worst_v = fmax(worst_v, fabs(p[j] - prev_p[j]) / dt / vm);
            worst_a = fmax(worst_a, fabs(v[j] - prev_v[j]) / dt / am);
        }
        memcpy(prev_p, p, sizeof p);
        memcpy(prev_v, v, sizeof v);
    }
    ck_assert_msg(worst_v <= 1 + 1e-9, "velocity %.6f x vel_max", worst_v);
    ck_assert_msg(worst_a <= 1 + 1e-9, "acceleration %.6f x acc_max", worst_a);
    ck_assert_msg(worst_v > 0.5, "the property was not exercised (peak %.3f x vel_max)", worst_v);
}
END_TEST

START_TEST(scaled_limits_are_the_limits)
{
    stream_destroy(R.s);
    stream_config_t cfg;
    stream_config_default(&cfg);
    cfg.vel_scale = 0.25;
    cfg.acc_scale = 0.5;
    start_rig(&cfg);
    start_session(1);
    double q[6];
    memcpy(q, QN, sizeof q);
    q[0] += 0.19;
    double peak = 0, prev = R.st.q[0];
    for (int k = 0; k < 400; k++) {
        if (k % 10 == 0)
            heartbeat(R.sender);
        if (k % 2 == 0)
            send_q(q);
        tick_dt(TICK_US);
        peak = fmax(peak, fabs(R.st.q[0] - prev) / (TICK_US * 1e-6));
        prev = R.st.q[0];
    }
    ck_assert_msg(peak <= 0.25 * cfg.model.vel_max[0] * (1 + 1e-9), "J1 %.4f rad/s", peak);
    ck_assert_msg(max_dist(R.st.q, q) < 1e-6, "did not arrive");
}
END_TEST

START_TEST(stream_is_rate_limited)
{
    start_session(1);
    tick_dt(TICK_US);
    double q[6];
    memcpy(q, QN, sizeof q);
    q[0] = 0.01;
    R.now += 3 * MS;
    ck_assert_int_eq(send_q(q), 0);
    q[0] = 0.02;
    R.now += 1 * MS; /* 1 ms later: over the 500 Hz cap */
    ck_assert_int_eq(send_q(q), EXEC_ERR_STREAM_RATE);
    ck_assert_ptr_nonnull(strstr(R.last.note, "STREAM_RATE"));
    ck_assert_uint_eq(stream_refused(R.s, EXEC_ERR_STREAM_RATE), 1);
    /* The refused target is not the target: the arm settles at 0.01. */
    q[0] = 0.01;
    for (int i = 0; i < 40; i++) {
        if (i % 10 == 0)
            heartbeat(R.sender);
        if (i % 2 == 1)
            send_q(q);
        tick_dt(TICK_US);
    }
    ck_assert_double_eq_tol(R.st.q[0], 0.01, 1e-9);
}
END_TEST

/* ------------------------------------------------------------ stale stream */

START_TEST(stale_stream_holds_then_stops)
{
    start_session(1);
    stream_for(500, sine_j1); /* moving at the end: J1 crosses zero fast at k = 50 */
    ck_assert_int_eq(stream_state(R.s), EXEC_EXECUTING);
    double v0[6];
    stream_setpoint(R.s, NULL, v0);
    /* No more targets; heartbeats continue. */
    int64_t silent_from = R.now;
    while (stream_state(R.s) == EXEC_EXECUTING && R.now - silent_from < 200 * MS) {
        if ((R.now - silent_from) % (50 * MS) == 0)
            heartbeat(R.sender);
        tick_dt(TICK_US);
    }
    ck_assert_int_eq(stream_state(R.s), EXEC_PAUSED);
    ck_assert_int_eq(R.st_last.state, EXEC_PAUSED);
    ck_assert_int_eq(R.st_last.reason_code, EXEC_ERR_STREAM_STALE);
    ck_assert_int_gt(R.now - R.target_us, R.cfg.hold_after_us);
    ck_assert_int_le(R.now - R.target_us, R.cfg.hold_after_us + TICK_US);
    /* It brakes to rest and then holds exactly still, still sending setpoints. */
    double held[6];
    int sp_before = R.setpoints;
    for (int i = 0; i < 80; i++) { /* braking from <= 0.95 rad/s at 3 rad/s^2 */
        if (i % 10 == 0)
            heartbeat(R.sender);
        tick_dt(TICK_US);
    }
    ck_assert_int_gt(R.setpoints, sp_before);
    double v[6];
    stream_setpoint(R.s, held, v);
    for (int j = 0; j < 6; j++)
        ck_assert_double_eq(v[j], 0);
    for (int i = 0; i < 20; i++) {
        if (i % 10 == 0)
            heartbeat(R.sender);
        tick_dt(TICK_US);
        ck_assert(max_dist(R.st.q, held) == 0);
    }
    /* Still no target at stop_after: STOP, ABORTED, and silence after. */
    while (stream_active(R.s)) {
        if ((R.now - silent_from) % (50 * MS) == 0)
            heartbeat(R.sender);
        tick_dt(TICK_US);
    }
    ck_assert(R.last.stop);
    ck_assert_int_eq(stream_state(R.s), EXEC_ABORTED);
    ck_assert_int_eq(R.st_last.reason_code, EXEC_ERR_STREAM_STALE);
    ck_assert_int_gt(R.now - R.target_us, R.cfg.stop_after_us);
    ck_assert_int_le(R.now - R.target_us, R.cfg.stop_after_us + TICK_US);
    int sp = R.setpoints;
    run_heartbeats(500);
    ck_assert_int_eq(R.setpoints, sp);
}
END_TEST

START_TEST(stream_resumes_after_a_hold)
{
    start_session(1);
    stream_for(300, sine_j1);
    for (int i = 0; i < 40; i++) { /* 200 ms silent: held */
        if (i % 10 == 0)
            heartbeat(R.sender);
        tick_dt(TICK_US);
    }
    ck_assert_int_eq(stream_state(R.s), EXEC_PAUSED);
    double q[6];
    memcpy(q, R.st.q, sizeof q);
    q[0] += 0.3; /* too far from the held pose */
    ck_assert_int_eq(send_q(q), EXEC_ERR_STREAM_JUMP);
    ck_assert_ptr_nonnull(strstr(R.last.note, "held pose"));
    ck_assert_int_eq(stream_state(R.s), EXEC_PAUSED);
    R.now += 3 * MS; /* the refused one counts for the rate limit */
    q[0] -= 0.25;
    ck_assert_int_eq(send_q(q), 0);
    ck_assert_int_eq(stream_state(R.s), EXEC_EXECUTING);
    ck_assert_int_eq(R.st_last.state, EXEC_EXECUTING);
}
END_TEST

/* ------------------------------------------------------------ stops */

typedef enum { AT_ACCEPTED, AT_EXECUTING, AT_PAUSED, AT_IDLE } at_t;

START_TEST(no_setpoint_after_stop_in_every_state)
{
    at_t at = (at_t)_i;
    if (at != AT_IDLE) {
        start_session(1);
        if (at != AT_ACCEPTED)
            stream_for(200, sine_j1);
        if (at == AT_PAUSED)
            for (int i = 0; i < 30; i++) {
                if (i % 10 == 0)
                    heartbeat(R.sender);
                tick_dt(TICK_US);
            }
        ck_assert_int_eq(stream_state(R.s), at == AT_ACCEPTED    ? EXEC_ACCEPTED
                                            : at == AT_EXECUTING ? EXEC_EXECUTING
                                                                 : EXEC_PAUSED);
    }
    int stops = R.stops;
    command("someone-else", TARS_COMMAND_T_STOP); /* stop wins, from anyone */
    ck_assert(R.last.stop);
    ck_assert(!R.last.setpoint);
    ck_assert_int_eq(R.stops, stops + 1);
    if (at != AT_IDLE) {
        ck_assert_int_eq(stream_state(R.s), EXEC_STOPPED);
        ck_assert_int_eq(R.st_last.reason_code, EXEC_ERR_STOP_COMMAND);
    }
    /* The stream carries on as if nothing happened: not one setpoint. */
    int sp = R.setpoints;
    double q[6];
    memcpy(q, R.st.q, sizeof q);
    for (int k = 0; k < 100; k++) {
        if (k % 10 == 0)
            heartbeat(R.sender);
        q[0] += 0.001;
        int rc = send_q(q);
        ck_assert_int_ne(rc, 0);
        tick_dt(TICK_US);
    }
    ck_assert_int_eq(R.setpoints, sp);
    ck_assert(at == AT_IDLE || stream_refused(R.s, EXEC_ERR_STREAM_ORDER) > 0);
    /* A new session id while the dead-man is still held: refused. */
    R.session = 2;
    R.seq = 0;
    ck_assert_int_eq(send_q(R.st.q), EXEC_ERR_DEADMAN);
    ck_assert_ptr_nonnull(strstr(R.last.note, "release the dead-man"));
    /* Release, then press: a new session, and it re-arms the controller. */
    tars_teleop_t rel = target_msg(R.sender, 3, 1, R.st.q, false);
    ck_assert_int_eq(send_msg(&rel), 0);
    int enables = R.enables;
    start_session(4);
    ck_assert_int_eq(R.enables, enables + 1);
}
END_TEST

START_TEST(deadman_release_stops)
{
    start_session(1);
    stream_for(200, sine_j1);
    tars_teleop_t m = target_msg(R.sender, 1, ++R.seq, R.st.q, false);
    send_msg(&m);
    ck_assert(R.last.stop);
    ck_assert_int_eq(stream_state(R.s), EXEC_STOPPED);
    ck_assert_int_eq(R.st_last.reason_code, EXEC_ERR_DEADMAN);
    int sp = R.setpoints;
    run_heartbeats(300);
    ck_assert_int_eq(R.setpoints, sp);
    /* The release itself counts: pressing again with a new session starts. */
    start_session(2);
}
END_TEST

START_TEST(heartbeat_loss_at_exactly_200_ms)
{
    start_session(1);
    stream_for(100, sine_j1);
    heartbeat(R.sender);
    int64_t hb = R.now;
    double q[6];
    memcpy(q, R.st.q, sizeof q);
    /* Targets keep coming (a stream is not a heartbeat). */
    while (R.now - hb < R.cfg.heartbeat_timeout_us) {
        send_q(q);
        R.now += MS;
        R.st.host_us = R.now;
        exec_out_t o;
        stream_tick(R.s, R.now, &R.st, &o);
        apply(&o);
        ck_assert_msg(stream_active(R.s), "stopped at %lld ms", (long long)(R.now - hb) / MS);
    }
    R.now += 1;
    tick_dt(0);
    ck_assert(R.last.stop);
    ck_assert_int_eq(R.st_last.reason_code, EXEC_ERR_HEARTBEAT_LOST);
    ck_assert_int_eq(stream_state(R.s), EXEC_ABORTED);
}
END_TEST

START_TEST(heartbeats_from_others_do_not_count)
{
    start_session(1);
    for (int i = 0; i < 60 && stream_active(R.s); i++) {
        if (i % 10 == 0)
            heartbeat("op2");
        send_q(R.st.q);
        tick_dt(TICK_US);
    }
    ck_assert_int_eq(stream_state(R.s), EXEC_ABORTED);
    ck_assert_int_eq(R.st_last.reason_code, EXEC_ERR_HEARTBEAT_LOST);
}
END_TEST

START_TEST(protective_stops)
{
    int what = _i; /* 0 estop, 1 controller fault, 2 stale state, 3 link fault, 4 note_stop */
    static const int codes[] = {EXEC_ERR_ESTOP, EXEC_ERR_CONTROLLER_FAULT, EXEC_ERR_LINK_FAULT,
                                EXEC_ERR_LINK_FAULT, EXEC_ERR_STOP_COMMAND};
    start_session(1);
    stream_for(100, sine_j1);
    int sp = R.setpoints;
    exec_out_t o;
    switch (what) {
    case 0:
        R.st.flags |= WIRE_FLAG_ESTOP;
        tick_dt(TICK_US);
        break;
    case 1:
        R.st.flags |= WIRE_FLAG_FAULT;
        tick_dt(TICK_US);
        break;
    case 2:
        R.now += R.cfg.state_timeout_us + 1; /* state not refreshed */
        stream_tick(R.s, R.now, &R.st, &o);
        apply(&o);
        break;
    case 3:
        stream_on_link(R.s, ROBOT_LINK_FAULT, R.now, &o);
        apply(&o);
        break;
    case 4:
        stream_note_stop(R.s); /* the plan executor's reconnect STOP, say */
        tick_dt(TICK_US);
        break;
    }
    ck_assert(R.last.stop);
    ck_assert_int_eq(R.setpoints, sp);
    ck_assert_int_eq(R.st_last.reason_code, codes[what]);
    ck_assert(!stream_active(R.s));
    if (what == 2)
        R.st.host_us = R.now;
    run_heartbeats(300);
    ck_assert_int_eq(R.setpoints, sp);
}
END_TEST

/* ------------------------------------------------------------ refusals */

typedef struct {
    const char *name;
    int code;
} breach_t;

static const breach_t BREACHES[] = {
    {"nan", PLAN_ERR_NOT_FINITE},          {"joint_limit", PLAN_ERR_JOINT_LIMIT},
    {"workspace", PLAN_ERR_WORKSPACE},     {"gripper", PLAN_ERR_GRIPPER},
    {"jump", EXEC_ERR_STREAM_JUMP},        {"old_seq", EXEC_ERR_STREAM_ORDER},
    {"replay", EXEC_ERR_STREAM_ORDER},     {"other_session", EXEC_ERR_STREAM_ORDER},
    {"other_sender", EXEC_ERR_LEASE_HELD},
};

/* Every envelope breach during a session is refused with its reason, and
 * the arm goes on to the last good target as if the bad one never came. */
START_TEST(every_breach_is_refused_with_its_reason)
{
    const breach_t *b = &BREACHES[_i];
    if (b->code == PLAN_ERR_WORKSPACE) {
        stream_destroy(R.s);
        stream_config_t cfg;
        stream_config_default(&cfg);
        double T[16];
        robot_fk(&cfg.model, QN, T);
        cfg.workspace_max[2] = T[11] + 0.02; /* 2 cm above the start */
        start_rig(&cfg);
    }
    start_session(1);
    double good[6];
    memcpy(good, QN, sizeof good);
    good[0] = 0.05;
    tick_dt(TICK_US);
    ck_assert_int_eq(send_q(good), 0);
    tick_dt(TICK_US);
    tick_dt(TICK_US);
    double bad[6];
    memcpy(bad, good, sizeof bad);
    tars_teleop_t m = target_msg(R.sender, 1, R.seq + 1, bad, true);
    if (!strcmp(b->name, "nan")) {
        m.q[3] = NAN;
    } else if (!strcmp(b->name, "joint_limit")) {
        stream_destroy(R.s);
        stream_config_t cfg;
        stream_config_default(&cfg);
        cfg.model.q_max[0] = 0.1; /* a site's narrower J1 */
        start_rig(&cfg);
        start_session(1);
        tick_dt(TICK_US);
        ck_assert_int_eq(send_q(good), 0);
        tick_dt(TICK_US);
        m = target_msg(R.sender, 1, R.seq + 1, good, true);
        m.q[0] = 0.12;
    } else if (!strcmp(b->name, "workspace")) {
        /* The shoulder, whichever way raises the flange out of the box. */
        double up[6], T[16];
        memcpy(up, bad, sizeof up);
        up[1] += 0.15;
        robot_fk(&R.cfg.model, up, T);
        double z_plus = T[11];
        up[1] -= 0.30;
        robot_fk(&R.cfg.model, up, T);
        m.q[1] += z_plus > T[11] ? 0.15 : -0.15;
    } else if (!strcmp(b->name, "gripper")) {
        m.gripper = 1.5;
    } else if (!strcmp(b->name, "jump")) {
        m.q[4] += 0.25;
    } else if (!strcmp(b->name, "old_seq")) {
        m.seq = R.seq - 1;
        m.q[0] = 0.07;
    } else if (!strcmp(b->name, "replay")) {
        m.seq = R.seq; /* the last good one again */
        m.q[0] = 0.07;
    } else if (!strcmp(b->name, "other_session")) {
        m.session_id = 9;
        m.q[0] = 0.07;
    } else if (!strcmp(b->name, "other_sender")) {
        m.sender = (char *)"op2";
        m.session_id = 9;
        m.q[0] = 0.07;
    }
    int statuses = R.statuses;
    int rc = send_msg(&m);
    ck_assert_int_eq(rc, b->code);
    ck_assert_msg(strstr(R.last.note, exec_code_name(b->code)), "note: %s", R.last.note);
    ck_assert_int_eq(R.statuses, statuses + 1);
    ck_assert_int_eq(R.st_last.reason_code, b->code);
    ck_assert_msg(R.st_last.reason[0], "status without a reason");
    ck_assert(!R.last.stop && !R.last.setpoint);
    ck_assert_uint_eq(stream_refused(R.s, b->code), 1);
    /* The arm finishes at the last good target. */
    for (int i = 0; i < 60; i++) {
        if (i % 10 == 0)
            heartbeat(R.sender);
        if (i % 2 == 0)
            send_q(good);
        tick_dt(TICK_US);
    }
    ck_assert(stream_active(R.s));
    ck_assert_msg(max_dist(R.st.q, good) < 1e-9, "arm %.6f from the good target",
                  max_dist(R.st.q, good));
    /* A flood of the same refusal is one status per period, not one each. */
    statuses = R.statuses;
    for (int i = 0; i < 10; i++) {
        if (!strcmp(b->name, "replay") || !strcmp(b->name, "old_seq"))
            m.seq = R.seq;
        else if (strcmp(b->name, "other_session") && strcmp(b->name, "other_sender"))
            m.seq = ++R.seq;
        R.now += 3 * MS;
        send_msg(&m);
    }
    ck_assert_int_le(R.statuses - statuses, 1);
}
END_TEST

typedef struct {
    const char *name;
    int code;
} start_refusal_t;

static const start_refusal_t START_REFUSALS[] = {
    {"deadman_not_held", EXEC_ERR_DEADMAN},
    {"far_from_the_arm", EXEC_ERR_STREAM_JUMP},
    {"plan_active", EXEC_ERR_BUSY},
    {"plan_lease", EXEC_ERR_LEASE_HELD},
    {"estop", EXEC_ERR_ROBOT_NOT_READY},
    {"no_link", EXEC_ERR_ROBOT_NOT_READY},
    {"stale_state", EXEC_ERR_ROBOT_NOT_READY},
};

START_TEST(session_start_refusals)
{
    const start_refusal_t *r = &START_REFUSALS[_i];
    tars_teleop_t m = target_msg(R.sender, 1, 1, R.st.q, true);
    exec_out_t o;
    if (!strcmp(r->name, "deadman_not_held")) {
        m.deadman = false;
        m.session_id = 0; /* not a release: nothing was stopped */
    } else if (!strcmp(r->name, "far_from_the_arm")) {
        m.q[2] += 0.06;
    } else if (!strcmp(r->name, "plan_active")) {
        R.plan_active = true;
        R.plan_holder = "op1";
    } else if (!strcmp(r->name, "plan_lease")) {
        R.plan_holder = "op2";
    } else if (!strcmp(r->name, "estop")) {
        R.st.flags |= WIRE_FLAG_ESTOP;
    } else if (!strcmp(r->name, "no_link")) {
        stream_on_link(R.s, ROBOT_LINK_FAULT, R.now, &o);
    } else if (!strcmp(r->name, "stale_state")) {
        R.now += R.cfg.state_timeout_us + 1;
    }
    int rc = send_msg(&m);
    ck_assert_int_eq(rc, r->code);
    ck_assert_msg(strstr(R.last.note, exec_code_name(r->code)), "note: %s", R.last.note);
    ck_assert_int_eq(R.st_last.state, EXEC_STATUS_REJECTED);
    ck_assert_int_eq(R.st_last.reason_code, r->code);
    ck_assert_int_eq(R.st_last.plan_id, m.session_id);
    ck_assert(!stream_active(R.s));
    for (int i = 0; i < 20; i++)
        tick_dt(TICK_US);
    ck_assert_int_eq(R.setpoints, 0);
}
END_TEST

/* The limiter's path between two good targets is checked too: here both
 * ends are inside the box and the joint-space path between them is not. */
START_TEST(smoothed_path_leaving_the_box_stops)
{
    stream_destroy(R.s);
    stream_config_t cfg;
    stream_config_default(&cfg);
    cfg.jump_max_rad = 0.5;
    /* x(J1) of the flange peaks at some J1 = c; targets at c -/+ 0.15. */
    double q[6], T[16], best = -1e9, c = 0;
    memcpy(q, QN, sizeof q);
    for (double a = -0.5; a <= 0.5; a += 1e-4) {
        q[0] = a;
        robot_fk(&cfg.model, q, T);
        if (T[3] > best) {
            best = T[3];
            c = a;
        }
    }
    double qa[6], qb[6], xa, xb;
    memcpy(qa, QN, sizeof qa);
    memcpy(qb, QN, sizeof qb);
    qa[0] = c - 0.15;
    qb[0] = c + 0.15;
    robot_fk(&cfg.model, qa, T);
    xa = T[3];
    robot_fk(&cfg.model, qb, T);
    xb = T[3];
    cfg.workspace_max[0] = fmax(xa, xb) + 1e-4;
    ck_assert(best > cfg.workspace_max[0]);
    start_rig(&cfg);
    memcpy(R.st.q, qa, sizeof qa);
    start_session(1);
    tick_dt(TICK_US);
    ck_assert_int_eq(send_q(qb), 0);
    for (int i = 0; i < 200 && stream_active(R.s); i++) {
        if (i % 10 == 0)
            heartbeat(R.sender);
        if (i % 2 == 1)
            send_q(qb);
        tick_dt(TICK_US);
        double Tq[16];
        robot_fk(&cfg.model, R.st.q, Tq);
        ck_assert_msg(Tq[3] <= cfg.workspace_max[0], "a setpoint left the box: x %.5f", Tq[3]);
    }
    ck_assert(!stream_active(R.s));
    ck_assert(R.last.stop);
    ck_assert_int_eq(R.st_last.reason_code, PLAN_ERR_WORKSPACE);
    ck_assert_ptr_nonnull(strstr(R.st_last.reason, "smoothed setpoint"));
}
END_TEST

/* ------------------------------------------------------------ lease, plans */

static void plan_msg(tars_plan_t *p, const char *who)
{
    memset(p, 0, sizeof *p);
    p->sender = (char *)who;
    p->plan_id = 42;
}

START_TEST(plans_are_refused_while_streaming)
{
    tars_plan_t p;
    exec_out_t o;
    plan_msg(&p, "op1");
    ck_assert(!stream_refuse_plan(R.s, &p, R.now, &o)); /* no session: the executor decides */
    start_session(1);
    stream_for(100, sine_j1);
    ck_assert(stream_refuse_plan(R.s, &p, R.now, &o));
    ck_assert_int_eq(o.st.state, EXEC_STATUS_REJECTED);
    ck_assert_int_eq(o.st.reason_code, EXEC_ERR_BUSY);
    ck_assert_int_eq(o.st.plan_id, 42);
    ck_assert_ptr_nonnull(strstr(o.st.reason, "direct teleoperation"));
    ck_assert(!o.stop && !o.setpoint);
    /* After the session: its lease still keeps others out for the grace. */
    tars_teleop_t rel = target_msg("op1", 1, ++R.seq, R.st.q, false);
    send_msg(&rel);
    ck_assert(!stream_active(R.s));
    plan_msg(&p, "op2");
    ck_assert(stream_refuse_plan(R.s, &p, R.now, &o));
    ck_assert_int_eq(o.st.reason_code, EXEC_ERR_LEASE_HELD);
    ck_assert_str_eq(stream_lease_holder(R.s, R.now), "op1");
    plan_msg(&p, "op1");
    ck_assert(!stream_refuse_plan(R.s, &p, R.now, &o));
    R.now += R.cfg.lease_grace_us;
    plan_msg(&p, "op2");
    ck_assert(!stream_refuse_plan(R.s, &p, R.now, &o));
    ck_assert_ptr_null(stream_lease_holder(R.s, R.now));
}
END_TEST

START_TEST(disable_from_the_holder_stops)
{
    start_session(1);
    stream_for(100, sine_j1);
    command("op2", TARS_COMMAND_T_DISABLE); /* not the holder: ignored */
    ck_assert(stream_active(R.s));
    command("op1", TARS_COMMAND_T_DISABLE);
    ck_assert(R.last.stop);
    ck_assert(R.last.disable);
    ck_assert_int_eq(R.st_last.reason_code, EXEC_ERR_DISABLED);
    ck_assert(!stream_active(R.s));
}
END_TEST

START_TEST(names_and_config)
{
    ck_assert_str_eq(exec_code_name(EXEC_ERR_DEADMAN), "DEADMAN");
    ck_assert_str_eq(exec_code_name(EXEC_ERR_STREAM_STALE), "STREAM_STALE");
    ck_assert_str_eq(exec_code_name(EXEC_ERR_STREAM_ORDER), "STREAM_ORDER");
    ck_assert_str_eq(exec_code_name(EXEC_ERR_STREAM_RATE), "STREAM_RATE");
    ck_assert_str_eq(exec_code_name(EXEC_ERR_STREAM_JUMP), "STREAM_JUMP");
    stream_config_t c;
    stream_config_default(&c);
    c.vel_scale = 1.5;
    ck_assert_ptr_null(stream_create(&c));
    stream_config_default(&c);
    c.stop_after_us = c.hold_after_us;
    ck_assert_ptr_null(stream_create(&c));
    stream_config_default(&c);
    c.model.acc_max[2] = 0;
    ck_assert_ptr_null(stream_create(&c));
    stream_destroy(NULL);
}
END_TEST

static Suite *suite(void)
{
    Suite *s = suite_create("stream");
    TCase *t = tcase_create("streaming executor");
    tcase_add_checked_fixture(t, setup, teardown);
    tcase_set_timeout(t, 30);
    tcase_add_test(t, session_streams_and_tracks);
    tcase_add_loop_test(t, setpoints_respect_velocity_and_acceleration, 0, 5);
    tcase_add_test(t, scaled_limits_are_the_limits);
    tcase_add_test(t, stream_is_rate_limited);
    tcase_add_test(t, stale_stream_holds_then_stops);
    tcase_add_test(t, stream_resumes_after_a_hold);
    tcase_add_loop_test(t, no_setpoint_after_stop_in_every_state, 0, 4);
    tcase_add_test(t, deadman_release_stops);
    tcase_add_test(t, heartbeat_loss_at_exactly_200_ms);
    tcase_add_test(t, heartbeats_from_others_do_not_count);
    tcase_add_loop_test(t, protective_stops, 0, 5);
    tcase_add_loop_test(t, every_breach_is_refused_with_its_reason, 0,
                        (int)(sizeof BREACHES / sizeof BREACHES[0]));
    tcase_add_loop_test(t, session_start_refusals, 0,
                        (int)(sizeof START_REFUSALS / sizeof START_REFUSALS[0]));
    tcase_add_test(t, smoothed_path_leaving_the_box_stops);
    tcase_add_test(t, plans_are_refused_while_streaming);
    tcase_add_test(t, disable_from_the_holder_stops);
    tcase_add_test(t, names_and_config);
    suite_add_tcase(s, t);
    return s;
}

int main(void)
{
    return tars_check_run(suite());
}
