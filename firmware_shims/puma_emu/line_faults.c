/* Fault injection on the emulated serial cable; see line_faults.h. */
#include "line_faults.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>

/* splitmix64: tiny, fast, and good enough that bit errors do not cluster
 * by artefact of the generator. */
static uint64_t next_u64(line_dir_t *d)
{
    uint64_t z = (d->rng += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

/* Uniform in [0, 1) with 53 random bits. */
static double uniform(line_dir_t *d)
{
    return (double)(next_u64(d) >> 11) * (1.0 / 9007199254740992.0);
}

int line_dir_init(line_dir_t *d, uint64_t seed)
{
    memset(d, 0, sizeof(*d));
    d->rng = seed;
    d->q = calloc(LINE_QUEUE_CHUNKS, sizeof(*d->q));
    return d->q ? 0 : -ENOMEM;
}

void line_dir_free(line_dir_t *d)
{
    free(d->q);
    d->q = NULL;
}

size_t line_mangle(line_dir_t *d, uint8_t *buf, size_t n)
{
    size_t out = 0;
    d->bytes += n;
    for (size_t i = 0; i < n; i++) {
        uint8_t c = buf[i];
        if (d->drop > 0 && uniform(d) < d->drop) {
            d->bytes_dropped++;
            continue;
        }
        if (d->ber > 0) {
            /* Start and stop bits can be hit too, but a flipped start/stop
             * bit shows up as a framing error in the UART, i.e. a wrong or
             * lost byte: flipping data bits only is the conservative model
             * for the CRC (it never reaches the decoder as "clean"). */
            for (int b = 0; b < 8; b++)
                if (uniform(d) < d->ber) {
                    c ^= (uint8_t)(1u << b);
                    d->bits_flipped++;
                }
        }
        buf[out++] = c;
    }
    return out;
}

void line_push(line_dir_t *d, int64_t due_us, const uint8_t *buf, size_t n)
{
    while (n > 0) {
        if (d->count == LINE_QUEUE_CHUNKS) {
            d->bytes_overflowed += n;
            return;
        }
        line_chunk_t *c = &d->q[(d->head + d->count) % LINE_QUEUE_CHUNKS];
        size_t k = n < LINE_CHUNK_MAX ? n : LINE_CHUNK_MAX;
        c->due_us = due_us;
        c->len = (uint16_t)k;
        memcpy(c->b, buf, k);
        d->count++;
        buf += k;
        n -= k;
    }
}

size_t line_pop_due(line_dir_t *d, int64_t now_us, uint8_t *out, size_t cap)
{
    if (d->count == 0 || d->q[d->head].due_us > now_us)
        return 0;
    line_chunk_t *c = &d->q[d->head];
    size_t k = c->len < cap ? c->len : cap;
    memcpy(out, c->b, k);
    d->head = (d->head + 1) % LINE_QUEUE_CHUNKS;
    d->count--;
    return k;
}

int64_t line_next_due(const line_dir_t *d)
{
    return d->count ? d->q[d->head].due_us : INT64_MAX;
}

void line_flush(line_dir_t *d)
{
    d->head = 0;
    d->count = 0;
}
