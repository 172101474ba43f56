/* Direct teleoperation: the streaming executor. The operator's master arm
 * streams signed joint targets (teleop_t on TARS_TELEOP); this state machine
 * checks each against the envelope, rate-limits the stream and smooths it
 * into setpoints that respect the model's joint velocity and acceleration
 * limits, holds the arm when the stream goes stale and stops it for every
 * reason docs/safety.md ("Direct teleoperation") lists.
 *
 * Pure, like exec.h: no threads, devices, LCM or clocks; the same exec_out_t
 * contract (STOP first, never a STOP and a setpoint at once, no setpoint
 * after a STOP until a new session has started):
 *
 *   stream_config_t cfg; stream_config_default(&cfg);
 *   stream_t *s = stream_create(&cfg);
 *   // after auth_open_teleop() said AUTH_OK:
 *   stream_on_target(s, &msg, now, wall_now, &latest, exec_lease_holder(x, now),
 *                    exec_is_active, &out);                          apply(out)
 *   // after auth_open_command():  stream_on_command(s, &cmd, now, &out)
 *   // before exec_on_plan():      if (stream_refuse_plan(s, &plan, now, &out)) apply(out)
 *   // whenever anyone sends STOP: stream_note_stop(s)
 *   // datagrams lost on the control socket: stream_on_commands_lost(s, why, now, &out)
 *   // robot thread, every state / 10 ms:
 *   stream_on_link(s, link_state, now, &out);  stream_tick(s, now, &latest, &out);
 *
 * Not thread-safe: the caller serialises all calls (tars-server's control
 * lock, the same as the plan executor's). */
#ifndef TARS_STREAM_H
#define TARS_STREAM_H

#include <stdbool.h>
#include <stdint.h>

#include "exec.h"
#include "tars_teleop_t.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The rate limit's burst: targets that may arrive back to back (a server
 * thread descheduled for a few ms reads its queue at once) after a pause. */
#define STREAM_RATE_BURST 4

typedef struct {
    robot_model_t model;     /* joint limits, vel_max, acc_max (robot_model_puma560) */
    double workspace_min[3]; /* flange box, base frame, m (plan_rules_default's) */
    double workspace_max[3];
    double vel_scale;             /* 0 < . <= 1: fraction of model vel_max (default 1) */
    double acc_scale;             /* 0 < . <= 1: fraction of model acc_max (default 1) */
    int64_t heartbeat_timeout_us; /* 200 ms: no HEARTBEAT from the holder -> STOP */
    int64_t state_timeout_us;     /* 50 ms: measured state older -> STOP (link fault) */
    int64_t hold_after_us;        /* 100 ms without a target -> decelerate and hold */
    int64_t stop_after_us;        /* 1 s without a target -> STOP (STREAM_STALE) */
    int64_t min_interval_us;      /* 2 ms: at most one target per this on average (500 Hz),
                                   * STREAM_RATE_BURST back to back; more are dropped */
    double start_tolerance_rad;   /* 0.05: first target vs measured, per joint */
    double jump_max_rad;          /* 0.2: target vs the previous target, per joint */
    int64_t lease_grace_us;       /* 2 s: lease kept after a session ends */
    int64_t status_period_us;     /* 100 ms: status while streaming */
    /* A target older than this (its sign_utime against the server's wall
     * clock) is refused (STREAM_STALE): over a slow link the arm must not
     * follow the master as it was long ago. Needs the two sites' clocks in
     * step to well under it (NTP). Releases of the dead-man are never late. */
    int64_t max_age_us;          /* 250 ms */
    double start_speed_max;      /* 0.02 rad/s: |qd| per joint at a session start */
    double following_error_rad;  /* 0.05: measured vs the recent setpoints -> ABORT */
    int64_t following_window_us; /* 100 ms: the controller's lag allowed for */
    int64_t enable_timeout_us;   /* 200 ms: ENABLED without HOLD seen, else ABORT */
} stream_config_t;

void stream_config_default(stream_config_t *cfg);

typedef struct stream stream_t;

/* NULL on allocation failure or a config out of range. */
stream_t *stream_create(const stream_config_t *cfg);
void stream_destroy(stream_t *s);

/* An authenticated target. plan_holder: the plan executor's lease holder
 * (NULL if none); plan_active: a plan is accepted/executing/paused. Starts a
 * session (new session_id, dead-man held, robot ready, target within
 * start_tolerance of the measured pose and at rest, not older than
 * max_age_us by wall_us (the server's wall clock), the dead-man seen released
 * by this sender since the last STOP) or updates its target. A released
 * dead-man from the holder with a session id >= the current one stops an
 * active session, whatever its seq (the release may have been lost). Returns 0 when taken, else the
 * reason code; a refused target never moves the arm (it keeps the last
 * good one), and out.note names the reason. */
int stream_on_target(stream_t *s, const tars_teleop_t *msg, int64_t now_us, int64_t wall_us,
                     const robot_state_t *latest, const char *plan_holder, bool plan_active,
                     exec_out_t *out);

/* STOP (any sender, any state), HEARTBEAT and DISABLE from the holder. */
void stream_on_command(stream_t *s, const tars_command_t *cmd, int64_t now_us, exec_out_t *out);

/* true (and a REJECTED status in out) when a plan must be refused because
 * a session is active or its lease (grace) belongs to another sender. */
bool stream_refuse_plan(stream_t *s, const tars_plan_t *msg, int64_t now_us, exec_out_t *out);

/* Someone (the plan executor, the link glue) sent the controller a STOP:
 * the next session must re-arm it, and an active session ends at the next
 * tick without another setpoint. */
void stream_note_stop(stream_t *s);

void stream_on_link(stream_t *s, int link_state, int64_t now_us, exec_out_t *out);

/* The kernel dropped datagrams on the socket the session's targets and
 * commands arrive on (tars-server's control socket, cmd_rx.h). One may
 * have been a STOP or the dead-man's release, so an active session stops
 * (ABORTED, COMMANDS_LOST, `why` in its status): stricter than the hold of
 * a stale stream, which could resume on the next target. Idle: nothing
 * (a session needs a release and a press to start anyway). */
void stream_on_commands_lost(stream_t *s, const char *why, int64_t now_us, exec_out_t *out);

/* Checks, then one smoothed setpoint (EXECUTING: toward the target; PAUSED:
 * decelerating to rest and holding) and the periodic status. */
void stream_tick(stream_t *s, int64_t now_us, const robot_state_t *latest, exec_out_t *out);

/* Read-only views. EXEC_IDLE before the first session; ACCEPTED/EXECUTING/
 * PAUSED (holding, stream stale) while active; STOPPED/ABORTED after. */
exec_state_t stream_state(const stream_t *s);
bool stream_active(const stream_t *s);
const char *stream_lease_holder(const stream_t *s, int64_t now_us);
/* The teleoperation lease at now_us, as exec_lease() gives the plan
 * executor's (exec.h): holder "" when free; age since the holder's session
 * took it; expires_in_us -1 while the session is active, else what is left
 * of the grace; 0 when free. */
void stream_lease(const stream_t *s, int64_t now_us, exec_lease_t *out);
/* The last setpoint and its velocity (rad, rad/s). */
void stream_setpoint(const stream_t *s, double q[PLAN_JOINTS], double qd[PLAN_JOINTS]);
/* Targets refused since creation, per reason code (0 for codes never seen). */
uint64_t stream_refused(const stream_t *s, int code);

#ifdef __cplusplus
}
#endif

#endif
