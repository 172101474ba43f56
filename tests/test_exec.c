/* Check suite of server/exec: the executor as a pure state machine. Time is
 * injected and the robot is a few lines of simulation in this file, so every
 * transition, stop and timing edge is exact (no threads, devices or LCM).
 *
 * The simulated arm tracks each setpoint with a first-order lag (as the
 * emulator does), or not at all for a stuck joint. */
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "exec.h"
#include "plan.h"
#include "tars_plan_status_t.h"
#include "wire.h"

#define MS 1000LL
#define TICK_US (5 * MS) /* the 200 Hz control rate of tars-server */

/* good.yaml of tests/data/plans: 3 waypoints, 3 s, valid from q = 0. */
static const double T3[3] = {0.0, 1.5, 3.0};
static const double Q3[3][6] = {
    {0, 0, 0, 0, 0, 0}, {0.6, 0.2, -0.3, 0, 0.4, 0}, {1.2, 0, 0, 0, 0, 0.5}};
static const double G3[3] = {1, 1, 0};

typedef struct {
    tars_plan_t msg;
    double t[3], g[3], rows[3][6], *q[3];
    char sender[64], robot[32];
} plan_msg_t;

static void make_plan(plan_msg_t *m, const char *sender, int64_t id)
{
    memset(m, 0, sizeof *m);
    snprintf(m->sender, sizeof m->sender, "%s", sender);
    snprintf(m->robot, sizeof m->robot, "puma560");
    memcpy(m->t, T3, sizeof T3);
    memcpy(m->g, G3, sizeof G3);
    memcpy(m->rows, Q3, sizeof Q3);
    for (int k = 0; k < 3; k++)
        m->q[k] = m->rows[k];
    m->msg.sender = m->sender;
    m->msg.robot = m->robot;
    m->msg.plan_id = id;
    m->msg.num_joints = 6;
    m->msg.num_points = 3;
    m->msg.t = m->t;
    m->msg.q = m->q;
    m->msg.gripper = m->g;
}

static tars_command_t command(const char *sender, int8_t what)
{
    tars_command_t c;
    memset(&c, 0, sizeof c);
    c.sender = (char *)sender;
    c.command = what;
    return c;
}

/* ------------------------------------------------------------ fixture */

typedef struct {
    exec_t *x;
    int64_t now;
    robot_state_t st; /* the arm as measured */
    double target[6]; /* last setpoint it received */
    bool have_target;
    double lag_s;    /* first-order lag, 0 = perfect tracking */
    double bias[6];  /* the arm settles this far from its setpoint (per joint) */
    int stuck_joint; /* -1 none */
    int setpoints, stops, enables;
    double last_sp[6];
    exec_out_t last;       /* the latest output, whatever it held */
    exec_status_t st_last; /* the latest status published */
} rig_t;

static rig_t R;

static void apply(const exec_out_t *o)
{
    R.last = *o;
    if (o->status)
        R.st_last = o->st;
    ck_assert_msg(!(o->stop && o->setpoint), "STOP and a setpoint in one output");
    if (o->stop) {
        R.stops++;
        R.have_target = false; /* the controller halts at its position */
    }
    if (o->enable)
        R.enables++;
    if (o->setpoint) {
        R.setpoints++;
        memcpy(R.target, o->q, sizeof R.target);
        memcpy(R.last_sp, o->q, sizeof R.last_sp);
        R.have_target = true;
    }
}

static void setup(void)
{
    memset(&R, 0, sizeof R);
    exec_config_t cfg;
    exec_config_default(&cfg);
    R.x = exec_create(&cfg);
    ck_assert_ptr_nonnull(R.x);
    R.now = 1000000;
    R.stuck_joint = -1;
    R.st.flags = WIRE_FLAG_ENABLED;
    R.st.host_us = R.now;
    exec_out_t o;
    exec_on_link(R.x, ROBOT_LINK_OK, R.now, &o);
    ck_assert(o.stop); /* stop on connect */
    apply(&o);
}

static void teardown(void)
{
    exec_destroy(R.x);
}

/* Advances the simulated arm and the clock by dt, then ticks. */
static void step(int64_t dt_us)
{
    R.now += dt_us;
    double dt = dt_us * 1e-6;
    if (R.have_target) {
        for (int j = 0; j < 6; j++) {
            if (j == R.stuck_joint)
                continue;
            double a = R.lag_s > 0 ? 1 - exp(-dt / R.lag_s) : 1;
            R.st.q[j] += a * (R.target[j] + R.bias[j] - R.st.q[j]);
        }
    }
    R.st.host_us = R.now;
    exec_out_t o;
    exec_tick(R.x, R.now, &R.st, &o);
    apply(&o);
}

static void heartbeat(const char *who)
{
    tars_command_t c = command(who, TARS_COMMAND_T_HEARTBEAT);
    exec_out_t o;
    exec_on_command(R.x, &c, R.now, &o);
    apply(&o);
}

/* Runs for ms with heartbeats from `who` every 50 ms (NULL: none). */
static void run(int ms, const char *who)
{
    for (int64_t t = 0; t < ms * MS; t += TICK_US) {
        if (who && (t % (50 * MS)) == 0)
            heartbeat(who);
        step(TICK_US);
    }
}

static int cmd(const char *who, int8_t what)
{
    tars_command_t c = command(who, what);
    exec_out_t o;
    int rc = exec_on_command(R.x, &c, R.now, &o);
    apply(&o);
    return rc;
}

static exec_out_t send_plan(const char *who, int64_t id)
{
    static plan_msg_t m;
    make_plan(&m, who, id);
    exec_out_t o;
    exec_on_plan(R.x, &m.msg, R.now, &R.st, &o);
    apply(&o);
    return o;
}

static void start_plan(void)
{
    exec_out_t o = send_plan("op1", 7);
    ck_assert_msg(o.status && o.st.state == TARS_PLAN_STATUS_T_ACCEPTED, "not accepted: %s",
                  o.st.reason);
    ck_assert_int_eq(exec_state(R.x), EXEC_ACCEPTED);
}

/* ------------------------------------------------------------ transitions */

START_TEST(plan_runs_to_completion)
{
    exec_out_t o = send_plan("op1", 7);
    ck_assert(o.status);
    ck_assert_int_eq(o.st.state, TARS_PLAN_STATUS_T_ACCEPTED);
    ck_assert_int_eq(o.st.plan_id, 7);
    ck_assert(o.enable); /* the connect STOP latched the controller: re-arm */
    ck_assert(!o.setpoint);
    ck_assert_str_eq(exec_lease_holder(R.x, R.now), "op1");

    step(TICK_US);
    ck_assert_int_eq(exec_state(R.x), EXEC_EXECUTING);
    ck_assert(R.last.status && R.last.st.state == TARS_PLAN_STATUS_T_EXECUTING);
    ck_assert(R.last.setpoint);

    /* Setpoints are plan_sample at the plan clock. */
    plan_msg_t m;
    make_plan(&m, "op1", 7);
    char err[128];
    plan_t *ref = plan_from_msg(&m.msg, err, sizeof err);
    int statuses = 0;
    for (int i = 0; i < 300; i++) {
        if ((i % 10) == 0)
            heartbeat("op1");
        step(TICK_US);
        statuses += R.last.status;
        if (R.last.setpoint && exec_plan_time(R.x) < 3.0) {
            double q[6];
            plan_sample(ref, exec_plan_time(R.x), q, NULL);
            for (int j = 0; j < 6; j++)
                ck_assert_double_eq_tol(R.last.q[j], q[j], 1e-12);
        }
    }
    ck_assert_int_ge(statuses, 10); /* 10 Hz while executing */
    run(2500, "op1");
    ck_assert_int_eq(exec_state(R.x), EXEC_COMPLETED);
    for (int j = 0; j < 6; j++)
        ck_assert_double_eq_tol(R.st.q[j], Q3[2][j], 0.005);
    int n = R.setpoints;
    run(500, "op1");
    ck_assert_int_eq(R.setpoints, n); /* nothing after COMPLETED */
    plan_destroy(ref);
}
END_TEST

START_TEST(completion_status_reports_full_progress)
{
    start_plan();
    int completed = 0;
    for (int i = 0; i < 1000 && !completed; i++) {
        if ((i % 10) == 0)
            heartbeat("op1");
        step(TICK_US);
        if (R.last.status && R.last.st.state == TARS_PLAN_STATUS_T_COMPLETED)
            completed = 1;
    }
    ck_assert(completed);
    ck_assert_double_eq_tol(R.last.st.progress, 1.0, 1e-12);
    ck_assert_int_eq(R.last.st.waypoint, 1);
    ck_assert_int_eq(R.last.st.reason_code, 0);
}
END_TEST

START_TEST(rejections_name_their_reason)
{
    /* Not at the plan's start: START_STATE (16), nothing changes. */
    R.st.q[0] = 0.05;
    exec_out_t o = send_plan("op1", 3);
    ck_assert_int_eq(o.st.state, TARS_PLAN_STATUS_T_REJECTED);
    ck_assert_int_eq(o.st.reason_code, PLAN_ERR_START_STATE);
    ck_assert_int_eq(exec_state(R.x), EXEC_IDLE);
    ck_assert_ptr_null(exec_lease_holder(R.x, R.now));
    R.st.q[0] = 0;

    /* E-stop active. */
    R.st.flags |= WIRE_FLAG_ESTOP;
    o = send_plan("op1", 3);
    ck_assert_int_eq(o.st.reason_code, EXEC_ERR_ROBOT_NOT_READY);
    ck_assert_ptr_nonnull(strstr(o.st.reason, "emergency stop"));
    R.st.flags &= ~(uint32_t)WIRE_FLAG_ESTOP;

    /* Stale measurement. */
    R.now += 100 * MS;
    o = send_plan("op1", 3);
    ck_assert_int_eq(o.st.reason_code, EXEC_ERR_ROBOT_NOT_READY);
    ck_assert_ptr_nonnull(strstr(o.st.reason, "ms old"));
    R.st.host_us = R.now;

    /* Link in fault. */
    exec_on_link(R.x, ROBOT_LINK_FAULT, R.now, &o);
    o = send_plan("op1", 3);
    ck_assert_int_eq(o.st.reason_code, EXEC_ERR_ROBOT_NOT_READY);
    exec_on_link(R.x, ROBOT_LINK_OK, R.now, &o);

    /* A validation rule: too fast. */
    static plan_msg_t m;
    make_plan(&m, "op1", 4);
    m.t[1] = 0.2;
    m.t[2] = 0.4;
    exec_on_plan(R.x, &m.msg, R.now, &R.st, &o);
    ck_assert_int_eq(o.st.state, TARS_PLAN_STATUS_T_REJECTED);
    ck_assert_int_eq(o.st.reason_code, PLAN_ERR_VELOCITY);
    ck_assert_int_eq(o.st.plan_id, 4);

    /* Not convertible at all (robot name too long). */
    make_plan(&m, "op1", 5);
    static char longname[100];
    memset(longname, 'x', 99);
    m.msg.robot = longname;
    exec_on_plan(R.x, &m.msg, R.now, &R.st, &o);
    ck_assert_int_eq(o.st.reason_code, EXEC_ERR_BAD_PLAN);

    /* Busy: a second plan while one runs, even from the holder. */
    start_plan();
    step(TICK_US);
    o = send_plan("op1", 8);
    ck_assert_int_eq(o.st.state, TARS_PLAN_STATUS_T_REJECTED);
    ck_assert_int_eq(o.st.reason_code, EXEC_ERR_BUSY);
    ck_assert_int_eq(o.st.plan_id, 8);
    ck_assert_int_eq(exec_state(R.x), EXEC_EXECUTING);
    ck_assert(!o.stop && !o.setpoint);
    ck_assert_ptr_nonnull(o.note);
    ck_assert_str_ne(o.note, "");
}
END_TEST

START_TEST(no_state_yet_is_not_ready)
{
    plan_msg_t m;
    make_plan(&m, "op1", 1);
    exec_out_t o;
    exec_on_plan(R.x, &m.msg, R.now, NULL, &o);
    ck_assert_int_eq(o.st.reason_code, EXEC_ERR_ROBOT_NOT_READY);
    ck_assert(!o.enable && !o.setpoint);
}
END_TEST

/* ------------------------------------------------------------ stop */

static const exec_state_t STATES[] = {EXEC_IDLE,      EXEC_ACCEPTED, EXEC_EXECUTING, EXEC_PAUSED,
                                      EXEC_COMPLETED, EXEC_ABORTED,  EXEC_STOPPED};

static void reach(exec_state_t s)
{
    if (s == EXEC_IDLE)
        return;
    start_plan();
    if (s == EXEC_ACCEPTED)
        return;
    run(500, "op1");
    if (s == EXEC_EXECUTING)
        return;
    if (s == EXEC_PAUSED) {
        ck_assert_int_eq(cmd("op1", TARS_COMMAND_T_PAUSE), 0);
        run(100, "op1");
    } else if (s == EXEC_COMPLETED) {
        run(4000, "op1");
    } else if (s == EXEC_ABORTED) {
        run(300, NULL); /* heartbeat lost */
    } else if (s == EXEC_STOPPED) {
        cmd("someone", TARS_COMMAND_T_STOP);
    }
    ck_assert_int_eq(exec_state(R.x), s);
}

START_TEST(stop_in_every_state)
{
    exec_state_t s = STATES[_i];
    reach(s);
    int stops = R.stops;
    /* From a client that does not hold the lease: stop always wins. */
    ck_assert_int_eq(cmd("observer", TARS_COMMAND_T_STOP), 0);
    ck_assert_int_eq(R.stops, stops + 1);
    ck_assert(R.last.stop && !R.last.setpoint);
    ck_assert(R.last.status);
    ck_assert_int_eq(R.last.st.state, TARS_PLAN_STATUS_T_STOPPED);
    ck_assert_int_eq(R.last.st.reason_code, EXEC_ERR_STOP_COMMAND);
    ck_assert_ptr_nonnull(strstr(R.last.st.reason, "observer"));
    ck_assert_int_eq(exec_state(R.x), EXEC_STOPPED);
    int n = R.setpoints;
    run(2000, "op1");
    ck_assert_int_eq(R.setpoints, n);
    /* A RESUME does not bring it back either. */
    cmd("op1", TARS_COMMAND_T_RESUME);
    run(200, "op1");
    ck_assert_int_eq(R.setpoints, n);
    ck_assert_int_eq(exec_state(R.x), EXEC_STOPPED);
}
END_TEST

START_TEST(new_plan_after_stop_re_arms_the_controller)
{
    reach(EXEC_EXECUTING);
    cmd("op1", TARS_COMMAND_T_STOP);
    R.now += 3000 * MS; /* past the lease grace */
    R.st.host_us = R.now;
    /* The plan must start where the arm stopped. */
    static plan_msg_t m;
    make_plan(&m, "op2", 9);
    for (int k = 0; k < 3; k++)
        for (int j = 0; j < 6; j++)
            m.rows[k][j] = R.st.q[j];
    m.rows[2][0] = R.st.q[0] + 0.2;
    exec_out_t o;
    exec_on_plan(R.x, &m.msg, R.now, &R.st, &o);
    ck_assert_msg(o.st.state == TARS_PLAN_STATUS_T_ACCEPTED, "%s", o.st.reason);
    ck_assert(o.enable); /* explicit new plan + ENABLE */
    apply(&o);
    run(4000, "op2");
    ck_assert_int_eq(exec_state(R.x), EXEC_COMPLETED);
}
END_TEST

/* ------------------------------------------------------------ pause */

START_TEST(pause_and_resume_are_smooth)
{
    exec_config_t cfg;
    exec_config_default(&cfg);
    start_plan();
    double prev[6], prev_v[6] = {0};
    bool have = false;
    int64_t paused_at = 0, resumed_at = 0;
    double tau_paused = 0;
    for (int i = 0; i < 2000 && exec_state(R.x) != EXEC_COMPLETED; i++) {
        if ((i % 10) == 0)
            heartbeat("op1");
        if (i == 100) { /* t = 0.5 s: J1 well under way */
            ck_assert_int_eq(cmd("op1", TARS_COMMAND_T_PAUSE), 0);
            ck_assert_int_eq(R.last.st.state, TARS_PLAN_STATUS_T_PAUSED);
            paused_at = R.now;
        }
        if (i == 700) {
            tau_paused = exec_plan_time(R.x);
            ck_assert_double_eq(exec_time_scale(R.x), 0.0);
            ck_assert_int_eq(cmd("op1", TARS_COMMAND_T_RESUME), 0);
            ck_assert_int_eq(R.last.st.state, TARS_PLAN_STATUS_T_EXECUTING);
            resumed_at = R.now;
        }
        step(TICK_US);
        if (!R.last.setpoint)
            continue;
        if (have) {
            double dt = TICK_US * 1e-6;
            for (int j = 0; j < 6; j++) {
                double v = (R.last.q[j] - prev[j]) / dt;
                ck_assert_msg(fabs(v) <= cfg.model.vel_max[j] * (1 + 1e-9),
                              "J%d step %.6f rad in one tick at i=%d", j + 1, v * dt, i);
                /* Acceleration within the documented bound (1.5 acc_max). */
                double a = (v - prev_v[j]) / dt;
                ck_assert_msg(fabs(a) <= 1.5 * cfg.model.acc_max[j] + 0.05,
                              "J%d acceleration %.3f at i=%d", j + 1, a, i);
                prev_v[j] = v;
            }
        }
        memcpy(prev, R.last.q, sizeof prev);
        have = true;
    }
    ck_assert(paused_at > 0 && resumed_at > 0);
    /* It came to rest within the ramp and resumed the same plan. */
    ck_assert(tau_paused > 0.5 && tau_paused < 3.0);
    ck_assert_int_eq(exec_state(R.x), EXEC_COMPLETED);
    for (int j = 0; j < 6; j++)
        ck_assert_double_eq_tol(R.st.q[j], Q3[2][j], 0.005);
}
END_TEST

START_TEST(paused_arm_holds_still)
{
    start_plan();
    run(500, "op1");
    cmd("op1", TARS_COMMAND_T_PAUSE);
    run(2000, "op1"); /* > the ramp */
    double q[6];
    memcpy(q, R.last_sp, sizeof q);
    run(1000, "op1");
    for (int j = 0; j < 6; j++)
        ck_assert_double_eq(R.last_sp[j], q[j]);
    ck_assert_int_eq(exec_state(R.x), EXEC_PAUSED);
    /* Still checked while paused: heartbeat loss aborts it. */
    run(300, NULL);
    ck_assert_int_eq(exec_state(R.x), EXEC_ABORTED);
}
END_TEST

START_TEST(pause_resume_need_the_right_plan)
{
    ck_assert_int_eq(cmd("op1", TARS_COMMAND_T_PAUSE), EXEC_ERR_NO_PLAN);
    start_plan();
    step(TICK_US);
    tars_command_t c = command("op1", TARS_COMMAND_T_PAUSE);
    c.plan_id = 99;
    exec_out_t o;
    ck_assert_int_eq(exec_on_command(R.x, &c, R.now, &o), EXEC_ERR_NO_PLAN);
    ck_assert_int_eq(exec_state(R.x), EXEC_EXECUTING);
    c.plan_id = 7;
    ck_assert_int_eq(exec_on_command(R.x, &c, R.now, &o), 0);
    ck_assert_int_eq(exec_state(R.x), EXEC_PAUSED);
    ck_assert_int_eq(cmd("op1", TARS_COMMAND_T_HOME), EXEC_ERR_UNSUPPORTED);
}
END_TEST

/* ------------------------------------------------------------ heartbeat */

START_TEST(heartbeat_loss_at_exactly_200_ms)
{
    start_plan();
    step(TICK_US);
    heartbeat("op1");
    int64_t hb = R.now;
    /* 1 ms ticks up to 199 ms after the heartbeat: still moving. */
    for (int i = 0; i < 199; i++) {
        step(MS);
        ck_assert_int_eq(exec_state(R.x), EXEC_EXECUTING);
    }
    ck_assert_int_eq(R.now - hb, 199 * MS);
    step(MS); /* 200 ms: the limit itself still passes */
    ck_assert_int_eq(exec_state(R.x), EXEC_EXECUTING);
    int n = R.setpoints;
    step(MS); /* 201 ms */
    ck_assert_int_eq(exec_state(R.x), EXEC_ABORTED);
    ck_assert(R.last.stop && !R.last.setpoint);
    ck_assert_int_eq(R.last.st.reason_code, EXEC_ERR_HEARTBEAT_LOST);
    ck_assert_int_eq(R.last.st.state, TARS_PLAN_STATUS_T_ABORTED);
    ck_assert_int_eq(R.setpoints, n);
    run(500, "op1"); /* a late heartbeat does not restart anything */
    ck_assert_int_eq(R.setpoints, n);
}
END_TEST

START_TEST(heartbeats_from_others_do_not_count)
{
    start_plan();
    ck_assert_int_eq(cmd("intruder", TARS_COMMAND_T_HEARTBEAT), EXEC_ERR_LEASE_HELD);
    run(300, "intruder");
    ck_assert_int_eq(exec_state(R.x), EXEC_ABORTED);
    ck_assert_int_eq(R.st_last.reason_code, EXEC_ERR_HEARTBEAT_LOST);
}
END_TEST

/* ------------------------------------------------------------ following */

START_TEST(lagging_arm_is_not_a_following_error)
{
    R.lag_s = 0.015; /* the emulator's servo lag */
    start_plan();
    run(4000, "op1");
    ck_assert_int_eq(exec_state(R.x), EXEC_COMPLETED);
}
END_TEST

START_TEST(stuck_joint_aborts)
{
    R.lag_s = 0.015;
    R.stuck_joint = 0;
    start_plan();
    run(4000, "op1");
    ck_assert_int_eq(exec_state(R.x), EXEC_ABORTED);
    ck_assert_int_eq(R.st_last.reason_code, EXEC_ERR_FOLLOWING);
    ck_assert_ptr_nonnull(strstr(R.st_last.reason, "J1"));
    /* Caught early: J1 got nowhere near its 1.2 rad target. */
    ck_assert_double_lt(R.last_sp[0], 0.3);
}
END_TEST

/* ------------------------------------------------------------ e-stop, link */

START_TEST(estop_is_mirrored_and_nothing_restarts)
{
    start_plan();
    run(500, "op1");
    R.st.flags = WIRE_FLAG_ESTOP; /* drives drop */
    step(TICK_US);
    ck_assert_int_eq(exec_state(R.x), EXEC_ABORTED);
    ck_assert(R.last.stop && !R.last.setpoint);
    ck_assert_int_eq(R.last.st.reason_code, EXEC_ERR_ESTOP);
    int n = R.setpoints;
    run(500, "op1");
    R.st.flags = 0; /* reset: released, drives still off */
    step(TICK_US);
    ck_assert(R.last.status);
    ck_assert_int_eq(R.last.st.state, TARS_PLAN_STATUS_T_ABORTED);
    ck_assert_ptr_nonnull(strstr(R.last.st.reason, "released"));
    ck_assert(!R.last.enable && !R.last.setpoint);
    run(1000, "op1");
    ck_assert_int_eq(R.setpoints, n);
    ck_assert_int_eq(R.enables, 1); /* only the one for the first plan */
}
END_TEST

START_TEST(estop_while_idle_is_reported)
{
    R.st.flags |= WIRE_FLAG_ESTOP;
    step(TICK_US);
    ck_assert(R.last.status && R.last.stop);
    ck_assert_int_eq(R.last.st.reason_code, EXEC_ERR_ESTOP);
    ck_assert_int_eq(R.setpoints, 0);
}
END_TEST

START_TEST(link_fault_aborts_and_reconnect_stops)
{
    start_plan();
    run(500, "op1");
    exec_out_t o;
    exec_on_link(R.x, ROBOT_LINK_FAULT, R.now, &o);
    apply(&o);
    ck_assert_int_eq(exec_state(R.x), EXEC_ABORTED);
    ck_assert_int_eq(o.st.reason_code, EXEC_ERR_LINK_FAULT);
    int n = R.setpoints;
    run(300, "op1");
    exec_on_link(R.x, ROBOT_LINK_OK, R.now, &o);
    ck_assert(o.stop); /* STOP first on reconnect */
    apply(&o);
    run(1000, "op1");
    ck_assert_int_eq(R.setpoints, n);
}
END_TEST

START_TEST(stale_state_aborts)
{
    start_plan();
    run(200, "op1");
    /* States stop arriving but ticks go on (a timer tick). */
    int64_t last = R.st.host_us;
    for (int i = 0; i < 20 && exec_state(R.x) == EXEC_EXECUTING; i++) {
        R.now += 5 * MS;
        heartbeat("op1");
        exec_out_t o;
        exec_tick(R.x, R.now, &R.st, &o);
        apply(&o);
    }
    ck_assert_int_eq(exec_state(R.x), EXEC_ABORTED);
    ck_assert_int_eq(R.st_last.reason_code, EXEC_ERR_LINK_FAULT);
    ck_assert_int_le(R.now - last, 55 * MS);
}
END_TEST

/* ------------------------------------------------------------ lease */

START_TEST(lease_refuses_others_but_not_their_stop)
{
    const int64_t t0 = R.now;
    exec_lease_t l;
    exec_lease(R.x, R.now, &l);
    ck_assert_str_eq(l.holder, "");
    ck_assert_int_eq(l.expires_in_us, 0);
    start_plan();
    step(TICK_US);
    /* What TARS_STATUS publishes: op1, held while the plan is active. */
    exec_lease(R.x, R.now, &l);
    ck_assert_str_eq(l.holder, "op1");
    ck_assert_int_eq(l.age_us, R.now - t0);
    ck_assert_int_eq(l.expires_in_us, -1);
    exec_out_t o = send_plan("op2", 11);
    ck_assert_int_eq(o.st.state, TARS_PLAN_STATUS_T_REJECTED);
    ck_assert_int_eq(o.st.reason_code, EXEC_ERR_LEASE_HELD);
    ck_assert_ptr_nonnull(strstr(o.st.reason, "op1"));
    ck_assert_int_eq(cmd("op2", TARS_COMMAND_T_PAUSE), EXEC_ERR_LEASE_HELD);
    ck_assert_int_eq(cmd("op2", TARS_COMMAND_T_ENABLE), EXEC_ERR_LEASE_HELD);
    ck_assert_int_eq(cmd("op2", TARS_COMMAND_T_DISABLE), EXEC_ERR_LEASE_HELD);
    ck_assert_ptr_nonnull(strstr(R.last.note, "LEASE_HELD"));
    ck_assert_int_eq(exec_state(R.x), EXEC_EXECUTING);
    run(4000, "op1");
    ck_assert_int_eq(exec_state(R.x), EXEC_COMPLETED);
    /* Grace after the plan: still op1's. */
    o = send_plan("op2", 12);
    ck_assert_int_eq(o.st.reason_code, EXEC_ERR_LEASE_HELD);
    exec_lease(R.x, R.now, &l);
    ck_assert_str_eq(l.holder, "op1");
    ck_assert_int_eq(l.age_us, R.now - t0);
    ck_assert_int_gt(l.expires_in_us, 0);
    ck_assert_int_le(l.expires_in_us, 2000 * MS);
    R.now += l.expires_in_us - 1;
    exec_lease(R.x, R.now, &l);
    ck_assert_str_eq(l.holder, "op1");
    ck_assert_int_eq(l.expires_in_us, 1);
    R.now += 1;
    exec_lease(R.x, R.now, &l);
    ck_assert_str_eq(l.holder, "");
    ck_assert_int_eq(l.age_us, 0);
    R.now += 2500 * MS;
    R.st.host_us = R.now;
    ck_assert_ptr_null(exec_lease_holder(R.x, R.now));
    /* Lease free; the plan starts at q = 0 but the arm is at the end: the
     * validator (not the lease) refuses it now. */
    o = send_plan("op2", 12);
    ck_assert_int_eq(o.st.reason_code, PLAN_ERR_START_STATE);
}
END_TEST

/* ------------------------------------------------------------ plan identity */

START_TEST(exactly_the_validated_plan_runs)
{
    static plan_msg_t m;
    make_plan(&m, "op1", 7);
    exec_out_t o;
    exec_on_plan(R.x, &m.msg, R.now, &R.st, &o);
    apply(&o);
    ck_assert_int_eq(o.st.state, TARS_PLAN_STATUS_T_ACCEPTED);
    uint8_t h[32];
    memcpy(h, o.st.plan_hash, 32);

    /* Reference: an independent copy of the original payload. */
    plan_msg_t orig;
    make_plan(&orig, "op1", 7);
    char err[128];
    plan_t *ref = plan_from_msg(&orig.msg, err, sizeof err);
    uint8_t href[32];
    plan_hash(ref, href);
    ck_assert_mem_eq(h, href, 32);

    /* The caller's message is mangled after acceptance (a decoder buffer
     * reused, an attacker racing): nothing the executor does changes. */
    for (int k = 0; k < 3; k++)
        for (int j = 0; j < 6; j++)
            m.rows[k][j] = 2.0;
    m.t[2] = 0.1;
    m.msg.num_points = 2;
    m.msg.plan_id = 666;
    for (int i = 0; i < 400; i++) {
        if ((i % 10) == 0)
            heartbeat("op1");
        step(TICK_US);
        if (R.last.status) {
            ck_assert_mem_eq(R.last.st.plan_hash, href, 32);
            ck_assert_int_eq(R.last.st.plan_id, 7);
        }
        if (R.last.setpoint && exec_plan_time(R.x) < 3.0) {
            double q[6];
            plan_sample(ref, exec_plan_time(R.x), q, NULL);
            for (int j = 0; j < 6; j++)
                ck_assert_double_eq_tol(R.last.q[j], q[j], 1e-12);
        }
    }
    plan_destroy(ref);
}
END_TEST

/* ------------------------------------------------------------ reason codes */

/* A plan pair of the same test: setpoints frozen from here on. */
static void assert_no_more_setpoints(void)
{
    int n = R.setpoints;
    run(500, "op1");
    ck_assert_int_eq(R.setpoints, n);
}

START_TEST(controller_fault_at_acceptance_is_not_ready)
{
    R.st.flags = WIRE_FLAG_ENABLED | WIRE_FLAG_FAULT;
    exec_out_t o = send_plan("op1", 7);
    ck_assert_int_eq(o.st.state, TARS_PLAN_STATUS_T_REJECTED);
    ck_assert_int_eq(o.st.reason_code, EXEC_ERR_ROBOT_NOT_READY);
    ck_assert_msg(strstr(o.st.reason, "FAULT"), "%s", o.st.reason);
    ck_assert(!o.enable && !o.setpoint);
    ck_assert_int_eq(exec_state(R.x), EXEC_IDLE);
    assert_no_more_setpoints();
}
END_TEST

START_TEST(controller_fault_mid_plan_aborts)
{
    start_plan();
    run(500, "op1");
    ck_assert_int_eq(exec_state(R.x), EXEC_EXECUTING);
    int stops = R.stops;
    R.st.flags |= WIRE_FLAG_FAULT;
    step(TICK_US);
    ck_assert_int_eq(exec_state(R.x), EXEC_ABORTED);
    ck_assert_int_eq(R.st_last.reason_code, EXEC_ERR_CONTROLLER_FAULT);
    ck_assert_int_eq(R.stops, stops + 1);
    assert_no_more_setpoints();
}
END_TEST

START_TEST(disable_during_a_plan_stops_and_disables)
{
    start_plan();
    run(500, "op1");
    ck_assert_int_eq(cmd("op1", TARS_COMMAND_T_DISABLE), 0);
    ck_assert(R.last.stop && R.last.disable && !R.last.setpoint);
    ck_assert_int_eq(exec_state(R.x), EXEC_STOPPED);
    ck_assert_int_eq(R.st_last.reason_code, EXEC_ERR_DISABLED);
    ck_assert_msg(strstr(R.st_last.reason, "op1"), "%s", R.st_last.reason);
    assert_no_more_setpoints();
}
END_TEST

/* The arm ends 0.01 rad off on J4 (inside the following error, outside the
 * settle tolerance): the final setpoint is held for 2 s, then NOT_SETTLED. */
START_TEST(not_settled_two_seconds_after_the_end)
{
    R.bias[3] = 0.01;
    start_plan();
    run(3000, "op1");
    int held = R.setpoints;
    run(1900, "op1"); /* the plan's end plus 1.9 s: still holding */
    ck_assert_int_eq(exec_state(R.x), EXEC_EXECUTING);
    ck_assert_int_gt(R.setpoints, held);
    run(300, "op1");
    ck_assert_int_eq(exec_state(R.x), EXEC_ABORTED);
    ck_assert_int_eq(R.st_last.reason_code, EXEC_ERR_NOT_SETTLED);
    ck_assert(R.last.stop || R.stops > 0);
    assert_no_more_setpoints();
}
END_TEST

/* HOME and an unknown command are refused (UNSUPPORTED) and change nothing:
 * the plan goes on to the end. */
START_TEST(unsupported_commands_change_nothing)
{
    start_plan();
    run(500, "op1");
    int stops = R.stops;
    ck_assert_int_eq(cmd("op1", TARS_COMMAND_T_HOME), EXEC_ERR_UNSUPPORTED);
    ck_assert_msg(strstr(R.last.note, "UNSUPPORTED"), "%s", R.last.note);
    ck_assert_int_eq(cmd("op1", 99), EXEC_ERR_UNSUPPORTED);
    ck_assert_int_eq(cmd("op1", -3), EXEC_ERR_UNSUPPORTED);
    ck_assert(!R.last.stop && !R.last.setpoint && !R.last.status);
    ck_assert_int_eq(R.stops, stops);
    ck_assert_int_eq(exec_state(R.x), EXEC_EXECUTING);
    run(4000, "op1");
    ck_assert_int_eq(exec_state(R.x), EXEC_COMPLETED);
}
END_TEST

/* ENABLE re-arms a stopped controller (and only when no plan is active);
 * the next plan then needs no ENABLE of its own. */
START_TEST(enable_re_arms_after_a_stop)
{
    start_plan();
    run(500, "op1");
    int enables = R.enables;
    ck_assert_int_eq(cmd("op1", TARS_COMMAND_T_ENABLE), 0); /* during a plan: nothing */
    ck_assert_int_eq(R.enables, enables);
    cmd("op1", TARS_COMMAND_T_STOP);
    ck_assert_int_eq(cmd("op1", TARS_COMMAND_T_ENABLE), 0);
    ck_assert(R.last.enable && !R.last.setpoint && !R.last.stop);
    ck_assert_int_eq(R.enables, enables + 1);
    ck_assert_int_eq(exec_state(R.x), EXEC_STOPPED); /* re-armed, nothing moves */
    assert_no_more_setpoints();
    static plan_msg_t m;
    make_plan(&m, "op1", 8);
    for (int k = 0; k < 3; k++)
        for (int j = 0; j < 6; j++)
            m.rows[k][j] = R.st.q[j];
    m.rows[2][0] += 0.1;
    exec_out_t o;
    exec_on_plan(R.x, &m.msg, R.now, &R.st, &o);
    ck_assert_msg(o.st.state == TARS_PLAN_STATUS_T_ACCEPTED, "%s", o.st.reason);
    ck_assert(!o.enable);
    apply(&o);
    run(4000, "op1");
    ck_assert_int_eq(exec_state(R.x), EXEC_COMPLETED);
}
END_TEST

/* Two breaches in the same tick: the first in docs/safety.md's order of
 * checks names the abort (link, stale state, controller FAULT, heartbeat,
 * following error). */
START_TEST(two_breaches_follow_the_documented_order)
{
    enum { STALE, FAULT, HEARTBEAT, FOLLOWING };
    static const struct {
        int a, b, want;
    } pairs[] = {{STALE, FAULT, EXEC_ERR_LINK_FAULT},
                 {FAULT, HEARTBEAT, EXEC_ERR_CONTROLLER_FAULT},
                 {FAULT, FOLLOWING, EXEC_ERR_CONTROLLER_FAULT},
                 {HEARTBEAT, FOLLOWING, EXEC_ERR_HEARTBEAT_LOST},
                 {STALE, HEARTBEAT, EXEC_ERR_LINK_FAULT}};
    for (size_t i = 0; i < sizeof pairs / sizeof pairs[0]; i++) {
        teardown();
        setup();
        start_plan();
        run(500, "op1");
        ck_assert_int_eq(exec_state(R.x), EXEC_EXECUTING);
        /* both breaches become true between this tick and the next */
        int64_t next = R.now + TICK_US;
        int which[2] = {pairs[i].a, pairs[i].b};
        robot_state_t st = R.st;
        st.host_us = next;
        for (int k = 0; k < 2; k++) {
            switch (which[k]) {
            case STALE:
                st.host_us = next - 60 * MS;
                break;
            case FAULT:
                st.flags |= WIRE_FLAG_FAULT;
                break;
            case HEARTBEAT: /* below: the tick comes 250 ms late */
                break;
            case FOLLOWING:
                st.q[3] += 0.2;
                break;
            }
        }
        if (which[0] == HEARTBEAT || which[1] == HEARTBEAT)
            next += 250 * MS, st.host_us = which[0] == STALE ? next - 60 * MS : next;
        exec_out_t o;
        exec_tick(R.x, next, &st, &o);
        ck_assert_msg(o.status && o.st.state == EXEC_ABORTED && o.st.reason_code == pairs[i].want,
                      "pair %zu: want %s, got state %d %s: %s", i, exec_code_name(pairs[i].want),
                      o.st.state, exec_code_name(o.st.reason_code), o.st.reason);
        ck_assert(o.stop && !o.setpoint);
    }
}
END_TEST

/* The following-error threshold at its edge: J4's setpoints stay 0 all plan
 * long, so its error is exactly the arm's offset. 1 µrad inside passes the
 * whole plan; 1 µrad outside aborts at once. */
START_TEST(following_error_at_its_edge)
{
    exec_config_t cfg;
    exec_config_default(&cfg);
    for (int outside = 0; outside < 2; outside++) {
        teardown();
        setup();
        R.bias[3] = cfg.following_error_rad + (outside ? 1e-6 : -1e-6);
        start_plan();
        run(2500, "op1");
        if (outside) {
            ck_assert_int_eq(exec_state(R.x), EXEC_ABORTED);
            ck_assert_int_eq(R.st_last.reason_code, EXEC_ERR_FOLLOWING);
            ck_assert_msg(strstr(R.st_last.reason, "J4"), "%s", R.st_last.reason);
            ck_assert_int_le(R.setpoints, 3); /* caught at the first measurement */
        } else {
            ck_assert_msg(exec_state(R.x) == EXEC_EXECUTING, "inside the limit: %s",
                          R.st_last.reason);
        }
    }
}
END_TEST

START_TEST(names_and_config)
{
    ck_assert_str_eq(exec_code_name(EXEC_ERR_HEARTBEAT_LOST), "HEARTBEAT_LOST");
    ck_assert_str_eq(exec_code_name(PLAN_ERR_VELOCITY), "VELOCITY");
    ck_assert_str_eq(exec_code_name(EXEC_ERR_BAD_PLAN), "BAD_PLAN");
    ck_assert_str_eq(exec_code_name(0), "OK");
    ck_assert_str_eq(exec_state_name(EXEC_STOPPED), "STOPPED");
    ck_assert_str_eq(exec_state_name(EXEC_STATUS_REJECTED), "REJECTED");
    exec_config_t c;
    exec_config_default(&c);
    c.heartbeat_timeout_us = 0;
    ck_assert_ptr_null(exec_create(&c));
    exec_destroy(NULL);
}
END_TEST

static Suite *suite(void)
{
    Suite *s = suite_create("exec");
    TCase *t = tcase_create("executor");
    tcase_add_checked_fixture(t, setup, teardown);
    tcase_set_timeout(t, 30);
    tcase_add_test(t, plan_runs_to_completion);
    tcase_add_test(t, completion_status_reports_full_progress);
    tcase_add_test(t, rejections_name_their_reason);
    tcase_add_test(t, no_state_yet_is_not_ready);
    tcase_add_loop_test(t, stop_in_every_state, 0, (int)(sizeof STATES / sizeof STATES[0]));
    tcase_add_test(t, new_plan_after_stop_re_arms_the_controller);
    tcase_add_test(t, pause_and_resume_are_smooth);
    tcase_add_test(t, paused_arm_holds_still);
    tcase_add_test(t, pause_resume_need_the_right_plan);
    tcase_add_test(t, heartbeat_loss_at_exactly_200_ms);
    tcase_add_test(t, heartbeats_from_others_do_not_count);
    tcase_add_test(t, lagging_arm_is_not_a_following_error);
    tcase_add_test(t, stuck_joint_aborts);
    tcase_add_test(t, estop_is_mirrored_and_nothing_restarts);
    tcase_add_test(t, estop_while_idle_is_reported);
    tcase_add_test(t, link_fault_aborts_and_reconnect_stops);
    tcase_add_test(t, stale_state_aborts);
    tcase_add_test(t, lease_refuses_others_but_not_their_stop);
    tcase_add_test(t, exactly_the_validated_plan_runs);
    tcase_add_test(t, controller_fault_at_acceptance_is_not_ready);
    tcase_add_test(t, controller_fault_mid_plan_aborts);
    tcase_add_test(t, disable_during_a_plan_stops_and_disables);
    tcase_add_test(t, not_settled_two_seconds_after_the_end);
    tcase_add_test(t, unsupported_commands_change_nothing);
    tcase_add_test(t, enable_re_arms_after_a_stop);
    tcase_add_test(t, two_breaches_follow_the_documented_order);
    tcase_add_test(t, following_error_at_its_edge);
    tcase_add_test(t, names_and_config);
    suite_add_tcase(s, t);
    return s;
}

int main(void)
{
    SRunner *sr = srunner_create(suite());
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed ? 1 : 0;
}
