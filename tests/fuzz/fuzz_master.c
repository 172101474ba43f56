/* libFuzzer target for the master arm (server/master; make fuzz): what the
 * DAQ board sends and what the operator's site reads from disk.
 *
 * The first input byte picks the mode, the rest is the data:
 *   0, 1  a stream of 40-byte sample packets, cut as the USB transport
 *         delivers them (mode 0) or as COBS frames between 0x00 delimiters
 *         as the serial variant does (mode 1), each through
 *         master_packet_decode and then the link/dead-man state machine
 *         exactly as master.c's reader does. Bit 2 of the first byte
 *         rewrites each packet's CRC, so mutations reach the fields behind it.
 *   2     the GET_IDENTITY reply (master_identity_decode);
 *   3     a calibration file (master_calib_load).
 *
 * Properties (abort() on violation, so libFuzzer keeps the input):
 *  - no out-of-bounds access or UB (ASan/UBSan);
 *  - a packet that decodes re-encodes to the same 40 bytes;
 *  - a live sample (not holding) comes only from an intact packet without a
 *    fault, with the dead-man switch held, every angle finite and inside its
 *    calibrated range, and only after a release-and-press: the previous
 *    intact packet had the switch released or the previous sample was live
 *    already (a fault in between makes it holding, so it needs a new press);
 *  - the identity's model string is NUL-terminated;
 *  - a calibration that loads passes master_calib_validate and maps every
 *    count to a finite angle. */
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz_file.h"
#include "master_internal.h"
#include "wire.h"

typedef struct {
    master_sm_t sm;
    bool prev_live;
    bool prev_enable; /* of the previous intact packet; true at session start */
    int64_t now_us;
} run_t;

static void check_sample(const run_t *r, const master_sample_t *s, const master_packet_t *p)
{
    if (s->link_state < MASTER_LINK_CONNECTING || s->link_state > MASTER_LINK_FAULT ||
        s->fault < MASTER_FAULT_NONE || s->fault >= MASTER_FAULT_COUNT_ ||
        s->num_joints != MASTER_JOINTS)
        abort();
    if (s->holding)
        return;
    if (!p || s->fault != MASTER_FAULT_NONE || s->link_state != MASTER_LINK_OK ||
        !(p->buttons & MASTER_BTN_ENABLE) || !(s->buttons & MASTER_BTN_ENABLE))
        abort();
    if (r->prev_enable && !r->prev_live)
        abort(); /* live without a release-and-press */
    for (int j = 0; j < MASTER_JOINTS; j++)
        if (!isfinite(s->q[j]) || !master_angle_in_range(&r->sm.cal.joint[j], s->q[j]))
            abort();
}

/* One transport read's worth of bytes, as master.c's reader handles it. */
static void on_read(run_t *r, const uint8_t *buf, size_t len, int read_rc, bool fix_crc)
{
    uint8_t b[MASTER_PKT_LEN];
    master_packet_t p;
    master_sample_t s;
    int rc = read_rc;
    r->now_us += 10000;
    if (rc == 0 && fix_crc && len == MASTER_PKT_LEN) {
        memcpy(b, buf, len);
        uint16_t crc = wire_crc16(b, MASTER_PKT_LEN - 2);
        b[38] = (uint8_t)crc, b[39] = (uint8_t)(crc >> 8);
        buf = b;
    }
    if (rc == 0)
        rc = master_packet_decode(buf, len, &p);
    if (rc == 0) {
        uint8_t again[MASTER_PKT_LEN];
        master_packet_encode(&p, again);
        /* byte 37 is reserved (ignored); the CRC then differs too */
        if (memcmp(again, buf, MASTER_PKT_LEN - 3) != 0 ||
            (buf[37] == 0 && memcmp(again + 38, buf + 38, 2) != 0))
            abort();
        master_sm_on_packet(&r->sm, &p, r->now_us, &s);
        check_sample(r, &s, &p);
        r->prev_enable = p.buttons & MASTER_BTN_ENABLE;
    } else {
        master_fault_t f = rc == -EBADMSG ? MASTER_FAULT_CRC : MASTER_FAULT_PROTOCOL;
        master_sm_on_fault(&r->sm, f, r->now_us, &s);
        check_sample(r, &s, NULL);
    }
    r->prev_live = !s.holding;
}

static void packets(const uint8_t *d, size_t n, bool cobs, bool fix_crc)
{
    run_t r = {.prev_enable = true};
    master_calib_t cal;
    master_calib_default(&cal);
    master_sm_init(&r.sm, &cal);
    if (!cobs) {
        for (size_t off = 0; off < n; off += MASTER_PKT_LEN) {
            size_t k = n - off < MASTER_PKT_LEN ? n - off : MASTER_PKT_LEN;
            on_read(&r, d + off, k, 0, fix_crc);
        }
        return;
    }
    size_t start = 0;
    for (size_t i = 0; i < n; i++) {
        if (d[i] != 0)
            continue;
        if (i > start) {
            uint8_t out[MASTER_PKT_LEN];
            size_t len = 0;
            int rc = wire_cobs_decode(d + start, i - start, out, sizeof(out), &len);
            if (rc == 0 && len > sizeof(out))
                abort();
            on_read(&r, out, len, rc ? -EBADMSG : 0, fix_crc);
        }
        start = i + 1;
    }
}

static void identity(const uint8_t *d, size_t n)
{
    master_identity_t id;
    memset(&id, 0xAA, sizeof(id));
    if (master_identity_decode(d, n, &id) == 0 && memchr(id.model, 0, sizeof(id.model)) == NULL)
        abort();
}

static void calibration(const uint8_t *d, size_t n)
{
    master_calib_t c;
    char err[256];
    if (master_calib_load(fuzz_file(d, n), &c, err, sizeof(err)) != 0)
        return;
    if (master_calib_validate(&c, err, sizeof(err)) != 0)
        abort();
    const int32_t counts[] = {INT32_MIN, -1, 0, 1, 8192, INT32_MAX};
    for (int j = 0; j < MASTER_JOINTS; j++)
        for (size_t k = 0; k < sizeof(counts) / sizeof(counts[0]); k++)
            if (!isfinite(master_counts_to_rad(&c.joint[j], counts[k])))
                abort();
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t len)
{
    if (len < 1)
        return 0;
    uint8_t mode = data[0];
    data++, len--;
    switch (mode & 3) {
    case 0:
    case 1:
        packets(data, len, mode & 1, mode & 4);
        break;
    case 2:
        identity(data, len);
        break;
    default:
        calibration(data, len);
    }
    return 0;
}
