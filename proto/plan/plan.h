/* Motion plans on the server: the in-memory plan, the interpolation the
 * executor runs (plan_sample), whole-plan validation against the server's
 * own robot model (plan_validate) and the hash that ties execution to the
 * validated plan (plan_hash). docs/safety.md states the rules and codes.
 *
 *   plan_t *p = plan_from_msg(msg, err, sizeof err);      // after auth_open_plan
 *   plan_rules_t rules; plan_rules_default(&rules);
 *   robot_model_t model; robot_model_puma560(&model);
 *   plan_verdict_t v;
 *   if (plan_validate(&rules, &model, p, q_measured, &v) != PLAN_OK) reject(v.code, v.reason);
 *   uint8_t h[32]; plan_hash(p, h);                        // -> plan_status_t.plan_hash
 *   // executor, every tick: plan_sample(p, t, q, qd);
 *   plan_destroy(p);
 *
 * Interpolation: per joint, a piecewise cubic Hermite through the waypoints
 * with Fritsch-Carlson monotone (PCHIP) slopes and zero velocity at the
 * first and last waypoint. Why this one: it is C1 (no velocity jumps), local,
 * and never overshoots — between two waypoints each joint stays between
 * their values — so a joint limit respected at the waypoints is respected
 * everywhere; velocity and acceleration have closed-form maxima per segment.
 */
#ifndef TARS_PLAN_H
#define TARS_PLAN_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "robot_model.h"
#include "tars_plan_t.h"

#ifdef __cplusplus
extern "C" {
#endif

#define PLAN_JOINTS ROBOT_MODEL_JOINTS
#define PLAN_ROBOT_MAX 63

/* Reason codes: plan_status_t.reason_code (docs/safety.md, "Reason codes").
 * 1..99 are validation; the executor's codes start at 100. Never renumber. */
typedef enum {
    PLAN_OK = 0,
    PLAN_ERR_JOINT_COUNT = 1,     /* num_joints != 6 */
    PLAN_ERR_ROBOT = 2,           /* robot name is not the server's model */
    PLAN_ERR_TOO_FEW_POINTS = 3,  /* < 2 waypoints */
    PLAN_ERR_TOO_MANY_POINTS = 4, /* > rules.max_points */
    PLAN_ERR_NOT_FINITE = 5,      /* NaN or Inf in t, q or gripper */
    PLAN_ERR_TIME_START = 6,      /* t[0] != 0 */
    PLAN_ERR_TIME_ORDER = 7,      /* t not strictly increasing */
    PLAN_ERR_TOO_LONG = 8,        /* duration > rules.max_duration_s */
    PLAN_ERR_JOINT_LIMIT = 9,     /* a waypoint outside [q_min, q_max] */
    PLAN_ERR_GRIPPER = 10,        /* gripper outside 0..1 */
    PLAN_ERR_VELOCITY = 11,       /* |qd| > vel_max on the interpolation */
    PLAN_ERR_ACCELERATION = 12,   /* |qdd| > acc_max on the interpolation */
    PLAN_ERR_FINAL_VELOCITY = 13, /* interpolation does not end at rest */
    PLAN_ERR_WORKSPACE = 14,      /* flange outside the workspace box */
    PLAN_ERR_TOOL_SPEED = 15,     /* flange speed > tool_speed_max (reduced-speed mode) */
    PLAN_ERR_START_STATE = 16,    /* first waypoint farther than start_tolerance from q_measured */
    PLAN_ERR_NUM_CODES
} plan_code_t;

const char *plan_code_name(plan_code_t code); /* "JOINT_LIMIT", ... */

/* A plan: plain data. q is row-major, num_points x num_joints. */
typedef struct {
    int64_t plan_id;
    char robot[PLAN_ROBOT_MAX + 1];
    int num_joints;
    int num_points;
    double *t;       /* s from plan start */
    double *q;       /* rad */
    double *gripper; /* 0 closed .. 1 open */
} plan_t;

/* Zero-filled plan with room for the given sizes (0 <= num_joints <= 127,
 * 0 <= num_points <= 1e6); NULL on bad sizes or no memory. */
plan_t *plan_create(int num_joints, int num_points);
void plan_destroy(plan_t *p);

/* Copies a decoded (authenticated) message. NULL with a reason in err for
 * impossible sizes or a robot name longer than 63 bytes. */
plan_t *plan_from_msg(const tars_plan_t *msg, char *err, size_t errlen);

/* Fills msg's payload fields to point INTO p (q row pointers in rows[], one
 * per point); valid while p and rows live. Header fields are not touched. */
int plan_to_msg(const plan_t *p, double **rows, tars_plan_t *msg);

static inline double *plan_q(const plan_t *p, int k)
{
    return p->q + (size_t)k * (size_t)p->num_joints;
}

static inline double plan_duration(const plan_t *p)
{
    return p->num_points > 0 ? p->t[p->num_points - 1] : 0.0;
}

/* The interpolation (see above). p must have 6 joints and >= 1 point, and
 * strictly increasing t (a validated plan). t outside [0, duration] holds
 * the end point at zero velocity. Any output may be NULL. Returns the
 * segment index (k: t in [t_k, t_k+1]) or -EINVAL for an unusable plan. */
int plan_sample(const plan_t *p, double t, double q[PLAN_JOINTS], double qd[PLAN_JOINTS]);
int plan_sample_acc(const plan_t *p, double t, double q[PLAN_JOINTS], double qd[PLAN_JOINTS],
                    double qdd[PLAN_JOINTS]);
/* Gripper: linear between waypoints (it is an open/close actuator). */
double plan_sample_gripper(const plan_t *p, double t);

typedef struct {
    double start_tolerance_rad; /* |q[0] - q_measured| per joint; default 0.01 */
    bool reduced_speed;         /* enforce tool_speed_max */
    double tool_speed_max;      /* m/s; default 0.25 (ISO 10218 reduced speed) */
    double workspace_min[3];    /* flange box in base frame 0, m */
    double workspace_max[3];
    double sample_dt;            /* s between Cartesian checks; default 0.002 */
    int min_samples_per_segment; /* default 16 */
    int max_points;              /* default 10000 */
    double max_duration_s;       /* default 600 */
} plan_rules_t;

void plan_rules_default(plan_rules_t *r);

typedef struct {
    plan_code_t code;
    char reason[256]; /* one line naming waypoint/time, joint and values */
    int waypoint;     /* offending waypoint / segment start, -1 if none */
    int joint;        /* offending joint 0..5, -1 if none */
    double time;      /* s into the plan of the breach, NAN if none */
    /* Filled when the plan got far enough (always on PLAN_OK): */
    double duration;        /* s */
    double peak_tool_speed; /* m/s, max over the samples */
    double peak_vel_ratio;  /* max |qd| / vel_max over joints and time */
    double peak_acc_ratio;  /* max |qdd| / acc_max */
    int samples;            /* Cartesian samples checked */
} plan_verdict_t;

/* Checks the whole plan; returns out->code. q_measured NULL skips the start
 * check (offline validation). Limits are compared with a relative slack of
 * 1e-9 so a value exactly at a limit, after rounding, passes. */
plan_code_t plan_validate(const plan_rules_t *rules, const robot_model_t *model, const plan_t *p,
                          const double q_measured[PLAN_JOINTS], plan_verdict_t *out);

/* SHA-256 over the canonical encoding (docs/safety.md, "Plan hash"). */
void plan_hash(const plan_t *p, uint8_t out[32]);

#ifdef __cplusplus
}
#endif

#endif
