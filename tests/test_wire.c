/* Check suite of proto/wire: CRC and COBS reference values, round trips of
 * every message type, the test vectors of docs/serial_protocol.md (read from
 * the document itself, so the two cannot drift apart), and the streaming
 * decoder under garbage, corruption, truncation, 1-byte chunks and a
 * fixed-seed random stream. */
#include <check.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "wire.h"
#include "check_main.h"

#ifndef TARS_SERIAL_DOC
#error "TARS_SERIAL_DOC (path of docs/serial_protocol.md) must be defined by the build"
#endif

/* ------------------------------------------------------------ helpers */

static uint32_t rng_state;
static uint32_t rng(void)
{
    /* xorshift32: fixed seed per test, same stream on every machine */
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 17;
    rng_state ^= rng_state << 5;
    return rng_state;
}

static size_t encode(const wire_msg_t *m, uint8_t *out)
{
    size_t n = 0;
    ck_assert_int_eq(wire_encode(m, out, WIRE_MAX_FRAME, &n), 0);
    return n;
}

/* A frame around an arbitrary body with a correct CRC: lets tests build
 * well-formed frames that are wrong in one chosen way. */
static size_t frame_of_body(const uint8_t *body, size_t len, uint8_t *out)
{
    uint8_t b[256];
    size_t n;
    memcpy(b, body, len);
    uint16_t crc = wire_crc16(b, len);
    b[len] = (uint8_t)crc;
    b[len + 1] = (uint8_t)(crc >> 8);
    ck_assert_int_eq(wire_cobs_encode(b, len + 2, out, 300, &n), 0);
    out[n] = 0;
    return n + 1;
}

static wire_msg_t sample_state(uint16_t seq)
{
    wire_msg_t m = {.type = WIRE_MSG_STATE, .seq = seq};
    m.u.state.controller_us = 0xFEDCBA98u;
    m.u.state.setpoint_seq = 0xABCD;
    m.u.state.flags = WIRE_FLAG_ENABLED | WIRE_FLAG_MOVING | WIRE_FLAG_HOLD;
    const int32_t q[] = {INT32_MIN, -1, 0, 1, INT32_MAX, -3141593};
    const int16_t qd[] = {INT16_MIN, -1, 0, 1, INT16_MAX, 4500};
    for (int j = 0; j < 6; j++) {
        m.u.state.q_urad[j] = q[j];
        m.u.state.qd_mrad_s[j] = qd[j];
    }
    m.u.state.gripper = 200;
    return m;
}

/* Field-wise equality: memcmp of unions would compare padding bytes. */
static int msg_eq(const wire_msg_t *a, const wire_msg_t *b)
{
    if (a->type != b->type || a->seq != b->seq)
        return 0;
    switch (a->type) {
    case WIRE_MSG_STATE: {
        const wire_state_t *x = &a->u.state, *y = &b->u.state;
        if (x->controller_us != y->controller_us || x->setpoint_seq != y->setpoint_seq ||
            x->flags != y->flags || x->gripper != y->gripper)
            return 0;
        for (int j = 0; j < 6; j++)
            if (x->q_urad[j] != y->q_urad[j] || x->qd_mrad_s[j] != y->qd_mrad_s[j])
                return 0;
        return 1;
    }
    case WIRE_MSG_SETPOINT:
        for (int j = 0; j < 6; j++)
            if (a->u.setpoint.q_urad[j] != b->u.setpoint.q_urad[j])
                return 0;
        return a->u.setpoint.gripper == b->u.setpoint.gripper;
    case WIRE_MSG_ACK:
    case WIRE_MSG_NAK:
        return a->u.ack.acked_seq == b->u.ack.acked_seq &&
               a->u.ack.acked_type == b->u.ack.acked_type && a->u.ack.status == b->u.ack.status;
    case WIRE_MSG_VERSION:
        return a->u.version.firmware == b->u.version.firmware &&
               a->u.version.num_joints == b->u.version.num_joints &&
               a->u.version.state_rate_hz == b->u.version.state_rate_hz &&
               strcmp(a->u.version.model, b->u.version.model) == 0;
    default:
        return 1; /* no payload */
    }
}

typedef struct {
    wire_decoder_t d;
    uint8_t buf[WIRE_MAX_BODY];
    wire_msg_t got[64];
    int n;
} sink_t;

static void sink_init(sink_t *s)
{
    memset(s, 0, sizeof(*s));
    wire_decoder_init(&s->d, s->buf, sizeof(s->buf));
}

/* Feed data in chunks of `chunk` bytes (0 = all at once), collecting frames. */
static void feed(sink_t *s, const uint8_t *data, size_t len, size_t chunk)
{
    size_t off = 0;
    while (off < len) {
        size_t n = chunk && len - off > chunk ? chunk : len - off, done = 0;
        while (done < n) {
            size_t used;
            wire_msg_t m;
            if (wire_decoder_feed(&s->d, data + off + done, n - done, &used, &m) == 1) {
                ck_assert_int_lt(s->n, 64);
                s->got[s->n++] = m;
            }
            ck_assert_uint_ge(used, 1);
            done += used;
        }
        off += n;
    }
}

/* ------------------------------------------------------------ CRC, COBS */

START_TEST(crc_reference_values)
{
    ck_assert_uint_eq(wire_crc16((const uint8_t *)"123456789", 9), 0x29B1);
    ck_assert_uint_eq(wire_crc16(NULL, 0), 0xFFFF);
    const uint8_t a[] = {'A'};
    ck_assert_uint_eq(wire_crc16(a, 1), 0xB915);
}
END_TEST

static void check_cobs(const uint8_t *in, size_t len, const uint8_t *want, size_t wlen)
{
    uint8_t enc[300], dec[300];
    size_t n, m;
    ck_assert_int_eq(wire_cobs_encode(in, len, enc, sizeof(enc), &n), 0);
    ck_assert_uint_eq(n, wlen);
    ck_assert_mem_eq(enc, want, wlen);
    ck_assert_int_eq(wire_cobs_decode(enc, n, dec, sizeof(dec), &m), 0);
    ck_assert_uint_eq(m, len);
    if (len)
        ck_assert_mem_eq(dec, in, len);
}

START_TEST(cobs_reference_examples)
{
    /* The canonical examples (Cheshire & Baker; Wikipedia's table). */
    check_cobs((const uint8_t[]){0x00}, 1, (const uint8_t[]){0x01, 0x01}, 2);
    check_cobs((const uint8_t[]){0x00, 0x00}, 2, (const uint8_t[]){0x01, 0x01, 0x01}, 3);
    check_cobs((const uint8_t[]){0x00, 0x11, 0x00}, 3, (const uint8_t[]){1, 2, 0x11, 1}, 4);
    check_cobs((const uint8_t[]){0x11, 0x22, 0x00, 0x33}, 4,
               (const uint8_t[]){0x03, 0x11, 0x22, 0x02, 0x33}, 5);
    check_cobs((const uint8_t[]){0x11, 0x22, 0x33, 0x44}, 4,
               (const uint8_t[]){0x05, 0x11, 0x22, 0x33, 0x44}, 5);
    check_cobs((const uint8_t[]){0x11, 0x00, 0x00, 0x00}, 4,
               (const uint8_t[]){0x02, 0x11, 0x01, 0x01, 0x01}, 5);
    /* 254 non-zero bytes: one full block, no trailing empty block */
    uint8_t in[255], want[257];
    for (int i = 0; i < 254; i++)
        in[i] = (uint8_t)(i + 1);
    want[0] = 0xFF;
    memcpy(want + 1, in, 254);
    check_cobs(in, 254, want, 255);
    /* 255 bytes 01..FF: full block, then a block of one */
    in[254] = 0xFF;
    want[255] = 0x02;
    want[256] = 0xFF;
    check_cobs(in, 255, want, 257);
}
END_TEST

START_TEST(cobs_rejects_malformed)
{
    uint8_t out[16];
    size_t n;
    ck_assert_int_eq(wire_cobs_decode((const uint8_t[]){0x05, 1, 2}, 3, out, 16, &n), -EINVAL);
    ck_assert_int_eq(wire_cobs_decode((const uint8_t[]){0x03, 0, 2}, 3, out, 16, &n), -EINVAL);
    ck_assert_int_eq(wire_cobs_decode((const uint8_t[]){0x03, 1, 2}, 3, out, 1, &n), -ENOSPC);
    ck_assert_int_eq(wire_cobs_encode((const uint8_t[]){1, 2, 3}, 3, out, 3, &n), -ENOSPC);
}
END_TEST

/* ------------------------------------------------------------ messages */

START_TEST(roundtrip_every_type)
{
    static const uint8_t types[] = {WIRE_MSG_HELLO,   WIRE_MSG_VERSION, WIRE_MSG_STATE,
                                    WIRE_MSG_SETPOINT, WIRE_MSG_ENABLE,  WIRE_MSG_DISABLE,
                                    WIRE_MSG_STOP,    WIRE_MSG_ACK,     WIRE_MSG_NAK};
    for (size_t i = 0; i < sizeof(types); i++) {
        wire_msg_t m = {.type = types[i], .seq = (uint16_t)(0xFFF0 + i)}, back;
        if (types[i] == WIRE_MSG_STATE)
            m = sample_state(m.seq);
        if (types[i] == WIRE_MSG_SETPOINT) {
            for (int j = 0; j < 6; j++)
                m.u.setpoint.q_urad[j] = (j & 1 ? -1 : 1) * (int32_t)(j * 1234567 + 89);
            m.u.setpoint.gripper = 255;
        }
        if (types[i] == WIRE_MSG_ACK || types[i] == WIRE_MSG_NAK)
            m.u.ack = (wire_ack_t){.acked_seq = 0x8001, .acked_type = 0x20, .status = 5};
        if (types[i] == WIRE_MSG_VERSION) {
            m.u.version.firmware = 0x0203;
            m.u.version.num_joints = 6;
            m.u.version.state_rate_hz = 1000;
            strcpy(m.u.version.model, "ABCDEFGH"); /* all 8 bytes used */
        }
        uint8_t f[WIRE_MAX_FRAME];
        size_t n = encode(&m, f);
        ck_assert_uint_eq(n, (size_t)wire_payload_len(types[i]) + 8);
        for (size_t k = 0; k + 1 < n; k++)
            ck_assert_msg(f[k] != 0, "%s: 0x00 inside the frame", wire_msg_name(types[i]));
        ck_assert_uint_eq(f[n - 1], 0);

        uint8_t body[WIRE_MAX_BODY];
        size_t blen;
        ck_assert_int_eq(wire_cobs_decode(f, n - 1, body, sizeof(body), &blen), 0);
        ck_assert_int_eq(wire_parse_body(body, blen, &back), 0);
ck_assert_msg(msg_eq(&back, &m), "%s: fields differ after the round trip",
                      wire_msg_name(types[i]));
    }
}
END_TEST

START_TEST(encode_rejects_unknown_type_and_short_buffer)
{
    uint8_t f[WIRE_MAX_FRAME];
    size_t n;
    wire_msg_t m = {.type = 0x7E};
    ck_assert_int_eq(wire_encode(&m, f, sizeof(f), &n), -EINVAL);
    m = sample_state(1);
    ck_assert_int_eq(wire_encode(&m, f, 20, &n), -ENOSPC);
}
END_TEST

START_TEST(unit_conversions_round_and_saturate)
{
    ck_assert_int_eq(wire_rad_to_urad(0.7853985), 785399);
    ck_assert_int_eq(wire_rad_to_urad(-0.7853985), -785399);
    ck_assert_int_eq(wire_rad_to_urad(1e9), INT32_MAX);
    ck_assert_int_eq(wire_rad_to_urad(-1e9), -INT32_MAX);
    ck_assert_int_eq(wire_rad_to_urad(0.0 / 0.0), 0);
    ck_assert_int_eq(wire_rad_s_to_mrad_s(-4.5), -4500);
    ck_assert_int_eq(wire_rad_s_to_mrad_s(100.0), 32767);
    ck_assert_uint_eq(wire_gripper_to_u8(0.5), 128);
    ck_assert_uint_eq(wire_gripper_to_u8(2.0), 255);
    ck_assert_uint_eq(wire_gripper_to_u8(-1.0), 0);
    ck_assert_double_eq_tol(wire_urad_to_rad(wire_rad_to_urad(-2.5)), -2.5, 1e-9);
}
END_TEST

/* ------------------------------------------------------------ doc vectors */

/* Reads "vector NAME: hex..." from the protocol document. */
static size_t doc_vector(const char *name, uint8_t *out, size_t cap)
{
    FILE *f = fopen(TARS_SERIAL_DOC, "r");
    char line[1024], key[64];
    size_t n = 0;
    ck_assert_msg(f != NULL, "%s: cannot open", TARS_SERIAL_DOC);
    snprintf(key, sizeof(key), "vector %s:", name);
    while (fgets(line, sizeof(line), f)) {
        if (strncmp(line, key, strlen(key)) != 0)
            continue;
        char *p = line + strlen(key), *end;
        for (;;) {
            unsigned long v = strtoul(p, &end, 16);
            if (end == p)
                break;
            ck_assert_uint_lt(n, cap);
            out[n++] = (uint8_t)v;
            p = end;
        }
        break;
    }
    fclose(f);
    ck_assert_msg(n > 0, "%s: no 'vector %s:' line", TARS_SERIAL_DOC, name);
    return n;
}

static void check_vector(const char *name, const wire_msg_t *m)
{
    uint8_t want[128], got[WIRE_MAX_FRAME];
    size_t wn = doc_vector(name, want, sizeof(want)), gn = encode(m, got);
    ck_assert_msg(gn == wn && memcmp(got, want, wn) == 0, "vector %s: encoding differs", name);
    sink_t s;
    sink_init(&s);
    feed(&s, want, wn, 0);
    ck_assert_int_eq(s.n, 1);
    ck_assert_msg(msg_eq(&s.got[0], m), "vector %s: fields differ", name);
}

START_TEST(doc_test_vectors)
{
    static const int32_t q[6] = {0, 785398, -3141593, 0, 785398, 0};
    wire_msg_t m;

    m = (wire_msg_t){.type = WIRE_MSG_HELLO, .seq = 0};
    check_vector("hello", &m);
    m = (wire_msg_t){.type = WIRE_MSG_ENABLE, .seq = 1};
    check_vector("enable", &m);
    m = (wire_msg_t){.type = WIRE_MSG_STOP, .seq = 0xFFFF};
    check_vector("stop", &m);

    m = (wire_msg_t){.type = WIRE_MSG_SETPOINT, .seq = 0x0102};
    memcpy(m.u.setpoint.q_urad, q, sizeof(q));
    m.u.setpoint.gripper = 128;
    check_vector("setpoint", &m);

    m = (wire_msg_t){.type = WIRE_MSG_STATE, .seq = 7};
    m.u.state.controller_us = 1000000;
    m.u.state.setpoint_seq = 0x0102;
    m.u.state.flags = WIRE_FLAG_ENABLED | WIRE_FLAG_MOVING;
    memcpy(m.u.state.q_urad, q, sizeof(q));
    m.u.state.qd_mrad_s[0] = 100;
    m.u.state.qd_mrad_s[1] = -200;
    m.u.state.gripper = 255;
    check_vector("state", &m);

    m = (wire_msg_t){.type = WIRE_MSG_NAK, .seq = 9};
    m.u.ack = (wire_ack_t){.acked_seq = 0x0102, .acked_type = WIRE_MSG_SETPOINT,
                           .status = WIRE_STATUS_LIMIT};
    check_vector("nak", &m);

    m = (wire_msg_t){.type = WIRE_MSG_VERSION, .seq = 0};
    m.u.version.firmware = 0x0100;
    m.u.version.num_joints = 6;
    m.u.version.state_rate_hz = 200;
    strcpy(m.u.version.model, "PUMA560");
    check_vector("version", &m);
}
END_TEST

/* ------------------------------------------------------------ decoder */

START_TEST(decoder_garbage_before_frame)
{
    uint8_t stream[512];
    size_t n = 0;
    sink_t s;
    wire_msg_t st = sample_state(10);
    /* Case 1: garbage that ends with a delimiter (a host opening the port in
     * the middle of a frame): the frame right after it decodes. */
    for (int i = 0; i < 37; i++)
        stream[n++] = (uint8_t)(0x5A + i);
    stream[n++] = 0;
    n += encode(&st, stream + n);
    sink_init(&s);
    feed(&s, stream, n, 0);
    ck_assert_int_eq(s.n, 1);
    ck_assert_uint_eq(s.got[0].seq, 10);
    ck_assert_uint_eq(s.d.stats.resyncs, 1);
    ck_assert_uint_eq(s.d.stats.bytes_dropped, 37);

    /* Case 2: garbage with no 0x00 glues onto the next frame, which is
     * lost; the one after it decodes (resync within one frame). */
    n = 0;
    for (int i = 0; i < 20; i++)
        stream[n++] = (uint8_t)(0xA0 + i);
    n += encode(&st, stream + n);
    st.seq = 11;
    n += encode(&st, stream + n);
    sink_init(&s);
    feed(&s, stream, n, 0);
    ck_assert_int_eq(s.n, 1);
    ck_assert_uint_eq(s.got[0].seq, 11);
    ck_assert_uint_eq(s.d.stats.resyncs, 1);
}
END_TEST

START_TEST(decoder_corrupted_byte_counted_next_frame_ok)
{
    uint8_t stream[256];
    wire_msg_t a = sample_state(1), b = sample_state(2);
    size_t na = encode(&a, stream), n = na + encode(&b, stream + na);
    /* Flip one payload bit in the middle of frame a; keep it non-zero so it
     * stays one frame (a 0x00 would be a framing error instead). */
    size_t k = na / 2;
    stream[k] ^= (stream[k] ^ 0x01) ? 0x01 : 0x02;
    sink_t s;
    sink_init(&s);
    feed(&s, stream, n, 0);
    ck_assert_int_eq(s.n, 1);
    ck_assert_uint_eq(s.got[0].seq, 2);
    ck_assert_uint_eq(s.d.stats.resyncs, 1);
    ck_assert_uint_eq(s.d.stats.crc_errors + s.d.stats.framing_errors, 1);
    ck_assert_uint_eq(s.d.stats.frames_ok, 1);
}
END_TEST

START_TEST(decoder_truncated_frame_then_good)
{
    uint8_t stream[256], f[WIRE_MAX_FRAME];
    wire_msg_t a = sample_state(1), b = sample_state(2), c = sample_state(3);
    size_t fa = encode(&a, f), n;
    /* (a) the tail of frame a was lost but its delimiter arrived */
    memcpy(stream, f, fa / 2);
    n = fa / 2;
    stream[n++] = 0;
    n += encode(&b, stream + n);
    sink_t s;
    sink_init(&s);
    feed(&s, stream, n, 0);
    ck_assert_int_eq(s.n, 1);
    ck_assert_uint_eq(s.got[0].seq, 2);
    ck_assert_uint_eq(s.d.stats.resyncs, 1);
    ck_assert_uint_eq(s.d.stats.framing_errors + s.d.stats.crc_errors +
                          s.d.stats.length_errors, 1);

    /* (b) the tail and the delimiter were lost: b is sacrificed, c decodes */
    memcpy(stream, f, fa / 2);
    n = fa / 2;
    n += encode(&b, stream + n);
    n += encode(&c, stream + n);
    sink_init(&s);
    feed(&s, stream, n, 0);
    ck_assert_int_eq(s.n, 1);
    ck_assert_uint_eq(s.got[0].seq, 3);
}
END_TEST

START_TEST(decoder_one_byte_chunks)
{
    uint8_t stream[1024];
    size_t n = 0;
    for (int i = 0; i < 12; i++) {
        wire_msg_t m = sample_state((uint16_t)(100 + i));
        if (i % 3 == 1)
            m = (wire_msg_t){.type = WIRE_MSG_STOP, .seq = (uint16_t)(100 + i)};
        n += encode(&m, stream + n);
        if (i % 4 == 0)
            stream[n++] = 0; /* idle delimiters are not frames */
    }
    sink_t s;
    sink_init(&s);
    feed(&s, stream, n, 1);
    ck_assert_int_eq(s.n, 12);
    for (int i = 0; i < 12; i++)
        ck_assert_uint_eq(s.got[i].seq, 100 + i);
    ck_assert_uint_eq(s.d.stats.resyncs, 0);
    ck_assert_uint_eq(s.d.stats.frames_ok, 12);
}
END_TEST

START_TEST(decoder_rejects_version_type_length_with_counters)
{
    uint8_t stream[512], body[80];
    size_t n = 0;
    /* a STATE-shaped body with version 2 */
    memset(body, 0x11, sizeof(body));
    body[0] = 2, body[1] = WIRE_MSG_STATE, body[2] = 1, body[3] = 0;
    n += frame_of_body(body, 4 + 44, stream + n);
    /* unknown type 0x7E */
    body[0] = WIRE_VERSION, body[1] = 0x7E;
    n += frame_of_body(body, 4 + 3, stream + n);
    /* STATE one byte short, and SETPOINT one byte long */
    body[1] = WIRE_MSG_STATE;
    n += frame_of_body(body, 4 + 43, stream + n);
    body[1] = WIRE_MSG_SETPOINT;
    n += frame_of_body(body, 4 + 26, stream + n);
    /* shorter than any header */
    n += frame_of_body(body, 1, stream + n);
    /* and a good one at the end */
    wire_msg_t ok = {.type = WIRE_MSG_ENABLE, .seq = 77};
    n += encode(&ok, stream + n);
    sink_t s;
    sink_init(&s);
    feed(&s, stream, n, 7);
    ck_assert_int_eq(s.n, 1);
    ck_assert_uint_eq(s.got[0].seq, 77);
    ck_assert_uint_eq(s.d.stats.version_errors, 1);
    ck_assert_uint_eq(s.d.stats.type_errors, 1);
    ck_assert_uint_eq(s.d.stats.length_errors, 3);
    ck_assert_uint_eq(s.d.stats.crc_errors, 0);
    ck_assert_uint_eq(s.d.stats.resyncs, 5);
}
END_TEST

START_TEST(decoder_overlong_frame_stays_in_buffer)
{
    /* A tiny buffer inside guard bytes: a frame longer than cap is dropped
     * and nothing outside buf[0..cap) is ever written. */
    uint8_t mem[16 + 8 + 16], stream[600];
    memset(mem, 0xEE, sizeof(mem));
    wire_decoder_t d;
    wire_decoder_init(&d, mem + 16, 8);
    for (size_t i = 0; i < 500; i++)
        stream[i] = (uint8_t)(1 + i % 200);
    stream[500] = 0;
    size_t used;
    wire_msg_t m;
    ck_assert_int_eq(wire_decoder_feed(&d, stream, 501, &used, &m), 0);
    ck_assert_uint_eq(used, 501);
    ck_assert_uint_eq(d.stats.length_errors, 1);
    for (size_t i = 0; i < 16; i++) {
        ck_assert_uint_eq(mem[i], 0xEE);
        ck_assert_uint_eq(mem[16 + 8 + i], 0xEE);
    }
    /* and it decodes normally afterwards, given a buffer big enough */
    uint8_t big[WIRE_MAX_BODY];
    wire_decoder_init(&d, big, sizeof(big));
    wire_msg_t st = sample_state(5);
    size_t n = encode(&st, stream);
    ck_assert_int_eq(wire_decoder_feed(&d, stream, n, &used, &m), 1);
    ck_assert_uint_eq(m.seq, 5);
}
END_TEST

START_TEST(decoder_resyncs_within_one_frame_exactly)
{
    /* For every garbage length 1..120 (random non-zero bytes, so no frame
     * end hides in it) followed by frames A B C: exactly A is lost, the very
     * first frame out is B, consumed exactly up to its own delimiter, and
     * every dropped byte is accounted for (garbage + A's stuffed bytes).
     * With a 0x00 appended to the garbage instead, nothing is lost. */
    uint8_t stream[512], fa[WIRE_MAX_FRAME];
    wire_msg_t a = sample_state(1), b = {.type = WIRE_MSG_STOP, .seq = 2}, c = sample_state(3);
    size_t la = encode(&a, fa);
    rng_state = 0x1234567u;
    for (size_t g = 1; g <= 120; g++) {
        for (int with_delim = 0; with_delim < 2; with_delim++) {
            size_t n = 0;
            for (size_t i = 0; i < g; i++)
                stream[n++] = (uint8_t)(1 + rng() % 255);
            if (with_delim)
                stream[n++] = 0;
            size_t a_at = n;
            memcpy(stream + n, fa, la);
            n += la;
            size_t b_end = n + encode(&b, stream + n);
            n = b_end + encode(&c, stream + b_end);

            wire_decoder_t d;
            uint8_t buf[WIRE_MAX_BODY];
            wire_msg_t m;
            size_t used;
            wire_decoder_init(&d, buf, sizeof(buf));
            ck_assert_int_eq(wire_decoder_feed(&d, stream, n, &used, &m), 1);
            if (with_delim) {
                ck_assert_uint_eq(m.seq, 1); /* A survives */
                ck_assert_uint_eq(used, a_at + la);
                ck_assert_uint_eq(d.stats.bytes_dropped, g);
            } else {
                ck_assert_msg(m.seq == 2 && m.type == WIRE_MSG_STOP,
                              "garbage %zu: first frame out is seq %u, want B", g, m.seq);
                ck_assert_uint_eq(used, b_end);
                ck_assert_uint_eq(d.stats.bytes_dropped, g + la - 1);
            }
            ck_assert_uint_eq(d.stats.resyncs, 1);
            /* and the stream goes on normally */
            size_t off = used;
            int more = 0;
            while (off < n) {
                if (wire_decoder_feed(&d, stream + off, n - off, &used, &m) == 1)
                    more++;
                off += used;
            }
            ck_assert_int_eq(more, with_delim ? 2 : 1);
            ck_assert_uint_eq(m.seq, 3);
            ck_assert_uint_eq(d.stats.resyncs, 1);
        }
    }
}
END_TEST

START_TEST(decoder_random_garbage_never_lies)
{
    /* 256 KiB of random bytes in random chunk sizes, with a valid frame
     * after every random segment. Whatever the decoder emits must (a) be
     * an exact independent CRC-valid body of a segment we can find, and
     * (b) all our real frames after a delimiter must come out, in order. */
    static uint8_t stream[300000];
    static uint16_t real_seq[8000];
    int n_real = 0;
    size_t n = 0;
    rng_state = 0x2545F491u;
    while (n < 262144) {
        size_t seg = rng() % 200;
        for (size_t i = 0; i < seg; i++)
            stream[n++] = (uint8_t)rng();
        stream[n++] = 0; /* end the garbage so the real frame survives */
        wire_msg_t m = sample_state((uint16_t)n_real);
        m.u.state.controller_us = rng();
        n += encode(&m, stream + n);
        real_seq[n_real++] = m.seq;
    }
    wire_decoder_t d;
    uint8_t buf[WIRE_MAX_BODY];
    wire_decoder_init(&d, buf, sizeof(buf));
    size_t off = 0;
    int next_real = 0, bogus = 0;
    while (off < n) {
        size_t chunk = 1 + rng() % 97, used;
        if (chunk > n - off)
            chunk = n - off;
        wire_msg_t m;
        if (wire_decoder_feed(&d, stream + off, chunk, &used, &m) == 1) {
            /* locate the segment that just ended and verify it independently */
            size_t end = off + used - 1, start = end;
            while (start > 0 && stream[start - 1] != 0)
                start--;
            uint8_t body[WIRE_MAX_BODY];
            size_t blen;
            ck_assert_int_eq(wire_cobs_decode(stream + start, end - start, body, sizeof(body),
                                              &blen), 0);
            ck_assert_uint_ge(blen, 6);
            uint16_t crc = (uint16_t)(body[blen - 2] | body[blen - 1] << 8);
            ck_assert_uint_eq(wire_crc16(body, blen - 2), crc);
            if (m.type == WIRE_MSG_STATE && next_real < n_real && m.seq == real_seq[next_real] &&
                m.u.state.setpoint_seq == 0xABCD)
                next_real++;
            else
                bogus++;
        }
        off += used;
    }
    ck_assert_int_eq(next_real, n_real);
    /* a random segment passes CRC + version + type + length about never */
    ck_assert_int_le(bogus, 2);
    ck_assert_uint_eq(d.stats.frames_ok, (uint32_t)(n_real + bogus));
    ck_assert_uint_eq(d.stats.resyncs, d.stats.crc_errors + d.stats.length_errors +
                                           d.stats.version_errors + d.stats.type_errors +
                                           d.stats.framing_errors);
    ck_assert_uint_gt(d.stats.resyncs, 1000);
}
END_TEST

static Suite *wire_suite(void)
{
    Suite *s = suite_create("wire");
    TCase *c = tcase_create("crc_cobs");
    tcase_add_test(c, crc_reference_values);
    tcase_add_test(c, cobs_reference_examples);
    tcase_add_test(c, cobs_rejects_malformed);
    suite_add_tcase(s, c);

    c = tcase_create("messages");
    tcase_add_test(c, roundtrip_every_type);
    tcase_add_test(c, encode_rejects_unknown_type_and_short_buffer);
    tcase_add_test(c, unit_conversions_round_and_saturate);
    tcase_add_test(c, doc_test_vectors);
    suite_add_tcase(s, c);

    c = tcase_create("decoder");
    tcase_add_test(c, decoder_garbage_before_frame);
    tcase_add_test(c, decoder_resyncs_within_one_frame_exactly);
    tcase_add_test(c, decoder_corrupted_byte_counted_next_frame_ok);
    tcase_add_test(c, decoder_truncated_frame_then_good);
    tcase_add_test(c, decoder_one_byte_chunks);
    tcase_add_test(c, decoder_rejects_version_type_length_with_counters);
    tcase_add_test(c, decoder_overlong_frame_stays_in_buffer);
    tcase_add_test(c, decoder_random_garbage_never_lies);
    tcase_set_timeout(c, 30);
    suite_add_tcase(s, c);
    return s;
}

int main(void)
{
    return tars_check_run(wire_suite());
}
