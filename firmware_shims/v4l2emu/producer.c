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
 * Faults (late_us, jitter_us, drop, drop_every, error_every, unplug_after)
 * act here, on the same schedule: a late frame is drawn and done late_us
 * after its timestamp; a dropped one is never drawn.
 *
 * The sleep is pthread_cond_clockwait on CLOCK_MONOTONIC with an absolute
 * deadline: the same absolute schedule as clock_nanosleep(TIMER_ABSTIME),
 * but STREAMOFF can wake it at once instead of waiting out the period. */
#include "emu.h"
#include "frame_source.h"
#include "pattern_code.h"

#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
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
        uint32_t flags = used ? 0 : V4L2_BUF_FLAG_ERROR;
        uint32_t every = d->cfg->error_every;
        d->buffers_done++;
        if (every && d->buffers_done % every == 0) {
            /* error_every: the transfer "broke". uvcvideo still returns such
             * a buffer, flagged, with whatever had arrived: nothing for
             * the 1st, 3rd, ... error buffer, half the image for the others. */
            flags |= V4L2_BUF_FLAG_ERROR;
            used = (d->buffers_done / every) % 2 ? 0 : used / 2;
        }
        b->state = EMU_BUF_DONE;
        b->order = d->order_next++;
        b->bytesused = used;
        b->flags = flags;
        b->sequence = seq;
        b->timestamp.tv_sec = ts_us / 1000000;
        b->timestamp.tv_usec = ts_us % 1000000;
        d->ndone++;
        /* makes the fd readable; MSG_NOSIGNAL: no SIGPIPE if the
         * application's end is gone */
        (void)!send(d->owner->pipe_wr, "", 1, MSG_DONTWAIT | MSG_NOSIGNAL);
    }
    pthread_cond_broadcast(&d->cv);
}

/* How far behind its schedule the producer may fall and still deliver every
 * frame (late, with its own timestamp), as a real camera keeps capturing
 * while its host is busy; beyond it the missed frames are dropped. */
#define CATCH_UP_NS 250000000

/* The random draws of the faults are a hash of (seed, device, sequence,
 * purpose) rather than a running generator: the same seed drops the same
 * sequence numbers and jitters them by the same amounts in every stream,
 * however the producer was scheduled (splitmix64's finaliser). */
static uint64_t draw(const struct emu_dev_cfg *cfg, uint32_t seq, uint64_t purpose)
{
    uint64_t z = cfg->seed * 0x9E3779B97F4A7C15ULL + ((uint64_t)cfg->index << 40) +
                 ((uint64_t)seq << 2) + purpose;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
}

static int dropped(const struct emu_dev_cfg *cfg, uint32_t seq)
{
    if (cfg->drop_every && (seq + 1) % cfg->drop_every == 0)
        return 1;
    return cfg->drop_ppm && draw(cfg, seq, 1) % 1000000 < cfg->drop_ppm;
}

/* Jitter of frame seq in ns, uniform in [-max, max]. */
static int64_t jitter_ns(const struct emu_dev_cfg *cfg, uint32_t seq, int64_t max)
{
    if (max <= 0)
        return 0;
    uint64_t span = (uint64_t)(max / 1000) * 2 + 1; /* whole microseconds */
    return ((int64_t)(draw(cfg, seq, 2) % span) - max / 1000) * 1000;
}

static void run(struct emu_device *d, uint64_t gen, struct stream *s, struct emu_interval iv)
{
    const struct emu_dev_cfg *cfg = d->cfg;
    int64_t phase = cfg->phase_us * 1000, late = cfg->late_us * 1000;
    /* Jitter below half a period keeps timestamps (and deliveries) in order,
     * as any real camera's are; a larger jitter_us is cut to that. */
    int64_t period = (int64_t)((__int128)iv.num * 1000000000 / iv.den);
    int64_t jmax = cfg->jitter_us * 1000;
    if (jmax > period / 2 - 1000)
        jmax = period / 2 - 1000;
    /* the first frame is exposed after STREAMON, and arrives late_us later */
    int64_t k = tick_after(iv, phase, emu_now_ns());
    const int64_t k0 = k;
    while (d->streaming && d->gen == gen) {
        uint32_t seq = (uint32_t)(k - k0);
        int64_t t = tick_ns(iv, phase, k) + jitter_ns(cfg, seq, jmax);
        int64_t due = t + late, now = emu_now_ns();
        if (now < due) {
            struct timespec dl = {(time_t)(due / 1000000000), (long)(due % 1000000000)};
            pthread_cond_clockwait(&d->prod_cv, &d->mu, CLOCK_MONOTONIC, &dl);
            continue; /* re-check the stream and the clock */
        }
        if (now - due > CATCH_UP_NS) { /* stopped or starved for long: skip ahead */
            k = tick_after(iv, phase, now - late) - 1;
            seq = (uint32_t)(k - k0);
            t = tick_ns(iv, phase, k) + jitter_ns(cfg, seq, jmax);
        }
        if (cfg->unplug_after >= 0 && !d->unplug_done && seq >= cfg->unplug_after) {
            emu_queue_unplug(d); /* instead of frame unplug_after; ends the stream */
            break;
        }
        if (!dropped(cfg, seq))
            deliver(d, gen, s, seq, t);
        k++;
    }
}

/* A source that cannot start (an image file that is missing or not PPM or
 * JPEG) is the user's configuration error: say so once per stream on
 * stderr, as for a malformed spec, instead of silently sending nothing. */
static void report_source_error(const struct emu_device *d, int rc)
{
    if (rc == -ECANCELED)
        return; /* the source has said why itself (scene_source.c) */
    char line[EMU_PATH_MAX + EMU_SOURCE_MAX + 120];
    const char *why = rc == -ENOTSUP ? "not a binary PPM (P6, maxval 255) or JPEG file"
                      : rc == -EINVAL ? "corrupt or truncated image"
                                      : strerror(-rc);
    int n = snprintf(line, sizeof line, "tars-v4l2emu: %s: source \"%s\": %s; streaming no frames\n",
                     d->cfg->path, d->cfg->source, why);
    if (n > (int)sizeof line)
        n = (int)sizeof line;
    (void)!write(2, line, (size_t)n);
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
        if (rc == 0) {
            run(d, gen, &s, iv);
        } else { /* cannot draw: behave as a camera that sends nothing */
            report_source_error(d, rc);
            while (d->streaming && d->gen == gen)
                pthread_cond_wait(&d->prod_cv, &d->mu);
        }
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
