/* camera.c — one V4L2 capture device: negotiation, mmap buffers, dequeue.
 *
 * The open sequence follows the kernel's capture.c example and distrusts the
 * driver at every step where real drivers are known to lie; each guard says
 * which behaviour it protects against. All ioctls go through xioctl().
 */
#include "camera.h"
#include "host_check.h"
#include "tars_time.h"

#include <errno.h>
#include <fcntl.h>
#include <linux/videodev2.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <time.h>
#include <unistd.h>

#define MAX_OFFERED 32
#define SPEC_PREFIX "v4l2:"

enum buf_owner { BUF_DRIVER, BUF_USER };

struct cam_buf {
    void *start;
    size_t length;
    enum buf_owner owner;
};

struct camera {
    char name[32];
    char spec[256];
    const char *path; /* inside spec, after "v4l2:" */
    camera_config_t cfg;

    int fd;
    camera_state_t state;

    /* negotiated format (read back and sanitised) */
    uint32_t width, height, stride, fourcc;
    size_t sizeimage;   /* bytes a full raw frame needs */
    size_t frame_bytes; /* largest buffer, bounds any bytesused */
    double fps;

    struct cam_buf *bufs;
    uint32_t n_bufs;

    camera_stats_t stats;
    bool have_seq;
    uint32_t last_seq;
    int64_t stream_start_us;
    int64_t fps_window_start_us;
    int64_t fps_window_frames;
};

/* The one choke point for V4L2 ioctls: 0 or -errno, retrying EINTR only.
 * It never logs; callers add the device name and the operation. */
static int xioctl(int fd, unsigned long req, void *arg)
{
    int r;
    do {
        r = ioctl(fd, req, arg);
    } while (r == -1 && errno == EINTR);
    return r == -1 ? -errno : 0;
}

const char *camera_fourcc_str(uint32_t f, char buf[5])
{
    for (int i = 0; i < 4; i++) {
        char c = (char)((f >> (8 * i)) & 0xff);
        buf[i] = (c >= 32 && c < 127) ? c : '?';
    }
    buf[4] = '\0';
    /* "GREY" is "GREY", but V4L2 pads short codes with spaces ("Y16 "). */
    for (int i = 3; i > 0 && buf[i] == ' '; i--)
        buf[i] = '\0';
    return buf;
}

const char *camera_state_name(camera_state_t s)
{
    switch (s) {
    case CAMERA_CLOSED:
        return "closed";
    case CAMERA_STREAMING:
        return "streaming";
    case CAMERA_STALLED:
        return "stalled";
    case CAMERA_GONE:
        return "gone";
    case CAMERA_READY:
        return "ready";
    }
    return "?";
}

void camera_config_default(camera_config_t *cfg)
{
    memset(cfg, 0, sizeof *cfg);
    cfg->width = 640;
    cfg->height = 480;
    cfg->fourcc[0] = V4L2_PIX_FMT_YUYV;
    cfg->fourcc[1] = V4L2_PIX_FMT_MJPEG;
    cfg->fourcc[2] = V4L2_PIX_FMT_GREY;
    cfg->fourcc[3] = V4L2_PIX_FMT_RGB24;
    cfg->fps = 30;
    cfg->buffers = 4;
}

/* Bytes per pixel of the raw formats we can hand downstream; 0 for
 * compressed ones (the image size is then whatever bytesused says); -1 for
 * formats this module does not know. */
static int fourcc_bpp(uint32_t f)
{
    switch (f) {
    case V4L2_PIX_FMT_GREY:
        return 1;
    case V4L2_PIX_FMT_YUYV:
    case V4L2_PIX_FMT_UYVY:
        return 2;
    case V4L2_PIX_FMT_RGB24:
    case V4L2_PIX_FMT_BGR24:
        return 3;
    case V4L2_PIX_FMT_MJPEG:
    case V4L2_PIX_FMT_JPEG:
        return 0;
    default:
        return -1;
    }
}

/* "left camera v4l2:/dev/video0: OP: reason" into err. */
static void cam_err(const camera_t *cam, char *err, size_t errlen, const char *op, const char *fmt,
                    ...) __attribute__((format(printf, 5, 6)));
static void cam_err(const camera_t *cam, char *err, size_t errlen, const char *op, const char *fmt,
                    ...)
{
    if (!err || errlen == 0)
        return;
    int n = snprintf(err, errlen, "%s camera %s: %s: ", cam->name, cam->spec, op);
    if (n < 0 || (size_t)n >= errlen)
        return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err + n, errlen - (size_t)n, fmt, ap);
    va_end(ap);
}

/* Appends printf output to buf (bounded, always terminated). */
static void appendf(char *buf, size_t len, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
static void appendf(char *buf, size_t len, const char *fmt, ...)
{
    size_t used = strlen(buf);
    if (used + 1 >= len)
        return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf + used, len - used, fmt, ap);
    va_end(ap);
}

/* "YUYV 320x240, 640x480": the frame sizes the driver lists for a format.
 * Drivers without ENUM_FRAMESIZES get the size S_FMT settled on instead. */
static void describe_sizes(int fd, uint32_t fourcc, uint32_t fallback_w, uint32_t fallback_h,
                           char *buf, size_t len)
{
    char fc[5];
    appendf(buf, len, "%s ", camera_fourcc_str(fourcc, fc));
    int listed = 0;
    for (uint32_t i = 0; i < 64; i++) {
        struct v4l2_frmsizeenum fs = {.index = i, .pixel_format = fourcc};
        if (xioctl(fd, VIDIOC_ENUM_FRAMESIZES, &fs) != 0)
            break;
        if (fs.type == V4L2_FRMSIZE_TYPE_DISCRETE) {
            appendf(buf, len, "%s%ux%u", listed ? ", " : "", fs.discrete.width, fs.discrete.height);
            listed++;
        } else {
            appendf(buf, len, "%s%ux%u..%ux%u", listed ? ", " : "", fs.stepwise.min_width,
                    fs.stepwise.min_height, fs.stepwise.max_width, fs.stepwise.max_height);
            listed++;
            break; /* stepwise/continuous: one entry describes everything */
        }
    }
    if (!listed)
        appendf(buf, len, "%ux%u", fallback_w, fallback_h);
}

/* Frees buffers and closes the device; leaves the camera CLOSED. Safe on a
 * half-opened camera (the open sequence's cleanup ladder ends here). */
static void close_device(camera_t *cam)
{
    if (cam->fd >= 0) {
        enum v4l2_buf_type type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        if (cam->state == CAMERA_STREAMING || cam->state == CAMERA_STALLED)
            (void)xioctl(cam->fd, VIDIOC_STREAMOFF, &type);
    }
    for (uint32_t i = 0; cam->bufs && i < cam->n_bufs; i++)
        if (cam->bufs[i].start && cam->bufs[i].start != MAP_FAILED)
            munmap(cam->bufs[i].start, cam->bufs[i].length);
    if (cam->fd >= 0 && cam->n_bufs > 0) {
        /* After munmap: vb2 refuses to free buffers that are still mapped. */
        struct v4l2_requestbuffers rb = {
            .count = 0, .type = V4L2_BUF_TYPE_VIDEO_CAPTURE, .memory = V4L2_MEMORY_MMAP};
        (void)xioctl(cam->fd, VIDIOC_REQBUFS, &rb);
    }
    free(cam->bufs);
    cam->bufs = NULL;
    cam->n_bufs = 0;
    if (cam->fd >= 0)
        close(cam->fd);
    cam->fd = -1;
    cam->state = CAMERA_CLOSED;
}

static int query_caps(camera_t *cam, char *err, size_t errlen)
{
    struct v4l2_capability cap;
    memset(&cap, 0, sizeof cap);
    int r = xioctl(cam->fd, VIDIOC_QUERYCAP, &cap);
    if (r == -ENOTTY || r == -EINVAL) {
        cam_err(cam, err, errlen, "QUERYCAP", "not a V4L2 device");
        return r;
    }
    if (r) {
        cam_err(cam, err, errlen, "QUERYCAP", "%s", strerror(-r));
        return r;
    }
    /* capabilities describes the whole physical device; device_caps (when
     * present) this node, which is what we opened. */
    uint32_t caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
    if (!(caps & V4L2_CAP_VIDEO_CAPTURE)) {
        const char *what = "not a video capture device";
        if (caps & V4L2_CAP_VIDEO_CAPTURE_MPLANE)
            what = "a multi-planar capture device (only single-planar capture is supported)";
        else if (caps & (V4L2_CAP_VIDEO_M2M | V4L2_CAP_VIDEO_M2M_MPLANE))
            what = "a memory-to-memory codec, not a camera";
        else if (caps & (V4L2_CAP_VIDEO_OUTPUT | V4L2_CAP_VIDEO_OUTPUT_MPLANE))
            what = "a video output device, not a camera";
        else if (caps & V4L2_CAP_META_CAPTURE)
            what = "a metadata node (try the camera's other /dev/video node)";
        cam_err(cam, err, errlen, "QUERYCAP", "%.32s (%.32s) is %s", (const char *)cap.card,
                (const char *)cap.driver, what);
        return -ENODEV;
    }
    if (!(caps & V4L2_CAP_STREAMING)) {
        cam_err(cam, err, errlen, "QUERYCAP",
                "%.32s (%.32s) supports only read() I/O, not streaming", (const char *)cap.card,
                (const char *)cap.driver);
        return -ENOTSUP;
    }
    return 0;
}

/* ENUM_FMT, pick the first preferred format offered, S_FMT, and read back. */
static int negotiate_format(camera_t *cam, char *err, size_t errlen)
{
    uint32_t offered[MAX_OFFERED];
    uint32_t n_offered = 0;
    char list[512] = "";
    char fc[5];
    for (uint32_t i = 0; n_offered < MAX_OFFERED; i++) {
        struct v4l2_fmtdesc d = {.index = i, .type = V4L2_BUF_TYPE_VIDEO_CAPTURE};
        int r = xioctl(cam->fd, VIDIOC_ENUM_FMT, &d);
        if (r == -EINVAL)
            break; /* end of the list */
        if (r) {
            cam_err(cam, err, errlen, "ENUM_FMT", "%s", strerror(-r));
            return r;
        }
        offered[n_offered++] = d.pixelformat;
        appendf(list, sizeof list, "%s%s", n_offered > 1 ? ", " : "",
                camera_fourcc_str(d.pixelformat, fc));
    }
    if (n_offered == 0) {
        cam_err(cam, err, errlen, "ENUM_FMT", "the device lists no capture formats");
        return -EINVAL;
    }

    uint32_t want = 0;
    char asked[128] = "";
    for (int p = 0; p < CAMERA_MAX_FOURCC && cam->cfg.fourcc[p]; p++) {
        appendf(asked, sizeof asked, "%s%s", p ? ", " : "",
                camera_fourcc_str(cam->cfg.fourcc[p], fc));
        for (uint32_t i = 0; i < n_offered && !want; i++)
            if (offered[i] == cam->cfg.fourcc[p])
                want = offered[i];
        if (want)
            break;
    }
    if (!want) {
        cam_err(cam, err, errlen, "S_FMT", "none of %s offered; the device offers only %s", asked,
                list);
        return -EINVAL;
    }

    struct v4l2_format f;
    memset(&f, 0, sizeof f);
    f.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    uint32_t ask_w = cam->cfg.width, ask_h = cam->cfg.height;
    if (ask_w == 0 || ask_h == 0) {
        int r = xioctl(cam->fd, VIDIOC_G_FMT, &f);
        if (r) {
            cam_err(cam, err, errlen, "G_FMT", "%s", strerror(-r));
            return r;
        }
        ask_w = f.fmt.pix.width;
        ask_h = f.fmt.pix.height;
    }
    memset(&f, 0, sizeof f);
    f.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    f.fmt.pix.width = ask_w;
    f.fmt.pix.height = ask_h;
    f.fmt.pix.pixelformat = want;
    f.fmt.pix.field = V4L2_FIELD_NONE; /* progressive: stereo matching wants whole frames */
    int r = xioctl(cam->fd, VIDIOC_S_FMT, &f);
    if (r == -EBUSY) {
        /* uvcvideo: another handle holds the streaming privilege */
        cam_err(cam, err, errlen, "S_FMT", "busy: another process is streaming from it");
        return r;
    }
    if (r) {
        cam_err(cam, err, errlen, "S_FMT", "%s %ux%u: %s", camera_fourcc_str(want, fc), ask_w,
                ask_h, strerror(-r));
        return r;
    }

    /* S_FMT adjusts instead of failing: the driver may have substituted its
     * own format; taking it would mislabel every byte downstream. */
    if (f.fmt.pix.pixelformat != want) {
        char got[5];
        cam_err(cam, err, errlen, "S_FMT", "asked %s, the driver set %s",
                camera_fourcc_str(want, fc), camera_fourcc_str(f.fmt.pix.pixelformat, got));
        return -EINVAL;
    }
    /* ... or clamped the size to the nearest it supports. Calibration is per
     * resolution, so a silently different size is an error, not a detail. */
    if (f.fmt.pix.width != ask_w || f.fmt.pix.height != ask_h) {
        char sizes[256] = "";
        describe_sizes(cam->fd, want, f.fmt.pix.width, f.fmt.pix.height, sizes, sizeof sizes);
        cam_err(cam, err, errlen, "S_FMT", "%s %ux%u not offered; the device offers only %s",
                camera_fourcc_str(want, fc), ask_w, ask_h, sizes);
        return -EINVAL;
    }
    if (f.fmt.pix.width == 0 || f.fmt.pix.height == 0 || f.fmt.pix.width > 16384 ||
        f.fmt.pix.height > 16384) {
        cam_err(cam, err, errlen, "S_FMT", "the driver reports an impossible size %ux%u",
                f.fmt.pix.width, f.fmt.pix.height);
        return -EINVAL;
    }

    int bpp = fourcc_bpp(want);
    if (bpp < 0) {
        cam_err(cam, err, errlen, "S_FMT", "format %s is not supported by the capture module",
                camera_fourcc_str(want, fc));
        return -EINVAL;
    }
    cam->fourcc = want;
    cam->width = f.fmt.pix.width;
    cam->height = f.fmt.pix.height;
    if (bpp > 0) {
        uint32_t min_stride = cam->width * (uint32_t)bpp;
        /* Some drivers leave bytesperline 0 or below the packed row size
         * (the kernel example's "buggy driver paranoia"); rows are then
         * packed, and a shorter stride would make us read past each row. */
        cam->stride = f.fmt.pix.bytesperline < min_stride ? min_stride : f.fmt.pix.bytesperline;
        /* A sizeimage smaller than stride*height would let a full frame
         * overrun our copy buffers; trust arithmetic, not the driver. */
        size_t min_size = (size_t)cam->stride * cam->height;
        cam->sizeimage = f.fmt.pix.sizeimage < min_size ? min_size : f.fmt.pix.sizeimage;
    } else {
        /* Compressed: no stride; sizeimage is only the driver's upper bound
         * (may be 0); the real bound is the mmap buffer length. */
        cam->stride = 0;
        cam->sizeimage = f.fmt.pix.sizeimage;
    }
    return 0;
}

/* Frame rate: S_PARM when the driver can set it, then G_PARM to learn what
 * it really does. A driver that cannot set its rate is not an error. */
static int negotiate_rate(camera_t *cam, char *err, size_t errlen)
{
    struct v4l2_streamparm p;
    memset(&p, 0, sizeof p);
    p.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    int r = xioctl(cam->fd, VIDIOC_G_PARM, &p);
    bool settable = r == 0 && (p.parm.capture.capability & V4L2_CAP_TIMEPERFRAME);
    if (cam->cfg.fps && settable) {
        memset(&p, 0, sizeof p);
        p.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        p.parm.capture.timeperframe.numerator = 1;
        p.parm.capture.timeperframe.denominator = cam->cfg.fps;
        r = xioctl(cam->fd, VIDIOC_S_PARM, &p);
        if (r && r != -EINVAL && r != -ENOTTY) {
            cam_err(cam, err, errlen, "S_PARM", "%u fps: %s", cam->cfg.fps, strerror(-r));
            return r;
        }
        memset(&p, 0, sizeof p);
        p.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        r = xioctl(cam->fd, VIDIOC_G_PARM, &p);
    }
    cam->fps = 0;
    /* A zero numerator or denominator means "unknown", not infinity. */
    if (r == 0 && p.parm.capture.timeperframe.numerator && p.parm.capture.timeperframe.denominator)
        cam->fps =
            (double)p.parm.capture.timeperframe.denominator / p.parm.capture.timeperframe.numerator;
    return 0;
}

static int map_buffers(camera_t *cam, char *err, size_t errlen)
{
    struct v4l2_requestbuffers rb = {
        .count = cam->cfg.buffers, .type = V4L2_BUF_TYPE_VIDEO_CAPTURE, .memory = V4L2_MEMORY_MMAP};
    int r = xioctl(cam->fd, VIDIOC_REQBUFS, &rb);
    if (r == -EINVAL) {
        cam_err(cam, err, errlen, "REQBUFS", "the driver does not support mmap streaming");
        return r;
    }
    if (r == -EBUSY) {
        /* vb2: the queue belongs to another file handle */
        cam_err(cam, err, errlen, "REQBUFS", "busy: another process is streaming from it");
        return r;
    }
    if (r) {
        cam_err(cam, err, errlen, "REQBUFS", "%u buffers: %s", cam->cfg.buffers, strerror(-r));
        return r;
    }
    /* The driver may grant fewer buffers than asked (memory, its own limits).
     * One buffer cannot stream: the driver would have nowhere to write while
     * we hold the frame. */
    if (rb.count < 2) {
        cam_err(cam, err, errlen, "REQBUFS",
                "the driver gave %u buffer(s) of %u asked, need at least 2", rb.count,
                cam->cfg.buffers);
        struct v4l2_requestbuffers none = {
            .count = 0, .type = V4L2_BUF_TYPE_VIDEO_CAPTURE, .memory = V4L2_MEMORY_MMAP};
        (void)xioctl(cam->fd, VIDIOC_REQBUFS, &none);
        return -ENOMEM;
    }
    cam->bufs = calloc(rb.count, sizeof *cam->bufs);
    if (!cam->bufs) {
        cam_err(cam, err, errlen, "REQBUFS", "%s", strerror(ENOMEM));
        return -ENOMEM;
    }
    cam->n_bufs = rb.count;
    cam->frame_bytes = 0;
    for (uint32_t i = 0; i < cam->n_bufs; i++) {
        struct v4l2_buffer b = {
            .index = i, .type = V4L2_BUF_TYPE_VIDEO_CAPTURE, .memory = V4L2_MEMORY_MMAP};
        r = xioctl(cam->fd, VIDIOC_QUERYBUF, &b);
        if (r) {
            cam_err(cam, err, errlen, "QUERYBUF", "buffer %u: %s", i, strerror(-r));
            return r;
        }
        /* A buffer shorter than a raw frame would be overrun by the driver's
         * own claim (bytesused) or truncate every image: refuse it now. */
        if (b.length == 0 || (cam->stride && b.length < cam->sizeimage)) {
            cam_err(cam, err, errlen, "QUERYBUF", "buffer %u holds %u bytes, a frame needs %zu", i,
                    b.length, cam->sizeimage);
            return -EINVAL;
        }
        void *p = mmap(NULL, b.length, PROT_READ | PROT_WRITE, MAP_SHARED, cam->fd, b.m.offset);
        if (p == MAP_FAILED) {
            int e = errno;
            cam_err(cam, err, errlen, "mmap", "buffer %u (%u bytes): %s", i, b.length, strerror(e));
            return -e;
        }
        cam->bufs[i].start = p;
        cam->bufs[i].length = b.length;
        cam->bufs[i].owner = BUF_USER;
        if (b.length > cam->frame_bytes)
            cam->frame_bytes = b.length;
    }
    for (uint32_t i = 0; i < cam->n_bufs; i++) {
        struct v4l2_buffer b = {
            .index = i, .type = V4L2_BUF_TYPE_VIDEO_CAPTURE, .memory = V4L2_MEMORY_MMAP};
        r = xioctl(cam->fd, VIDIOC_QBUF, &b);
        if (r) {
            cam_err(cam, err, errlen, "QBUF", "buffer %u: %s", i, strerror(-r));
            return r;
        }
        cam->bufs[i].owner = BUF_DRIVER;
    }
    return 0;
}

/* The canonical open sequence; on failure everything is undone (CLOSED). */
static int open_device(camera_t *cam, char *err, size_t errlen)
{
    int r;
    /* O_NONBLOCK: DQBUF returns EAGAIN instead of sleeping, so one poll loop
     * can serve both cameras and the stop eventfd. */
    cam->fd = open(cam->path, O_RDWR | O_NONBLOCK | O_CLOEXEC);
    if (cam->fd < 0) {
        r = -errno;
        char why[256];
        cam_err(cam, err, errlen, "open", "%s",
                tars_open_error(cam->path, -r, "video", why, sizeof why));
        goto fail;
    }
    if ((r = query_caps(cam, err, errlen)) != 0)
        goto fail;
    if ((r = negotiate_format(cam, err, errlen)) != 0)
        goto fail;
    if ((r = negotiate_rate(cam, err, errlen)) != 0)
        goto fail;
    if ((r = map_buffers(cam, err, errlen)) != 0)
        goto fail;
    cam->state = CAMERA_READY;
    cam->have_seq = false;
    return 0;
fail:
    close_device(cam);
    return r;
}

camera_t *camera_create(const char *name, const char *spec, const camera_config_t *cfg, char *err,
                        size_t errlen)
{
    if (err && errlen)
        err[0] = '\0';
    camera_t *cam = calloc(1, sizeof *cam);
    if (!cam) {
        if (err)
            snprintf(err, errlen, "%s camera %s: %s", name ? name : "?", spec ? spec : "?",
                     strerror(ENOMEM));
        return NULL;
    }
    cam->fd = -1;
    cam->state = CAMERA_CLOSED;
    snprintf(cam->name, sizeof cam->name, "%s", name ? name : "camera");
    snprintf(cam->spec, sizeof cam->spec, "%s", spec ? spec : "");
    if (cfg)
        cam->cfg = *cfg;
    else
        camera_config_default(&cam->cfg);

    if (strncmp(cam->spec, SPEC_PREFIX, strlen(SPEC_PREFIX)) != 0 ||
        !cam->spec[strlen(SPEC_PREFIX)]) {
        cam_err(cam, err, errlen, "spec", "expected v4l2:/dev/videoN");
        goto fail;
    }
    cam->path = cam->spec + strlen(SPEC_PREFIX);
    if (!cam->cfg.fourcc[0]) {
        cam_err(cam, err, errlen, "config", "no pixel format in the preference list");
        goto fail;
    }
    if (cam->cfg.buffers < 2 || cam->cfg.buffers > 32) {
        cam_err(cam, err, errlen, "config", "buffers %u out of range 2..32", cam->cfg.buffers);
        goto fail;
    }
    if (open_device(cam, err, errlen) != 0)
        goto fail;
    return cam;
fail:
    free(cam);
    return NULL;
}

void camera_destroy(camera_t *cam)
{
    if (!cam)
        return;
    close_device(cam);
    free(cam);
}

int camera_reopen(camera_t *cam, char *err, size_t errlen)
{
    close_device(cam);
    int r = open_device(cam, err, errlen);
    /* Still unplugged (the node is missing, or the driver is still tearing
     * down): stay GONE, so the status says "unplugged", not "closed". */
    if (r == -ENOENT || r == -ENODEV)
        cam->state = CAMERA_GONE;
    return r;
}

int camera_start(camera_t *cam)
{
    if (cam->state == CAMERA_STREAMING || cam->state == CAMERA_STALLED)
        return 0;
    if (cam->state != CAMERA_READY)
        return -EBADFD;
    enum v4l2_buf_type type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    int r = xioctl(cam->fd, VIDIOC_STREAMON, &type);
    if (r == -ENODEV)
        cam->state = CAMERA_GONE;
    if (r)
        return r;
    cam->state = CAMERA_STREAMING;
    cam->stream_start_us = tars_mono_us();
    cam->fps_window_start_us = 0;
    cam->fps_window_frames = 0;
    cam->have_seq = false; /* sequence numbers restart at STREAMON */
    return 0;
}

int camera_stop(camera_t *cam)
{
    if (cam->state != CAMERA_STREAMING && cam->state != CAMERA_STALLED)
        return cam->state == CAMERA_READY ? 0 : -EBADFD;
    enum v4l2_buf_type type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    int r = xioctl(cam->fd, VIDIOC_STREAMOFF, &type);
    if (r) {
        if (r == -ENODEV)
            cam->state = CAMERA_GONE;
        return r;
    }
    cam->state = CAMERA_READY;
    /* STREAMOFF takes back every queued buffer; queue the driver's ones again
     * so camera_start works. Frames the caller still holds come back through
     * camera_requeue. */
    for (uint32_t i = 0; i < cam->n_bufs; i++) {
        if (cam->bufs[i].owner != BUF_DRIVER)
            continue;
        struct v4l2_buffer b = {
            .index = i, .type = V4L2_BUF_TYPE_VIDEO_CAPTURE, .memory = V4L2_MEMORY_MMAP};
        r = xioctl(cam->fd, VIDIOC_QBUF, &b);
        if (r) {
            cam->bufs[i].owner = BUF_USER; /* lost to us; close_device still unmaps it */
            return r;
        }
    }
    return 0;
}

/* Counts frames the driver skipped, from every buffer it returned (error
 * buffers carry sequence numbers too, so they are not counted as gaps). */
static void track_sequence(camera_t *cam, uint32_t seq)
{
    /* A sequence that goes backwards means the driver restarted its count
     * (some do on resume); resynchronise instead of counting 4 billion gaps. */
    if (cam->have_seq && seq > cam->last_seq + 1u)
        cam->stats.sequence_gaps += seq - cam->last_seq - 1u;
    cam->last_seq = seq;
    cam->have_seq = true;
}

static void track_fps(camera_t *cam, int64_t capture_us)
{
    if (cam->fps_window_start_us == 0) {
        cam->fps_window_start_us = capture_us;
        cam->fps_window_frames = 0;
        return;
    }
    cam->fps_window_frames++;
    int64_t span = capture_us - cam->fps_window_start_us;
    if (span >= 1000000) {
        cam->stats.fps = (double)cam->fps_window_frames * 1e6 / (double)span;
        cam->fps_window_start_us = capture_us;
        cam->fps_window_frames = 0;
    }
}

static int qbuf_index(camera_t *cam, uint32_t i)
{
    struct v4l2_buffer b = {
        .index = i, .type = V4L2_BUF_TYPE_VIDEO_CAPTURE, .memory = V4L2_MEMORY_MMAP};
    int r = xioctl(cam->fd, VIDIOC_QBUF, &b);
    if (r == 0)
        cam->bufs[i].owner = BUF_DRIVER;
    else if (r == -ENODEV)
        cam->state = CAMERA_GONE;
    return r;
}

int camera_dequeue(camera_t *cam, camera_frame_t *out)
{
    if (cam->fd < 0 || cam->state == CAMERA_GONE)
        return -ENODEV;
    for (;;) {
        struct v4l2_buffer b = {.type = V4L2_BUF_TYPE_VIDEO_CAPTURE, .memory = V4L2_MEMORY_MMAP};
        int r = xioctl(cam->fd, VIDIOC_DQBUF, &b);
        if (r == -ENODEV)
            cam->state = CAMERA_GONE;
        if (r)
            return r; /* -EAGAIN: nothing ready (non-blocking) */
        int64_t now = tars_mono_us();
        /* An index we never mapped is a driver bug; we cannot requeue what
         * we do not own, so it is skipped (and counted) rather than used. */
        if (b.index >= cam->n_bufs || cam->bufs[b.index].owner != BUF_DRIVER) {
            cam->stats.error_frames++;
            continue;
        }
        cam->bufs[b.index].owner = BUF_USER;
        track_sequence(cam, b.sequence);

        size_t used = b.bytesused;
        /* bytesused beyond the buffer would have us read foreign memory. */
        if (used > cam->bufs[b.index].length)
            used = cam->bufs[b.index].length;
        /* Old drivers leave bytesused 0 for raw formats: the frame is full. */
        if (used == 0 && cam->stride)
            used = cam->sizeimage;
        /* The driver flags frames it knows are corrupt; a raw frame shorter
         * than its rows is truncated (USB bandwidth). Neither is handed out. */
        bool short_raw = cam->stride && used < (size_t)cam->stride * cam->height;
        if ((b.flags & V4L2_BUF_FLAG_ERROR) || short_raw || used == 0) {
            cam->stats.error_frames++;
            r = qbuf_index(cam, b.index);
            if (r)
                return r;
            continue;
        }

        int64_t ts = (int64_t)b.timestamp.tv_sec * 1000000 + b.timestamp.tv_usec;
        /* Pairing compares timestamps of two cameras on this host's
         * CLOCK_MONOTONIC. A driver stamping with another clock (old ones used
         * gettimeofday; "COPY" means the stamp came from elsewhere) or with a
         * stamp in the future cannot be compared: we then use the dequeue
         * time, which is late by the driver's latency but on the right clock,
         * and count the fallback so the status shows it. */
        bool mono = (b.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) == V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC;
        if (!mono || ts <= 0 || ts > now) {
            ts = now;
            cam->stats.clock_fallbacks++;
        }

        out->data = cam->bufs[b.index].start;
        out->bytesused = used;
        out->width = cam->width;
        out->height = cam->height;
        out->stride = cam->stride;
        out->fourcc = cam->fourcc;
        out->capture_us = ts;
        out->dequeue_us = now;
        out->sequence = b.sequence;
        out->index = b.index;

        cam->stats.frames++;
        cam->stats.last_frame_us = now;
        track_fps(cam, ts);
        if (cam->state == CAMERA_STALLED)
            cam->state = CAMERA_STREAMING;
        return 0;
    }
}

int camera_requeue(camera_t *cam, const camera_frame_t *frame)
{
    if (cam->fd < 0 || cam->state == CAMERA_GONE)
        return -ENODEV;
    if (!frame || frame->index >= cam->n_bufs || cam->bufs[frame->index].owner != BUF_USER ||
        frame->data != cam->bufs[frame->index].start)
        return -EINVAL;
    return qbuf_index(cam, frame->index);
}

camera_state_t camera_watchdog(camera_t *cam, int64_t now_us, int64_t timeout_us)
{
    if (cam->state == CAMERA_STREAMING) {
        int64_t last = cam->stats.last_frame_us > cam->stream_start_us ? cam->stats.last_frame_us
                                                                       : cam->stream_start_us;
        if (now_us - last > timeout_us)
            cam->state = CAMERA_STALLED;
    }
    return cam->state;
}

int camera_fd(const camera_t *cam)
{
    return cam->fd;
}
camera_state_t camera_state(const camera_t *cam)
{
    return cam->state;
}
const char *camera_name(const camera_t *cam)
{
    return cam->name;
}
const char *camera_spec(const camera_t *cam)
{
    return cam->spec;
}

void camera_get_stats(const camera_t *cam, camera_stats_t *out)
{
    *out = cam->stats;
    out->state = cam->state;
}

void camera_get_format(const camera_t *cam, camera_format_t *out)
{
    out->width = cam->width;
    out->height = cam->height;
    out->stride = cam->stride;
    out->fourcc = cam->fourcc;
    out->frame_bytes = cam->frame_bytes;
    out->fps = cam->fps;
    out->buffers = cam->n_bufs;
}
