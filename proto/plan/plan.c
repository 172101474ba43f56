/* Plan storage, conversion from/to plan_t messages, the interpolation and
 * the plan hash; see plan.h. */
#include "plan.h"
#include "plan_internal.h"

#include <errno.h>
#include <math.h>
#include <sodium.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define PLAN_ABS_MAX_POINTS 1000000

plan_t *plan_create(int num_joints, int num_points)
{
    if (num_joints < 0 || num_joints > 127 || num_points < 0 || num_points > PLAN_ABS_MAX_POINTS)
        return NULL;
    plan_t *p = calloc(1, sizeof *p);
    if (!p)
        return NULL;
    size_t n = (size_t)num_points;
    /* +1 so that zero-sized plans still get distinct non-NULL arrays */
    p->t = calloc(n + 1, sizeof *p->t);
    p->q = calloc(n * (size_t)num_joints + 1, sizeof *p->q);
    p->gripper = calloc(n + 1, sizeof *p->gripper);
    if (!p->t || !p->q || !p->gripper) {
        plan_destroy(p);
        return NULL;
    }
    p->num_joints = num_joints;
    p->num_points = num_points;
    return p;
}

void plan_destroy(plan_t *p)
{
    if (!p)
        return;
    free(p->t);
    free(p->q);
    free(p->gripper);
    free(p);
}

plan_t *plan_from_msg(const tars_plan_t *msg, char *err, size_t errlen)
{
    if (!msg || msg->num_joints < 0 || msg->num_points < 0 ||
        msg->num_points > PLAN_ABS_MAX_POINTS) {
        snprintf(err, errlen, "plan: num_joints %d / num_points %d out of range",
                 msg ? msg->num_joints : 0, msg ? msg->num_points : 0);
        return NULL;
    }
    const char *robot = msg->robot ? msg->robot : "";
    if (strlen(robot) > PLAN_ROBOT_MAX) {
        snprintf(err, errlen, "plan %lld: robot name longer than %d bytes", (long long)msg->plan_id,
                 PLAN_ROBOT_MAX);
        return NULL;
    }
    plan_t *p = plan_create(msg->num_joints, msg->num_points);
    if (!p) {
        snprintf(err, errlen, "plan %lld: out of memory", (long long)msg->plan_id);
        return NULL;
    }
    p->plan_id = msg->plan_id;
    snprintf(p->robot, sizeof p->robot, "%s", robot);
    for (int k = 0; k < msg->num_points; k++) {
        p->t[k] = msg->t[k];
        p->gripper[k] = msg->gripper[k];
        for (int j = 0; j < msg->num_joints; j++)
            plan_q(p, k)[j] = msg->q[k][j];
    }
    return p;
}

int plan_to_msg(const plan_t *p, double **rows, tars_plan_t *msg)
{
    if (!p || !msg || (p->num_points && !rows) || p->num_joints > 127)
        return -EINVAL;
    for (int k = 0; k < p->num_points; k++)
        rows[k] = plan_q(p, k);
    msg->plan_id = p->plan_id;
    msg->robot = (char *)p->robot;
    msg->num_joints = (int8_t)p->num_joints;
    msg->num_points = p->num_points;
    msg->t = p->t;
    msg->q = rows;
    msg->gripper = p->gripper;
    return 0;
}

/* PCHIP slope of joint j at waypoint k (Fritsch-Carlson with the
 * Fritsch-Butland weights for uneven spacing); zero at both ends. */
static double knot_slope(const plan_t *p, int k, int j)
{
    if (k <= 0 || k >= p->num_points - 1)
        return 0.0;
    double h0 = p->t[k] - p->t[k - 1], h1 = p->t[k + 1] - p->t[k];
    double d0 = (plan_q(p, k)[j] - plan_q(p, k - 1)[j]) / h0;
    double d1 = (plan_q(p, k + 1)[j] - plan_q(p, k)[j]) / h1;
    if (!(d0 * d1 > 0.0)) /* a local extremum or a flat side: stop there, no overshoot */
        return 0.0;
    double w1 = 2.0 * h1 + h0, w2 = h1 + 2.0 * h0;
    return (w1 + w2) / (w1 / d0 + w2 / d1);
}

/* Largest k <= n-2 with t[k] <= t (t inside the plan). */
static int find_segment(const plan_t *p, double t)
{
    int lo = 0, hi = p->num_points - 2;
    while (lo < hi) {
        int mid = (lo + hi + 1) / 2;
        if (p->t[mid] <= t)
            lo = mid;
        else
            hi = mid - 1;
    }
    return lo;
}

int plan_sample_acc(const plan_t *p, double t, double q[PLAN_JOINTS], double qd[PLAN_JOINTS],
                    double qdd[PLAN_JOINTS])
{
    if (!p || p->num_joints != PLAN_JOINTS || p->num_points < 1 || isnan(t))
        return -EINVAL;
    int n = p->num_points;
    if (n == 1 || t <= p->t[0] || t >= p->t[n - 1]) {
        int k = (n == 1 || t <= p->t[0]) ? 0 : n - 1;
        for (int j = 0; j < PLAN_JOINTS; j++) {
            if (q)
                q[j] = plan_q(p, k)[j];
            if (qd)
                qd[j] = 0.0;
            if (qdd)
                qdd[j] = 0.0;
        }
        return k == 0 ? 0 : n - 2;
    }
    int k = find_segment(p, t);
    double h = p->t[k + 1] - p->t[k];
    double s = (t - p->t[k]) / h, s2 = s * s, s3 = s2 * s;
    for (int j = 0; j < PLAN_JOINTS; j++) {
        double p0, p1, m0, m1;
        plan_segment(p, k, j, &p0, &p1, &m0, &m1);
        /* Cubic Hermite basis and its derivatives in s. */
        if (q)
            q[j] = (2 * s3 - 3 * s2 + 1) * p0 + (s3 - 2 * s2 + s) * m0 + (-2 * s3 + 3 * s2) * p1 +
                   (s3 - s2) * m1;
        if (qd)
            qd[j] =
                ((6 * s2 - 6 * s) * (p0 - p1) + (3 * s2 - 4 * s + 1) * m0 + (3 * s2 - 2 * s) * m1) /
                h;
        if (qdd)
            qdd[j] = ((12 * s - 6) * (p0 - p1) + (6 * s - 4) * m0 + (6 * s - 2) * m1) / (h * h);
    }
    return k;
}

void plan_segment(const plan_t *p, int k, int j, double *p0, double *p1, double *m0, double *m1)
{
    double h = p->t[k + 1] - p->t[k];
    *p0 = plan_q(p, k)[j];
    *p1 = plan_q(p, k + 1)[j];
    *m0 = knot_slope(p, k, j) * h;
    *m1 = knot_slope(p, k + 1, j) * h;
}

int plan_sample(const plan_t *p, double t, double q[PLAN_JOINTS], double qd[PLAN_JOINTS])
{
    return plan_sample_acc(p, t, q, qd, NULL);
}

double plan_sample_gripper(const plan_t *p, double t)
{
    if (!p || p->num_points < 1)
        return 0.0;
    int n = p->num_points;
    if (n == 1 || !(t > p->t[0]))
        return p->gripper[0];
    if (t >= p->t[n - 1])
        return p->gripper[n - 1];
    int k = find_segment(p, t);
    double s = (t - p->t[k]) / (p->t[k + 1] - p->t[k]);
    return p->gripper[k] + s * (p->gripper[k + 1] - p->gripper[k]);
}

static void put_be64(crypto_hash_sha256_state *st, uint64_t v)
{
    uint8_t b[8];
    for (int i = 0; i < 8; i++)
        b[i] = (uint8_t)(v >> (56 - 8 * i));
    crypto_hash_sha256_update(st, b, 8);
}

static void put_double(crypto_hash_sha256_state *st, double d)
{
    uint64_t v;
    memcpy(&v, &d, sizeof v); /* IEEE 754 bits, big-endian as on the LCM wire */
    put_be64(st, v);
}

void plan_hash(const plan_t *p, uint8_t out[32])
{
    static const char tag[] = "TARS plan v1"; /* domain separation; NUL included */
    crypto_hash_sha256_state st;
    crypto_hash_sha256_init(&st);
    crypto_hash_sha256_update(&st, (const unsigned char *)tag, sizeof tag);
    put_be64(&st, (uint64_t)p->plan_id);
    size_t rl = strlen(p->robot);
    put_be64(&st, (uint64_t)rl);
    crypto_hash_sha256_update(&st, (const unsigned char *)p->robot, rl);
    put_be64(&st, (uint64_t)p->num_joints);
    put_be64(&st, (uint64_t)p->num_points);
    for (int k = 0; k < p->num_points; k++) {
        put_double(&st, p->t[k]);
        for (int j = 0; j < p->num_joints; j++)
            put_double(&st, plan_q(p, k)[j]);
        put_double(&st, p->gripper[k]);
    }
    crypto_hash_sha256_final(&st, out);
}
