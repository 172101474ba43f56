/* camera.h — one V4L2 capture device (memory-mapped streaming I/O).
 *
 * A camera_t is an opaque handle on one video node, opened and configured in
 * the canonical V4L2 order (open → QUERYCAP → ENUM_FMT → S_FMT → read back →
 * S_PARM/G_PARM → REQBUFS → QUERYBUF+mmap → QBUF). A stereo rig is two
 * camera_t objects; there is no device state outside the handle.
 *
 * Errors follow docs/conventions.md: int functions return 0 or -errno and
 * never print; camera_create writes a one-line reason naming the camera and
 * the operation into err ("left camera v4l2:/dev/video7: open: No such file
 * or directory").
 *
 * Thread-safety: a camera_t is NOT thread-safe. One thread owns it at a time
 * (the stereo capture thread once it is handed to stereo_capture_create).
 * Other threads read its statistics through the owner (stereo_capture_stats).
 *
 *     camera_config_t cfg = CAMERA_CONFIG_DEFAULT;
 *     camera_t *cam = camera_create("left", "v4l2:/dev/video0", &cfg, err, sizeof err);
 *     camera_start(cam);
 *     poll camera_fd(cam) for POLLIN, then
 *     while (camera_dequeue(cam, &f) == 0) { use f.data; camera_requeue(cam, &f); }
 *     camera_destroy(cam);
 */
#ifndef TARS_CAPTURE_CAMERA_H
#define TARS_CAPTURE_CAMERA_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct camera camera_t;

#define CAMERA_MAX_FOURCC 8

typedef struct camera_config {
    uint32_t width;                     /* pixels; 0 = keep the driver's current size */
    uint32_t height;                    /* pixels; 0 = keep the driver's current size */
    uint32_t fourcc[CAMERA_MAX_FOURCC]; /* V4L2_PIX_FMT_* in order of preference, 0-terminated */
    uint32_t fps;     /* frames per second asked with S_PARM; 0 = driver default */
    uint32_t buffers; /* mmap buffers asked with REQBUFS (driver may give fewer, >= 2) */
} camera_config_t;

/* 640x480 at 30 fps, YUYV preferred, then MJPEG, GREY, RGB24; 4 buffers. */
void camera_config_default(camera_config_t *cfg);

/* Values match tars.camera_status_t.STATE_* so they can be published as is;
 * CAMERA_READY (configured, buffers queued, not streaming) is local. */
typedef enum camera_state {
    CAMERA_CLOSED = 0,    /* no device open (after an ENODEV teardown, before reopen) */
    CAMERA_STREAMING = 1, /* STREAMON done, frames flowing */
    CAMERA_STALLED = 2,   /* streaming but no frame within the dequeue watchdog */
    CAMERA_GONE = 3,      /* device reported ENODEV (unplugged); camera_reopen() to retry */
    CAMERA_READY = 4,     /* configured and buffers queued, not streaming */
} camera_state_t;

const char *camera_state_name(camera_state_t s);

/* One dequeued frame. data points into the driver's mmap buffer and stays
 * valid until camera_requeue(); the buffer is the driver's again after that. */
typedef struct camera_frame {
    const uint8_t *data;
    size_t bytesused;   /* valid bytes at data */
    uint32_t width;     /* pixels */
    uint32_t height;    /* pixels */
    uint32_t stride;    /* bytes per row; 0 for compressed formats */
    uint32_t fourcc;    /* V4L2_PIX_FMT_* */
    int64_t capture_us; /* CLOCK_MONOTONIC µs: the buffer timestamp (see camera.c) */
    int64_t dequeue_us; /* CLOCK_MONOTONIC µs: VIDIOC_DQBUF returned */
    uint32_t sequence;  /* driver's frame counter */
    uint32_t index;     /* V4L2 buffer index, for camera_requeue */
} camera_frame_t;

typedef struct camera_stats {
    int64_t frames;        /* good frames handed out by camera_dequeue */
    int64_t error_frames;  /* buffers flagged V4L2_BUF_FLAG_ERROR or short: requeued, skipped */
    int64_t sequence_gaps; /* frames the driver skipped (sum of sequence jumps) */
    int64_t
        clock_fallbacks;   /* frames whose buffer timestamp was not monotonic (dequeue time used) */
    double fps;            /* measured over the last ~1 s of capture timestamps */
    int64_t last_frame_us; /* CLOCK_MONOTONIC µs of the last good dequeue, 0 = none yet */
    camera_state_t state;
} camera_stats_t;

/* Opens and configures the device named by spec ("v4l2:/dev/video0") and
 * queues all buffers; does not start streaming. name ("left") only labels
 * errors. Returns NULL with a one-line reason in err on failure. */
camera_t *camera_create(const char *name, const char *spec, const camera_config_t *cfg, char *err,
                        size_t errlen);
/* Stops streaming, unmaps, frees the buffers (REQBUFS 0), closes. NULL ok. */
void camera_destroy(camera_t *cam);

int camera_start(camera_t *cam); /* STREAMON: READY → STREAMING */
int camera_stop(camera_t *cam);  /* STREAMOFF and requeue all: → READY */

/* Closes the device and opens it again with the same configuration, ending in
 * READY. For unplug recovery (state GONE); the caller paces retries. On
 * failure err says why and the camera is GONE when the device is still
 * absent (-ENOENT, -ENODEV), CLOSED otherwise (e.g. -EBUSY). */
int camera_reopen(camera_t *cam, char *err, size_t errlen);

/* Non-blocking. 0 and a frame; -EAGAIN if none is ready; -ENODEV if the
 * device went away (state becomes GONE); other -errno from VIDIOC_DQBUF.
 * Error-flagged buffers are requeued, counted and skipped. */
int camera_dequeue(camera_t *cam, camera_frame_t *out);
/* Gives the frame's buffer back to the driver. -EINVAL for a frame this
 * camera did not hand out (or already requeued). */
int camera_requeue(camera_t *cam, const camera_frame_t *frame);

/* Dequeue watchdog: a STREAMING camera with no frame for timeout_us becomes
 * STALLED (and STREAMING again with its next frame). Returns the state. */
camera_state_t camera_watchdog(camera_t *cam, int64_t now_us, int64_t timeout_us);

int camera_fd(const camera_t *cam); /* -1 when CLOSED/GONE */
camera_state_t camera_state(const camera_t *cam);
const char *camera_name(const camera_t *cam); /* "left" */
const char *camera_spec(const camera_t *cam); /* "v4l2:/dev/video0" */
void camera_get_stats(const camera_t *cam, camera_stats_t *out);

/* The negotiated format, as read back from the driver. */
typedef struct camera_format {
    uint32_t width, height, stride, fourcc;
    size_t frame_bytes; /* largest image the camera can hand out (buffer size) */
    double fps;         /* from G_PARM; 0 if the driver does not say */
    uint32_t buffers;   /* buffers the driver actually gave */
} camera_format_t;
void camera_get_format(const camera_t *cam, camera_format_t *out);

/* "YUYV" for V4L2_PIX_FMT_YUYV; buf must hold 5 bytes. */
const char *camera_fourcc_str(uint32_t fourcc, char buf[5]);

#ifdef __cplusplus
}
#endif
#endif
