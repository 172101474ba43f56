#include "clock_pong.h"

#include <stdlib.h>

#include "tars_time.h"

#include "tars_clock_ping_t.h"
#include "tars_clock_pong_t.h"

struct clock_pong {
    lcm_t *lcm;
    tars_clock_ping_t_subscription_t *sub;
    int64_t (*now_us)(void);
    long answered;
};

static void on_ping(const lcm_recv_buf_t *rbuf, const char *channel, const tars_clock_ping_t *m,
                    void *user)
{
    clock_pong_t *p = user;
    (void)rbuf;
    (void)channel;
    int64_t t2 = p->now_us();
    tars_clock_pong_t r = {
        .utime = tars_wall_us(),
        .sender = m->sender,
        .seq = m->seq,
        .t1_us = m->t1_us,
        .t2_us = t2,
    };
    r.t3_us = p->now_us();
    if (tars_clock_pong_t_publish(p->lcm, TARS_CHANNEL_CLOCK_PONG, &r) == 0)
        p->answered++;
}

clock_pong_t *clock_pong_create(lcm_t *lcm, int64_t (*now_us)(void))
{
    clock_pong_t *p = calloc(1, sizeof *p);
    if (!p)
        return NULL;
    p->lcm = lcm;
    p->now_us = now_us ? now_us : tars_mono_us;
    p->sub = tars_clock_ping_t_subscribe(lcm, TARS_CHANNEL_CLOCK_PING, on_ping, p);
    if (!p->sub) {
        free(p);
        return NULL;
    }
    return p;
}

void clock_pong_destroy(clock_pong_t *p)
{
    if (!p)
        return;
    tars_clock_ping_t_unsubscribe(p->lcm, p->sub);
    free(p);
}

long clock_pong_answered(const clock_pong_t *p)
{
    return p ? p->answered : 0;
}
