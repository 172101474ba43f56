/* The server's link to a robot controller over a serial line speaking the
 * TARS wire protocol (docs/serial_protocol.md).
 *
 * Single-threaded by design: the robot thread owns the link, polls
 * robot_link_fd(), calls robot_link_on_readable() when it is readable and
 * robot_link_tick() at least every few milliseconds. Functions return 0 or
 * -errno; create returns NULL with a one-line reason in err
 * (docs/conventions.md).
 *
 *   char err[256];
 *   robot_link_t *l = robot_link_create("serial:/dev/ttyUSB0?baud=115200", err, sizeof err);
 *   if (!l) { fprintf(stderr, "tars-server: robot %s\n", err); return 1; }
 *   robot_state_t st[16]; int n;
 *   // poll(robot_link_fd(l)) readable:
 *   robot_link_on_readable(l, st, 16, &n);   // n new states, oldest first
 *   robot_link_tick(l, now_us);              // CONNECTING / OK / FAULT
 *   if (robot_link_take_events(l) & ROBOT_LINK_EV_RECONNECT_STOP) abort the plan;
 */
#ifndef TARS_ROBOT_LINK_H
#define TARS_ROBOT_LINK_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "robot_state.h"

typedef struct {
    uint64_t frames_ok; /* every valid frame, any type */
    uint64_t states;    /* valid STATE frames */
    uint64_t crc_errors;
    uint64_t resyncs; /* frames discarded for any reason */
    uint64_t bytes_dropped;
    uint64_t seq_gaps;          /* controller frames lost (gaps in its seq) */
    uint64_t states_overflowed; /* states dropped because `max` was too small */
    uint64_t acks, naks;
    uint16_t last_nak_seq;   /* our seq the last NAK refers to */
    uint8_t last_nak_status; /* its WIRE_STATUS_* */
    uint16_t firmware;       /* from VERSION, 0 until one arrived */
    uint16_t state_rate_hz;  /* from VERSION, 0 until one arrived */
    /* the decoder's reject reasons (resyncs is their sum with crc_errors) */
    uint64_t length_errors, version_errors, type_errors, framing_errors;
    uint64_t setpoints_sent;
    uint64_t setpoints_refused; /* not sent: link not OK (-ENOLINK) */
    uint64_t tx_full;           /* frames not sent: tty output buffer full */
    uint64_t faults;            /* transitions into FAULT */
    uint64_t reconnect_stops;   /* STOPs sent because the link came back */
    /* The device itself (docs/serial_protocol.md, "Reopening the tty"). */
    bool device_gone;          /* the tty hung up and is closed */
    bool reopening;            /* ... and is being reopened with backoff (not for a
                                * /dev/pts/N path: that number goes to the next pty) */
    uint64_t unplugs;          /* times the tty hung up (read error) */
    uint64_t reopens;          /* successful reopens after that */
    uint64_t reopen_failures;  /* reopen attempts that failed (device still away) */
    int last_error;            /* errno of the last failure (read or reopen), 0 none */
    const char *last_error_op; /* its step: "read", "open", "tcsetattr", ... (static) */
} robot_link_stats_t;

/* Events latched by the link until robot_link_take_events() reads them. */
#define ROBOT_LINK_EV_FAULT 0x1u /* the link went FAULT */
/* The link came back from FAULT and the STOP was sent before any other
 * frame: the controller is latched (NAK STOPPED) until ENABLE. Whatever plan
 * ran before the fault is over; the executor must not resume it. */
#define ROBOT_LINK_EV_RECONNECT_STOP 0x2u
#define ROBOT_LINK_EV_GONE 0x4u     /* the tty hung up; the link closed it (FAULT) */
#define ROBOT_LINK_EV_REOPENED 0x8u /* a reopen of the gone tty succeeded */

typedef struct robot_link robot_link_t;

/* spec: "serial:PATH" or "serial:PATH?baud=N" (N a rate of the serial
 * module's table, 9600..4000000, default 115200; server/serial/). Opens
 * PATH O_NOCTTY|O_NONBLOCK, makes it raw, and says HELLO. */
robot_link_t *robot_link_create(const char *spec, char *err, size_t errlen);
void robot_link_destroy(robot_link_t *link);

/* The tty's fd, or -1 while the device is gone (poll() ignores a negative
 * fd). It changes after a reopen: take it afresh before every poll. */
int robot_link_fd(const robot_link_t *link);
const char *robot_link_name(const robot_link_t *link); /* the spec, for log lines */

/* Drain the fd and decode. Up to `max` new STATEs are stored in out[],
 * oldest first (when more arrived, the newest `max` are kept). Returns 0,
 * or the -errno of a failed read (-EIO: the device hung up). After a read
 * error the link has closed the tty, is FAULT, raised ROBOT_LINK_EV_GONE,
 * and robot_link_tick() reopens the same path with backoff (100 ms,
 * doubling to 2 s) until it is back; the caller keeps the link. A
 * /dev/pts/N path is not reopened (stats.reopening false): the kernel gives
 * the number to the next pty, which is not our controller. */
int robot_link_on_readable(robot_link_t *link, robot_state_t *out, int max, int *n_out);

/* Commands. 0, -EAGAIN when the tty's output buffer is full (the frame is
 * not sent; for setpoints the next one supersedes it), -ENOLINK while the
 * device is gone, or -errno.
 * Setpoints also fail with -ENOLINK unless the link is OK (no setpoints into
 * a link that is CONNECTING or FAULT) and while the reconnect STOP is still
 * owed. After FAULT -> OK, when setpoints were sent since the last STOP,
 * the link sends STOP before any other frame (from
 * robot_link_on_readable or robot_link_tick, or ahead of the next command)
 * and raises ROBOT_LINK_EV_RECONNECT_STOP. */
int robot_link_send_setpoint(robot_link_t *link, const double q[ROBOT_JOINTS], double gripper);
int robot_link_send_stop(robot_link_t *link);
int robot_link_send_enable(robot_link_t *link, bool enable);
/* Seq the next frame we send will carry (to match it with setpoint_seq / NAKs). */
uint16_t robot_link_next_seq(const robot_link_t *link);

/* State machine. CONNECTING until the first STATE (FAULT if none within
 * 1 s); OK while STATEs keep coming; FAULT when none arrived for 3 state
 * periods and at least 50 ms (period learnt from the controller's timestamps);
 * OK again as soon as they resume; FAULT at once when the tty hung up, and
 * while it is gone (each tick past the backoff tries one reopen). Returns
 * the state (ROBOT_LINK_*). */
int robot_link_tick(robot_link_t *link, int64_t now_us);
int robot_link_state(const robot_link_t *link);
/* The current FAULT timeout in µs (3 periods, floored). */
int64_t robot_link_timeout_us(const robot_link_t *link);

void robot_link_stats(const robot_link_t *link, robot_link_stats_t *out);
/* ROBOT_LINK_EV_* raised since the last call (then cleared). */
unsigned robot_link_take_events(robot_link_t *link);

#endif
