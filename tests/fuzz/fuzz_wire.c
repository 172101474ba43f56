/* libFuzzer target for proto/wire: the streaming decoder and COBS decoding
 * on arbitrary bytes. Built only with clang and -DTARS_FUZZ=ON (target
 * fuzz_wire, tests/wire.cmake); how to run it: docs/serial_protocol.md.
 *
 * Properties checked (abort() on violation, so libFuzzer keeps the input):
 *  - no out-of-bounds access or UB anywhere (ASan/UBSan do the checking);
 *  - the decoder's result does not depend on how the stream is chunked;
 *  - every frame it emits re-encodes to a frame that decodes to the same
 *    message (nothing half-parsed escapes);
 *  - resyncs is exactly the sum of the per-reason counters. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "wire.h"

#define MAX_MSGS 512

static int same(const wire_msg_t *a, const wire_msg_t *b)
{
    uint8_t fa[WIRE_MAX_FRAME], fb[WIRE_MAX_FRAME];
    size_t na, nb;
    /* compare by encoding: field-wise, independent of union padding */
    if (wire_encode(a, fa, sizeof(fa), &na) != 0 || wire_encode(b, fb, sizeof(fb), &nb) != 0)
        return 0;
    return na == nb && memcmp(fa, fb, na) == 0;
}

/* Decodes data in chunks of `chunk` bytes (0: all at once). */
static int run(const uint8_t *data, size_t len, size_t chunk, wire_msg_t *out,
               wire_stats_t *st)
{
    uint8_t buf[WIRE_MAX_BODY];
    wire_decoder_t d;
    int n = 0;
    wire_decoder_init(&d, buf, sizeof(buf));
    size_t off = 0;
    while (off < len) {
        size_t k = chunk && chunk < len - off ? chunk : len - off, pos = 0, used;
        while (pos < k) {
            wire_msg_t m;
            if (wire_decoder_feed(&d, data + off + pos, k - pos, &used, &m) == 1 && n < MAX_MSGS)
                out[n++] = m;
            if (used == 0 || used > k - pos)
                abort(); /* must always make progress, never over-consume */
            pos += used;
        }
        off += k;
    }
    *st = d.stats;
    return n;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t len)
{
    static wire_msg_t a[MAX_MSGS], b[MAX_MSGS];
    wire_stats_t sa, sb;
    if (len == 0)
        return 0;
    /* first byte picks the chunk size of the second pass */
    size_t chunk = 1 + data[0] % 64;
    data++, len--;
    int na = run(data, len, 0, a, &sa), nb = run(data, len, chunk, b, &sb);
    if (na != nb || memcmp(&sa, &sb, sizeof(sa)) != 0)
        abort();
    if (sa.resyncs != sa.crc_errors + sa.length_errors + sa.version_errors + sa.type_errors +
                          sa.framing_errors)
        abort();
    for (int i = 0; i < na; i++) {
        if (!same(&a[i], &b[i]))
            abort();
        uint8_t f[WIRE_MAX_FRAME];
        size_t n;
        if (wire_encode(&a[i], f, sizeof(f), &n) != 0)
            abort();
        wire_msg_t r[2];
        wire_stats_t sr;
        if (run(f, n, 0, r, &sr) != 1 || !same(&a[i], &r[0]))
            abort();
    }
    /* the one-shot COBS decoder on the raw bytes: must not crash */
    uint8_t out[512];
    size_t on;
    (void)wire_cobs_decode(data, len < 300 ? len : 300, out, sizeof(out), &on);
    return 0;
}
