/* Joint servo model of the emulated PUMA 560 controller: a time-optimal
 * trajectory generator (per-joint velocity and acceleration limits) feeding
 * a first-order following lag, like a position loop that trails its
 * reference. Pure computation, no I/O, so it is easy to reason about. */
#ifndef PUMA_SERVO_H
#define PUMA_SERVO_H

#include <stdbool.h>

#define SERVO_JOINTS 6

typedef struct {
    double lo[SERVO_JOINTS], hi[SERVO_JOINTS]; /* joint limits, rad */
    double vmax[SERVO_JOINTS];                 /* rad/s */
    double amax[SERVO_JOINTS];                 /* rad/s^2 */
    double lag_s;                              /* following-lag time constant */
} servo_limits_t;

typedef struct {
    double target[SERVO_JOINTS]; /* latest accepted setpoint */
    double ref[SERVO_JOINTS];    /* limited reference trajectory */
    double ref_v[SERVO_JOINTS];
    double q[SERVO_JOINTS];      /* "measured" joint angle: ref through the lag */
    double qd[SERVO_JOINTS];
    /* Fault injection: a stuck joint (seized gearbox, dead amplifier) keeps
     * its q while ref runs on, so the following error ref - q grows. */
    bool stuck[SERVO_JOINTS];
} servo_t;

/* PUMA 560 limits: DESIGN.md joint ranges; speeds and accelerations of the
 * order Unimation quotes for the arm (shoulder ~1.5 rad/s, wrist ~3 rad/s). */
void servo_puma560_limits(servo_limits_t *lim);
bool servo_within_limits(const servo_limits_t *lim, const double q[SERVO_JOINTS]);

void servo_init(servo_t *s, const double q0[SERVO_JOINTS]);
void servo_set_target(servo_t *s, const double q[SERVO_JOINTS]);
/* Replace the target by the point where the reference can stop at maximum
 * deceleration: the controlled stop used by STOP, DISABLE and the watchdog. */
void servo_halt(servo_t *s, const servo_limits_t *lim);
/* Brakes on: everything stops where the joints are now (emergency stop).
 * Also the re-arm point after a fault: ref and target snap to q, so the
 * drives come back without a jump towards where ref had run off to. */
void servo_brake(servo_t *s);
/* Largest |ref - q| over the joints, and which joint (0-based) has it. */
double servo_following_error(const servo_t *s, int *joint);
/* Advance by dt seconds (internally in steps of at most 1 ms). */
void servo_step(servo_t *s, const servo_limits_t *lim, double dt);
/* True while any joint moves or has not yet reached its target. */
bool servo_moving(const servo_t *s);

#endif
