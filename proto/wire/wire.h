/* TARS serial wire protocol between the server and a robot controller.
 *
 * Spec: docs/serial_protocol.md (frame layout, message table, test vectors).
 * Portable C11 for hosts and microcontrollers alike: no malloc, no OS calls,
 * no struct memcpy onto the wire; every field is encoded explicitly,
 * little-endian. Functions return 0 or -errno (docs/conventions.md); the
 * errno constants come from <errno.h>, which freestanding toolchains
 * (newlib, picolibc) provide too.
 *
 * Frame, before byte stuffing:
 *   version u8 | type u8 | seq u16 | payload (fixed length per type) | crc16 u16
 * CRC-16/CCITT-FALSE over version..payload. The body is COBS-encoded and
 * terminated by one 0x00 byte, so 0x00 never appears inside a frame.
 */
#ifndef TARS_WIRE_H
#define TARS_WIRE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#define WIRE_VERSION 1 /* schema version byte; a change in meaning bumps it */
#define WIRE_NUM_JOINTS 6
#define WIRE_HEADER_LEN 4 /* version, type, seq */
#define WIRE_CRC_LEN 2
#define WIRE_MAX_PAYLOAD 64
#define WIRE_MAX_BODY (WIRE_HEADER_LEN + WIRE_MAX_PAYLOAD + WIRE_CRC_LEN)
/* COBS adds one code byte per 254 data bytes (one for bodies < 254), plus the
 * 0x00 delimiter. */
#define WIRE_MAX_FRAME (WIRE_MAX_BODY + 1 + WIRE_MAX_BODY / 254 + 1)

/* Message types. 0x0_: session, 0x1_: controller reports, 0x2_: host
 * commands, 0x3_: replies. */
typedef enum {
    WIRE_MSG_HELLO = 0x01,    /* host -> controller: ask for VERSION */
    WIRE_MSG_VERSION = 0x02,  /* controller -> host */
    WIRE_MSG_STATE = 0x10,    /* controller -> host, periodic */
    WIRE_MSG_SETPOINT = 0x20, /* host -> controller, streamed */
    WIRE_MSG_ENABLE = 0x21,   /* host -> controller: power drives, release brakes */
    WIRE_MSG_DISABLE = 0x22,  /* host -> controller: brakes on */
    WIRE_MSG_STOP = 0x23,     /* host -> controller: decelerate, latch until ENABLE */
    WIRE_MSG_ACK = 0x30,      /* controller -> host */
    WIRE_MSG_NAK = 0x31,      /* controller -> host */
} wire_msg_type_t;

/* STATE flags. The low three bits equal tars_joint_state_t FLAG_* so the
 * server can copy them through. */
#define WIRE_FLAG_ENABLED 0x01 /* drives powered, brakes released */
#define WIRE_FLAG_ESTOP 0x02   /* emergency-stop input active */
#define WIRE_FLAG_MOVING 0x04  /* some joint is moving or has not reached its setpoint */
#define WIRE_FLAG_FAULT 0x08   /* controller fault (drive, encoder, limit) */
#define WIRE_FLAG_HOLD 0x10    /* holding: watchdog expired or STOP latched */

/* ACK / NAK status codes */
typedef enum {
    WIRE_STATUS_OK = 0,
    WIRE_STATUS_NOT_ENABLED = 1, /* setpoint while disabled */
    WIRE_STATUS_STOPPED = 2,     /* setpoint while a STOP is latched */
    WIRE_STATUS_LIMIT = 3,       /* setpoint outside the joint limits */
    WIRE_STATUS_ESTOP = 4,       /* command refused: emergency stop active */
    WIRE_STATUS_FAULT = 5,       /* command refused: controller fault */
    /* Setpoint implausible: a joint would have to move further than it can
     * in the time since the previous setpoint, or the seq is not newer than
     * the last applied one. The last line of defence against a corrupted
     * frame that slipped past the CRC (docs/serial_protocol.md). */
    WIRE_STATUS_JUMP = 6,
} wire_status_t;

/* Physical units on the wire: joint angles int32 micro-radians, velocities
 * int16 milli-radians/s (+-32 rad/s), gripper u8 0..255 (0 closed, 255 open),
 * controller time u32 microseconds (wraps every 71.6 min; hosts unwrap). */
typedef struct {
    uint32_t controller_us;
    uint16_t setpoint_seq; /* seq of the last SETPOINT applied */
    uint8_t flags;         /* WIRE_FLAG_* */
    int32_t q_urad[WIRE_NUM_JOINTS];
    int16_t qd_mrad_s[WIRE_NUM_JOINTS];
    uint8_t gripper;
} wire_state_t;

typedef struct {
    int32_t q_urad[WIRE_NUM_JOINTS];
    uint8_t gripper;
} wire_setpoint_t;

typedef struct {
    uint16_t acked_seq; /* the host seq being answered */
    uint8_t acked_type; /* its message type */
    uint8_t status;     /* wire_status_t; 0 in ACK, non-zero in NAK */
} wire_ack_t;

typedef struct {
    uint16_t firmware; /* controller firmware version, major << 8 | minor */
    uint8_t num_joints;
    uint16_t state_rate_hz; /* nominal STATE rate */
    char model[9];          /* 8 bytes on the wire, NUL-padded; NUL-terminated here */
} wire_version_t;

/* One decoded message. `seq` is the sender's per-direction frame counter
 * (every frame the sender emits increments it, whatever its type). */
typedef struct {
    uint8_t type; /* wire_msg_type_t */
    uint16_t seq;
    union {
        wire_state_t state;
        wire_setpoint_t setpoint;
        wire_ack_t ack;
        wire_version_t version;
    } u;
} wire_msg_t;

/* CRC-16/CCITT-FALSE: poly 0x1021, init 0xFFFF, no reflection, no xorout. */
uint16_t wire_crc16(const uint8_t *data, size_t len);

/* COBS. Encode: returns 0 and *out_len (no delimiter appended), -ENOSPC if
 * cap is too small. Decode: -EINVAL for a malformed block (a 0x00 inside or
 * a code running past the end), -ENOSPC when the output does not fit. */
int wire_cobs_encode(const uint8_t *in, size_t len, uint8_t *out, size_t cap, size_t *out_len);
int wire_cobs_decode(const uint8_t *in, size_t len, uint8_t *out, size_t cap, size_t *out_len);

/* Payload length of a known type, or -1 for an unknown type. */
int wire_payload_len(uint8_t type);
const char *wire_msg_name(uint8_t type); /* "STATE", ..., "?" for unknown */

/* Encode msg into one complete frame (COBS body + 0x00). cap >= WIRE_MAX_FRAME
 * always suffices. -EINVAL for an unknown type, -ENOSPC when cap is short. */
int wire_encode(const wire_msg_t *msg, uint8_t *out, size_t cap, size_t *out_len);

/* Parse one unstuffed body (header + payload + CRC) into *msg. Errors:
 * -EPROTO unknown version, -EBADMSG bad CRC, -EMSGSIZE wrong length for the
 * type (or shorter than a header), -ENOMSG unknown type. */
int wire_parse_body(const uint8_t *body, size_t len, wire_msg_t *msg);

/* Unit conversions, rounding to nearest and saturating at the field range. */
int32_t wire_rad_to_urad(double rad);
double wire_urad_to_rad(int32_t urad);
int16_t wire_rad_s_to_mrad_s(double rad_s);
double wire_mrad_s_to_rad_s(int16_t mrad_s);
uint8_t wire_gripper_to_u8(double open01);
double wire_gripper_from_u8(uint8_t g);

/* ---- streaming decoder ------------------------------------------------ */

typedef struct {
    uint32_t frames_ok;
    uint32_t crc_errors;
    uint32_t length_errors; /* too short, too long, or wrong for the type */
    uint32_t version_errors;
    uint32_t type_errors;    /* unknown message type */
    uint32_t framing_errors; /* COBS block cut short by a delimiter */
    uint32_t resyncs;        /* frames discarded, any reason: sum of the above */
    uint32_t bytes_dropped;  /* bytes of discarded frames, delimiters excluded */
} wire_stats_t;

/* Caller-provided storage: `buf` holds one unstuffed body while it arrives;
 * cap >= WIRE_MAX_BODY accepts every valid frame (larger is harmless). The
 * struct is public only so it can live on a microcontroller's stack or in
 * static storage; treat its fields as private except `stats`. */
typedef struct {
    uint8_t *buf;
    size_t cap;
    size_t len;    /* bytes of body decoded so far */
    size_t raw;    /* stuffed bytes seen in the current frame */
    uint8_t left;  /* data bytes left in the current COBS block */
    bool zero_due; /* a 0x00 is owed before the next block (previous code < 0xFF) */
    bool overflow; /* frame longer than cap: drop it at its delimiter */
    wire_stats_t stats;
} wire_decoder_t;

void wire_decoder_init(wire_decoder_t *d, uint8_t *buf, size_t cap);
/* Forget any partial frame (e.g. after reopening the port); stats are kept. */
void wire_decoder_reset(wire_decoder_t *d);

/* Feed bytes. Consumes data up to and including the delimiter of the first
 * valid frame and returns 1 with *msg filled, or consumes everything and
 * returns 0. *used tells how many bytes were consumed; call again with the
 * rest. Invalid frames are counted in stats and skipped silently. */
int wire_decoder_feed(wire_decoder_t *d, const uint8_t *data, size_t len, size_t *used,
                      wire_msg_t *msg);

#endif
