/* Wire protocol: CRC, COBS, and explicit little-endian message codecs.
 * Layouts are the tables of docs/serial_protocol.md; keep the two in step. */
#include "wire.h"

#include <errno.h>
#include <string.h>

#define LEN_STATE 44
#define LEN_SETPOINT 25
#define LEN_ACK 4
#define LEN_VERSION 13

uint16_t wire_crc16(const uint8_t *data, size_t len)
{
    /* Bitwise on purpose: 2 bytes of table-free code beat a 512-byte table on
     * a small controller, and 50-byte frames at 200 Hz cost nothing. */
    uint16_t crc = 0xFFFF;
    for (size_t i = 0; i < len; i++) {
        crc ^= (uint16_t)data[i] << 8;
        for (int b = 0; b < 8; b++)
            crc = (crc & 0x8000) ? (uint16_t)((crc << 1) ^ 0x1021) : (uint16_t)(crc << 1);
    }
    return crc;
}

int wire_cobs_encode(const uint8_t *in, size_t len, uint8_t *out, size_t cap, size_t *out_len)
{
    size_t code_at = 0, o = 1;
    uint8_t code = 1;
    if (cap < 1)
        return -ENOSPC;
    for (size_t i = 0; i < len; i++) {
        if (in[i] == 0) {
            out[code_at] = code;
            code_at = o++;
            code = 1;
        } else {
            if (o >= cap)
                return -ENOSPC;
            out[o++] = in[i];
            code++;
            /* A full block ends without an implied zero; open the next block
             * only if data follows, so the canonical encoding has no
             * trailing empty block. */
            if (code == 0xFF && i + 1 < len) {
                out[code_at] = code;
                code_at = o++;
                code = 1;
            }
        }
        if (o > cap)
            return -ENOSPC;
    }
    out[code_at] = code;
    *out_len = o;
    return 0;
}

int wire_cobs_decode(const uint8_t *in, size_t len, uint8_t *out, size_t cap, size_t *out_len)
{
    size_t i = 0, o = 0;
    while (i < len) {
        uint8_t code = in[i++];
        if (code == 0)
            return -EINVAL;
        for (uint8_t k = 1; k < code; k++) {
            if (i >= len || in[i] == 0)
                return -EINVAL;
            if (o >= cap)
                return -ENOSPC;
            out[o++] = in[i++];
        }
        if (code != 0xFF && i < len) {
            if (o >= cap)
                return -ENOSPC;
            out[o++] = 0;
        }
    }
    *out_len = o;
    return 0;
}

int wire_payload_len(uint8_t type)
{
    switch (type) {
    case WIRE_MSG_HELLO:
    case WIRE_MSG_ENABLE:
    case WIRE_MSG_DISABLE:
    case WIRE_MSG_STOP:
        return 0;
    case WIRE_MSG_VERSION:
        return LEN_VERSION;
    case WIRE_MSG_STATE:
        return LEN_STATE;
    case WIRE_MSG_SETPOINT:
        return LEN_SETPOINT;
    case WIRE_MSG_ACK:
    case WIRE_MSG_NAK:
        return LEN_ACK;
    default:
        return -1;
    }
}

const char *wire_msg_name(uint8_t type)
{
    switch (type) {
    case WIRE_MSG_HELLO:
        return "HELLO";
    case WIRE_MSG_VERSION:
        return "VERSION";
    case WIRE_MSG_STATE:
        return "STATE";
    case WIRE_MSG_SETPOINT:
        return "SETPOINT";
    case WIRE_MSG_ENABLE:
        return "ENABLE";
    case WIRE_MSG_DISABLE:
        return "DISABLE";
    case WIRE_MSG_STOP:
        return "STOP";
    case WIRE_MSG_ACK:
        return "ACK";
    case WIRE_MSG_NAK:
        return "NAK";
    default:
        return "?";
    }
}

/* ---- little-endian field access; shifts, never casts of the buffer ---- */

static uint8_t *put_u16(uint8_t *p, uint16_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
    return p + 2;
}

static uint8_t *put_u32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
    p[2] = (uint8_t)(v >> 16);
    p[3] = (uint8_t)(v >> 24);
    return p + 4;
}

static uint16_t get_u16(const uint8_t *p)
{
    return (uint16_t)(p[0] | (uint16_t)p[1] << 8);
}

static uint32_t get_u32(const uint8_t *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

/* Two's complement conversions spelled out: a plain cast of an out-of-range
 * unsigned value to a signed type is implementation-defined in C11. */
static int32_t to_i32(uint32_t u)
{
    return u <= 0x7FFFFFFFu ? (int32_t)u : -(int32_t)(~u) - 1;
}

static int16_t to_i16(uint16_t u)
{
    return u <= 0x7FFF ? (int16_t)u : (int16_t)(-(int32_t)(uint16_t)~u - 1);
}

static size_t encode_payload(const wire_msg_t *m, uint8_t *p0)
{
    uint8_t *p = p0;
    switch (m->type) {
    case WIRE_MSG_STATE: {
        const wire_state_t *s = &m->u.state;
        p = put_u32(p, s->controller_us);
        p = put_u16(p, s->setpoint_seq);
        *p++ = s->flags;
        for (int j = 0; j < WIRE_NUM_JOINTS; j++)
            p = put_u32(p, (uint32_t)s->q_urad[j]);
        for (int j = 0; j < WIRE_NUM_JOINTS; j++)
            p = put_u16(p, (uint16_t)s->qd_mrad_s[j]);
        *p++ = s->gripper;
        break;
    }
    case WIRE_MSG_SETPOINT:
        for (int j = 0; j < WIRE_NUM_JOINTS; j++)
            p = put_u32(p, (uint32_t)m->u.setpoint.q_urad[j]);
        *p++ = m->u.setpoint.gripper;
        break;
    case WIRE_MSG_ACK:
    case WIRE_MSG_NAK:
        p = put_u16(p, m->u.ack.acked_seq);
        *p++ = m->u.ack.acked_type;
        *p++ = m->u.ack.status;
        break;
    case WIRE_MSG_VERSION: {
        const wire_version_t *v = &m->u.version;
        size_t n = 0;
        while (n < 8 && v->model[n]) /* strnlen is POSIX, not C11 */
            n++;
        p = put_u16(p, v->firmware);
        *p++ = v->num_joints;
        p = put_u16(p, v->state_rate_hz);
        memset(p, 0, 8);
        memcpy(p, v->model, n);
        p += 8;
        break;
    }
    default:
        break;
    }
    return (size_t)(p - p0);
}

int wire_encode(const wire_msg_t *msg, uint8_t *out, size_t cap, size_t *out_len)
{
    uint8_t body[WIRE_MAX_BODY];
    int plen = wire_payload_len(msg->type);
    size_t n, stuffed;
    if (plen < 0)
        return -EINVAL;
    body[0] = WIRE_VERSION;
    body[1] = msg->type;
    put_u16(body + 2, msg->seq);
    n = WIRE_HEADER_LEN + encode_payload(msg, body + WIRE_HEADER_LEN);
    put_u16(body + n, wire_crc16(body, n));
    n += WIRE_CRC_LEN;
    if (cap < 1)
        return -ENOSPC;
    int rc = wire_cobs_encode(body, n, out, cap - 1, &stuffed);
    if (rc < 0)
        return rc;
    out[stuffed] = 0x00;
    *out_len = stuffed + 1;
    return 0;
}

int wire_parse_body(const uint8_t *b, size_t len, wire_msg_t *m)
{
    const uint8_t *p;
    int plen;
    if (len < WIRE_HEADER_LEN + WIRE_CRC_LEN)
        return -EMSGSIZE;
    /* CRC first: a corrupted version or type byte is line noise, not a
     * peer speaking another schema, and must be counted as such. */
    if (wire_crc16(b, len - WIRE_CRC_LEN) != get_u16(b + len - WIRE_CRC_LEN))
        return -EBADMSG;
    if (b[0] != WIRE_VERSION)
        return -EPROTO;
    plen = wire_payload_len(b[1]);
    if (plen < 0)
        return -ENOMSG;
    if (len != (size_t)(WIRE_HEADER_LEN + plen + WIRE_CRC_LEN))
        return -EMSGSIZE;
    memset(m, 0, sizeof(*m));
    m->type = b[1];
    m->seq = get_u16(b + 2);
    p = b + WIRE_HEADER_LEN;
    switch (m->type) {
    case WIRE_MSG_STATE: {
        wire_state_t *s = &m->u.state;
        s->controller_us = get_u32(p);
        s->setpoint_seq = get_u16(p + 4);
        s->flags = p[6];
        p += 7;
        for (int j = 0; j < WIRE_NUM_JOINTS; j++, p += 4)
            s->q_urad[j] = to_i32(get_u32(p));
        for (int j = 0; j < WIRE_NUM_JOINTS; j++, p += 2)
            s->qd_mrad_s[j] = to_i16(get_u16(p));
        s->gripper = *p;
        break;
    }
    case WIRE_MSG_SETPOINT:
        for (int j = 0; j < WIRE_NUM_JOINTS; j++, p += 4)
            m->u.setpoint.q_urad[j] = to_i32(get_u32(p));
        m->u.setpoint.gripper = *p;
        break;
    case WIRE_MSG_ACK:
    case WIRE_MSG_NAK:
        m->u.ack.acked_seq = get_u16(p);
        m->u.ack.acked_type = p[2];
        m->u.ack.status = p[3];
        break;
    case WIRE_MSG_VERSION:
        m->u.version.firmware = get_u16(p);
        m->u.version.num_joints = p[2];
        m->u.version.state_rate_hz = get_u16(p + 3);
        memcpy(m->u.version.model, p + 5, 8);
        m->u.version.model[8] = '\0';
        break;
    default:
        break;
    }
    return 0;
}

/* ---- unit conversions, without libm so small targets need no float lib ---- */

static double clampd(double x, double lo, double hi)
{
    return x < lo ? lo : (x > hi ? hi : x);
}

static long round_half_away(double x)
{
    return x >= 0 ? (long)(x + 0.5) : -(long)(-x + 0.5);
}

int32_t wire_rad_to_urad(double rad)
{
    /* NaN compares false everywhere and would reach the cast: map it to 0 so
     * a bad number from upstream never becomes a wild joint command. */
    if (!(rad == rad))
        return 0;
    return (int32_t)round_half_away(clampd(rad * 1e6, -2147483647.0, 2147483647.0));
}

double wire_urad_to_rad(int32_t urad)
{
    return urad * 1e-6;
}

int16_t wire_rad_s_to_mrad_s(double rad_s)
{
    if (!(rad_s == rad_s))
        return 0;
    return (int16_t)round_half_away(clampd(rad_s * 1e3, -32767.0, 32767.0));
}

double wire_mrad_s_to_rad_s(int16_t mrad_s)
{
    return mrad_s * 1e-3;
}

uint8_t wire_gripper_to_u8(double open01)
{
    if (!(open01 == open01))
        return 0;
    return (uint8_t)round_half_away(clampd(open01, 0.0, 1.0) * 255.0);
}

double wire_gripper_from_u8(uint8_t g)
{
    return g / 255.0;
}
