/* tars-server's control path: signed TARS_PLAN / TARS_COMMAND in, the
 * executor (server/exec) in the middle, setpoints/STOP to the robot link and
 * TARS_PLAN_STATUS out. docs/safety.md ("Execution") has the rules.
 *
 * Threads and locking:
 *   receive thread  (control_start): TARS_COMMAND, TARS_TELEOP, TARS_PLAN
 *                   and TARS_CLOCK_PING off the server's one inbound
 *                   socket (cmd_rx.h), in arrival order (when the URL is
 *                   not udpm: its own LCM handle, RAW lcm_subscribe on the
 *                   first three); auth_open_* before
 *                   anything else (the verifier belongs to this thread),
 *                   then the executors under the control lock. A STOP goes
 *                   to the controller from this thread, at once. Datagrams
 *                   the kernel dropped on that socket abort a running plan
 *                   or teleoperation session (COMMANDS_LOST), before
 *                   anything that arrived after them is acted on: one of
 *                   them may have been a STOP.
 *   robot thread    holds the control lock (control_lock) around every use
 *                   of the robot link and calls control_robot_locked() after
 *                   each read/tick; it publishes afterwards (control_flush)
 *                   so no LCM send happens under the lock.
 * The lock guards both executors (plans: exec.h; direct teleoperation:
 * stream.h), the robot link and the latest state. */
#ifndef TARS_SERVER_EXEC_CONTROL_H
#define TARS_SERVER_EXEC_CONTROL_H

#include <lcm/lcm.h>
#include <stddef.h>
#include <stdint.h>

#include "auth.h"
#include "clock_pong.h"
#include "exec.h"
#include "robot/robot_link.h"

#define TARS_CHANNEL_PLAN "TARS_PLAN"
#define TARS_CHANNEL_COMMAND "TARS_COMMAND"
#define TARS_CHANNEL_PLAN_STATUS "TARS_PLAN_STATUS"
#define TARS_CHANNEL_TELEOP "TARS_TELEOP" /* teleop_t: direct teleoperation (stream.h) */

typedef struct control control_t;

/* What the robot thread publishes/logs after releasing the lock. */
typedef struct {
    int n_status;
    exec_status_t status[4];
    int64_t seq[4];                      /* the status sequence number of each */
    char sender[4][AUTH_SENDER_MAX + 1]; /* the request each answers (plan_status_t) */
    int64_t counter[4];
    const tars_plan_t *request; /* set while a TARS_PLAN is handled */
    int n_notes;
    char notes[4][384];
} control_pending_t;

/* Creates the verifier (the session starts now) and the executor. pub
 * publishes TARS_PLAN_STATUS; lcm_url ("" = LCM's default) is opened again
 * for receiving. link must outlive the control. NULL + err. */
control_t *control_create(lcm_t *pub, const char *lcm_url, robot_link_t *link,
                          const exec_config_t *cfg, char *err, size_t errlen);
/* Loads a key file (tars_key_load's checks: missing, wrong size, readable by
 * others...); err names the file. 0 or -errno. Before control_start. */
int control_add_key(control_t *c, const char *path, char *err, size_t errlen);
/* The inbound socket reads TARS_CLOCK_PING too: p answers them (on the
 * receive thread) when this returns 1; 0 = no socket (memq://), the caller
 * subscribes itself. Before start. */
int control_take_clock(control_t *c, clock_pong_t *p);
/* The inbound socket's buffer (cmd_rx_set_rcvbuf; 0 = default); returns
 * the bytes granted, or 0 when commands come through LCM. Before start. */
int control_set_command_rcvbuf(control_t *c, int bytes);
/* Direct teleoperation's age window (stream.h max_age_us), 1..5000 ms;
 * 250 unless set. 0 or -EINVAL (out of range) / -ENOMEM. Before start. */
int control_set_teleop_max_age_ms(control_t *c, int ms);
/* Subscribes and starts the receive thread. 0 or -errno. */
int control_start(control_t *c);
/* Stops the thread, sends a last STOP if a plan was active, frees. NULL ok. */
void control_destroy(control_t *c);

/* NULL-safe: without plan execution the robot thread runs unlocked. */
void control_lock(control_t *c);
void control_unlock(control_t *c);

/* Lock held. New states from the link (n may be 0: a timer tick), the link
 * state, now. Runs the executor and sends its commands on the link. */
void control_robot_locked(control_t *c, const robot_state_t *states, int n, int link_state,
                          int64_t now_us, control_pending_t *pend);
/* Lock NOT held: publishes pending statuses, prints pending notes. */
void control_flush(control_t *c, control_pending_t *pend);

/* The control lease now, a plan's or a teleoperation session's, for
 * TARS_STATUS (any thread; takes the control lock). */
void control_lease(control_t *c, exec_lease_t *out);

/* The verifier's results per auth_code_t since start (any thread; c NULL:
 * all zero). */
void control_counts(control_t *c, uint64_t out[AUTH_NUM_CODES]);

/* The inbound socket (cmd_rx.h), for TARS_STATUS (any thread). */
typedef struct {
    int have_socket;       /* 0: commands come through LCM (not a udpm:// URL) */
    uint64_t datagrams;    /* read off it, any channel */
    uint64_t kernel_drops; /* dropped by the kernel (buffer full) */
    uint64_t rate;         /* datagrams/s arriving, last full second */
    int rcvbuf_bytes;
} control_cmd_stats_t;
void control_cmd_stats(control_t *c, control_cmd_stats_t *out);

#endif
