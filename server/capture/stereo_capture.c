/* stereo_capture.c — the capture thread: one poll loop, pairing, triple
 * buffer hand-off to the publisher. See stereo_capture.h for the design.
 */
#include "stereo_capture.h"
#include "tars_time.h"

#include "pairing.h"

#include <errno.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/eventfd.h>
#include <time.h>
#include <unistd.h>

#define NSLOTS 3
/* Both cameras deliver this many frames and none pairs: a pairing fault in
 * the status (frames, not time: a camera at any rate is judged the same). */
#define PAIR_FAULT_PERIODS 30
#define POLL_TICK_MS 100 /* watchdog granularity when no frame arrives */

/* Unplug recovery: the first reopen 100 ms after the ENODEV (uvcvideo
 * needs a moment to tear down and udev to create the node again), then
 * doubling to a 2 s cap, so a camera that stays away costs one failed
 * open() every 2 s and one that returns is streaming again within 2 s. */
#define REOPEN_FIRST_US 100000
#define REOPEN_MAX_US 2000000
#define WATCHDOG_MIN_US 1000000
#define RETRY_PAUSE_US 10000 /* after a transient DQBUF error (EIO) */
#define SUSPENDED_FOREVER                                                                          \
    INT64_MAX /* after a permanent one other than ENODEV */ /* default: 1 s or 3 frame periods,    \
                                                               the larger */

/* What the capture thread knows about one camera beyond camera_t. */
struct eye_ctl {
    int64_t resume_us;   /* 0: in the poll set; else when to retry (or SUSPENDED_FOREVER) */
    int64_t backoff_us;  /* delay before the next reopen attempt */
    bool gone;           /* unplugged: resume_us is the next reopen attempt */
    bool stalled;        /* the watchdog fault below is set */
    int fault_err;       /* -errno of the camera's current fault, 0 = none */
    char fault[200];     /* its one-line text, naming the camera */
    int64_t reopens;     /* successful reopen + restart after an unplug */
    int64_t frames_seen; /* frames offered to the pairer */
};

struct slot {
    stereo_pair_t pair;
    uint8_t *buf[2]; /* image storage per eye, cap[eye] bytes */
};

/* A frame waiting in the pairer's window for its partner (pairing.h). */
struct waiting {
    stereo_image_t img;
    uint8_t *buf; /* cap[eye] bytes; swapped into the pair slot on a match */
};

struct stereo_capture {
    camera_t *cam[2];
    stereo_config_t cfg;
    int64_t tolerance_us;
    size_t cap[2];
    struct slot slots[NSLOTS];

    /* Capture-thread private: no lock. */
    struct eye_ctl eye[2];
    int64_t watchdog_us;
    int thread_err; /* last error not about one camera (poll) */
    char thread_msg[200];
    pairer_t pairer;
    struct waiting win[2][PAIR_WINDOW]; /* frames pending in the pairer, per eye */
    int64_t last_pair_us;               /* when the last pair formed (or the stream started) */
    int64_t frames_at_last_pair[2];
    bool pair_fault;
    int fill; /* slot being written */
    int64_t next_pair_id;
    stereo_stats_t local; /* the thread's counters, published to `shared` */

    /* Shared between the capture thread and the publisher/stat readers:
     * everything below is guarded by mu. */
    pthread_mutex_t mu;
    pthread_cond_t cond; /* signalled when `ready` is set or the thread ends */
    int ready;           /* slot index of the newest untaken pair, -1 none */
    int held;            /* slot index the publisher holds, -1 none */
    bool running;
    int64_t dropped;
    int64_t taken;
    stereo_stats_t shared;

    int stop_fd; /* eventfd: a write stops the thread */
    pthread_t thread;
    bool thread_started;
    bool stopped;
};

void stereo_config_default(stereo_config_t *cfg)
{
    cfg->tolerance_us = 0;
    cfg->watchdog_ms = 0; /* 1 s or 3 frame periods, whichever is larger */
}

static void timing_add(stereo_timing_t *t, int64_t us)
{
    t->last_us = us;
    if (us > t->max_us)
        t->max_us = us;
    t->count++;
    t->mean_us += ((double)us - t->mean_us) / (double)t->count;
}

/* Sets (or with fmt NULL clears) the current fault of one camera. */
static void set_fault(stereo_capture_t *sc, int eye, int err, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
static void set_fault(stereo_capture_t *sc, int eye, int err, const char *fmt, ...)
{
    struct eye_ctl *c = &sc->eye[eye];
    c->fault_err = fmt ? err : 0;
    c->fault[0] = '\0';
    if (!fmt)
        return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(c->fault, sizeof c->fault, fmt, ap);
    va_end(ap);
}

/* error/error_msg of the stats: the cameras' current faults (both, joined
 * by "; "), else the thread's own last error. A fault that is over (camera
 * back, frames flowing again) disappears from the status with it. */
static void compose_error(stereo_capture_t *sc)
{
    stereo_stats_t *st = &sc->local;
    st->error = 0;
    st->error_msg[0] = '\0';
    for (int e = 0; e < 2; e++) {
        if (!sc->eye[e].fault_err)
            continue;
        size_t n = strlen(st->error_msg);
        snprintf(st->error_msg + n, sizeof st->error_msg - n, "%s%s", n ? "; " : "",
                 sc->eye[e].fault);
        if (!st->error)
            st->error = sc->eye[e].fault_err;
    }
    if (sc->pair_fault) {
        size_t n = strlen(st->error_msg);
        snprintf(st->error_msg + n, sizeof st->error_msg - n,
                 "%spairing: no stereo pair for %d frame periods while both cameras deliver "
                 "frames (skew beyond the %lld us tolerance?)",
                 n ? "; " : "", PAIR_FAULT_PERIODS, (long long)sc->tolerance_us);
        if (!st->error)
            st->error = -ETIME;
    }
    if (!st->error && sc->thread_err) {
        st->error = sc->thread_err;
        snprintf(st->error_msg, sizeof st->error_msg, "%s", sc->thread_msg);
    }
}

/* Copies the thread's counters into the shared snapshot; mu held. */
static void snapshot_locked(stereo_capture_t *sc)
{
    camera_get_stats(sc->cam[0], &sc->local.left);
    camera_get_stats(sc->cam[1], &sc->local.right);
    sc->local.pairs = sc->pairer.pairs;
    sc->local.unpaired[0] = sc->pairer.unpaired[0];
    sc->local.unpaired[1] = sc->pairer.unpaired[1];
    sc->local.reopens[0] = sc->eye[0].reopens;
    sc->local.reopens[1] = sc->eye[1].reopens;
    sc->local.watchdog_us = sc->watchdog_us;
    compose_error(sc);
    sc->shared = sc->local;
}

static void publish_stats(stereo_capture_t *sc)
{
    pthread_mutex_lock(&sc->mu);
    snapshot_locked(sc);
    pthread_mutex_unlock(&sc->mu);
}

/* Hands the filled slot to the publisher side (latest-pair policy). */
static void hand_off(stereo_capture_t *sc)
{
    pthread_mutex_lock(&sc->mu);
    int next;
    if (sc->ready >= 0) {
        /* The publisher has not taken the previous pair: it is stale now.
         * Recycle its slot rather than queueing it. */
        sc->dropped++;
        next = sc->ready;
    } else {
        /* The one slot that is neither being filled nor held. */
        next = 0;
        while (next == sc->fill || next == sc->held)
            next++;
    }
    sc->slots[sc->fill].pair.dropped = sc->dropped;
    /* Snapshot with the pair, not at the end of the loop pass, so a reader
     * never sees a pair taken that the counters do not include yet. */
    snapshot_locked(sc);
    sc->ready = sc->fill;
    sc->fill = next;
    pthread_cond_signal(&sc->cond);
    pthread_mutex_unlock(&sc->mu);
}

/* Copies a frame into buf (cap[eye] bytes) and describes it in *img. */
static int64_t copy_frame(stereo_capture_t *sc, int eye, const camera_frame_t *f, uint8_t *buf,
                          stereo_image_t *img)
{
    size_t n = f->bytesused <= sc->cap[eye] ? f->bytesused : sc->cap[eye];
    int64_t t0 = tars_mono_us();
    memcpy(buf, f->data, n);
    int64_t t1 = tars_mono_us();
    timing_add(&sc->local.copy, t1 - t0);
    img->data = buf;
    img->size = n;
    img->width = f->width;
    img->height = f->height;
    img->stride = f->stride;
    img->fourcc = f->fourcc;
    img->capture_us = f->capture_us;
    img->dequeue_us = f->dequeue_us;
    img->sequence = f->sequence;
    return t1;
}

/* A matched pair into the FILL slot: the new frame copied, its partner's
 * window buffer swapped in (no second copy), the slot's old buffer given
 * to the window in its place. */
static int64_t fill_pair(stereo_capture_t *sc, int eye, const camera_frame_t *f, int partner_slot)
{
    struct slot *s = &sc->slots[sc->fill];
    int other = !eye;
    struct waiting *w = &sc->win[other][partner_slot];
    uint8_t *spare = s->buf[other];
    s->buf[other] = w->buf;
    w->buf = spare;
    stereo_image_t *oimg = other == PAIR_LEFT ? &s->pair.left : &s->pair.right;
    *oimg = w->img;
    oimg->data = s->buf[other];
    return copy_frame(sc, eye, f, s->buf[eye], eye == PAIR_LEFT ? &s->pair.left : &s->pair.right);
}

/* One dequeued frame through the pairer; the V4L2 buffer is requeued before
 * this returns whatever the verdict. */
static void process_frame(stereo_capture_t *sc, int eye, const camera_frame_t *f)
{
    sc->eye[eye].frames_seen++;
    const struct eye_ctl *other = &sc->eye[!eye];
    if (other->gone || other->resume_us == SUSPENDED_FOREVER) {
        /* The partner is unplugged or dead: no frame can pair, so skip the
         * copy and count the frame unpaired; this camera keeps streaming. */
        sc->pairer.unpaired[eye]++;
        int r = camera_requeue(sc->cam[eye], f);
        if (r)
            set_fault(sc, eye, r, "%s camera %s: QBUF: %s", camera_name(sc->cam[eye]),
                      camera_spec(sc->cam[eye]), strerror(-r));
        return;
    }
    int64_t skew = 0;
    pair_verdict_t v = pairer_offer(&sc->pairer, eye, f->capture_us, &skew);
    int64_t copied_us = 0;
    if (v == PAIR_KEEP) {
        struct waiting *w = &sc->win[eye][sc->pairer.slot];
        copy_frame(sc, eye, f, w->buf, &w->img);
    } else if (v == PAIR_MATCH) {
        copied_us = fill_pair(sc, eye, f, sc->pairer.slot);
    }
    int r = camera_requeue(sc->cam[eye], f);
    if (r)
        set_fault(sc, eye, r, "%s camera %s: QBUF: %s", camera_name(sc->cam[eye]),
                  camera_spec(sc->cam[eye]), strerror(-r));
    if (v != PAIR_MATCH)
        return;

    struct slot *s = &sc->slots[sc->fill];
    stereo_pair_t *p = &s->pair;
    p->paired_us = copied_us;
    p->skew_us = skew;
    p->pair_id = ++sc->next_pair_id;
    sc->last_pair_us = copied_us;
    sc->frames_at_last_pair[0] = sc->eye[0].frames_seen;
    sc->frames_at_last_pair[1] = sc->eye[1].frames_seen;
    sc->pair_fault = false;
    int64_t last_dq =
        p->left.dequeue_us > p->right.dequeue_us ? p->left.dequeue_us : p->right.dequeue_us;
    int64_t first_cap =
        p->left.capture_us < p->right.capture_us ? p->left.capture_us : p->right.capture_us;
    timing_add(&sc->local.dequeue_to_ready, p->paired_us - last_dq);
    timing_add(&sc->local.capture_to_ready, p->paired_us - first_cap);
    sc->local.skew_us_last = skew;
    int64_t a = skew < 0 ? -skew : skew;
    if (a > sc->local.skew_us_max)
        sc->local.skew_us_max = a;
    hand_off(sc);
}

/* After a DQBUF error the camera's fd usually stays readable (POLLERR), so
 * retrying at once would spin. A transient error (EIO: signal loss, USB
 * hiccup) takes the camera out of the poll set for a short pause; ENODEV
 * (unplugged) until a reopen with backoff succeeds; any other permanent one
 * (EINVAL/EBADF: not streaming any more) for good. */
static bool permanent_error(int r)
{
    return r == -EINVAL || r == -EBADF || r == -ENOTTY || r == -ENXIO;
}

static void camera_failed(stereo_capture_t *sc, int e, int r, struct pollfd *pfd, int64_t now)
{
    struct eye_ctl *c = &sc->eye[e];
    camera_t *cam = sc->cam[e];
    pfd->fd = -1; /* poll ignores negative fds */
    c->stalled = false;
    if (r == -ENODEV || camera_state(cam) == CAMERA_GONE) {
        set_fault(sc, e, -ENODEV, "%s camera %s: unplugged (ENODEV); reopening", camera_name(cam),
                  camera_spec(cam));
        c->gone = true;
        c->backoff_us = REOPEN_FIRST_US;
        c->resume_us = now + c->backoff_us;
        pairer_flush(&sc->pairer); /* its pending frame will never pair */
        return;
    }
    set_fault(sc, e, r, "%s camera %s: DQBUF: %s", camera_name(cam), camera_spec(cam),
              strerror(-r));
    c->resume_us = permanent_error(r) ? SUSPENDED_FOREVER : now + RETRY_PAUSE_US;
    if (permanent_error(r))
        pairer_flush(&sc->pairer);
}

/* One reopen attempt of an unplugged camera: camera_reopen + camera_start.
 * On failure the next attempt waits twice as long (capped). */
static void try_reopen(stereo_capture_t *sc, int e, struct pollfd *pfd, int64_t now)
{
    struct eye_ctl *c = &sc->eye[e];
    camera_t *cam = sc->cam[e];
    char err[200];
    int r = camera_reopen(cam, err, sizeof err);
    if (r == 0) {
        r = camera_start(cam);
        if (r)
            snprintf(err, sizeof err, "%s camera %s: STREAMON: %s", camera_name(cam),
                     camera_spec(cam), strerror(-r));
    }
    if (r == 0) {
        c->gone = false;
        c->resume_us = 0;
        c->reopens++;
        pfd->fd = camera_fd(cam);
        set_fault(sc, e, 0, NULL);
        return;
    }
    if (r == -ENOENT || r == -ENODEV)
        set_fault(sc, e, -ENODEV, "%s camera %s: unplugged (ENODEV); reopening", camera_name(cam),
                  camera_spec(cam));
    else /* back, but unusable (another process took it, ...): say why, keep trying */
        set_fault(sc, e, r, "%s; retrying", err);
    c->backoff_us = c->backoff_us * 2 > REOPEN_MAX_US ? REOPEN_MAX_US : c->backoff_us * 2;
    c->resume_us = now + c->backoff_us;
}

/* The dequeue watchdog, and the fault it raises and clears. */
static void watch(stereo_capture_t *sc, int e, int64_t now)
{
    struct eye_ctl *c = &sc->eye[e];
    camera_state_t st = camera_watchdog(sc->cam[e], now, sc->watchdog_us);
    if (st == CAMERA_STALLED && !c->stalled && !c->fault_err) {
        c->stalled = true;
        set_fault(sc, e, -ETIMEDOUT, "%s camera %s: stalled: no frame for %lld ms",
                  camera_name(sc->cam[e]), camera_spec(sc->cam[e]),
                  (long long)(sc->watchdog_us / 1000));
    } else if (st == CAMERA_STREAMING && c->stalled) {
        c->stalled = false;
        set_fault(sc, e, 0, NULL);
    } else if (st == CAMERA_STREAMING && c->fault_err && !c->gone && c->resume_us == 0) {
        set_fault(sc, e, 0, NULL); /* a transient DQBUF/QBUF error is over */
    }
}

static void *capture_thread(void *arg)
{
    /* Named so top -H / perf / the benchmarks can attribute CPU per stage. */
    pthread_setname_np(pthread_self(), "tars-capture");
    stereo_capture_t *sc = arg;
    struct pollfd pfd[3];
    for (int e = 0; e < 2; e++)
        pfd[e] = (struct pollfd){.fd = camera_fd(sc->cam[e]), .events = POLLIN};
    pfd[2] = (struct pollfd){.fd = sc->stop_fd, .events = POLLIN};

    for (;;) {
        int timeout_ms = POLL_TICK_MS;
        int64_t now = tars_mono_us();
        for (int e = 0; e < 2; e++) {
            struct eye_ctl *c = &sc->eye[e];
            if (!c->resume_us || c->resume_us == SUSPENDED_FOREVER)
                continue;
            if (now >= c->resume_us) {
                if (c->gone) {
                    try_reopen(sc, e, &pfd[e], now);
                } else {
                    c->resume_us = 0;
                    pfd[e].fd = camera_fd(sc->cam[e]);
                }
            }
            if (c->resume_us && (c->resume_us - now) / 1000 + 1 < timeout_ms)
                timeout_ms = (int)((c->resume_us - now) / 1000 + 1);
        }
        int n = poll(pfd, 3, timeout_ms);
        if (n < 0) {
            if (errno == EINTR)
                continue;
            sc->thread_err = -errno;
            snprintf(sc->thread_msg, sizeof sc->thread_msg, "capture thread: poll: %s",
                     strerror(errno));
            break;
        }
        if (pfd[2].revents)
            break; /* stop requested */

        camera_frame_t f[2];
        bool got[2] = {false, false};
        for (int e = 0; e < 2; e++) {
            if (pfd[e].fd < 0 || !pfd[e].revents)
                continue;
            int r = camera_dequeue(sc->cam[e], &f[e]);
            if (r == 0)
                got[e] = true;
            else if (r != -EAGAIN)
                camera_failed(sc, e, r, &pfd[e], tars_mono_us());
        }
        /* Offer the older frame first (the pairer pairs in any order; this
         * only spares a frame a round in its window). */
        if (got[0] && got[1] && f[1].capture_us < f[0].capture_us) {
            process_frame(sc, PAIR_RIGHT, &f[1]);
            process_frame(sc, PAIR_LEFT, &f[0]);
        } else {
            for (int e = 0; e < 2; e++)
                if (got[e])
                    process_frame(sc, e, &f[e]);
        }

        now = tars_mono_us();
        for (int e = 0; e < 2; e++)
            watch(sc, e, now);
        if (sc->eye[0].frames_seen - sc->frames_at_last_pair[0] >= PAIR_FAULT_PERIODS &&
            sc->eye[1].frames_seen - sc->frames_at_last_pair[1] >= PAIR_FAULT_PERIODS)
            sc->pair_fault = true;
        publish_stats(sc);
    }

    pthread_mutex_lock(&sc->mu);
    sc->running = false;
    pthread_cond_broadcast(&sc->cond);
    pthread_mutex_unlock(&sc->mu);
    publish_stats(sc);
    return NULL;
}

static void free_slots(stereo_capture_t *sc)
{
    for (int e = 0; e < 2; e++) {
        for (int i = 0; i < NSLOTS; i++)
            free(sc->slots[i].buf[e]);
        for (int i = 0; i < PAIR_WINDOW; i++)
            free(sc->win[e][i].buf);
    }
}

stereo_capture_t *stereo_capture_create(camera_t *left, camera_t *right, const stereo_config_t *cfg,
                                        char *err, size_t errlen)
{
    if (err && errlen)
        err[0] = '\0';
    if (!left || !right || left == right) {
        snprintf(err, errlen, "stereo capture: needs two distinct cameras");
        return NULL;
    }
    camera_t *cams[2] = {left, right};
    for (int e = 0; e < 2; e++) {
        if (camera_state(cams[e]) != CAMERA_READY) {
            snprintf(err, errlen, "stereo capture: %s camera %s: is %s, expected ready",
                     camera_name(cams[e]), camera_spec(cams[e]),
                     camera_state_name(camera_state(cams[e])));
            return NULL;
        }
    }

    stereo_capture_t *sc = calloc(1, sizeof *sc);
    if (!sc) {
        snprintf(err, errlen, "stereo capture: %s", strerror(ENOMEM));
        return NULL;
    }
    sc->cam[0] = left;
    sc->cam[1] = right;
    if (cfg)
        sc->cfg = *cfg;
    else
        stereo_config_default(&sc->cfg);
    sc->stop_fd = -1;
    sc->ready = -1;
    sc->held = -1;
    sc->fill = 0;

    camera_format_t fmt[2];
    for (int e = 0; e < 2; e++) {
        camera_get_format(cams[e], &fmt[e]);
        sc->cap[e] = fmt[e].frame_bytes;
        for (int i = 0; i < NSLOTS; i++) {
            sc->slots[i].buf[e] = malloc(sc->cap[e]);
            if (!sc->slots[i].buf[e]) {
                snprintf(err, errlen, "stereo capture: pair buffers (%zu bytes): %s", sc->cap[e],
                         strerror(ENOMEM));
                goto fail_slots;
            }
        }
        for (int i = 0; i < PAIR_WINDOW; i++) {
            sc->win[e][i].buf = malloc(sc->cap[e]);
            if (!sc->win[e][i].buf) {
                snprintf(err, errlen, "stereo capture: pairing window (%d x %zu bytes): %s",
                         PAIR_WINDOW, sc->cap[e], strerror(ENOMEM));
                goto fail_slots;
            }
        }
    }
    sc->tolerance_us = sc->cfg.tolerance_us > 0
                           ? sc->cfg.tolerance_us
                           : pairer_default_tolerance_us(fmt[0].fps, fmt[1].fps);
    pairer_init(&sc->pairer, sc->tolerance_us);
    /* The watchdog must not call a slow camera stalled between two frames. */
    double slow_fps =
        fmt[0].fps > 0 && (fmt[1].fps <= 0 || fmt[0].fps < fmt[1].fps) ? fmt[0].fps : fmt[1].fps;
    int64_t three_periods = slow_fps > 0 ? (int64_t)(3e6 / slow_fps) : 0;
    sc->watchdog_us = sc->cfg.watchdog_ms > 0           ? (int64_t)sc->cfg.watchdog_ms * 1000
                      : three_periods > WATCHDOG_MIN_US ? three_periods
                                                        : WATCHDOG_MIN_US;
    sc->local.tolerance_us = sc->tolerance_us;

    pthread_condattr_t ca;
    pthread_condattr_init(&ca);
    /* The wait deadline is on CLOCK_MONOTONIC like every other time here. */
    pthread_condattr_setclock(&ca, CLOCK_MONOTONIC);
    pthread_cond_init(&sc->cond, &ca);
    pthread_condattr_destroy(&ca);
    pthread_mutex_init(&sc->mu, NULL);

    sc->stop_fd = eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
    if (sc->stop_fd < 0) {
        snprintf(err, errlen, "stereo capture: eventfd: %s", strerror(errno));
        goto fail_sync;
    }
    for (int e = 0; e < 2; e++) {
        int r = camera_start(cams[e]);
        if (r) {
            snprintf(err, errlen, "%s camera %s: STREAMON: %s", camera_name(cams[e]),
                     camera_spec(cams[e]), strerror(-r));
            if (e == 1)
                camera_stop(cams[0]);
            goto fail_fd;
        }
    }

    sc->running = true;
    /* Block every signal in the capture thread: handlers are the caller's
     * business and run on the caller's threads, never mid-dequeue here. */
    sigset_t all, old;
    sigfillset(&all);
    pthread_sigmask(SIG_SETMASK, &all, &old);
    int r = pthread_create(&sc->thread, NULL, capture_thread, sc);
    pthread_sigmask(SIG_SETMASK, &old, NULL);
    if (r) {
        snprintf(err, errlen, "stereo capture: pthread_create: %s", strerror(r));
        camera_stop(cams[0]);
        camera_stop(cams[1]);
        goto fail_fd;
    }
    sc->thread_started = true;
    return sc;

fail_fd:
    close(sc->stop_fd);
fail_sync:
    pthread_mutex_destroy(&sc->mu);
    pthread_cond_destroy(&sc->cond);
fail_slots:
    free_slots(sc);
    free(sc);
    return NULL;
}

int stereo_capture_wait(stereo_capture_t *sc, int timeout_ms, const stereo_pair_t **out)
{
    struct timespec deadline;
    clock_gettime(CLOCK_MONOTONIC, &deadline);
    if (timeout_ms > 0) {
        deadline.tv_sec += timeout_ms / 1000;
        deadline.tv_nsec += (long)(timeout_ms % 1000) * 1000000L;
        if (deadline.tv_nsec >= 1000000000L) {
            deadline.tv_sec++;
            deadline.tv_nsec -= 1000000000L;
        }
    }
    int ret = 0;
    pthread_mutex_lock(&sc->mu);
    if (sc->held >= 0) {
        ret = -EBUSY;
        goto out;
    }
    while (sc->ready < 0 && sc->running && timeout_ms != 0) {
        int r = timeout_ms < 0 ? pthread_cond_wait(&sc->cond, &sc->mu)
                               : pthread_cond_timedwait(&sc->cond, &sc->mu, &deadline);
        if (r == ETIMEDOUT)
            break;
    }
    if (sc->ready < 0) {
        ret = sc->running ? -ETIMEDOUT : -ESHUTDOWN;
        goto out;
    }
    sc->held = sc->ready;
    sc->ready = -1;
    sc->taken++;
    *out = &sc->slots[sc->held].pair;
out:
    pthread_mutex_unlock(&sc->mu);
    return ret;
}

int stereo_capture_release(stereo_capture_t *sc, const stereo_pair_t *pair)
{
    int ret = 0;
    pthread_mutex_lock(&sc->mu);
    if (sc->held < 0 || pair != &sc->slots[sc->held].pair)
        ret = -EINVAL;
    else
        sc->held = -1;
    pthread_mutex_unlock(&sc->mu);
    return ret;
}

void stereo_capture_stats(stereo_capture_t *sc, stereo_stats_t *out)
{
    pthread_mutex_lock(&sc->mu);
    *out = sc->shared;
    out->dropped = sc->dropped;
    out->taken = sc->taken;
    out->running = sc->running;
    out->tolerance_us = sc->tolerance_us;
    out->watchdog_us = sc->watchdog_us;
    pthread_mutex_unlock(&sc->mu);
}

void stereo_capture_stop(stereo_capture_t *sc)
{
    if (!sc || sc->stopped)
        return;
    sc->stopped = true;
    if (sc->thread_started) {
        uint64_t one = 1;
        ssize_t w;
        do {
            w = write(sc->stop_fd, &one, sizeof one);
        } while (w < 0 && errno == EINTR);
        pthread_join(sc->thread, NULL);
        sc->thread_started = false;
    }
    /* The thread is gone: the cameras are ours again to stop. A camera that
     * went away (GONE) just reports an error here, which changes nothing. */
    for (int e = 0; e < 2; e++)
        (void)camera_stop(sc->cam[e]);
    pthread_mutex_lock(&sc->mu);
    sc->running = false;
    pthread_cond_broadcast(&sc->cond);
    pthread_mutex_unlock(&sc->mu);
}

void stereo_capture_destroy(stereo_capture_t *sc)
{
    if (!sc)
        return;
    stereo_capture_stop(sc);
    close(sc->stop_fd);
    pthread_mutex_destroy(&sc->mu);
    pthread_cond_destroy(&sc->cond);
    free_slots(sc);
    free(sc);
}
