/* Check suite of server/plan: the interpolation, every validation rule with
 * its boundary, NaN/Inf, the plan hash, the C FK against the client's
 * tars-kin, and the tars-plan validate CLI on tests/data/plans/. */
#include "plan.h"

#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>

#define DEG (M_PI / 180.0)

static robot_model_t g_model;
static plan_rules_t g_rules;

static void setup(void)
{
    robot_model_puma560(&g_model);
    plan_rules_default(&g_rules);
}

/* A plan from n rows of {t, q1..q6}; gripper 0.5. */
static plan_t *mk(int n, const double rows[][7])
{
    plan_t *p = plan_create(6, n);
    ck_assert_ptr_nonnull(p);
    snprintf(p->robot, sizeof p->robot, "puma560");
    p->plan_id = 1;
    for (int k = 0; k < n; k++) {
        p->t[k] = rows[k][0];
        for (int j = 0; j < 6; j++)
            plan_q(p, k)[j] = rows[k][1 + j];
        p->gripper[k] = 0.5;
    }
    return p;
}

/* Joint j from a to b in T seconds, others 0 (the qz pose). */
static plan_t *move1(int j, double a, double b, double T)
{
    double rows[2][7] = {{0}, {T}};
    rows[0][1 + j] = a;
    rows[1][1 + j] = b;
    return mk(2, rows);
}

static plan_code_t check(const plan_t *p, const double *qm, plan_verdict_t *v)
{
    return plan_validate(&g_rules, &g_model, p, qm, v);
}

#define ASSERT_CODE(p, qm, want)                                                                   \
    do {                                                                                           \
        plan_verdict_t v_;                                                                         \
        plan_code_t c_ = check((p), (qm), &v_);                                                    \
        if (c_ != (want))                                                                          \
            ck_abort_msg("expected %s, got %s: %s", plan_code_name(want), plan_code_name(c_),      \
                         v_.reason);                                                               \
    } while (0)

START_TEST(valid_plan_accepted)
{
    const double rows[3][7] = {
        {0, 0, 0, 0, 0, 0, 0}, {1.5, 0.6, 0.2, -0.3, 0, 0.4, 0}, {3.0, 1.2, 0, 0, 0, 0, 0.5}};
    plan_t *p = mk(3, rows);
    plan_verdict_t v;
    ck_assert_int_eq(check(p, NULL, &v), PLAN_OK);
    ck_assert_str_eq(v.reason, "OK");
    ck_assert_double_eq(v.duration, 3.0);
    ck_assert(v.peak_tool_speed > 0.05 && v.peak_tool_speed < 1.0);
    ck_assert(v.peak_vel_ratio > 0 && v.peak_vel_ratio <= 1.0);
    ck_assert_int_ge(v.samples, 1500); /* 3 s at 2 ms */
    double qm[6] = {0.005, -0.005, 0, 0, 0, 0};
    ck_assert_int_eq(check(p, qm, &v), PLAN_OK);
    plan_destroy(p);
}
END_TEST

START_TEST(joint_count)
{
    plan_t *p = plan_create(5, 2);
    snprintf(p->robot, sizeof p->robot, "puma560");
    p->t[1] = 1.0;
    ASSERT_CODE(p, NULL, PLAN_ERR_JOINT_COUNT);
    plan_destroy(p);
}
END_TEST

START_TEST(robot_name)
{
    plan_t *p = move1(0, 0, 0.1, 1);
    snprintf(p->robot, sizeof p->robot, "puma560x");
    ASSERT_CODE(p, NULL, PLAN_ERR_ROBOT);
    plan_destroy(p);
}
END_TEST

START_TEST(too_few_and_too_many_points)
{
    const double one[1][7] = {{0}};
    plan_t *p = mk(1, one);
    ASSERT_CODE(p, NULL, PLAN_ERR_TOO_FEW_POINTS);
    plan_destroy(p);
    const double four[4][7] = {{0}, {1}, {2}, {3}};
    p = mk(4, four);
    g_rules.max_points = 4;
    ASSERT_CODE(p, NULL, PLAN_OK);
    g_rules.max_points = 3;
    ASSERT_CODE(p, NULL, PLAN_ERR_TOO_MANY_POINTS);
    plan_destroy(p);
}
END_TEST

/* NaN, +Inf and -Inf in every number of the plan. */
START_TEST(not_finite_anywhere)
{
    const double bad[3] = {NAN, INFINITY, -INFINITY};
    const double rows[3][7] = {
        {0, 0, 0, 0, 0, 0, 0}, {1, 0.1, 0, 0, 0, 0, 0}, {2, 0.2, 0, 0, 0, 0, 0}};
    for (int b = 0; b < 3; b++) {
        for (int k = 0; k < 3; k++) {
            for (int f = 0; f < 8; f++) { /* 0 = t, 1..6 = q, 7 = gripper */
                plan_t *p = mk(3, rows);
                if (f == 0)
                    p->t[k] = bad[b];
                else if (f == 7)
                    p->gripper[k] = bad[b];
                else
                    plan_q(p, k)[f - 1] = bad[b];
                plan_verdict_t v;
                if (check(p, NULL, &v) != PLAN_ERR_NOT_FINITE)
                    ck_abort_msg("%g at waypoint %d field %d: %s", bad[b], k, f, v.reason);
                plan_destroy(p);
            }
        }
        plan_t *p = mk(3, rows);
        double qm[6] = {0, 0, 0, 0, 0, 0};
        qm[3] = bad[b]; /* a broken measurement never passes the start check */
        ASSERT_CODE(p, qm, PLAN_ERR_START_STATE);
        plan_destroy(p);
    }
}
END_TEST

START_TEST(time_rules)
{
    const double late[2][7] = {{0.1}, {1}};
    plan_t *p = mk(2, late);
    ASSERT_CODE(p, NULL, PLAN_ERR_TIME_START);
    plan_destroy(p);
    const double equal[3][7] = {{0}, {1}, {1}};
    p = mk(3, equal);
    ASSERT_CODE(p, NULL, PLAN_ERR_TIME_ORDER);
    plan_destroy(p);
    const double back[3][7] = {{0}, {1}, {0.5}};
    p = mk(3, back);
    ASSERT_CODE(p, NULL, PLAN_ERR_TIME_ORDER);
    plan_destroy(p);
    const double neg[2][7] = {{0}, {-1}};
    p = mk(2, neg);
    ASSERT_CODE(p, NULL, PLAN_ERR_TIME_ORDER);
    plan_destroy(p);
}
END_TEST

START_TEST(too_long)
{
    plan_t *p = move1(0, 0, 0.1, 10.0);
    g_rules.max_duration_s = 10.0;
    ASSERT_CODE(p, NULL, PLAN_OK);
    p->t[1] = 10.001;
    ASSERT_CODE(p, NULL, PLAN_ERR_TOO_LONG);
    plan_destroy(p);
}
END_TEST

/* Every joint, both ends: exactly at the limit passes, 1 µrad beyond fails. */
START_TEST(joint_limits_boundary)
{
    for (int a = 0; a < 3; a++) /* isolate the joint rule from the workspace box */
        g_rules.workspace_min[a] = -10, g_rules.workspace_max[a] = 10;
    for (int j = 0; j < 6; j++) {
        for (int end = 0; end < 2; end++) {
            double lim = end ? g_model.q_max[j] : g_model.q_min[j];
            double beyond = end ? lim + 1e-6 : lim - 1e-6;
            plan_t *p = move1(j, 0, lim, 8.0);
            plan_verdict_t v;
            if (check(p, NULL, &v) != PLAN_OK)
                ck_abort_msg("J%d at its limit %.6f rejected: %s", j + 1, lim, v.reason);
            plan_q(p, 1)[j] = beyond;
            ck_assert_int_eq(check(p, NULL, &v), PLAN_ERR_JOINT_LIMIT);
            ck_assert_int_eq(v.joint, j);
            ck_assert_int_eq(v.waypoint, 1);
            char want[8];
            snprintf(want, sizeof want, "J%d", j + 1);
            ck_assert_ptr_nonnull(strstr(v.reason, want));
            ck_assert_ptr_nonnull(strstr(v.reason, "waypoint 1"));
            plan_destroy(p);
        }
    }
}
END_TEST

START_TEST(gripper_range)
{
    plan_t *p = move1(0, 0, 0.1, 1);
    p->gripper[0] = 0.0;
    p->gripper[1] = 1.0;
    ASSERT_CODE(p, NULL, PLAN_OK);
    p->gripper[1] = 1.0 + 1e-9;
    ASSERT_CODE(p, NULL, PLAN_ERR_GRIPPER);
    p->gripper[1] = 1.0;
    p->gripper[0] = -1e-9;
    ASSERT_CODE(p, NULL, PLAN_ERR_GRIPPER);
    plan_destroy(p);
}
END_TEST

/* Two waypoints: the cubic peaks at 1.5 D/T (velocity, mid-segment) and
 * 6 D/T^2 (acceleration, at the ends). D = 2 rad, T = 2 s puts J1 exactly
 * at both of its limits (1.5 rad/s, 3 rad/s^2). */
START_TEST(velocity_boundary)
{
    plan_t *p = move1(0, -1, 1, 2.0);
    plan_verdict_t v;
    ck_assert_int_eq(check(p, NULL, &v), PLAN_OK);
    ck_assert_double_eq_tol(v.peak_vel_ratio, 1.0, 1e-12);
    ck_assert_double_eq_tol(v.peak_acc_ratio, 1.0, 1e-12);
    p->t[1] = 2.0 * (1 - 1e-6);
    ck_assert_int_eq(check(p, NULL, &v), PLAN_ERR_VELOCITY);
    ck_assert_int_eq(v.joint, 0);
    ck_assert_double_eq_tol(v.time, p->t[1] / 2, 1e-9); /* the peak is mid-segment */
    plan_destroy(p);
}
END_TEST

START_TEST(acceleration_boundary)
{
    g_model.vel_max[1] = 100;          /* only acceleration can fail */
    plan_t *p = move1(1, 0, 0.5, 1.0); /* J2: 6 * 0.5 / 1 = 3 rad/s^2 */
    ASSERT_CODE(p, NULL, PLAN_OK);
    p->t[1] = 1.0 - 1e-6;
    plan_verdict_t v;
    ck_assert_int_eq(check(p, NULL, &v), PLAN_ERR_ACCELERATION);
    ck_assert_int_eq(v.joint, 1);
    ck_assert_ptr_nonnull(strstr(v.reason, "J2"));
    plan_destroy(p);
}
END_TEST

/* Velocity is judged on the interpolation, not on waypoint differences:
 * here every average segment speed is under the limit, but the cubic's
 * peak is not, and the reported peak equals what dense sampling finds. */
START_TEST(velocity_from_interpolation_not_waypoints)
{
    const double rows[3][7] = {
        {0, 0, 0, 0, 0, 0, 0}, {1.0, 1.2, 0, 0, 0, 0, 0}, {2.0, 1.3, 0, 0, 0, 0, 0}};
    plan_t *p = mk(3, rows);
    /* average speeds 1.2 and 0.1 rad/s < 1.5 */
    g_model.acc_max[0] = 100;
    plan_verdict_t v;
    ck_assert_int_eq(check(p, NULL, &v), PLAN_ERR_VELOCITY);
    double peak = 0;
    for (int i = 0; i <= 200000; i++) {
        double qd[6];
        plan_sample(p, 2.0 * i / 200000, NULL, qd);
        peak = fmax(peak, fabs(qd[0]));
    }
    ck_assert(peak > 1.5);
    g_model.vel_max[0] = 100;
    ck_assert_int_eq(check(p, NULL, &v), PLAN_OK);
    ck_assert_double_eq_tol(v.peak_vel_ratio * 100, peak, 1e-6);
    plan_destroy(p);
}
END_TEST

/* The documented default limit (docs/safety.md: max_points 10000): a plan
 * of exactly 10000 waypoints passes the rule, 10001 do not. */
START_TEST(too_many_points_at_the_default_limit)
{
    ck_assert_int_eq(g_rules.max_points, 10000);
    for (int n = 10000; n <= 10001; n++) {
        plan_t *p = plan_create(6, n);
        ck_assert_ptr_nonnull(p);
        snprintf(p->robot, sizeof p->robot, "puma560");
        for (int k = 0; k < n; k++) {
            p->t[k] = 0.01 * k;
            for (int j = 0; j < 6; j++)
                plan_q(p, k)[j] = 0;
            p->gripper[k] = 0.5;
        }
        plan_verdict_t v;
        plan_code_t c = check(p, NULL, &v);
        if (n == 10000)
            ck_assert_msg(c == PLAN_OK, "10000 points: %s", v.reason);
        else
            ck_assert_msg(c == PLAN_ERR_TOO_MANY_POINTS, "10001 points: %s", v.reason);
        plan_destroy(p);
    }
}
END_TEST

/* Every face of the workspace box: a face exactly at the flange passes,
 * 1 µm inside the flange's side rejects, and the reason names the axis. */
START_TEST(workspace_every_face)
{
    double T[16], q0[6] = {0};
    robot_fk(&g_model, q0, T);
    const double at[3] = {T[3], T[7], T[11]};
    static const char *const axis[3] = {"x outside", "y outside", "z outside"};
    for (int a = 0; a < 3; a++) {
        for (int face = 0; face < 2; face++) {
            plan_rules_default(&g_rules);
            double *lim = face ? &g_rules.workspace_max[a] : &g_rules.workspace_min[a];
            plan_t *p = move1(0, 0, 0, 1.0); /* standing still at qz */
            *lim = at[a];
            plan_verdict_t v;
            ck_assert_msg(check(p, NULL, &v) == PLAN_OK, "axis %d face %d at the flange: %s", a,
                          face, v.reason);
            *lim = at[a] + (face ? -1e-6 : 1e-6);
            ck_assert_msg(check(p, NULL, &v) == PLAN_ERR_WORKSPACE, "axis %d face %d: %s", a, face,
                          v.reason);
            ck_assert_msg(strstr(v.reason, axis[a]), "axis %d face %d: %s", a, face, v.reason);
            plan_destroy(p);
        }
    }
}
END_TEST

/* The hash's byte layout as docs/safety.md states it ("Plan hash"): the
 * digest below was computed from that text with Python's hashlib (13 bytes
 * "TARS plan v1\0", plan_id int64, robot length uint64 + bytes, num_joints
 * and num_points uint64, then t, q[0..5], gripper per waypoint; big-endian
 * IEEE-754), not with this library. */
START_TEST(hash_golden_vector)
{
    const double rows[2][7] = {{0, 0, 0, 0, 0, 0, 0}, {1.5, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6}};
    plan_t *p = mk(2, rows);
    p->plan_id = 7;
    p->gripper[0] = 1.0;
    p->gripper[1] = 0.5;
    uint8_t h[32];
    plan_hash(p, h);
    char hex[65];
    for (int i = 0; i < 32; i++)
        snprintf(hex + 2 * i, 3, "%02x", h[i]);
    ck_assert_str_eq(hex, "0cecd1cb9c20dac66a7f13db0c9531c5d7e35995e1fc2d0ceaa84d75095ffaba");
    plan_destroy(p);
}
END_TEST

START_TEST(workspace_boundary)
{
    double T[16], q0[6] = {0};
    robot_fk(&g_model, q0, T);
    plan_t *p = move1(0, 0, 0, 1.0); /* standing still at qz */
    g_rules.workspace_max[2] = T[11];
    ASSERT_CODE(p, NULL, PLAN_OK);
    g_rules.workspace_max[2] = T[11] - 1e-6;
    plan_verdict_t v;
    ck_assert_int_eq(check(p, NULL, &v), PLAN_ERR_WORKSPACE);
    ck_assert_ptr_nonnull(strstr(v.reason, "z outside"));
    plan_destroy(p);
    /* a breach between waypoints is found: raising J2 to 1.4 rad lifts the
     * flange over z 1.29 m on the way, though both waypoints are below 1.2 m */
    plan_rules_default(&g_rules);
    const double rows[3][7] = {
        {0, 0, 0, 0, 0, 0, 0}, {3, 0, 1.4, 0, 0, 0, 0}, {6, 0, 0, 0, 0, 0, 0}};
    p = mk(3, rows);
    g_rules.workspace_max[2] = 1.25;
    ck_assert_int_eq(check(p, NULL, &v), PLAN_ERR_WORKSPACE);
    ck_assert(v.time > 0 && v.time < 3.0); /* before waypoint 1 */
    plan_destroy(p);
}
END_TEST

/* J1 alone turns the flange on a circle of radius r: speed r |qd1|, peak
 * r * 1.5 D / T at mid-segment (a sample point). */
START_TEST(tool_speed_boundary)
{
    double T[16], q0[6] = {0};
    robot_fk(&g_model, q0, T);
    double r = hypot(T[3], T[7]), D = 0.5;
    double Tlim = r * 1.5 * D / 0.25;
    plan_t *p = move1(0, 0, D, Tlim);
    g_rules.reduced_speed = true;
    plan_verdict_t v;
    ck_assert_int_eq(check(p, NULL, &v), PLAN_OK);
    ck_assert_double_eq_tol(v.peak_tool_speed, 0.25, 1e-9);
    p->t[1] = Tlim * (1 - 1e-6);
    ck_assert_int_eq(check(p, NULL, &v), PLAN_ERR_TOOL_SPEED);
    ck_assert_ptr_nonnull(strstr(v.reason, "mm/s"));
    g_rules.reduced_speed = false;
    ck_assert_int_eq(check(p, NULL, &v), PLAN_OK);
    plan_destroy(p);
}
END_TEST

START_TEST(start_state_boundary)
{
    plan_t *p = move1(2, 0, -0.3, 2.0);
    double qm[6] = {0, 0, 0.01, 0, 0, 0};
    ASSERT_CODE(p, qm, PLAN_OK);
    qm[2] = 0.0100001;
    plan_verdict_t v;
    ck_assert_int_eq(check(p, qm, &v), PLAN_ERR_START_STATE);
    ck_assert_int_eq(v.joint, 2);
    ck_assert_int_eq(check(p, NULL, &v), PLAN_OK); /* NULL skips it */
    g_rules.start_tolerance_rad = 0.001;
    qm[2] = 0.002;
    ASSERT_CODE(p, qm, PLAN_ERR_START_STATE);
    plan_destroy(p);
}
END_TEST

/* --- interpolation --- */

static plan_t *random_plan(unsigned *seed, int n)
{
    plan_t *p = plan_create(6, n);
    snprintf(p->robot, sizeof p->robot, "puma560");
    double t = 0;
    for (int k = 0; k < n; k++) {
        p->t[k] = t;
        t += 0.2 + 2.0 * rand_r(seed) / RAND_MAX;
        for (int j = 0; j < 6; j++)
            plan_q(p, k)[j] = -1.5 + 3.0 * rand_r(seed) / RAND_MAX;
        p->gripper[k] = (double)rand_r(seed) / RAND_MAX;
    }
    return p;
}

START_TEST(sample_through_waypoints_and_rest_at_end)
{
    unsigned seed = 7;
    for (int trial = 0; trial < 50; trial++) {
        plan_t *p = random_plan(&seed, 2 + trial % 9);
        int n = p->num_points;
        double q[6], qd[6];
        for (int k = 0; k < n; k++) {
            plan_sample(p, p->t[k], q, qd);
            for (int j = 0; j < 6; j++)
                ck_assert_double_eq_tol(q[j], plan_q(p, k)[j], 1e-12);
            ck_assert_double_eq_tol(plan_sample_gripper(p, p->t[k]), p->gripper[k], 1e-12);
        }
        /* at rest at both ends, approached smoothly */
        double T = p->t[n - 1], e = 1e-7;
        plan_sample(p, T - e, NULL, qd);
        for (int j = 0; j < 6; j++)
            ck_assert_double_le(fabs(qd[j]), 1e-4);
        plan_sample(p, e, NULL, qd);
        for (int j = 0; j < 6; j++)
            ck_assert_double_le(fabs(qd[j]), 1e-4);
        /* beyond the ends: held */
        plan_sample(p, T + 5, q, qd);
        for (int j = 0; j < 6; j++) {
            ck_assert_double_eq(q[j], plan_q(p, n - 1)[j]);
            ck_assert_double_eq(qd[j], 0.0);
        }
        plan_destroy(p);
    }
}
END_TEST

/* qd is the derivative of q, qdd of qd (central differences); qd is
 * continuous at the waypoints (C1); no overshoot between waypoints. */
START_TEST(sample_derivatives_continuity_no_overshoot)
{
    unsigned seed = 11;
    for (int trial = 0; trial < 30; trial++) {
        plan_t *p = random_plan(&seed, 6);
        double T = plan_duration(p), h = 1e-6;
        for (int i = 1; i < 400; i++) {
            double t = T * i / 400.0;
            double q[6], qd[6], qdd[6], qa[6], qb[6], qda[6], qdb[6];
            int k = plan_sample_acc(p, t, q, qd, qdd);
            plan_sample_acc(p, t - h, qa, qda, NULL);
            plan_sample_acc(p, t + h, qb, qdb, NULL);
            for (int j = 0; j < 6; j++) {
                ck_assert_double_eq_tol((qb[j] - qa[j]) / (2 * h), qd[j], 1e-5);
                double lo = fmin(plan_q(p, k)[j], plan_q(p, k + 1)[j]);
                double hi = fmax(plan_q(p, k)[j], plan_q(p, k + 1)[j]);
                ck_assert(q[j] >= lo - 1e-12 && q[j] <= hi + 1e-12);
            }
            /* qdd jumps at waypoints; compare only well inside a segment */
            if (t - h > p->t[k] && t + h < p->t[k + 1])
                for (int j = 0; j < 6; j++)
                    ck_assert_double_eq_tol((qdb[j] - qda[j]) / (2 * h), qdd[j], 1e-3);
        }
        for (int k = 1; k + 1 < p->num_points; k++) {
            double a[6], b[6];
            plan_sample(p, p->t[k] - 1e-9, NULL, a);
            plan_sample(p, p->t[k] + 1e-9, NULL, b);
            for (int j = 0; j < 6; j++)
                ck_assert_double_eq_tol(a[j], b[j], 1e-6);
        }
        plan_destroy(p);
    }
}
END_TEST

START_TEST(hash_and_msg_round_trip)
{
    const double rows[3][7] = {
        {0, 0, 0, 0, 0, 0, 0}, {1, 0.1, 0.2, 0.3, 0, 0, 0}, {2, 0, 0, 0, 0, 0, 1}};
    plan_t *p = mk(3, rows);
    uint8_t h0[32], h1[32];
    plan_hash(p, h0);
    double *r[3];
    tars_plan_t msg;
    memset(&msg, 0, sizeof msg);
    ck_assert_int_eq(plan_to_msg(p, r, &msg), 0);
    char err[128];
    plan_t *back = plan_from_msg(&msg, err, sizeof err);
    ck_assert_ptr_nonnull(back);
    plan_hash(back, h1);
    ck_assert_mem_eq(h0, h1, 32);
    /* any single change changes the hash */
    double *fields[] = {&back->t[1], &plan_q(back, 2)[5], &back->gripper[0]};
    for (size_t i = 0; i < 3; i++) {
        double keep = *fields[i];
        *fields[i] = nextafter(keep, 10);
        plan_hash(back, h1);
        ck_assert(memcmp(h0, h1, 32) != 0);
        *fields[i] = keep;
    }
    back->plan_id = 2;
    plan_hash(back, h1);
    ck_assert(memcmp(h0, h1, 32) != 0);
    plan_destroy(back);
    plan_destroy(p);
}
END_TEST

/* --- kinematics: the server's C model against the client's tars::kin --- */

START_TEST(fk_matches_tars_kin)
{
    char in[] = "/tmp/test_plan_fk.XXXXXX";
    int fd = mkstemp(in);
    ck_assert_int_ge(fd, 0);
    FILE *f = fdopen(fd, "w");
    enum { N = 300 };
    static double qs[N][6];
    unsigned seed = 3;
    for (int i = 0; i < N; i++) {
        for (int j = 0; j < 6; j++) {
            double u = (double)rand_r(&seed) / RAND_MAX;
            qs[i][j] = g_model.q_min[j] + u * (g_model.q_max[j] - g_model.q_min[j]);
            fprintf(f, "%.17g ", qs[i][j]);
        }
        fprintf(f, "\n");
    }
    fclose(f);
    char cmd[512];
    snprintf(cmd, sizeof cmd, "'%s' fk --batch < '%s'", TARS_KIN_BIN, in);
    FILE *out = popen(cmd, "r");
    ck_assert_ptr_nonnull(out);
    static const int idx[12] = {3, 7, 11, 0, 1, 2, 4, 5, 6, 8, 9, 10}; /* x y z r11..r33 */
    for (int i = 0; i < N; i++) {
        double T[16], want[12];
        for (int c = 0; c < 12; c++)
            if (fscanf(out, "%lf", &want[c]) != 1)
                ck_abort_msg("tars-kin fk --batch: short output at line %d", i + 1);
        robot_fk(&g_model, qs[i], T);
        for (int c = 0; c < 12; c++)
            if (fabs(T[idx[c]] - want[c]) > 1e-9)
                ck_abort_msg("line %d value %d: C FK %.12f, tars-kin %.12f", i + 1, c, T[idx[c]],
                             want[c]);
    }
    ck_assert_int_eq(pclose(out), 0);
    unlink(in);
}
END_TEST

START_TEST(fk_reference_pose_and_velocity)
{
    /* docs/kinematics.md: qz puts the flange at (a2 + a3, -d3, d1 + d4), R = I */
    double T[16], q[6] = {0};
    robot_fk(&g_model, q, T);
    ck_assert_double_eq_tol(T[3], 0.4318 + 0.0203, 1e-12);
    ck_assert_double_eq_tol(T[7], -0.15005, 1e-12);
    ck_assert_double_eq_tol(T[11], 0.67183 + 0.4318, 1e-12);
    ck_assert_double_eq_tol(T[0] + T[5] + T[10], 3.0, 1e-12);
    /* flange velocity = finite difference of FK positions */
    unsigned seed = 5;
    for (int trial = 0; trial < 50; trial++) {
        double qd[6], p[3], v[3], Ta[16], Tb[16], qa[6], qb[6], h = 1e-6;
        for (int j = 0; j < 6; j++) {
            q[j] = -2 + 4.0 * rand_r(&seed) / RAND_MAX;
            qd[j] = -1 + 2.0 * rand_r(&seed) / RAND_MAX;
            qa[j] = q[j] - h * qd[j];
            qb[j] = q[j] + h * qd[j];
        }
        robot_flange_velocity(&g_model, q, qd, p, v);
        robot_fk(&g_model, qa, Ta);
        robot_fk(&g_model, qb, Tb);
        for (int a = 0; a < 3; a++)
            ck_assert_double_eq_tol(v[a], (Tb[4 * a + 3] - Ta[4 * a + 3]) / (2 * h), 1e-6);
    }
}
END_TEST

/* --- tars-plan validate --- */

static int run_cli(const char *args, char *out, size_t outlen)
{
    char cmd[1024];
    snprintf(cmd, sizeof cmd, "cd '%s' && '%s' %s 2>&1", TARS_PLAN_DATA, TARS_PLAN_BIN, args);
    FILE *f = popen(cmd, "r");
    ck_assert_ptr_nonnull(f);
    size_t n = fread(out, 1, outlen - 1, f);
    out[n] = '\0';
    int st = pclose(f);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

START_TEST(cli_good_files)
{
    char out[2048];
    ck_assert_int_eq(run_cli("validate good.yaml", out, sizeof out), 0);
    ck_assert_ptr_nonnull(strstr(out, "ok: 3 waypoints, duration 3.000 s, peak tool speed "));
    ck_assert_ptr_nonnull(strstr(out, " mm/s"));
    ck_assert_int_eq(run_cli("validate slow.yaml --reduced-speed", out, sizeof out), 0);
    ck_assert_int_eq(run_cli("validate good.yaml --start 0,0,0,0,0,0.009", out, sizeof out), 0);
    ck_assert_int_eq(run_cli("--help", out, sizeof out), 0);
    ck_assert_ptr_nonnull(strstr(out, "usage: tars-plan validate"));
}
END_TEST

START_TEST(cli_rejections)
{
    static const struct {
        const char *args, *want;
    } cases[] = {
        {"validate good.yaml --reduced-speed", "TOOL_SPEED"},
        {"validate good.yaml --start 0,0,0,0,0,0.02", "START_STATE: waypoint 0: J6"},
        {"validate reject_limit.yaml", "JOINT_LIMIT: waypoint 1 (t 3.0000 s): J3"},
        {"validate reject_fast.yaml", "VELOCITY: segment 0-1 at t 0.5000 s: J1"},
        {"validate reject_nan.yaml", "NOT_FINITE: waypoint 1: J2"},
        {"validate reject_robot.yaml", "ROBOT: plan is for robot 'ur5'"},
    };
    char out[2048];
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        int rc = run_cli(cases[i].args, out, sizeof out);
        if (rc != 1 || !strstr(out, cases[i].want))
            ck_abort_msg("%s: exit %d, output '%s', wanted '%s'", cases[i].args, rc, out,
                         cases[i].want);
    }
}
END_TEST

START_TEST(cli_file_errors)
{
    static const struct {
        const char *args, *want;
    } cases[] = {
        {"validate bad_unknown_key.yaml",
         "bad_unknown_key.yaml:4: waypoints[1].speed: unknown key"},
        {"validate bad_q_count.yaml", "bad_q_count.yaml:4: waypoints[1].q: must be a list of 6"},
        {"validate bad_type.yaml", "bad_type.yaml:4: waypoints[1].t: must be a number"},
        {"validate bad_missing_t.yaml", "bad_missing_t.yaml:4: waypoints[1].t: missing"},
        {"validate bad_syntax.yaml", "bad_syntax.yaml:4:"},
        {"validate no_such.yaml", "no_such.yaml: cannot open"},
        {"validate", "no plan file"},
        {"validate good.yaml --start 1,2,3", "--start needs 6"},
        {"validate good.yaml --fast", "unknown option '--fast'"},
        {"frobnicate good.yaml", "unknown command 'frobnicate'"},
    };
    char out[2048];
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        int rc = run_cli(cases[i].args, out, sizeof out);
        if (rc != 2 || !strstr(out, cases[i].want))
            ck_abort_msg("%s: exit %d, output '%s', wanted '%s'", cases[i].args, rc, out,
                         cases[i].want);
    }
}
END_TEST

static Suite *plan_suite(void)
{
    Suite *s = suite_create("plan");
    TCase *rules = tcase_create("rules");
    tcase_add_checked_fixture(rules, setup, NULL);
    tcase_set_timeout(rules, 30);
    tcase_add_test(rules, valid_plan_accepted);
    tcase_add_test(rules, joint_count);
    tcase_add_test(rules, robot_name);
    tcase_add_test(rules, too_few_and_too_many_points);
    tcase_add_test(rules, not_finite_anywhere);
    tcase_add_test(rules, time_rules);
    tcase_add_test(rules, too_long);
    tcase_add_test(rules, joint_limits_boundary);
    tcase_add_test(rules, gripper_range);
    tcase_add_test(rules, velocity_boundary);
    tcase_add_test(rules, acceleration_boundary);
    tcase_add_test(rules, velocity_from_interpolation_not_waypoints);
    tcase_add_test(rules, workspace_boundary);
    tcase_add_test(rules, workspace_every_face);
    tcase_add_test(rules, too_many_points_at_the_default_limit);
    tcase_add_test(rules, hash_golden_vector);
    tcase_add_test(rules, tool_speed_boundary);
    tcase_add_test(rules, start_state_boundary);
    suite_add_tcase(s, rules);

    TCase *interp = tcase_create("interpolation");
    tcase_add_checked_fixture(interp, setup, NULL);
    tcase_add_test(interp, sample_through_waypoints_and_rest_at_end);
    tcase_add_test(interp, sample_derivatives_continuity_no_overshoot);
    tcase_add_test(interp, hash_and_msg_round_trip);
    suite_add_tcase(s, interp);

    TCase *kin = tcase_create("kinematics");
    tcase_add_checked_fixture(kin, setup, NULL);
    tcase_set_timeout(kin, 30);
    tcase_add_test(kin, fk_matches_tars_kin);
    tcase_add_test(kin, fk_reference_pose_and_velocity);
    suite_add_tcase(s, kin);

    TCase *cli = tcase_create("cli");
    tcase_set_timeout(cli, 60);
    tcase_add_test(cli, cli_good_files);
    tcase_add_test(cli, cli_rejections);
    tcase_add_test(cli, cli_file_errors);
    suite_add_tcase(s, cli);
    return s;
}

int main(void)
{
    SRunner *sr = srunner_create(plan_suite());
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed ? 1 : 0;
}
