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
#define WALL0 1700000000000000LL /* the server's wall clock at R.now == 0 */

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
    bool stuck;        /* the controller ignores setpoints (the arm stays put) */
    /* The motion the setpoints actually sent ask for (not the executor's
     * own velocity): per joint, as fractions of the model's limits. */
    bool have_sp, have_v;
    double sp_q[6], sp_v[6];
    int64_t sp_us;
    double worst_v, worst_a, worst_step; /* step: |dq| / (vel_max * 20 ms) */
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
    if (o->stop)
        R.have_sp = R.have_v = false; /* the next session starts at rest */
    if (o->setpoint) {
        R.setpoints++;
        if (R.have_sp && R.now > R.sp_us) {
            double dt = (R.now - R.sp_us) * 1e-6, v[6];
            for (int j = 0; j < 6; j++) {
                double vm = R.cfg.model.vel_max[j], am = R.cfg.model.acc_max[j];
                v[j] = (o->q[j] - R.sp_q[j]) / dt;
                R.worst_v = fmax(R.worst_v, fabs(v[j]) / vm);
                R.worst_step = fmax(R.worst_step, fabs(o->q[j] - R.sp_q[j]) / (vm * 0.02));
                if (R.have_v)
                    R.worst_a = fmax(R.worst_a, fabs(v[j] - R.sp_v[j]) / dt / am);
            }
            memcpy(R.sp_v, v, sizeof v);
            R.have_v = true;
        } else if (!R.have_sp) {
            memset(R.sp_v, 0, sizeof R.sp_v); /* a session starts from rest */
            R.have_v = true;
        }
        memcpy(R.sp_q, o->q, sizeof R.sp_q);
        R.sp_us = R.now;
        R.have_sp = true;
        if (!R.stuck)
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
    m.sign_utime = WALL0 + R.now; /* signed just now */
    return m;
}

/* One target of the rig's own stream (next seq). Returns the code. */
static int send_q(const double q[6])
{
    tars_teleop_t m = target_msg(R.sender, R.session, ++R.seq, q, true);
    exec_out_t o;
    int rc =
        stream_on_target(R.s, &m, R.now, WALL0 + R.now, &R.st, R.plan_holder, R.plan_active, &o);
    apply(&o);
    if (rc == 0)
        R.target_us = R.now;
    return rc;
}

static int send_msg(const tars_teleop_t *m)
{
    exec_out_t o;
    int rc =
        stream_on_target(R.s, m, R.now, WALL0 + R.now, &R.st, R.plan_holder, R.plan_active, &o);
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
    double q[6], good[6];
    memcpy(q, QN, sizeof q);
    memcpy(good, QN, sizeof good);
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
        ck_assert(R.last.setpoint);
    }
    /* From the setpoints sent: velocity = their difference over the time
     * between them, acceleration = the difference of that. */
    ck_assert_msg(R.worst_v <= 1 + 1e-9, "velocity %.6f x vel_max", R.worst_v);
    ck_assert_msg(R.worst_a <= 1 + 1e-9, "acceleration %.6f x acc_max", R.worst_a);
    ck_assert_msg(R.worst_v > 0.5, "the property was not exercised (peak %.3f x vel_max)",
                  R.worst_v);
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

/* 500 targets/s on average (min_interval_us 2 ms), STREAM_RATE_BURST back
 * to back after a pause: a server thread descheduled for a few ms reads its
 * queued targets together, and they are not the sender's fault. */
START_TEST(stream_is_rate_limited)
{
    start_session(1);
    tick_dt(TICK_US);
    double q[6];
    memcpy(q, QN, sizeof q);
    /* After a pause, the burst arrives at one instant: all taken. */
    R.now += 20 * MS;
    for (int i = 0; i < STREAM_RATE_BURST; i++) {
        q[0] = 0.001 * (i + 1);
        ck_assert_msg(send_q(q) == 0, "target %d of the burst refused: %s", i, R.last.note);
    }
    ck_assert_uint_eq(stream_refused(R.s, EXEC_ERR_STREAM_RATE), 0);
    q[0] = 0.02; /* one more at the same instant: over the cap */
    ck_assert_int_eq(send_q(q), EXEC_ERR_STREAM_RATE);
    ck_assert_ptr_nonnull(strstr(R.last.note, "STREAM_RATE"));
    ck_assert_ptr_nonnull(strstr(R.last.note, "over 500 targets/s"));
    ck_assert_uint_eq(stream_refused(R.s, EXEC_ERR_STREAM_RATE), 1);
    /* Sustained at 1000/s for 200 ms, after the burst: half get through. */
    int taken = 0;
    for (int i = 0; i < 200; i++) {
        R.now += 1 * MS;
        q[0] = 0.004 + 0.00001 * i;
        taken += send_q(q) == 0;
    }
    ck_assert_msg(taken >= 99 && taken <= 101, "%d of 200 targets at 1 kHz taken", taken);
    ck_assert_uint_eq(stream_refused(R.s, EXEC_ERR_STREAM_RATE), 1 + 200 - taken);
    /* At 500/s every one is taken. */
    for (int i = 0; i < 50; i++) {
        R.now += 2 * MS;
        q[0] = 0.006 + 0.00001 * i;
        ck_assert_msg(send_q(q) == 0, "target %d at 500 Hz refused: %s", i, R.last.note);
    }
    /* No larger a burst after a longer pause (50 ms, under the hold's
     * 100 ms): the credit does not pile up. */
    R.now += 50 * MS;
    for (int i = 0; i < STREAM_RATE_BURST; i++) {
        q[0] = 0.01;
        ck_assert_int_eq(send_q(q), 0);
    }
    q[0] = 0.02;
    ck_assert_int_eq(send_q(q), EXEC_ERR_STREAM_RATE);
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
    /* tars-teleop repeats the release twice: taken quietly, no refusal. */
    int statuses = R.statuses;
    for (int i = 0; i < 2; i++) {
        m = target_msg(R.sender, 1, ++R.seq, R.st.q, false);
        ck_assert_int_eq(send_msg(&m), 0);
    }
    ck_assert_int_eq(R.statuses, statuses);
    ck_assert_int_eq(R.st_last.state, EXEC_STOPPED);
    int sp = R.setpoints;
    run_heartbeats(300);
    ck_assert_int_eq(R.setpoints, sp);
    /* The release itself counts: pressing again with a new session starts. */
    start_session(2);
}
END_TEST

/* Datagrams the kernel dropped on the control socket: any of them may have
 * been a STOP or the release, so an active session stops (ABORTED,
 * COMMANDS_LOST, the reason given), in every active state, and the stream
 * that goes on moves nothing until a release and a press. Idle: no-op. */
START_TEST(lost_datagrams_stop_the_session)
{
    at_t at = (at_t)_i;
    exec_out_t o;
    if (at == AT_IDLE) {
        stream_on_commands_lost(R.s, "the kernel dropped 3 datagrams", R.now, &o);
        ck_assert(!o.stop && !o.status && !o.setpoint);
        start_session(1);
        return;
    }
    start_session(1);
    if (at != AT_ACCEPTED)
        stream_for(200, sine_j1);
    if (at == AT_PAUSED)
        for (int i = 0; i < 30; i++) {
            if (i % 10 == 0)
                heartbeat(R.sender);
            tick_dt(TICK_US);
        }
    int stops = R.stops;
    stream_on_commands_lost(R.s, "the kernel dropped 3 datagrams", R.now, &o);
    apply(&o);
    ck_assert(o.stop && !o.setpoint);
    ck_assert_int_eq(R.stops, stops + 1);
    ck_assert_int_eq(stream_state(R.s), EXEC_ABORTED);
    ck_assert_int_eq(R.st_last.state, EXEC_ABORTED);
    ck_assert_int_eq(R.st_last.reason_code, EXEC_ERR_COMMANDS_LOST);
    ck_assert_ptr_nonnull(strstr(R.st_last.reason, "dropped 3 datagrams"));
    int sp = R.setpoints;
    double q[6];
    memcpy(q, R.st.q, sizeof q);
    for (int k = 0; k < 50; k++) {
        if (k % 10 == 0)
            heartbeat(R.sender);
        q[0] += 0.001;
        ck_assert_int_ne(send_q(q), 0);
        tick_dt(TICK_US);
    }
    ck_assert_int_eq(R.setpoints, sp);
    /* Its ABORTED status may have been lost in the same flood: the refusals
     * of the session's later targets say how it ended. */
    ck_assert_int_eq(R.st_last.reason_code, EXEC_ERR_STREAM_ORDER);
    ck_assert_msg(strstr(R.st_last.reason, "was ABORTED (COMMANDS_LOST); start a new session"),
                  "%s", R.st_last.reason);
    tars_teleop_t rel = target_msg(R.sender, 3, 1, R.st.q, false);
    ck_assert_int_eq(send_msg(&rel), 0);
    start_session(4);
}
END_TEST

/* Finding 1: the in-session release is lost. tars-teleop's later releases
 * carry new session ids (and its repeats of the release may arrive out of
 * seq order): each must stop the session at once, not be refused as
 * STREAM_ORDER while the arm goes on to the last target. */
START_TEST(a_lost_release_still_stops)
{
    int how = _i; /* 0 idle release (new session id, seq 1), 1 repeat with an old seq */
    start_session(1000);
    stream_for(200, sine_j1);
    int sp = R.setpoints;
    tars_teleop_t m = how == 0 ? target_msg(R.sender, 2000, 1, R.st.q, false)
                               : target_msg(R.sender, 1000, R.seq - 3, R.st.q, false);
    ck_assert_int_eq(send_msg(&m), 0);
    ck_assert(R.last.stop);
    ck_assert_int_eq(stream_state(R.s), EXEC_STOPPED);
    ck_assert_int_eq(R.st_last.reason_code, EXEC_ERR_DEADMAN);
    run_heartbeats(300);
    ck_assert_int_eq(R.setpoints, sp);
    /* That release counts: the next press starts a session. */
    start_session(3000);
}
END_TEST

/* Finding 1, the quick re-press: a new session from the holder while the
 * old one is active (its release was lost) ends the old one; it does not
 * start the new one, and the old session's heartbeats cannot keep it. */
START_TEST(a_new_session_while_active_stops_the_old_one)
{
    start_session(1000);
    stream_for(200, sine_j1);
    int sp = R.setpoints;
    tars_teleop_t m = target_msg(R.sender, 2000, 1, R.st.q, true);
    ck_assert_int_eq(send_msg(&m), EXEC_ERR_DEADMAN);
    ck_assert(R.last.stop);
    ck_assert_int_eq(stream_state(R.s), EXEC_STOPPED);
    ck_assert_int_eq(R.st_last.reason_code, EXEC_ERR_DEADMAN);
    m = target_msg(R.sender, 2000, 2, R.st.q, true);
    ck_assert_int_eq(send_msg(&m), EXEC_ERR_DEADMAN); /* release first */
    run_heartbeats(100);
    ck_assert_int_eq(R.setpoints, sp);
    tars_teleop_t rel = target_msg(R.sender, 2500, 1, R.st.q, false);
    ck_assert_int_eq(send_msg(&rel), 0);
    start_session(3000);
}
END_TEST

/* Finding 2: a target signed longer ago than max_age_us (a buffering link)
 * never moves the arm: refused as STREAM_STALE, the arm holds, then stops;
 * a late first target starts nothing; a late release still stops. */
START_TEST(late_targets_are_refused)
{
    double q[6];
    memcpy(q, R.st.q, sizeof q);
    tars_teleop_t m = target_msg(R.sender, 1, 1, q, true);
    m.sign_utime -= R.cfg.max_age_us + 1;
    ck_assert_int_eq(send_msg(&m), EXEC_ERR_STREAM_STALE);
    ck_assert(!stream_active(R.s));
    ck_assert_ptr_nonnull(strstr(R.last.note, "old"));
    start_session(2);
    stream_for(100, NULL);
    double held[6];
    memcpy(held, R.st.q, sizeof held);
    int64_t last_good = R.now;
    int refused = 0;
    while (stream_active(R.s)) {
        if ((R.now - last_good) % (50 * MS) == 0)
            heartbeat(R.sender);
        if ((R.now - last_good) % (10 * MS) == 0) {
            q[0] += 0.01; /* the master moves; its targets arrive 2 s late */
            m = target_msg(R.sender, 2, ++R.seq, q, true);
            m.sign_utime -= 2000 * MS;
            refused += send_msg(&m) == EXEC_ERR_STREAM_STALE;
        }
        tick_dt(TICK_US);
        ck_assert_msg(max_dist(R.st.q, held) == 0, "a late target moved the arm");
    }
    ck_assert_int_gt(refused, 50);
    ck_assert_int_eq(stream_state(R.s), EXEC_ABORTED);
    ck_assert_int_eq(R.st_last.reason_code, EXEC_ERR_STREAM_STALE);
    ck_assert_int_le(R.now - last_good, R.cfg.stop_after_us + TICK_US);
    /* Just inside the window: taken. A late release: stops. */
    tars_teleop_t rel = target_msg(R.sender, 3, 1, R.st.q, false);
    ck_assert_int_eq(send_msg(&rel), 0);
    m = target_msg(R.sender, 4, 1, R.st.q, true);
    m.sign_utime -= R.cfg.max_age_us;
    ck_assert_int_eq(send_msg(&m), 0);
    R.session = 4;
    R.seq = 1;
    stream_for(50, NULL);
    rel = target_msg(R.sender, 4, ++R.seq, R.st.q, false);
    rel.sign_utime -= 10 * R.cfg.max_age_us;
    ck_assert_int_eq(send_msg(&rel), 0);
    ck_assert_int_eq(stream_state(R.s), EXEC_STOPPED);
    ck_assert_int_eq(R.st_last.reason_code, EXEC_ERR_DEADMAN);
}
END_TEST

/* Finding 3: the stream checks that the controller executes its setpoints.
 * 0: drives drop out; 1: the controller latches HOLD; 2: the arm stops
 * following (stuck joint, setpoints ignored); 3: the session's ENABLE never
 * takes effect (the controller stays in HOLD after the last STOP). */
START_TEST(a_controller_not_executing_ends_the_session)
{
    int what = _i;
    static const int codes[] = {EXEC_ERR_DISABLED, EXEC_ERR_CONTROLLER_FAULT, EXEC_ERR_FOLLOWING,
                                EXEC_ERR_ROBOT_NOT_READY};
    if (what == 3)
        R.st.flags |= WIRE_FLAG_HOLD;
    start_session(1);
    if (what != 3)
        stream_for(100, sine_j1);
    int sp = R.setpoints;
    if (what == 0)
        R.st.flags &= ~(uint32_t)WIRE_FLAG_ENABLED;
    else if (what == 1)
        R.st.flags |= WIRE_FLAG_HOLD;
    else if (what == 2)
        R.stuck = true;
    int ticks = 0;
    double q[6];
    memcpy(q, QN, sizeof q);
    for (; stream_active(R.s) && ticks < 200; ticks++) {
        if (ticks % 10 == 0)
            heartbeat(R.sender);
        if (ticks % 2 == 0) {
            q[0] = fmin(q[0] + 0.01, 0.3);
            send_q(q);
        }
        tick_dt(TICK_US);
    }
    ck_assert_msg(!stream_active(R.s), "still %s after %d ticks",
                  exec_state_name(stream_state(R.s)), ticks);
    ck_assert(R.last.stop);
    ck_assert_int_eq(stream_state(R.s), EXEC_ABORTED);
    ck_assert_int_eq(R.st_last.reason_code, codes[what]);
    if (what < 2)
        ck_assert_int_eq(R.setpoints, sp); /* not one setpoint to a controller not executing */
    if (what == 2) /* stopped within the following bound (+ a tick of motion) */
        ck_assert_double_le(fabs(R.sp_q[0] - R.st.q[0]),
                            R.cfg.following_error_rad +
                                R.cfg.model.vel_max[0] *
                                    (R.cfg.following_window_us * 1e-6 + 0.010));
    if (what == 3) {
        ck_assert_int_eq(R.setpoints, 0);
        ck_assert_int_le(ticks * TICK_US, R.cfg.enable_timeout_us + TICK_US);
    }
}
END_TEST

/* Finding 4: the "released since the last STOP" acknowledgement is per
 * sender: another station's idle releases do not unlock a stuck button. */
START_TEST(a_release_from_another_station_does_not_unlock)
{
    start_session(1);
    stream_for(100, sine_j1);
    command("op1", TARS_COMMAND_T_STOP);
    ck_assert(!stream_active(R.s));
    R.now += R.cfg.lease_grace_us; /* op1's lease is over */
    R.st.host_us = R.now;
    tars_teleop_t rel = target_msg("op2", 5, 1, R.st.q, false);
    ck_assert_int_eq(send_msg(&rel), 0);
    R.session = 6;
    R.seq = 0;
    ck_assert_int_eq(send_q(R.st.q), EXEC_ERR_DEADMAN); /* op1's button is still held */
    ck_assert_ptr_nonnull(strstr(R.last.note, "op2"));
    ck_assert(!stream_active(R.s));
    rel = target_msg("op1", 7, 1, R.st.q, false);
    ck_assert_int_eq(send_msg(&rel), 0);
    start_session(8);
}
END_TEST

/* Finding 5: a stalled robot thread (one 100 ms tick) must not become one
 * setpoint step of vel_max * 100 ms. */
START_TEST(a_stalled_tick_is_not_a_jump)
{
    int j6 = 5; /* the wrist: no workspace box in the way */
    start_session(1);
    double q[6];
    memcpy(q, QN, sizeof q);
    for (int k = 0; k < 100; k++) { /* J6 up to full speed */
        tick_dt(TICK_US);
        if (k % 10 == 0)
            heartbeat(R.sender);
        if (k % 2 == 0) {
            q[j6] = fmin(q[j6] + 0.19, 2.0);
            ck_assert_int_eq(send_q(q), 0);
        }
    }
    double v[6];
    stream_setpoint(R.s, NULL, v);
    double vm = R.cfg.model.vel_max[j6];
    ck_assert_double_ge(fabs(v[j6]), 0.9 * vm);
    heartbeat(R.sender);
    double before = R.st.q[j6];
    tick_dt(100 * MS); /* the robot thread stalled */
    ck_assert(R.last.setpoint);
    ck_assert_msg(fabs(R.st.q[j6] - before) <= vm * 0.02 * (1 + 1e-9),
                  "one setpoint moved J6 %.4f rad", fabs(R.st.q[j6] - before));
    ck_assert_msg(R.worst_step <= 1 + 1e-9, "a setpoint step of %.3f x vel_max * 20 ms",
                  R.worst_step);
}
END_TEST

/* Finding 6: streaming at and around a joint limit, random tick spacing:
 * the setpoints sent never pass the limit and never ask for more than the
 * acceleration limit (computed from the setpoints, not the executor's v). */
START_TEST(near_the_joint_limits)
{
    srand(777 + (unsigned)_i);
    int j6 = 5;
    double top = R.cfg.model.q_max[j6];
    R.st.q[j6] = top - 0.15;
    start_session(1);
    double q[6];
    memcpy(q, R.st.q, sizeof q);
    double worst_over = 0;
    tick_dt(TICK_US);
    for (int k = 0; k < 4000; k++) {
        if (k % 10 == 0)
            heartbeat(R.sender);
        if (k % 3 == 0) {
            /* Mostly the limit itself, sometimes back off and return. */
            double want = rand() % 4 ? top : top - 0.19 * rand() / RAND_MAX;
            double nq = fmin(top, fmax(want, q[j6] - 0.19));
            if (fabs(nq - q[j6]) < 0.2) {
                q[j6] = nq;
                if (send_q(q) != 0)
                    ck_abort_msg("refused: %s", R.last.note);
            }
        }
        int64_t dt_us = 2 * MS + rand() % (10 * MS);
        tick_dt(dt_us);
        ck_assert_msg(stream_active(R.s), "stopped at tick %d: %s", k, R.last.note);
        worst_over = fmax(worst_over, R.st.q[j6] - top);
    }
    ck_assert_msg(worst_over <= 0, "J6 %.3g rad past its limit", worst_over);
    ck_assert_msg(R.worst_a <= 1 + 1e-9, "acceleration %.6f x acc_max", R.worst_a);
    ck_assert_msg(R.worst_v > 0.1, "not exercised (peak %.3f x vel_max)", R.worst_v);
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
    {"replay", EXEC_ERR_STREAM_ORDER},     {"older_session", EXEC_ERR_STREAM_ORDER},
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
    } else if (!strcmp(b->name, "older_session")) {
        /* (a NEWER session from the holder ends this one: see
         * a_new_session_while_active_stops_the_old_one) */
        m.session_id = 0;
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
    /* Finding 7: the session starts from rest, as the smoother assumes. */
    {"arm_moving", EXEC_ERR_ROBOT_NOT_READY},
    {"controller_moving", EXEC_ERR_ROBOT_NOT_READY},
    {"late", EXEC_ERR_STREAM_STALE},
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
    } else if (!strcmp(r->name, "arm_moving")) {
        R.st.qd[1] = 0.3; /* coasting after the last STOP, say */
    } else if (!strcmp(r->name, "controller_moving")) {
        R.st.flags |= WIRE_FLAG_MOVING;
    } else if (!strcmp(r->name, "late")) {
        m.sign_utime -= R.cfg.max_age_us + 1;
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

/* The lease as TARS_STATUS publishes it (stream_lease, the same fields as
 * the executor's exec_lease): the session's holder while it is active
 * (expires -1, age since the session took it), then the grace counting
 * down, then free; a second session inside the grace keeps the age. */
START_TEST(the_published_lease_names_the_session_holder)
{
    exec_lease_t l;
    stream_lease(R.s, R.now, &l);
    ck_assert_str_eq(l.holder, "");
    ck_assert_int_eq(l.age_us, 0);
    ck_assert_int_eq(l.expires_in_us, 0);
    const int64_t t0 = R.now;
    start_session(1);
    stream_for(300, sine_j1);
    stream_lease(R.s, R.now, &l);
    ck_assert_str_eq(l.holder, "op1");
    ck_assert_int_eq(l.expires_in_us, -1);
    ck_assert_int_eq(l.age_us, R.now - t0);
    tars_teleop_t rel = target_msg("op1", 1, ++R.seq, R.st.q, false);
    send_msg(&rel);
    ck_assert(!stream_active(R.s));
    const int64_t ended = R.now;
    for (int k = 0; k < 100; k++) /* 500 ms of ticks, the arm at rest */
        tick_dt(TICK_US);
    stream_lease(R.s, R.now, &l);
    ck_assert_str_eq(l.holder, "op1");
    ck_assert_int_eq(l.expires_in_us, R.cfg.lease_grace_us - (R.now - ended));
    ck_assert_int_eq(l.age_us, R.now - t0);
    /* op1 again inside the grace (released, pressed): the same lease. */
    start_session(2);
    stream_lease(R.s, R.now, &l);
    ck_assert_int_eq(l.expires_in_us, -1);
    ck_assert_int_eq(l.age_us, R.now - t0);
    rel = target_msg("op1", 2, ++R.seq, R.st.q, false);
    send_msg(&rel);
    R.now += R.cfg.lease_grace_us;
    stream_lease(R.s, R.now, &l);
    ck_assert_str_eq(l.holder, "");
    ck_assert_int_eq(l.age_us, 0);
    ck_assert_int_eq(l.expires_in_us, 0);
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
    tcase_add_loop_test(t, lost_datagrams_stop_the_session, 0, 4);
    tcase_add_test(t, deadman_release_stops);
    tcase_add_loop_test(t, a_lost_release_still_stops, 0, 2);
    tcase_add_test(t, a_new_session_while_active_stops_the_old_one);
    tcase_add_test(t, late_targets_are_refused);
    tcase_add_loop_test(t, a_controller_not_executing_ends_the_session, 0, 4);
    tcase_add_test(t, a_release_from_another_station_does_not_unlock);
    tcase_add_test(t, a_stalled_tick_is_not_a_jump);
    tcase_add_loop_test(t, near_the_joint_limits, 0, 5);
    tcase_add_test(t, heartbeat_loss_at_exactly_200_ms);
    tcase_add_test(t, heartbeats_from_others_do_not_count);
    tcase_add_loop_test(t, protective_stops, 0, 5);
    tcase_add_loop_test(t, every_breach_is_refused_with_its_reason, 0,
                        (int)(sizeof BREACHES / sizeof BREACHES[0]));
    tcase_add_loop_test(t, session_start_refusals, 0,
                        (int)(sizeof START_REFUSALS / sizeof START_REFUSALS[0]));
    tcase_add_test(t, smoothed_path_leaving_the_box_stops);
    tcase_add_test(t, plans_are_refused_while_streaming);
    tcase_add_test(t, the_published_lease_names_the_session_holder);
    tcase_add_test(t, disable_from_the_holder_stops);
    tcase_add_test(t, names_and_config);
    suite_add_tcase(s, t);
    return s;
}

int main(void)
{
    return tars_check_run(suite());
}
