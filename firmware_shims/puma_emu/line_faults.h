/* Fault injection on the emulated serial cable: what a long, noisy, badly
 * shielded or half-unplugged RS-232 line does to the bytes between the host
 * and the controller. One line_dir_t per direction, so noise is independent
 * both ways, as on a real cable (separate TX and RX wires).
 *
 *   bit errors    each bit flipped with probability ber (independent bits:
 *                 white noise; bursts are rarer on RS-232 than on radio)
 *   dropped bytes each byte lost with probability drop (a UART overrun)
 *   latency       every byte delivered latency_us after it was sent (a
 *                 USB-serial adapter's buffering, a serial-over-IP hop)
 *   cut           nothing gets through (applied by the caller: it is state
 *                 of the cable, not of a byte)
 *
 * Deterministic: a seeded generator per direction, so a failing test run
 * replays exactly with the same --seed. No I/O here. */
#ifndef PUMA_LINE_FAULTS_H
#define PUMA_LINE_FAULTS_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#define LINE_CHUNK_MAX 256  /* bytes per delayed chunk */
#define LINE_QUEUE_CHUNKS 1024 /* 1024 x 256 B: > 1 s of a saturated 115200 line */

typedef struct {
    int64_t due_us;
    uint16_t len;
    uint8_t b[LINE_CHUNK_MAX];
} line_chunk_t;

typedef struct {
    double ber;         /* per-bit flip probability, 0..1 */
    double drop;        /* per-byte drop probability, 0..1 */
    int64_t latency_us; /* one-way delay */
    uint64_t rng;

    /* delay line: a FIFO of chunks, due times non-decreasing */
    line_chunk_t *q;
    size_t head, count;

    /* what the faults did, for the control socket's "stats" */
    uint64_t bytes, bits_flipped, bytes_dropped, bytes_overflowed;
} line_dir_t;

/* 0 or -ENOMEM (the delay queue is allocated up front: no malloc later). */
int line_dir_init(line_dir_t *d, uint64_t seed);
void line_dir_free(line_dir_t *d);

/* Applies bit errors and byte drops to buf in place; returns the new length. */
size_t line_mangle(line_dir_t *d, uint8_t *buf, size_t n);

/* Delay line. push: queue n bytes due at due_us; bytes that do not fit are
 * lost (counted), like a full adapter buffer. pop: copies the oldest chunk if
 * it is due at now_us and returns its length, else 0. */
void line_push(line_dir_t *d, int64_t due_us, const uint8_t *buf, size_t n);
size_t line_pop_due(line_dir_t *d, int64_t now_us, uint8_t *out, size_t cap);
/* Due time of the oldest queued chunk, or INT64_MAX when empty. */
int64_t line_next_due(const line_dir_t *d);
/* Forget queued bytes (the cable was cut: what was on it is gone). */
void line_flush(line_dir_t *d);

#endif
