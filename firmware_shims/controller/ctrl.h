/* The controller's side of the TARS serial protocol (docs/controller.md),
 * for a lab's own interface board between the server and a robot's servo
 * amplifiers: frame intake (proto/wire's streaming decoder), the command
 * rules (ENABLE / DISABLE / STOP / SETPOINT checks, e-stop, fault), the
 * setpoint watchdog and the periodic STATE report.
 *
 * Portable C11 for microcontrollers and hosts alike: integers only (angles
 * in µrad, as on the wire), no malloc, no OS calls, no globals: the board
 * gives it a tx function and calls it from its UART receive path and its
 * servo tick. The same file runs in the Cortex-M reference firmware
 * (cortex_m/) and on a host against tars-server (tars-ctrl-host). */
#ifndef TARS_CTRL_H
#define TARS_CTRL_H

#include <stdbool.h>
#include <stdint.h>

#include "wire.h"

#define CTRL_JOINTS WIRE_NUM_JOINTS

typedef struct {
    int32_t lo_urad[CTRL_JOINTS], hi_urad[CTRL_JOINTS]; /* joint limits */
    int32_t vmax_urad_s[CTRL_JOINTS];                   /* for the jump check */
    uint32_t watchdog_us;     /* setpoints stop arriving mid-move: HOLD (100000) */
    uint32_t state_period_us; /* STATE every this many µs (5000 = 200 Hz) */
    uint16_t firmware;        /* major << 8 | minor, reported in VERSION */
    char model[9];            /* reported in VERSION, e.g. "PUMA560" */
} ctrl_config_t;

/* The PUMA 560 of DESIGN.md: its limits and the emulator's joint speeds. */
void ctrl_config_puma560(ctrl_config_t *cfg);

/* Writes one complete frame to the line. On a board: into the UART's
 * transmit ring (the frame is at most WIRE_MAX_FRAME bytes). */
typedef void (*ctrl_tx_fn)(void *user, const uint8_t *frame, uint32_t len);

/* What the servo loop must do after ctrl_tick. */
typedef struct {
    bool drives_on;                  /* power the amplifiers, brakes released */
    bool hold;                       /* stay where you are (STOP, watchdog) */
    int32_t target_urad[CTRL_JOINTS]; /* track this when drives_on && !hold */
    uint8_t gripper;                 /* 0 closed .. 255 open */
} ctrl_servo_cmd_t;

typedef struct {
    uint32_t setpoints, refused, stops, watchdog_holds, frames_sent;
} ctrl_counts_t;

/* Public only so it can live in static storage; fields are private. */
typedef struct {
    ctrl_config_t cfg;
    ctrl_tx_fn tx;
    void *tx_user;
    wire_decoder_t dec;
    uint8_t dec_buf[WIRE_MAX_BODY];
    uint16_t tx_seq;
    uint32_t now_us, next_state_us, last_setpoint_us, last_nak_us;
    bool enabled, stop_latched, hold, fault, estop, streaming, have_nak, state_started;
    uint16_t setpoint_seq;
    int32_t target[CTRL_JOINTS];
    uint8_t gripper_target;
    int32_t q[CTRL_JOINTS];           /* measured, from ctrl_set_measured */
    int16_t qd[CTRL_JOINTS];
    uint8_t gripper;
    bool moving;
    ctrl_counts_t n;
} ctrl_t;

/* Drives off, brakes on, target = the measured pose given. */
void ctrl_init(ctrl_t *c, const ctrl_config_t *cfg, ctrl_tx_fn tx, void *tx_user,
               const int32_t q_urad[CTRL_JOINTS]);

/* Bytes from the line, in order (a UART ISR's ring drained by the main
 * loop). Decodes frames and answers them; now_us is the board's clock. */
void ctrl_rx(ctrl_t *c, const uint8_t *data, uint32_t len, uint32_t now_us);

/* The servo loop's measurement: encoders (µrad), velocities (mrad/s),
 * gripper, and whether any joint is still moving toward its target. */
void ctrl_set_measured(ctrl_t *c, const int32_t q_urad[CTRL_JOINTS],
                       const int16_t qd_mrad_s[CTRL_JOINTS], uint8_t gripper, bool moving);

/* Hardware inputs: the e-stop chain (drives drop, stays off until ENABLE),
 * an amplifier/encoder fault (latched until ENABLE). */
void ctrl_set_estop(ctrl_t *c, bool on);
void ctrl_set_fault(ctrl_t *c, bool on);

/* Call every servo period: runs the watchdog, sends STATE when due and
 * says what the servo loop must do. */
void ctrl_tick(ctrl_t *c, uint32_t now_us, ctrl_servo_cmd_t *out);

const ctrl_counts_t *ctrl_counts(const ctrl_t *c);
const wire_stats_t *ctrl_wire_stats(const ctrl_t *c);

#endif
