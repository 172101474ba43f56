/* Plan execution: the executor's state machine, commands, control lease,
 * operator heartbeat and the protective stops (docs/safety.md, "Execution").
 *
 * Pure: no threads, devices, LCM or clocks. Time comes in as now_us
 * (CLOCK_MONOTONIC µs), the robot as its latest measured state, and every
 * call returns what the caller must do in an exec_out_t, in this order:
 *   1. out.stop      -> robot_link_send_stop()      (always first)
 *   2. out.disable   -> robot_link_send_enable(false)
 *   3. out.enable    -> robot_link_send_enable(true)
 *   4. out.setpoint  -> robot_link_send_setpoint(out.q, out.gripper)
 *   5. out.status    -> publish TARS_PLAN_STATUS from out.st
 * A call never asks for a STOP and a setpoint at once, and after a STOP no
 * setpoint is produced until a new plan has been accepted.
 *
 *   exec_config_t cfg; exec_config_default(&cfg);
 *   exec_t *x = exec_create(&cfg);
 *   exec_out_t out;
 *   // LCM thread, after auth_open_plan() said AUTH_OK:
 *   exec_on_plan(x, &msg, now, &latest_state, &out);   apply(out)
 *   // after auth_open_command():
 *   exec_on_command(x, &cmd, now, &out);                apply(out)
 *   // robot thread, on every new state and at least every 10 ms:
 *   exec_on_link(x, robot_link_state(link), now, &out); apply(out)
 *   exec_tick(x, now, &latest_state, &out);             apply(out)
 *   exec_destroy(x);
 *
 * Not thread-safe: the caller serialises all calls (tars-server holds one
 * mutex over the executor and the robot link). */
#ifndef TARS_EXEC_H
#define TARS_EXEC_H

#include <stdbool.h>
#include <stdint.h>

#include "exec_codes.h"
#include "plan.h"
#include "robot_state.h"
#include "tars_command_t.h"
#include "tars_plan_t.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    int8_t state; /* tars_plan_status_t constant */
    int64_t plan_id;
    uint8_t plan_hash[32]; /* of the plan the status is about; zero if none */
    int16_t reason_code;   /* 0, plan_code_t or exec_code_t */
    char reason[320];
    int32_t waypoint; /* segment being executed */
    double progress;  /* 0..1 of the plan's duration */
    char sender[64];  /* who sent the plan (or the STOP) */
} exec_status_t;

typedef struct {
    bool stop;
    bool disable;
    bool enable;
    bool setpoint;
    double q[PLAN_JOINTS];
    double gripper;
    bool status;
    exec_status_t st;
    /* One line for the caller's log when a command or plan was refused or a
     * protective stop happened ("" otherwise). */
    char note[384];
} exec_out_t;

typedef struct {
    plan_rules_t rules;           /* validation rules (plan_rules_default) */
    robot_model_t model;          /* the server's robot (robot_model_puma560) */
    int64_t heartbeat_timeout_us; /* 200 ms: no HEARTBEAT for longer -> protective stop */
    int64_t state_timeout_us;     /* 50 ms: measured state older than this -> link fault */
    int64_t lease_grace_us;       /* 2 s: lease kept after a plan ends */
    int64_t status_period_us;     /* 100 ms: status while active */
    double following_error_rad;   /* 0.05: allowed distance from the recent setpoints */
    int64_t following_window_us;  /* 100 ms: "recent" (covers the controller's lag) */
    double settle_tol_rad;        /* 0.005: end of plan reached when this close */
    int64_t settle_timeout_us;    /* 2 s after the plan's end */
    double pause_ramp_s;          /* full 1 -> 0 time-scaling ramp; 0 = from the model */
} exec_config_t;

void exec_config_default(exec_config_t *cfg);

typedef struct exec exec_t;

/* NULL on allocation failure or a config out of range. */
exec_t *exec_create(const exec_config_t *cfg);
void exec_destroy(exec_t *x);

/* An authenticated plan. Refused (status REJECTED, reason) when: another
 * sender holds the lease, a plan is active, the robot is not ready (latest
 * NULL/stale, e-stop, controller fault, link not OK), or validation against
 * latest->q fails. Accepted: the executor keeps ITS OWN copy (the message is
 * never read again), status ACCEPTED, the lease goes to msg->sender, the
 * heartbeat clock starts, and out.enable is set when the controller must be
 * re-armed (after any STOP, or drives off). Motion starts at the next tick. */
void exec_on_plan(exec_t *x, const tars_plan_t *msg, int64_t now_us, const robot_state_t *latest,
                  exec_out_t *out);

/* An authenticated command. STOP from anyone, in every state: out.stop and
 * state STOPPED. Others from a non-holder while the lease is held: refused
 * (note says LEASE_HELD). Returns 0 if acted on, else the reason code. */
int exec_on_command(exec_t *x, const tars_command_t *cmd, int64_t now_us, exec_out_t *out);

/* The controller link's state (ROBOT_LINK_*). FAULT during a plan aborts;
 * every transition into OK asks for a STOP first (never resume). */
void exec_on_link(exec_t *x, int link_state, int64_t now_us, exec_out_t *out);

/* The server could not read every command datagram (the kernel dropped
 * some on the command socket: a flood beyond what it can read). One of
 * them may have been a STOP, so an active plan is aborted (COMMANDS_LOST,
 * `why` in the reason) and STOP sent; otherwise nothing happens. */
void exec_on_commands_lost(exec_t *x, const char *why, int64_t now_us, exec_out_t *out);

/* One control tick: checks (e-stop, fault, stale state, heartbeat,
 * following error), then the setpoint at the plan clock, the settle phase,
 * and the periodic status. latest may be NULL (no state yet). */
void exec_tick(exec_t *x, int64_t now_us, const robot_state_t *latest, exec_out_t *out);

/* Someone else (the streaming executor, stream.h) sent the controller a
 * STOP: the next accepted plan must re-arm it with ENABLE. */
void exec_note_stop(exec_t *x);

/* Read-only views (tests, server log). */
exec_state_t exec_state(const exec_t *x);
/* Lease holder's name, or NULL when no lease is held at now_us. */
const char *exec_lease_holder(const exec_t *x, int64_t now_us);
/* The lease at now_us, for TARS_STATUS: holder "" when free; age since the
 * holder took it (a plan of theirs accepted while the lease was free or
 * another's had lapsed); expires_in_us -1 while their plan is active (the
 * grace starts when it ends), else what is left of the grace; 0 when free. */
typedef struct {
    char holder[64];
    int64_t age_us;
    int64_t expires_in_us;
} exec_lease_t;
void exec_lease(const exec_t *x, int64_t now_us, exec_lease_t *out);
/* The plan clock (s into the plan) and time scale (0..1). */
double exec_plan_time(const exec_t *x);
double exec_time_scale(const exec_t *x);

#ifdef __cplusplus
}
#endif

#endif
