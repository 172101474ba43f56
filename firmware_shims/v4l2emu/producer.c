/* The frame thread of a device. Frames fall on a fixed grid of
 * CLOCK_MONOTONIC: tick k is at phase_us + k * interval, counted from the
 * clock's zero, so two cameras with the same rate keep exactly phase_us
 * between them whenever they were started (as genlocked cameras do), and the
 * schedule never drifts however long each frame takes to draw.
 *
 * At each tick the oldest queued buffer receives the frame; with none queued
 * the frame is lost and the sequence still advances, as in a real driver.
 * A producer starved of CPU catches up (frames late, timestamps still on the
 * grid) for up to CATCH_UP_NS, then skips ahead.
 * The timestamp is the tick (the end of the emulated exposure, hence
 * V4L2_BUF_FLAG_TSTAMP_SRC_EOF); the buffer is done a few milliseconds later,
 * once drawn and converted, as a USB camera's transfer takes time too.
 *
 * The sleep is pthread_cond_clockwait on CLOCK_MONOTONIC with an absolute
 * deadline: the same absolute schedule as clock_nanosleep(TIMER_ABSTIME),
 * but STREAMOFF can wake it at once instead of waiting out the period. */
#include "emu.h"
#include "frame_source.h"
#include "pattern_code.h"

#include <errno.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>
#include <linux/videodev2.h>

int64_t emu_now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000 + ts.tv_nsec;
}

static int64_t tick_ns(struct emu_interval iv, int64_t phase_ns, int64_t k)
{
    return phase_ns + (int64_t)((__int128)k * iv.num * 1000000000 / iv.den);
}

/* The first k whose tick is after t. */
static int64_t tick_after(struct emu_interval iv, int64_t phase_ns, int64_t t)
{
    __int128 period_x_den = (__int128)iv.num * 1000000000;
    int64_t k = (int64_t)((__int128)(t - phase_ns) * iv.den / period_x_den);
    while (tick_ns(iv, phase_ns, k) <= t)
        k++;
    while (tick_ns(iv, phase_ns, k - 1) > t)
        k--;
    return k;
}

struct stream {
    const struct emu_source_ops *src;
    void *src_state;
    struct emu_encoder *enc;
    uint8_t *rgb;
    struct emu_format fmt;
};

static int stream_setup(struct stream *s, const struct emu_dev_cfg *cfg)
{
    s->src = emu_source_lookup(cfg->source);
    if (!s->src)
        return -ENOENT;
    s->rgb = malloc((size_t)s->fmt.width * s->fmt.height * 3);
    s->enc = emu_encoder_create();
    if (!s->rgb || !s->enc)
        return -ENOMEM;
    return s->src->start(&s->src_state, cfg, s->fmt.width, s->fmt.height);
}

static void stream_teardown(struct stream *s)
{
    if (s->src && s->src_state)
        s->src->stop(s->src_state);
    emu_encoder_destroy(s->enc);
    free(s->rgb);
    memset(s, 0, sizeof *s);
}

/* Fills the oldest queued buffer with frame seq (mutex held on entry and
 * exit, released while drawing). */
static void deliver(struct emu_device *d, uint64_t gen, struct stream *s, uint32_t seq, int64_t t)
{
    struct emu_buffer *b = NULL;
    for (uint32_t i = 0; i < d->nbufs; i++) {
        struct emu_buffer *c = &d->bufs[i];
        if (c->state == EMU_BUF_QUEUED && (!b || c->order < b->order))
            b = c;
    }
    if (!b)
        return; /* nothing queued: this frame is dropped */
    b->state = EMU_BUF_ACTIVE;
    d->rendering = 1;
    pthread_mutex_unlock(&d->mu);

    int64_t ts_us = t / 1000;
    struct emu_frame_info fi = {s->fmt.width, s->fmt.height, seq, ts_us};
    s->src->render(s->src_state, &fi, s->rgb);
    tars_pcode_draw_rgb24(s->rgb, fi.width, fi.height, (size_t)fi.width * 3, seq, ts_us);
    uint32_t used =
        emu_encode(s->enc, s->fmt.pixelformat, s->rgb, fi.width, fi.height, b->map, b->maplen);

    pthread_mutex_lock(&d->mu);
    d->rendering = 0;
    if (d->streaming && d->gen == gen && b->state == EMU_BUF_ACTIVE && d->owner) {
        b->state = EMU_BUF_DONE;
        b->order = d->order_next++;
        b->bytesused = used;
        b->flags = used ? 0 : V4L2_BUF_FLAG_ERROR;
        b->sequence = seq;
        b->timestamp.tv_sec = ts_us / 1000000;
        b->timestamp.tv_usec = ts_us % 1000000;
        d->ndone++;
        (void)!write(d->owner->pipe_wr, "", 1); /* makes the fd readable */
    }
    pthread_cond_broadcast(&d->cv);
}

/* How far behind its schedule the producer may fall and still deliver every
 * frame (late, with its own timestamp), as a real camera keeps capturing
 * while its host is busy; beyond it the missed frames are dropped. */
#define CATCH_UP_NS 250000000

static void run(struct emu_device *d, uint64_t gen, struct stream *s, struct emu_interval iv)
{
    int64_t phase = d->cfg->phase_us * 1000;
    int64_t k = tick_after(iv, phase, emu_now_ns());
    const int64_t k0 = k;
    while (d->streaming && d->gen == gen) {
        int64_t t = tick_ns(iv, phase, k), now = emu_now_ns();
        if (now < t) {
            struct timespec dl = {(time_t)(t / 1000000000), (long)(t % 1000000000)};
            pthread_cond_clockwait(&d->prod_cv, &d->mu, CLOCK_MONOTONIC, &dl);
            continue; /* re-check the stream and the clock */
        }
        if (now - t > CATCH_UP_NS) /* stopped or starved for long: skip ahead */
            k = tick_after(iv, phase, now) - 1;
        deliver(d, gen, s, (uint32_t)(k - k0), tick_ns(iv, phase, k));
        k++;
    }
}

static void *producer_main(void *arg)
{
    struct emu_device *d = arg;
    pthread_mutex_lock(&d->mu);
    for (;;) {
        while (!d->streaming)
            pthread_cond_wait(&d->prod_cv, &d->mu);
        uint64_t gen = d->gen;
        struct emu_interval iv = d->interval;
        struct stream s;
        memset(&s, 0, sizeof s);
        s.fmt = d->fmt; /* fixed while buffers exist (S_FMT is EBUSY) */
        pthread_mutex_unlock(&d->mu);
        int rc = stream_setup(&s, d->cfg);
        pthread_mutex_lock(&d->mu);
        if (rc == 0)
            run(d, gen, &s, iv);
        else /* cannot draw: behave as a camera that sends nothing */
            while (d->streaming && d->gen == gen)
                pthread_cond_wait(&d->prod_cv, &d->mu);
        pthread_mutex_unlock(&d->mu);
        stream_teardown(&s);
        pthread_mutex_lock(&d->mu);
    }
    return NULL;
}

int emu_producer_ensure(struct emu_device *d)
{
    if (d->thread_started)
        return 0;
    pthread_attr_t attr;
    pthread_t t;
    sigset_t all, old;
    /* The host's signals are the host's: never run its handlers on our thread. */
    sigfillset(&all);
    pthread_sigmask(SIG_SETMASK, &all, &old);
    pthread_attr_init(&attr);
    pthread_attr_setdetachstate(&attr, PTHREAD_CREATE_DETACHED);
    int rc = pthread_create(&t, &attr, producer_main, d);
    pthread_attr_destroy(&attr);
    pthread_sigmask(SIG_SETMASK, &old, NULL);
    if (rc)
        return -rc;
    d->thread_started = 1;
    return 0;
}
