/* Joint servo model; see servo.h. */
#include "servo.h"

#include "puma560.h"

#include <math.h>

#define DEG (M_PI / 180.0)
#define MAX_SUBSTEP 0.001
#define SETTLED_RAD 1e-6     /* 1 µrad: the wire resolution */
#define STILL_RAD_S 1e-4

void servo_puma560_limits(servo_limits_t *lim)
{
    /* DESIGN.md's table, typed once in proto/base/puma560.h. */
    const tars_puma560_joint_t *t = tars_puma560_joints();
    for (int j = 0; j < SERVO_JOINTS; j++) {
        lim->lo[j] = t[j].min_deg * DEG;
        lim->hi[j] = t[j].max_deg * DEG;
        lim->vmax[j] = t[j].vel_max;
        lim->amax[j] = t[j].acc_max;
    }
    lim->lag_s = 0.015;
}

bool servo_within_limits(const servo_limits_t *lim, const double q[SERVO_JOINTS])
{
    for (int j = 0; j < SERVO_JOINTS; j++)
        if (!(q[j] >= lim->lo[j] && q[j] <= lim->hi[j])) /* also rejects NaN */
            return false;
    return true;
}

void servo_init(servo_t *s, const double q0[SERVO_JOINTS])
{
    for (int j = 0; j < SERVO_JOINTS; j++) {
        s->target[j] = s->ref[j] = s->q[j] = q0[j];
        s->ref_v[j] = s->qd[j] = 0.0;
        s->stuck[j] = false;
    }
}

void servo_brake(servo_t *s)
{
    for (int j = 0; j < SERVO_JOINTS; j++) {
        s->target[j] = s->ref[j] = s->q[j];
        s->ref_v[j] = s->qd[j] = 0.0;
    }
}

double servo_following_error(const servo_t *s, int *joint)
{
    double worst = 0.0;
    *joint = 0;
    for (int j = 0; j < SERVO_JOINTS; j++)
        if (fabs(s->ref[j] - s->q[j]) > worst) {
            worst = fabs(s->ref[j] - s->q[j]);
            *joint = j;
        }
    return worst;
}

void servo_set_target(servo_t *s, const double q[SERVO_JOINTS])
{
    for (int j = 0; j < SERVO_JOINTS; j++)
        s->target[j] = q[j];
}

void servo_halt(servo_t *s, const servo_limits_t *lim)
{
    for (int j = 0; j < SERVO_JOINTS; j++) {
        double v = s->ref_v[j];
        double stop = s->ref[j] + v * fabs(v) / (2.0 * lim->amax[j]);
        s->target[j] = fmin(fmax(stop, lim->lo[j]), lim->hi[j]);
    }
}

static void step_joint(servo_t *s, const servo_limits_t *lim, int j, double dt)
{
    double a = lim->amax[j], e = s->target[j] - s->ref[j], v = s->ref_v[j];
    if (fabs(e) <= SETTLED_RAD && fabs(v) <= a * dt) {
        s->ref[j] = s->target[j];
        s->ref_v[j] = 0.0;
        return;
    }
    /* Fastest velocity from which the remaining distance can still be braked
     * to zero at amax in steps of dt: v^2/2a + v*dt/2 = |e|. The continuous
     * sqrt(2a|e|) overshoots its own curve in discrete time and ends with a
     * velocity jump at the target, i.e. an acceleration spike. */
    double hd = 0.5 * a * dt;
    double v_brake = sqrt(hd * hd + 2.0 * a * fabs(e)) - hd;
    double v_des = copysign(fmin(lim->vmax[j], v_brake), e);
    double dv = fmin(fmax(v_des - v, -a * dt), a * dt);
    v += dv;
    double next = s->ref[j] + v * dt;
    if ((s->target[j] - next) * e < 0.0) {
        /* Crossed the target inside one substep: only possible at a speed
         * below a*dt, so landing on it respects the acceleration limit. */
        next = s->target[j];
        v = 0.0;
    }
    s->ref[j] = next;
    s->ref_v[j] = v;
}

void servo_step(servo_t *s, const servo_limits_t *lim, double dt)
{
    while (dt > 1e-9) {
        double h = dt > MAX_SUBSTEP ? MAX_SUBSTEP : dt;
        /* Discrete first-order lag, stable for any h: q += (ref-q)*h/(tau+h) */
        double k = h / (lim->lag_s + h);
        for (int j = 0; j < SERVO_JOINTS; j++) {
            step_joint(s, lim, j, h);
            double q_old = s->q[j];
            if (!s->stuck[j])
                s->q[j] += (s->ref[j] - s->q[j]) * k;
            s->qd[j] = (s->q[j] - q_old) / h;
        }
        dt -= h;
    }
}

bool servo_moving(const servo_t *s)
{
    for (int j = 0; j < SERVO_JOINTS; j++)
        if (fabs(s->qd[j]) > STILL_RAD_S || fabs(s->ref_v[j]) > STILL_RAD_S ||
            fabs(s->target[j] - s->ref[j]) > SETTLED_RAD)
            return true;
    return false;
}
