/* The emulated master-arm DAQ board: what the firmware of a small
 * microcontroller board would do (sample six encoders and two buttons at a
 * fixed rate, stamp a sequence number and its own µs clock, append a CRC),
 * plus fault injection. Transport-free: emu_usb.c serves its packets on an
 * emulated usbfs device, emu_serial.c writes them COBS-framed to a pty.
 *
 * Thread-safe: the transports call emu_board_next() from their own threads
 * while a test or the CLI injects faults. */
#ifndef TARS_EMU_BOARD_H
#define TARS_EMU_BOARD_H

#include <stdbool.h>
#include <stdint.h>

#include "master_packet.h"

typedef enum {
    EMU_FAULT_STALL,           /* stop answering: transfers time out (persistent) */
    EMU_FAULT_RESUME,          /* answer again after STALL */
    EMU_FAULT_CORRUPT_CRC,     /* next packet has a flipped payload bit (one shot) */
    EMU_FAULT_OUT_OF_RANGE,    /* next packet: joint 1 counts far outside any range (one shot) */
    EMU_FAULT_JUMP,            /* joint 1 steps by jump_counts from the next packet on (persistent) */
    EMU_FAULT_SEQ_GAP,         /* skip seq_gap sequence numbers before the next packet */
    EMU_FAULT_ENCODER,         /* next packet carries MASTER_PKT_FLAG_ENCODER_FAULT (one shot) */
    EMU_FAULT_DEADMAN_RELEASE, /* clear the enable button (persistent, like a released switch) */
    EMU_FAULT_DEADMAN_PRESS,   /* set the enable button */
    EMU_FAULT_UNPLUG,          /* the cable is pulled: every usbfs call fails with ENODEV */
    EMU_FAULT_REPLUG,          /* plugged back in; samples resume with a fresh session */
} emu_fault_t;

typedef struct {
    unsigned rate_hz;      /* samples per second (device time), default 250 */
    int32_t counts0[MASTER_JOINTS]; /* counts at rest; default 0 */
    int32_t sway_counts;   /* amplitude of a slow sine on every joint (0: still) */
    int32_t jump_counts;   /* step of EMU_FAULT_JUMP, default 1000 */
    unsigned seq_gap;      /* sequence numbers skipped by EMU_FAULT_SEQ_GAP, default 10 */
    uint16_t buttons;      /* buttons at start, MASTER_BTN_* */
    uint16_t firmware;     /* identity: major << 8 | minor, default 0x0100 */
    const char *model;     /* identity, up to 8 chars, default "TARSDAQ" */
} emu_board_config_t;

typedef struct emu_board emu_board_t;

/* Fills c with the defaults above. */
void emu_board_config_default(emu_board_config_t *c);

emu_board_t *emu_board_create(const emu_board_config_t *c);
void emu_board_destroy(emu_board_t *b);

/* Takes the next packet when one is due at host time now_us (CLOCK_MONOTONIC
 * µs): returns 1 and fills out, or 0 when none is due yet (or the board is
 * stalled / unplugged). Packets are due every 1/rate s of device time; a
 * late reader gets the backlog one by one without gaps, like a board with a
 * FIFO, so device time always advances by exactly one period per packet. */
int emu_board_next(emu_board_t *b, int64_t now_us, uint8_t out[MASTER_PKT_LEN]);

/* Host time the next packet is due, for transports that sleep. */
int64_t emu_board_due_us(emu_board_t *b);

int emu_board_inject(emu_board_t *b, emu_fault_t f); /* 0 or -EINVAL */
/* Parses "stall", "resume", "crc", "range", "jump", "gap", "encoder",
 * "release", "press", "unplug", "replug". -EINVAL for another word. */
int emu_fault_parse(const char *word, emu_fault_t *out);

void emu_board_set_counts(emu_board_t *b, const int32_t counts[MASTER_JOINTS]);
bool emu_board_unplugged(emu_board_t *b);
void emu_board_identity(emu_board_t *b, master_identity_t *id);

#endif
