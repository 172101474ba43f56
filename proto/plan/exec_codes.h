/* The executor's reason codes and states as they travel in
 * TARS_PLAN_STATUS (plan_status_t.reason_code, .state), and their names.
 * Shared by the server's executor (server/exec/) and every client that
 * prints or matches them (tars-plan, the operator window): one table, so the
 * two sides can never disagree on what a number means. docs/safety.md. */
#ifndef TARS_EXEC_CODES_H
#define TARS_EXEC_CODES_H

#ifdef __cplusplus
extern "C" {
#endif

/* Executor reason codes (plan_status_t.reason_code). 1..99 are plan_code_t;
 * these start at 100. Never renumber: clients print and match them. */
typedef enum {
    EXEC_ERR_LEASE_HELD = 100,       /* another client holds the control lease */
    EXEC_ERR_BUSY = 101,             /* a plan is already active: stop it first */
    EXEC_ERR_ROBOT_NOT_READY = 102,  /* no fresh state, link not OK, or e-stop active */
    EXEC_ERR_STOP_COMMAND = 103,     /* STOP command (from any authenticated sender) */
    EXEC_ERR_HEARTBEAT_LOST = 104,   /* no HEARTBEAT from the lease holder for > timeout */
    EXEC_ERR_FOLLOWING = 105,        /* |q_measured - q_setpoint| beyond the threshold */
    EXEC_ERR_LINK_FAULT = 106,       /* controller link FAULT or stale state */
    EXEC_ERR_ESTOP = 107,            /* the controller reports the emergency stop */
    EXEC_ERR_CONTROLLER_FAULT = 108, /* the controller reports FAULT */
    EXEC_ERR_NO_PLAN = 109,          /* PAUSE/RESUME without a (matching) active plan */
    EXEC_ERR_UNSUPPORTED = 110,      /* command this server does not implement (HOME) */
    EXEC_ERR_DISABLED = 111,         /* DISABLE command during a plan */
    EXEC_ERR_NOT_SETTLED = 112,      /* end of plan reached, arm did not settle in time */
    EXEC_ERR_BAD_PLAN = 113,         /* plan message not convertible (sizes, robot name) */
    /* Direct teleoperation (server/exec/stream.h, docs/safety.md) */
    EXEC_ERR_DEADMAN = 114,       /* dead-man not held: stream start refused, or released: STOP */
    EXEC_ERR_STREAM_STALE = 115,  /* no stream target for longer than the stop timeout */
    EXEC_ERR_STREAM_ORDER = 116,  /* target of an old session, or seq not above the last */
    EXEC_ERR_STREAM_RATE = 117,   /* targets faster than the server's stream rate limit */
    EXEC_ERR_STREAM_JUMP = 118,   /* target too far from the arm (start) or the last target */
    EXEC_ERR_COMMANDS_LOST = 119, /* the kernel dropped datagrams on the command socket */
    EXEC_ERR_MAX
} exec_code_t;

/* Name of a plan_code_t (1..99) or exec_code_t (100..), "OK" for 0. */
const char *exec_code_name(int code);

/* Executor states. The values equal tars_plan_status_t's constants where
 * one exists; IDLE is "no plan yet" (never published as a state). */
typedef enum {
    EXEC_IDLE = -1,
    EXEC_ACCEPTED = 2,
    EXEC_EXECUTING = 3,
    EXEC_PAUSED = 4,
    EXEC_COMPLETED = 5,
    EXEC_ABORTED = 6,
    EXEC_STOPPED = 7,
} exec_state_t;

#define EXEC_STATUS_REJECTED 1 /* tars_plan_status_t REJECTED: a status, not a state */

/* Name of a state (exec_state_t or the REJECTED/RECEIVED statuses):
 * "EXECUTING", ..., "REJECTED"; "?" for an unknown value. */
const char *exec_state_name(int state);

#ifdef __cplusplus
}
#endif

#endif
