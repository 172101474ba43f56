/* stereo_capture.h — two cameras, one capture thread, latest-pair hand-off.
 *
 * stereo_capture_create starts both cameras and a capture thread that runs
 * ONE poll loop over the two camera fds and a stop eventfd. It dequeues,
 * pairs frames by capture timestamp (pairing.h), copies each kept image into
 * the capture-side pair slot and requeues the V4L2 buffer at once, so the
 * driver never starves however long the publisher takes.
 *
 * Hand-off (thesis §3.8 "double buffer", here a triple buffer): three pair
 * slots rotate between the roles FILL (capture thread writes, no lock held),
 * READY (latest complete pair, not yet taken) and HELD (the publisher reads
 * it, no lock held). A completed pair becomes READY; if the previous READY
 * pair was never taken it is recycled as the next FILL slot and counted as
 * dropped — the publisher always gets the newest pair, never a queue of
 * stale ones. With only two slots the capture thread would have to wait
 * for (or tear) the slot the publisher holds; the third slot is what makes
 * "capture never stalls" and "publisher never sees a half-written pair"
 * true at once. Only slot indices change hands under the mutex; images are
 * copied outside it.
 *
 * Threads: the capture thread owns both camera_t objects between create and
 * stop (do not call camera_* on them meanwhile). stereo_capture_wait/release
 * are for ONE publisher thread; stats may be read from any thread. The
 * capture thread blocks all signals: signal handling is the caller's, who
 * calls stereo_capture_stop. No globals.
 *
 *     stereo_capture_t *sc = stereo_capture_create(left, right, NULL, err, sizeof err);
 *     const stereo_pair_t *p;
 *     while (stereo_capture_wait(sc, 1000, &p) == 0) { publish(p); stereo_capture_release(sc, p); }
 *     stereo_capture_destroy(sc);   // then camera_destroy(left), camera_destroy(right)
 */
#ifndef TARS_CAPTURE_STEREO_CAPTURE_H
#define TARS_CAPTURE_STEREO_CAPTURE_H

#include "camera.h"

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct stereo_capture stereo_capture_t;

typedef struct stereo_config {
    int64_t tolerance_us; /* max |right - left| capture time of a pair; 0 = half the frame period */
    int watchdog_ms;      /* a camera without frames this long is STALLED;
                             0 = 1 s or 3 frame periods of the slower camera, the larger */
} stereo_config_t;

void stereo_config_default(stereo_config_t *cfg);

typedef struct stereo_image {
    const uint8_t *data;
    size_t size; /* bytes at data */
    uint32_t width, height;
    uint32_t stride;    /* bytes per row; 0 for compressed formats */
    uint32_t fourcc;    /* V4L2_PIX_FMT_* */
    int64_t capture_us; /* CLOCK_MONOTONIC µs: V4L2 buffer timestamp */
    int64_t dequeue_us; /* CLOCK_MONOTONIC µs: DQBUF returned */
    uint32_t sequence;  /* V4L2 sequence number */
} stereo_image_t;

typedef struct stereo_pair {
    stereo_image_t left, right;
    int64_t paired_us; /* CLOCK_MONOTONIC µs: pair complete (both images copied) */
    int64_t skew_us;   /* right.capture_us - left.capture_us */
    int64_t pair_id;   /* 1, 2, ... per pair formed (gaps = dropped pairs) */
    int64_t dropped;   /* pairs formed but replaced before being taken, so far */
} stereo_pair_t;

/* Running min/mean/max of one stage, µs. */
typedef struct stereo_timing {
    int64_t last_us, max_us;
    double mean_us;
    int64_t count;
} stereo_timing_t;

typedef struct stereo_stats {
    camera_stats_t left, right;
    int64_t pairs;       /* pairs formed */
    int64_t unpaired[2]; /* frames discarded without a partner: [0] left, [1] right */
    int64_t dropped;     /* pairs replaced before the publisher took them */
    int64_t taken;       /* pairs handed to the publisher */
    int64_t skew_us_last;
    int64_t skew_us_max;              /* largest |skew| seen */
    int64_t tolerance_us;             /* the pairing tolerance in force */
    stereo_timing_t copy;             /* copying one image into the pair slot */
    stereo_timing_t dequeue_to_ready; /* later DQBUF of the pair → pair ready */
    stereo_timing_t capture_to_ready; /* earlier capture timestamp → pair ready */
    int64_t reopens[2];               /* cameras reopened and streaming again after an unplug */
    int64_t watchdog_us;              /* the dequeue watchdog in force */
    bool running;                     /* capture thread alive */
    int error;                        /* -errno of the current fault, 0 = none (see error_msg) */
    char error_msg[256];              /* the current faults, one line naming each camera:
                                         "right camera v4l2:/dev/video1: unplugged (ENODEV); reopening",
                                         "left camera ...: stalled: no frame for 1000 ms",
                                         "... DQBUF: ..."; both cameras' joined by "; ". Cleared when
                                         the fault is over; otherwise the thread's own last error */
} stereo_stats_t;

/* Starts both cameras (which must be READY, i.e. just created) and the
 * capture thread. The cameras stay the caller's: destroy them after
 * stereo_capture_destroy. NULL cfg = defaults. NULL + err on failure. */
stereo_capture_t *stereo_capture_create(camera_t *left, camera_t *right, const stereo_config_t *cfg,
                                        char *err, size_t errlen);

/* Waits up to timeout_ms (< 0: forever, 0: just look) for a pair newer than
 * the last one taken. 0 and *out on success; -ETIMEDOUT; -ESHUTDOWN once
 * capture stopped and no pair is left; -EBUSY if the previous pair was not
 * released. The pair stays valid and untouched until released. */
int stereo_capture_wait(stereo_capture_t *sc, int timeout_ms, const stereo_pair_t **out);
/* Returns the pair to the capture side. -EINVAL if it is not the held pair. */
int stereo_capture_release(stereo_capture_t *sc, const stereo_pair_t *pair);

/* Snapshot of the counters; any thread. */
void stereo_capture_stats(stereo_capture_t *sc, stereo_stats_t *out);

/* Stops the thread (via its eventfd) and both cameras (STREAMOFF); wakes a
 * waiting publisher. Idempotent. The cameras are the caller's again. */
void stereo_capture_stop(stereo_capture_t *sc);
/* Stops if needed and frees. NULL ok. A held pair must be released first. */
void stereo_capture_destroy(stereo_capture_t *sc);

#ifdef __cplusplus
}
#endif
#endif
