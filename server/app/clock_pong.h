/* The server's side of the NTP-style clock exchange (docs/latency.md):
 * every clock_ping_t on TARS_CLOCK_PING is answered at once on
 * TARS_CLOCK_PONG with the server's CLOCK_MONOTONIC at receipt (t2) and at
 * sending (t3), so a client or tars-latency on another machine can put the
 * server's stage timestamps on its own clock. */
#ifndef TARS_SERVER_CLOCK_PONG_H
#define TARS_SERVER_CLOCK_PONG_H

#include <lcm/lcm.h>
#include <stdint.h>

#define TARS_CHANNEL_CLOCK_PING "TARS_CLOCK_PING"
#define TARS_CHANNEL_CLOCK_PONG "TARS_CLOCK_PONG"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct clock_pong clock_pong_t;

/* Subscribes on lcm (the caller handles it: lcm_get_fileno + lcm_handle).
 * now_us: the clock to answer with (NULL = CLOCK_MONOTONIC). NULL on failure. */
clock_pong_t *clock_pong_create(lcm_t *lcm, int64_t (*now_us)(void));
void clock_pong_destroy(clock_pong_t *p);
/* Pings answered so far. */
long clock_pong_answered(const clock_pong_t *p);

#ifdef __cplusplus
}
#endif

#endif
