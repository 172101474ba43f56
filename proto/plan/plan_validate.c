/* Whole-plan validation against the server's robot model; see plan.h and
 * docs/safety.md ("Plan rules"). One breach rejects the whole plan. Reason
 * texts name waypoints 0-based (file order) and joints J1..J6.
 */
#include "plan.h"
#include "plan_internal.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#define REL_SLACK 1e-9 /* floating-point rounding, not a tolerance anyone should plan with */
#define REST_EPS 1e-12 /* rad/s: "zero" final velocity */

static const char *const code_names[PLAN_ERR_NUM_CODES] = {
    [PLAN_OK] = "OK",
    [PLAN_ERR_JOINT_COUNT] = "JOINT_COUNT",
    [PLAN_ERR_ROBOT] = "ROBOT",
    [PLAN_ERR_TOO_FEW_POINTS] = "TOO_FEW_POINTS",
    [PLAN_ERR_TOO_MANY_POINTS] = "TOO_MANY_POINTS",
    [PLAN_ERR_NOT_FINITE] = "NOT_FINITE",
    [PLAN_ERR_TIME_START] = "TIME_START",
    [PLAN_ERR_TIME_ORDER] = "TIME_ORDER",
    [PLAN_ERR_TOO_LONG] = "TOO_LONG",
    [PLAN_ERR_JOINT_LIMIT] = "JOINT_LIMIT",
    [PLAN_ERR_GRIPPER] = "GRIPPER",
    [PLAN_ERR_VELOCITY] = "VELOCITY",
    [PLAN_ERR_ACCELERATION] = "ACCELERATION",
    [PLAN_ERR_FINAL_VELOCITY] = "FINAL_VELOCITY",
    [PLAN_ERR_WORKSPACE] = "WORKSPACE",
    [PLAN_ERR_TOOL_SPEED] = "TOOL_SPEED",
    [PLAN_ERR_START_STATE] = "START_STATE",
};

const char *plan_code_name(plan_code_t code)
{
    return (unsigned)code < PLAN_ERR_NUM_CODES ? code_names[code] : "UNKNOWN_CODE";
}

void plan_rules_default(plan_rules_t *r)
{
    memset(r, 0, sizeof *r);
    r->start_tolerance_rad = 0.01;
    r->reduced_speed = false;
    r->tool_speed_max = 0.25;
    /* PUMA 560 reach is ~0.86 m around the shoulder (0.67 m up); the box
     * keeps the flange 10 cm above the mounting plane and within the reach
     * cylinder's square. A site narrows it in its server config. */
    const double lo[3] = {-0.9, -0.9, 0.1}, hi[3] = {0.9, 0.9, 1.6};
    memcpy(r->workspace_min, lo, sizeof lo);
    memcpy(r->workspace_max, hi, sizeof hi);
    r->sample_dt = 0.002;
    r->min_samples_per_segment = 16;
    r->max_points = 10000;
    r->max_duration_s = 600.0;
}

static double slack(double limit)
{
    return REL_SLACK * fmax(1.0, fabs(limit));
}

static plan_code_t reject(plan_verdict_t *v, plan_code_t code, int waypoint, int joint, double time,
                          const char *fmt, ...) __attribute__((format(printf, 6, 7)));

static plan_code_t reject(plan_verdict_t *v, plan_code_t code, int waypoint, int joint, double time,
                          const char *fmt, ...)
{
    char detail[224];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(detail, sizeof detail, fmt, ap);
    va_end(ap);
    v->code = code;
    v->waypoint = waypoint;
    v->joint = joint;
    v->time = time;
    snprintf(v->reason, sizeof v->reason, "%s: %s", plan_code_name(code), detail);
    return code;
}

#define RAD2DEG (180.0 / M_PI)

/* Per segment and joint: the cubic's acceleration is linear in s, so its
 * extremes are at the segment ends; the velocity is quadratic, so its
 * extreme is at an end or where the acceleration crosses zero. This is the
 * exact maximum of what plan_sample will command, where sampling could
 * step over a narrow peak. */
static plan_code_t check_dynamics(const robot_model_t *m, const plan_t *p, plan_verdict_t *v)
{
    for (int k = 0; k + 1 < p->num_points; k++) {
        double t0 = p->t[k], h = p->t[k + 1] - t0;
        for (int j = 0; j < PLAN_JOINTS; j++) {
            double p0, p1, m0, m1;
            plan_segment(p, k, j, &p0, &p1, &m0, &m1);
            double D = p1 - p0;
            double A = (6 * D - 4 * m0 - 2 * m1) / (h * h);  /* qdd at s = 0 */
            double B = (-6 * D + 2 * m0 + 4 * m1) / (h * h); /* qdd at s = 1 */
            double s_acc = fabs(A) >= fabs(B) ? 0.0 : 1.0, acc = fmax(fabs(A), fabs(B));
            /* velocity candidates: both ends, and the vertex */
            double s_vel = 0.0, vel = fabs(m0 / h);
            if (fabs(m1 / h) > vel) {
                s_vel = 1.0;
                vel = fabs(m1 / h);
            }
            if ((A > 0 && B < 0) || (A < 0 && B > 0)) {
                double s = A / (A - B);
                double qd = ((6 * s * s - 6 * s) * (-D) + (3 * s * s - 4 * s + 1) * m0 +
                             (3 * s * s - 2 * s) * m1) /
                            h;
                if (fabs(qd) > vel) {
                    s_vel = s;
                    vel = fabs(qd);
                }
            }
            v->peak_vel_ratio = fmax(v->peak_vel_ratio, vel / m->vel_max[j]);
            v->peak_acc_ratio = fmax(v->peak_acc_ratio, acc / m->acc_max[j]);
            if (vel > m->vel_max[j] + slack(m->vel_max[j]))
                return reject(v, PLAN_ERR_VELOCITY, k, j, t0 + s_vel * h,
                              "segment %d-%d at t %.4f s: J%d |qd| %.6g rad/s > limit %.6g rad/s",
                              k, k + 1, t0 + s_vel * h, j + 1, vel, m->vel_max[j]);
            if (acc > m->acc_max[j] + slack(m->acc_max[j]))
                return reject(v, PLAN_ERR_ACCELERATION, k, j, t0 + s_acc * h,
                              "segment %d-%d at t %.4f s: J%d |qdd| %.6g rad/s^2 > limit %.6g "
                              "rad/s^2",
                              k, k + 1, t0 + s_acc * h, j + 1, acc, m->acc_max[j]);
            /* Defence in depth: the end slopes are zero by construction
             * (knot_slope); this catches a future change of the interpolation. */
            if (k + 2 == p->num_points && fabs(m1 / h) > REST_EPS)
                return reject(v, PLAN_ERR_FINAL_VELOCITY, k + 1, j, t0 + h,
                              "waypoint %d (t %.4f s): J%d ends moving at %.6g rad/s", k + 1,
                              t0 + h, j + 1, m1 / h);
        }
    }
    return PLAN_OK;
}

static bool in_limits(double x, double lo, double hi)
{
    return x >= lo - slack(lo) && x <= hi + slack(hi);
}

/* Dense samples of the interpolation: joint limits (the interpolation does
 * not overshoot, so this only guards against rounding), the flange inside
 * the workspace box, and the flange speed. Every segment gets at least
 * min_samples_per_segment samples and at most sample_dt between samples. */
static plan_code_t check_samples(const plan_rules_t *r, const robot_model_t *m, const plan_t *p,
                                 plan_verdict_t *v)
{
    static const char axis[3] = {'x', 'y', 'z'};
    double dt = r->sample_dt > 0 ? r->sample_dt : 0.002;
    int min_n = r->min_samples_per_segment > 0 ? r->min_samples_per_segment : 16;
    for (int k = 0; k + 1 < p->num_points; k++) {
        double t0 = p->t[k], h = p->t[k + 1] - t0;
        double want = ceil(h / dt);
        int n = want > min_n ? (int)fmin(want, 1e7) : min_n;
        /* Even, so the midpoint is a sample: a segment between two stops
         * (zero end slopes) has its speed peak exactly there. */
        n += n % 2;
        for (int i = (k == 0 ? 0 : 1); i <= n; i++) {
            double t = i == n ? p->t[k + 1] : t0 + h * (double)i / n;
            double q[PLAN_JOINTS], qd[PLAN_JOINTS], pos[3], vel[3];
            /* t exactly at t_k+1 would pick the next segment; same value (C1). */
            plan_sample(p, t, q, qd);
            v->samples++;
            for (int j = 0; j < PLAN_JOINTS; j++)
                if (!in_limits(q[j], m->q_min[j], m->q_max[j]))
                    return reject(v, PLAN_ERR_JOINT_LIMIT, k, j, t,
                                  "segment %d-%d at t %.4f s: J%d q %.6f rad outside [%.6f, %.6f]",
                                  k, k + 1, t, j + 1, q[j], m->q_min[j], m->q_max[j]);
            robot_flange_velocity(m, q, qd, pos, vel);
            for (int a = 0; a < 3; a++)
                if (!in_limits(pos[a], r->workspace_min[a], r->workspace_max[a]))
                    return reject(v, PLAN_ERR_WORKSPACE, k, -1, t,
                                  "segment %d-%d at t %.4f s: flange (%.4f, %.4f, %.4f) m, %c "
                                  "outside [%.4f, %.4f]",
                                  k, k + 1, t, pos[0], pos[1], pos[2], axis[a], r->workspace_min[a],
                                  r->workspace_max[a]);
            double speed = sqrt(vel[0] * vel[0] + vel[1] * vel[1] + vel[2] * vel[2]);
            v->peak_tool_speed = fmax(v->peak_tool_speed, speed);
            if (r->reduced_speed && speed > r->tool_speed_max + slack(r->tool_speed_max))
                return reject(v, PLAN_ERR_TOOL_SPEED, k, -1, t,
                              "segment %d-%d at t %.4f s: flange speed %.1f mm/s > %.1f mm/s "
                              "(reduced speed)",
                              k, k + 1, t, speed * 1e3, r->tool_speed_max * 1e3);
        }
    }
    return PLAN_OK;
}

plan_code_t plan_validate(const plan_rules_t *r, const robot_model_t *m, const plan_t *p,
                          const double q_measured[PLAN_JOINTS], plan_verdict_t *v)
{
    memset(v, 0, sizeof *v);
    v->waypoint = v->joint = -1;
    v->time = NAN;
    snprintf(v->reason, sizeof v->reason, "OK");
    if (!r || !m || !p)
        return reject(v, PLAN_ERR_TOO_FEW_POINTS, -1, -1, NAN, "no plan");

    if (p->num_joints != PLAN_JOINTS)
        return reject(v, PLAN_ERR_JOINT_COUNT, -1, -1, NAN, "plan has %d joints, robot %s has %d",
                      p->num_joints, m->name, PLAN_JOINTS);
    if (strcmp(p->robot, m->name) != 0)
        return reject(v, PLAN_ERR_ROBOT, -1, -1, NAN, "plan is for robot '%s', this is '%s'",
                      p->robot, m->name);
    int n = p->num_points;
    if (n < 2)
        return reject(v, PLAN_ERR_TOO_FEW_POINTS, -1, -1, NAN,
                      "%d waypoint(s); a plan needs at least 2", n);
    if (n > r->max_points)
        return reject(v, PLAN_ERR_TOO_MANY_POINTS, -1, -1, NAN, "%d waypoints > limit %d", n,
                      r->max_points);
    for (int k = 0; k < n; k++) {
        if (!isfinite(p->t[k]))
            return reject(v, PLAN_ERR_NOT_FINITE, k, -1, NAN, "waypoint %d: t is %g", k, p->t[k]);
        if (!isfinite(p->gripper[k]))
            return reject(v, PLAN_ERR_NOT_FINITE, k, -1, p->t[k], "waypoint %d: gripper is %g", k,
                          p->gripper[k]);
        for (int j = 0; j < PLAN_JOINTS; j++)
            if (!isfinite(plan_q(p, k)[j]))
                return reject(v, PLAN_ERR_NOT_FINITE, k, j, p->t[k], "waypoint %d: J%d q is %g", k,
                              j + 1, plan_q(p, k)[j]);
    }
    if (p->t[0] != 0.0)
        return reject(v, PLAN_ERR_TIME_START, 0, -1, p->t[0],
                      "waypoint 0: t %.6g s; a plan starts at t 0", p->t[0]);
    for (int k = 1; k < n; k++)
        if (!(p->t[k] > p->t[k - 1]))
            return reject(v, PLAN_ERR_TIME_ORDER, k, -1, p->t[k],
                          "waypoint %d: t %.6g s is not after waypoint %d's t %.6g s", k, p->t[k],
                          k - 1, p->t[k - 1]);
    v->duration = p->t[n - 1];
    if (v->duration > r->max_duration_s)
        return reject(v, PLAN_ERR_TOO_LONG, n - 1, -1, v->duration,
                      "duration %.3f s > limit %.3f s", v->duration, r->max_duration_s);
    for (int k = 0; k < n; k++) {
        for (int j = 0; j < PLAN_JOINTS; j++) {
            double q = plan_q(p, k)[j];
            if (!in_limits(q, m->q_min[j], m->q_max[j]))
                return reject(v, PLAN_ERR_JOINT_LIMIT, k, j, p->t[k],
                              "waypoint %d (t %.4f s): J%d q %.6f rad (%.3f deg) outside "
                              "[%.3f, %.3f] deg",
                              k, p->t[k], j + 1, q, q * RAD2DEG, m->q_min[j] * RAD2DEG,
                              m->q_max[j] * RAD2DEG);
        }
        if (!(p->gripper[k] >= 0.0 && p->gripper[k] <= 1.0))
            return reject(v, PLAN_ERR_GRIPPER, k, -1, p->t[k],
                          "waypoint %d (t %.4f s): gripper %g outside 0..1", k, p->t[k],
                          p->gripper[k]);
    }
    if (q_measured) {
        for (int j = 0; j < PLAN_JOINTS; j++) {
            double d = fabs(plan_q(p, 0)[j] - q_measured[j]);
            if (!(d <= r->start_tolerance_rad)) /* also a NaN measurement */
                return reject(v, PLAN_ERR_START_STATE, 0, j, 0.0,
                              "waypoint 0: J%d starts at %.6f rad but the arm is at %.6f rad "
                              "(%.6f apart, tolerance %.6f); start the plan where the arm is "
                              "(tars-plan here)",
                              j + 1, plan_q(p, 0)[j], q_measured[j], d, r->start_tolerance_rad);
        }
    }
    plan_code_t c = check_dynamics(m, p, v);
    if (c == PLAN_OK)
        c = check_samples(r, m, p, v);
    return c;
}
