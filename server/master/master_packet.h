/* The master-arm DAQ board's sample packet and identity reply
 * (docs/master_arm.md, "USB protocol").
 *
 * Portable C11 shared by the server and by board firmware/emulators: no
 * malloc, no OS calls, every field encoded explicitly little-endian (never a
 * struct memcpy, so the layout does not depend on a compiler's padding).
 * Functions return 0 or -errno (docs/conventions.md).
 *
 * Sample packet, 40 bytes, one per interrupt IN transfer (or one COBS frame
 * on the serial variant):
 *   off  size  field
 *     0     2  magic 0x4D54 ("TM" on the wire)
 *     2     1  version (MASTER_PKT_VERSION)
 *     3     1  num_joints (6)
 *     4     2  seq, +1 per sample, wraps
 *     6     4  device_us, the board's free-running µs clock, wraps
 *    10    24  counts[6], int32 encoder counts
 *    34     2  buttons, MASTER_BTN_*
 *    36     1  flags, MASTER_PKT_FLAG_*
 *    37     1  reserved, 0
 *    38     2  CRC-16/CCITT-FALSE over bytes 0..37
 */
#ifndef TARS_MASTER_PACKET_H
#define TARS_MASTER_PACKET_H

#include <stddef.h>
#include <stdint.h>

#define MASTER_PKT_MAGIC 0x4D54u
#define MASTER_PKT_VERSION 1
#define MASTER_JOINTS 6
#define MASTER_PKT_LEN 40

/* Buttons: the same bits as tars_master_arm_t BUTTON_* so the server copies
 * them through. */
#define MASTER_BTN_ENABLE 0x0001u /* dead-man switch held */
#define MASTER_BTN_GRIPPER 0x0002u

/* Board-reported conditions. */
#define MASTER_PKT_FLAG_ENCODER_FAULT 0x01u /* an encoder lost its signal / index */
#define MASTER_PKT_FLAG_OVERRUN 0x02u       /* the board dropped samples before this one */

/* Vendor control request GET_IDENTITY: bmRequestType 0xC0 (IN, vendor,
 * device), bRequest 0x01, wValue 0, wIndex 0, wLength 16. */
#define MASTER_REQ_TYPE_IN 0xC0u
#define MASTER_REQ_GET_IDENTITY 0x01u
#define MASTER_IDENTITY_LEN 16

/* The USB interface the board exposes: vendor class, one interrupt IN
 * endpoint. */
#define MASTER_USB_INTERFACE 0
#define MASTER_USB_EP_IN 0x81u

typedef struct {
    uint16_t seq;
    uint32_t device_us;
    int32_t counts[MASTER_JOINTS];
    uint16_t buttons;
    uint8_t flags;
} master_packet_t;

typedef struct {
    uint8_t version; /* packet version the board sends */
    uint8_t num_joints;
    uint16_t firmware; /* major << 8 | minor */
    uint16_t rate_hz;  /* nominal sample rate */
    char model[9];     /* 8 bytes on the wire, NUL-padded; NUL-terminated here */
} master_identity_t;

/* Encode into out[MASTER_PKT_LEN]. */
void master_packet_encode(const master_packet_t *p, uint8_t out[MASTER_PKT_LEN]);

/* Decode one packet. -EMSGSIZE: len != MASTER_PKT_LEN; -EPROTO: wrong
 * magic, version or joint count; -EBADMSG: CRC mismatch (checked first, so a
 * corrupted magic reads as a CRC error, which it is). */
int master_packet_decode(const uint8_t *buf, size_t len, master_packet_t *p);

void master_identity_encode(const master_identity_t *id, uint8_t out[MASTER_IDENTITY_LEN]);
/* -EMSGSIZE when len is short, -EPROTO on a wrong magic. */
int master_identity_decode(const uint8_t *buf, size_t len, master_identity_t *id);

#endif
