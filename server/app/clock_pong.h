/* The server's side of the NTP-style clock exchange (docs/latency.md):
 * every clock_ping_t on TARS_CLOCK_PING is answered at once on
 * TARS_CLOCK_PONG with the server's CLOCK_MONOTONIC at receipt (t2) and at
 * sending (t3), so a client or tars-latency on another machine can put the
 * server's stage timestamps on its own clock. */
#ifndef TARS_SERVER_CLOCK_PONG_H
#define TARS_SERVER_CLOCK_PONG_H

#include <lcm/lcm.h>
#include <stddef.h>
#include <stdint.h>

#define TARS_CHANNEL_CLOCK_PING "TARS_CLOCK_PING"
#define TARS_CHANNEL_CLOCK_PONG "TARS_CLOCK_PONG"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct clock_pong clock_pong_t;

/* Answers on lcm (publishing only). now_us: the clock to answer with
 * (NULL = CLOCK_MONOTONIC). NULL on failure. */
clock_pong_t *clock_pong_create(lcm_t *lcm, int64_t (*now_us)(void));
void clock_pong_destroy(clock_pong_t *p);

/* One ping's LCM payload, untrusted: checked (the sender string against
 * the length, the fingerprint) before it is decoded, then answered. Any
 * thread (publishing on an LCM handle is). 0, or -1 when malformed or the
 * answer could not be sent. The server's inbound socket (cmd_rx.h) calls
 * this. */
int clock_pong_on_bytes(clock_pong_t *p, const void *data, size_t len);

/* Where there is no inbound socket (memq:// and the like): a raw
 * subscription on rx, which the caller handles (lcm_get_fileno +
 * lcm_handle). 0 or -1. */
int clock_pong_subscribe(clock_pong_t *p, lcm_t *rx);

/* Pings answered so far, and refused as malformed. */
long clock_pong_answered(const clock_pong_t *p);
long clock_pong_malformed(const clock_pong_t *p);

#ifdef __cplusplus
}
#endif

#endif
