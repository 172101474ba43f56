#include "clock_pong.h"

#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>

#include "tars_time.h"

#include "tars_clock_ping_t.h"
#include "tars_clock_pong_t.h"

#define SENDER_MAX 256 /* "host:pid" and then some, with its NUL */

struct clock_pong {
    lcm_t *lcm; /* answers go out here */
    lcm_t *rx;  /* clock_pong_subscribe's handle */
    lcm_subscription_t *sub;
    int64_t (*now_us)(void);
    _Atomic long answered, malformed;
};

static uint32_t be32(const uint8_t *p)
{
    return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3];
}

/* clock_ping_t: fingerprint, utime, sender (int32 length with its NUL, then
 * the bytes), seq, t1_us. The generated decoder mallocs whatever length the
 * bytes claim, so the string is checked against the datagram first. */
static int ping_layout_ok(const uint8_t *b, size_t len)
{
    if (len < 20)
        return 0;
    int32_t n = (int32_t)be32(b + 16);
    if (n < 1 || n > SENDER_MAX || len != 20 + (size_t)n + 16)
        return 0;
    return b[20 + n - 1] == 0 && !memchr(b + 20, 0, (size_t)n - 1);
}

int clock_pong_on_bytes(clock_pong_t *p, const void *data, size_t len)
{
    int64_t t2 = p->now_us();
    tars_clock_ping_t m;
    if (!ping_layout_ok(data, len) || tars_clock_ping_t_decode(data, 0, (int)len, &m) != (int)len) {
        atomic_fetch_add(&p->malformed, 1);
        return -1;
    }
    tars_clock_pong_t r = {
        .utime = tars_wall_us(),
        .sender = m.sender,
        .seq = m.seq,
        .t1_us = m.t1_us,
        .t2_us = t2,
    };
    r.t3_us = p->now_us();
    int rc = tars_clock_pong_t_publish(p->lcm, TARS_CHANNEL_CLOCK_PONG, &r);
    tars_clock_ping_t_decode_cleanup(&m);
    if (rc != 0)
        return -1;
    atomic_fetch_add(&p->answered, 1);
    return 0;
}

static void on_raw(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    (void)channel;
    clock_pong_on_bytes(user, rbuf->data, rbuf->data_size);
}

clock_pong_t *clock_pong_create(lcm_t *lcm, int64_t (*now_us)(void))
{
    clock_pong_t *p = calloc(1, sizeof *p);
    if (!p)
        return NULL;
    p->lcm = lcm;
    p->now_us = now_us ? now_us : tars_mono_us;
    return p;
}

int clock_pong_subscribe(clock_pong_t *p, lcm_t *rx)
{
    if (p->sub)
        return 0;
    p->sub = lcm_subscribe(rx, TARS_CHANNEL_CLOCK_PING, on_raw, p);
    if (!p->sub)
        return -1;
    p->rx = rx;
    return 0;
}

void clock_pong_destroy(clock_pong_t *p)
{
    if (!p)
        return;
    if (p->sub)
        lcm_unsubscribe(p->rx, p->sub);
    free(p);
}

long clock_pong_answered(const clock_pong_t *p)
{
    return p ? atomic_load(&p->answered) : 0;
}

long clock_pong_malformed(const clock_pong_t *p)
{
    return p ? atomic_load(&p->malformed) : 0;
}
