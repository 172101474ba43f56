/* The operator's master arm: a DAQ board read over USB (libusb, vendor
 * interrupt endpoint) or serial (COBS frames on a tty), calibrated to joint
 * angles, guarded by a dead-man switch and a fault state machine
 * (docs/master_arm.md). Produces the fields of tars_master_arm_t.
 *
 * A dedicated thread per master reads the device (blocking transfers with a
 * timeout of one cycle), so a stalled or unplugged board is noticed within
 * one cycle however busy the caller is. Every sample, good or held, goes to
 * a queue; master_fd() becomes readable when the queue is not empty.
 *
 *   char err[256];
 *   master_calib_t cal; master_calib_default(&cal);
 *   master_t *m = master_create("usb:1209:0001", &cal, err, sizeof err);
 *   if (!m) { fprintf(stderr, "tars-server: master arm %s\n", err); return 1; }
 *   // poll(master_fd(m), POLLIN) ...
 *   master_sample_t s;
 *   while (master_read(m, &s) == 0)
 *       if (!s.holding) follow(s.q); // holding: values are frozen, do not move
 *   master_destroy(m);
 */
#ifndef TARS_MASTER_H
#define TARS_MASTER_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "master_calib.h"
#include "master_packet.h"

/* tars_master_arm_t LINK_* (proto/master_arm_t.lcm) */
#define MASTER_LINK_CONNECTING 0
#define MASTER_LINK_OK 1
#define MASTER_LINK_FAULT 2

typedef enum {
    MASTER_FAULT_NONE = 0,
    MASTER_FAULT_TIMEOUT,  /* no sample within timeout_ms */
    MASTER_FAULT_UNPLUG,   /* device gone (LIBUSB_ERROR_NO_DEVICE, tty hangup) or not found */
    MASTER_FAULT_IO,       /* another transfer error */
    MASTER_FAULT_CRC,      /* packet CRC mismatch / serial framing error */
    MASTER_FAULT_PROTOCOL, /* wrong length, magic, version or joint count */
    MASTER_FAULT_RANGE,    /* an angle outside its calibrated range */
    MASTER_FAULT_JUMP,     /* a joint moved more than max_step_rad per sample */
    MASTER_FAULT_SEQ_GAP,  /* more than max_seq_gap samples lost, or seq repeated */
    MASTER_FAULT_ENCODER,  /* the board flagged an encoder fault */
    MASTER_FAULT_COUNT_
} master_fault_t;

typedef struct {
    int64_t sample_us; /* CLOCK_MONOTONIC µs when the sample (or fault) was read */
    int64_t device_us; /* board clock, unwrapped from 32 bits; held on faults */
    uint32_t seq;      /* board seq, unwrapped from 16 bits */
    int link_state;    /* MASTER_LINK_* */
    /* true: do not follow. q/counts are the last live values (or the first
     * good ones of the session before it went live). Set on every fault, when
     * the enable is released, and after a fault until the enable is released
     * and pressed again; never cleared by the device alone. */
    bool holding;
    uint32_t buttons; /* MASTER_BTN_* as last received (0 on CRC errors / outages) */
    int num_joints;
    int32_t counts[MASTER_JOINTS];
    double q[MASTER_JOINTS]; /* rad */
    master_fault_t fault;    /* detected in this sample; NONE otherwise */
    master_fault_t latched;  /* last fault, kept until the operator re-arms */
} master_sample_t;

typedef struct {
    uint64_t samples; /* samples queued, good and held */
    uint64_t packets; /* packets received intact */
    uint64_t faults[MASTER_FAULT_COUNT_];
    uint64_t reconnects; /* successful (re)opens after the first */
    uint64_t dropped;    /* samples lost because the reader lagged > queue size */
    bool have_identity;  /* USB only: GET_IDENTITY answered */
    master_identity_t identity;
} master_stats_t;

typedef struct master master_t;

/* spec: "usb:VVVV:PPPP" (hex ids), "usb:VVVV:PPPP?serial=ABC", or
 * "serial:/dev/ttyACM0[?baud=N]". The calibration is copied and validated.
 * The device need not be present: the thread retries with backoff and the
 * link stays CONNECTING / FAULT meanwhile. NULL on a bad spec or
 * calibration, or when libusb or the thread cannot start. */
master_t *master_create(const char *spec, const master_calib_t *cal, char *err, size_t errlen);
void master_destroy(master_t *m);

/* Readable (POLLIN) while samples are queued. */
int master_fd(const master_t *m);
const char *master_name(const master_t *m);

/* Oldest queued sample: 0, or -EAGAIN when the queue is empty. */
int master_read(master_t *m, master_sample_t *out);

void master_stats(master_t *m, master_stats_t *out);

const char *master_fault_name(master_fault_t f); /* "timeout", ..., "?" */

#endif
