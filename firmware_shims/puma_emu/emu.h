/* tars-puma-emu internals shared by its files:
 *   puma_emu.c  main, poll loop, the (faulty) line between pty and decoder
 *   emu_ctrl.c  the controller: commands, setpoint checks, servo ticks,
 *               watchdog, e-stop, following-error fault, control socket
 *               commands, ground-truth log
 *   emu_args.c  command line
 *   bench_socket.c  the test bench's control socket (--control PATH)
 * One emu_t per process, passed explicitly (no globals). */
#ifndef PUMA_EMU_H
#define PUMA_EMU_H

#include "bench_socket.h"
#include "line_faults.h"
#include "servo.h"
#include "wire.h"

#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>

#include "truth_ring.h"

#define PROG "tars-puma-emu"
#define WATCHDOG_US 100000 /* setpoints older than this while moving: hold */

typedef enum { MOTION_HOLD, MOTION_DEMO } motion_t;

typedef struct {
    uint64_t setpoints_applied;
    uint64_t refused[8]; /* per WIRE_STATUS_* of the refusal */
    uint64_t naks_sent;  /* refusals actually NAKed (rate-limited) */
    uint64_t watchdog_holds, stops, estops, faults;
    uint64_t tx_frames, tx_dropped, tx_cut_bytes, rx_cut_bytes;
} emu_counters_t;

typedef struct {
    /* ---- the pty and the line --------------------------------------- */
    int master;
    char slave[64];
    bool connected;
    bool need_delim; /* a write was cut short: start the next with 0x00 */
    wire_decoder_t dec;
    uint8_t dec_buf[WIRE_MAX_BODY];
    uint16_t tx_seq;
    line_dir_t tx, rx; /* fault injection, controller->host and host->controller */
    bool cut;          /* cable cut: nothing in, nothing out */
    bool unplugged;    /* the "adapter" is out: no pty at all (master < 0) */
    int64_t cut_after_us; /* --cut-after-ms, from start; < 0: not armed */
    int tx_pieces;        /* --tx-pieces: each frame to the host in this many writes */
    uint64_t seed;

    /* ---- the controller ---------------------------------------------- */
    servo_limits_t lim;
    servo_t servo;
    double start[SERVO_JOINTS];
    double gripper, gripper_target;
    bool enabled, estop, stop_latched, hold, fault;
    bool host_driving;  /* a host setpoint arrived: demo motion yields for good */
    bool sp_streaming;  /* last_setpoint_* describe the current stream */
    uint16_t setpoint_seq;
    int64_t last_setpoint_us, last_nak_us, t0_us, sim_us, now_us;
    motion_t motion;
    int rate_hz;
    int stuck_joint; /* 1-based, 0 none (from --stuck-joint) */

    /* ---- bench side ---------------------------------------------------- */
    ctl_t ctl;
    const char *ctl_path, *link_path, *log_path;
    const char *truth_name;           /* --truth: shared-memory ring of the true pose */
    struct tars_truth_ring *truth;    /* for the filmed lab (docs/lab_scene.md) */
    FILE *log;
    int64_t last_log_us;
    emu_counters_t n;
} emu_t;

/* emu_args.c: fills e from argv. 0, or -1 after printing a one-line error
 * (exit 2); --help prints usage and exits 0. */
int emu_parse_args(emu_t *e, int argc, char **argv);

/* puma_emu.c: frame output through the faulty line. */
void emu_send(emu_t *e, wire_msg_t *m);

/* emu_ctrl.c */
void emu_on_msg(emu_t *e, const wire_msg_t *m);
void emu_simulate(emu_t *e);          /* one servo tick at e->now_us */
void emu_send_state(emu_t *e);
void emu_set_estop(emu_t *e, bool on); /* the hardware e-stop input */
void emu_set_cut(emu_t *e, bool on);
/* puma_emu.c: unplug closes the pty (the host's tty hangs up) and removes
 * the --link symlink; plug opens a new pty behind the same link. 0 or
 * -errno (*what names the failing call). */
int emu_set_unplugged(emu_t *e, bool on, const char **what);
void emu_session_reset(emu_t *e);     /* a host (re)opened the line */
void emu_control_cmd(void *arg, const char *line, char *reply, size_t cap);
void emu_log_event(emu_t *e, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

#endif
