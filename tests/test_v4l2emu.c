/* Conformance suite for libtars_v4l2emu: the emulated cameras must answer the
 * V4L2 API as a real UVC camera does, through plain open/ioctl/mmap/poll.
 *
 * main() re-executes this binary with LD_PRELOAD set to the emulator built
 * next to it and TARS_V4L2EMU set to the cameras below, so the tests need no
 * setup. Child processes (the second-process EBUSY test, the stderr test)
 * are this binary again in a --probe mode. */
#include <check.h>
#include <dlfcn.h>
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/epoll.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <sys/select.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>
#include <linux/videodev2.h>
#include <turbojpeg.h>

#include "emu_config.h"
#include "tars_time.h"
#include "pattern_code.h"
#include "test_v4l2emu.h"

extern char **environ;

#define CAM0 "/dev/video0"
#define CAM1 "/dev/video1"
#define CAM2 "/dev/video2"
#define CAM_BAD "/dev/video3"
#define CAM_NONE "/dev/video9"
#define TEST_CONFIG                                                                                \
    CAM0 "?width=640&height=480&fps=30&name=left&formats=YUYV,RGB24,GREY,MJPG&hue=0;" CAM1         \
         "?fps=30&name=right&phase_us=4000&hue=200;" CAM2                                          \
         "?width=352&height=288&fps=25&formats=GREY&name=cif;" CAM_BAD "?fps=fast;"           \
         TEST_FAULT_CONFIG

/* ---- helpers (shared with test_v4l2emu_faults.c through test_v4l2emu.h) ---- */

int xioctl(int fd, unsigned long req, void *arg)
{
    int r;
    do
        r = ioctl(fd, req, arg);
    while (r < 0 && errno == EINTR);
    return r;
}

void cam_open(struct cam *c, const char *path, int flags)
{
    memset(c, 0, sizeof *c);
    c->fd = open(path, O_RDWR | flags);
    ck_assert_msg(c->fd >= 0, "open %s: %s", path, strerror(errno));
    struct v4l2_format f = {.type = V4L2_BUF_TYPE_VIDEO_CAPTURE};
    ck_ioctl_ok(c->fd, VIDIOC_G_FMT, &f);
    c->pix = f.fmt.pix;
}

void cam_format(struct cam *c, uint32_t fourcc, uint32_t w, uint32_t h)
{
    struct v4l2_format f = {.type = V4L2_BUF_TYPE_VIDEO_CAPTURE};
    f.fmt.pix.pixelformat = fourcc;
    f.fmt.pix.width = w;
    f.fmt.pix.height = h;
    ck_ioctl_ok(c->fd, VIDIOC_S_FMT, &f);
    c->pix = f.fmt.pix;
}

/* REQBUFS + QUERYBUF + mmap; queue them all when queue is set. */
void cam_buffers(struct cam *c, uint32_t n, int queue)
{
    struct v4l2_requestbuffers r = {
        .count = n, .type = V4L2_BUF_TYPE_VIDEO_CAPTURE, .memory = V4L2_MEMORY_MMAP};
    ck_ioctl_ok(c->fd, VIDIOC_REQBUFS, &r);
    c->nbuf = r.count;
    for (uint32_t i = 0; i < c->nbuf; i++) {
        struct v4l2_buffer b = {
            .index = i, .type = V4L2_BUF_TYPE_VIDEO_CAPTURE, .memory = V4L2_MEMORY_MMAP};
        ck_ioctl_ok(c->fd, VIDIOC_QUERYBUF, &b);
        c->len[i] = b.length;
        c->map[i] = mmap(NULL, b.length, PROT_READ | PROT_WRITE, MAP_SHARED, c->fd, b.m.offset);
        ck_assert_msg(c->map[i] != MAP_FAILED, "mmap: %s", strerror(errno));
        if (queue)
            ck_ioctl_ok(c->fd, VIDIOC_QBUF, &b);
    }
}

void cam_streamon(struct cam *c)
{
    int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    ck_ioctl_ok(c->fd, VIDIOC_STREAMON, &type);
}

void cam_start(struct cam *c, const char *path, uint32_t fourcc, uint32_t w, uint32_t h,
                      uint32_t nbuf, int flags)
{
    cam_open(c, path, flags);
    cam_format(c, fourcc, w, h);
    cam_buffers(c, nbuf, 1);
    cam_streamon(c);
}

void cam_close(struct cam *c)
{
    int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    ck_ioctl_ok(c->fd, VIDIOC_STREAMOFF, &type);
    for (uint32_t i = 0; i < c->nbuf; i++)
        munmap(c->map[i], c->len[i]);
    struct v4l2_requestbuffers r = {
        .count = 0, .type = V4L2_BUF_TYPE_VIDEO_CAPTURE, .memory = V4L2_MEMORY_MMAP};
    ck_ioctl_ok(c->fd, VIDIOC_REQBUFS, &r);
    ck_assert_int_eq(close(c->fd), 0);
}

enum wait_how { WAIT_POLL, WAIT_SELECT, WAIT_EPOLL, WAIT_BLOCK };

/* 1 when fd is readable within ms, 0 on timeout. */
static int wait_readable(int fd, enum wait_how how, int ms)
{
    if (how == WAIT_POLL) {
        struct pollfd p = {.fd = fd, .events = POLLIN};
        int r = poll(&p, 1, ms);
        ck_assert_int_ge(r, 0);
        return r == 1 && (p.revents & POLLIN);
    }
    if (how == WAIT_SELECT) {
        fd_set rd;
        FD_ZERO(&rd);
        FD_SET(fd, &rd);
        struct timeval tv = {ms / 1000, (ms % 1000) * 1000};
        int r = select(fd + 1, &rd, NULL, NULL, &tv);
        ck_assert_int_ge(r, 0);
        return r == 1 && FD_ISSET(fd, &rd);
    }
    if (how == WAIT_EPOLL) {
        int ep = epoll_create1(EPOLL_CLOEXEC);
        struct epoll_event ev = {.events = EPOLLIN, .data.fd = fd}, out;
        ck_assert_int_eq(epoll_ctl(ep, EPOLL_CTL_ADD, fd, &ev), 0);
        int r = epoll_wait(ep, &out, 1, ms);
        close(ep);
        ck_assert_int_ge(r, 0);
        return r == 1 && out.data.fd == fd;
    }
    return 1; /* WAIT_BLOCK: DQBUF itself blocks */
}

/* The frame code of buffer b, decoded from its pixels. */
int decode_code(const struct cam *c, const struct v4l2_buffer *b, struct tars_pcode *code)
{
    const uint8_t *p = c->map[b->index];
    if (c->pix.pixelformat != V4L2_PIX_FMT_MJPEG)
        return tars_pcode_decode(p, b->bytesused, c->pix.pixelformat, c->pix.width, c->pix.height,
                                 c->pix.bytesperline, code);
    tjhandle tj = tjInitDecompress();
    size_t n = (size_t)c->pix.width * c->pix.height;
    uint8_t *grey = malloc(n);
    int rc = tjDecompress2(tj, p, b->bytesused, grey, (int)c->pix.width, 0, (int)c->pix.height,
                           TJPF_GRAY, 0);
    ck_assert_msg(rc == 0, "JPEG decode: %s", tjGetErrorStr2(tj));
    rc = tars_pcode_decode(grey, n, V4L2_PIX_FMT_GREY, c->pix.width, c->pix.height, 0, code);
    free(grey);
    tjDestroy(tj);
    return rc;
}

int64_t tv_us(struct timeval tv)
{
    return (int64_t)tv.tv_sec * 1000000 + tv.tv_usec;
}

/* What every dequeued frame must satisfy. */
static void check_frame(const struct cam *c, const struct v4l2_buffer *b)
{
    ck_assert_uint_eq(b->type, V4L2_BUF_TYPE_VIDEO_CAPTURE);
    ck_assert_uint_eq(b->memory, V4L2_MEMORY_MMAP);
    ck_assert_uint_eq(b->field, V4L2_FIELD_NONE);
    ck_assert_uint_eq(b->flags & V4L2_BUF_FLAG_TIMESTAMP_MASK, V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC);
    ck_assert_uint_eq(b->flags & V4L2_BUF_FLAG_TSTAMP_SRC_MASK, V4L2_BUF_FLAG_TSTAMP_SRC_EOF);
    ck_assert_uint_eq(b->flags & (V4L2_BUF_FLAG_QUEUED | V4L2_BUF_FLAG_DONE | V4L2_BUF_FLAG_ERROR),
                      0);
    ck_assert_uint_gt(b->bytesused, 0);
    ck_assert_uint_le(b->bytesused, b->length);
    if (c->pix.pixelformat != V4L2_PIX_FMT_MJPEG)
        ck_assert_uint_eq(b->bytesused, c->pix.sizeimage);
    int64_t ts = tv_us(b->timestamp);
    ck_assert_int_le(ts, tars_mono_us()); /* captured before we hold it */
    struct tars_pcode code;
    ck_assert_int_eq(decode_code(c, b, &code), 0);
    ck_assert_uint_eq(code.sequence, b->sequence);
    ck_assert_int_eq(code.timestamp_us, ts);
}

/* Dequeues one frame (waiting by how), checks it and queues it back. */
static void next_frame(struct cam *c, enum wait_how how, struct v4l2_buffer *out)
{
    struct v4l2_buffer b = {.type = V4L2_BUF_TYPE_VIDEO_CAPTURE, .memory = V4L2_MEMORY_MMAP};
    ck_assert_msg(wait_readable(c->fd, how, 2000), "no frame within 2 s");
    ck_ioctl_ok(c->fd, VIDIOC_DQBUF, &b);
    check_frame(c, &b);
    *out = b;
    ck_ioctl_ok(c->fd, VIDIOC_QBUF, &b);
}

static int cmp_i64(const void *a, const void *b)
{
    int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
    return (x > y) - (x < y);
}

/* Streams n frames and checks sequence, timestamps and spacing at fps. */
static void stream_and_check(enum wait_how how, int n, double fps)
{
    struct cam c;
    int64_t gaps[64];
    struct v4l2_buffer b, prev = {0};
    cam_start(&c, CAM0, V4L2_PIX_FMT_YUYV, 640, 480, 4, how == WAIT_BLOCK ? 0 : O_NONBLOCK);
    for (int i = 0; i < n; i++) {
        next_frame(&c, how, &b);
        if (i > 0) {
            /* requeued promptly: no frame may be lost */
            ck_assert_uint_eq(b.sequence, prev.sequence + 1);
            ck_assert_int_gt(tv_us(b.timestamp), tv_us(prev.timestamp));
            gaps[i - 1] = tv_us(b.timestamp) - tv_us(prev.timestamp);
        }
        prev = b;
    }
    qsort(gaps, (size_t)n - 1, sizeof gaps[0], cmp_i64);
    double median = (double)gaps[(n - 1) / 2], want = 1e6 / fps;
    ck_assert_msg(median > 0.7 * want && median < 1.3 * want, "median spacing %.0f us, want %.0f",
                  median, want);
    cam_close(&c);
}

/* Runs this binary in a probe mode; returns its exit status. */
int run_probe(const char *mode, const char *path, char **env, int *errfd)
{
    char *argv[] = {"test_v4l2emu", (char *)mode, (char *)path, NULL};
    posix_spawn_file_actions_t fa;
    int p[2] = {-1, -1};
    pid_t pid;
    posix_spawn_file_actions_init(&fa);
    if (errfd) {
        ck_assert_int_eq(pipe(p), 0);
        posix_spawn_file_actions_adddup2(&fa, p[1], 2);
        posix_spawn_file_actions_addclose(&fa, p[0]);
    }
    ck_assert_int_eq(posix_spawn(&pid, "/proc/self/exe", &fa, NULL, argv, env ? env : environ), 0);
    posix_spawn_file_actions_destroy(&fa);
    if (errfd) {
        close(p[1]);
        *errfd = p[0];
    }
    int st;
    ck_assert_int_eq(waitpid(pid, &st, 0), pid);
    ck_assert(WIFEXITED(st));
    return WEXITSTATUS(st);
}

/* ---- device identity -------------------------------------------------------- */

START_TEST(test_querycap)
{
    struct cam c;
    struct v4l2_capability cap;
    cam_open(&c, CAM0, 0);
    ck_ioctl_ok(c.fd, VIDIOC_QUERYCAP, &cap);
    ck_assert_str_eq((char *)cap.driver, "tars-v4l2emu");
    ck_assert_str_eq((char *)cap.card, "left");
    ck_assert_str_eq((char *)cap.bus_info, "platform:tars-emu-0");
    ck_assert_uint_eq(cap.capabilities,
                      V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING | V4L2_CAP_DEVICE_CAPS);
    ck_assert_uint_eq(cap.device_caps, V4L2_CAP_VIDEO_CAPTURE | V4L2_CAP_STREAMING);
    ck_assert_uint_ne(cap.version, 0);
    close(c.fd);

    cam_open(&c, CAM1, 0);
    ck_ioctl_ok(c.fd, VIDIOC_QUERYCAP, &cap);
    ck_assert_str_eq((char *)cap.card, "right");
    ck_assert_str_eq((char *)cap.bus_info, "platform:tars-emu-1");
    close(c.fd);
}
END_TEST

START_TEST(test_open_errors)
{
    errno = 0;
    ck_assert_int_eq(open(CAM_NONE, O_RDWR), -1);
    ck_assert_int_eq(errno, ENOENT); /* not configured: the real /dev has none */
    errno = 0;
    ck_assert_int_eq(open(CAM_BAD, O_RDWR), -1);
    ck_assert_int_eq(errno, ENODEV); /* configured, but its spec is malformed */
    errno = 0;
    ck_assert_int_eq(openat(AT_FDCWD, CAM_NONE, O_RDWR), -1);
    ck_assert_int_eq(errno, ENOENT);
    int fd = openat(AT_FDCWD, CAM0, O_RDWR | O_CLOEXEC);
    ck_assert_int_ge(fd, 0);
    ck_assert_int_eq(fcntl(fd, F_GETFD) & FD_CLOEXEC, FD_CLOEXEC);
    ck_assert_int_eq(close(fd), 0);
}
END_TEST

START_TEST(test_passthrough)
{
    /* Other files and fds are untouched: the kernel answers. */
    struct v4l2_capability cap;
    int fd = open("/dev/null", O_RDWR);
    ck_assert_int_ge(fd, 0);
    ck_ioctl_err(fd, VIDIOC_QUERYCAP, &cap, ENOTTY);
    ck_assert_int_eq(write(fd, "x", 1), 1);
    ck_assert_int_eq(close(fd), 0);
    void *p = mmap(NULL, 4096, PROT_READ, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    ck_assert_ptr_ne(p, MAP_FAILED);
    munmap(p, 4096);
    errno = 0;
    ck_assert_int_eq(close(fd), -1);
    ck_assert_int_eq(errno, EBADF);
}
END_TEST

START_TEST(test_inputs_and_unknown)
{
    struct cam c;
    int in = 7;
    struct v4l2_input ei = {.index = 0};
    cam_open(&c, CAM0, 0);
    ck_ioctl_ok(c.fd, VIDIOC_G_INPUT, &in);
    ck_assert_int_eq(in, 0);
    ck_ioctl_ok(c.fd, VIDIOC_S_INPUT, &in);
    in = 1;
    ck_ioctl_err(c.fd, VIDIOC_S_INPUT, &in, EINVAL);
    ck_ioctl_ok(c.fd, VIDIOC_ENUMINPUT, &ei);
    ck_assert_uint_eq(ei.type, V4L2_INPUT_TYPE_CAMERA);
    ck_assert_str_eq((char *)ei.name, "Camera 1");
    ei.index = 1;
    ck_ioctl_err(c.fd, VIDIOC_ENUMINPUT, &ei, EINVAL);
    struct v4l2_queryctrl qc = {.id = V4L2_CID_BRIGHTNESS};
    ck_ioctl_err(c.fd, VIDIOC_QUERYCTRL, &qc, ENOTTY);
    ck_ioctl_err(c.fd, VIDIOC_LOG_STATUS, NULL, ENOTTY);
    close(c.fd);
}
END_TEST

/* ---- formats, sizes, rates ---------------------------------------------- */

START_TEST(test_enum_fmt)
{
    static const uint32_t want0[] = {V4L2_PIX_FMT_YUYV, V4L2_PIX_FMT_RGB24, V4L2_PIX_FMT_GREY,
                                     V4L2_PIX_FMT_MJPEG};
    struct cam c;
    struct v4l2_fmtdesc d;
    cam_open(&c, CAM0, 0);
    for (uint32_t i = 0; i < 4; i++) {
        memset(&d, 0, sizeof d);
        d.index = i;
        d.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        ck_ioctl_ok(c.fd, VIDIOC_ENUM_FMT, &d);
        ck_assert_uint_eq(d.pixelformat, want0[i]);
        ck_assert_uint_eq(d.index, i);
        ck_assert_int_gt(strlen((char *)d.description), 0);
        ck_assert_uint_eq(d.flags & V4L2_FMT_FLAG_COMPRESSED,
                          want0[i] == V4L2_PIX_FMT_MJPEG ? V4L2_FMT_FLAG_COMPRESSED : 0);
    }
    d.index = 4;
    ck_ioctl_err(c.fd, VIDIOC_ENUM_FMT, &d, EINVAL);
    d.index = 0;
    d.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
    ck_ioctl_err(c.fd, VIDIOC_ENUM_FMT, &d, EINVAL);
    close(c.fd);

    cam_open(&c, CAM2, 0); /* configured with formats=GREY only */
    memset(&d, 0, sizeof d);
    d.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    ck_ioctl_ok(c.fd, VIDIOC_ENUM_FMT, &d);
    ck_assert_uint_eq(d.pixelformat, V4L2_PIX_FMT_GREY);
    d.index = 1;
    ck_ioctl_err(c.fd, VIDIOC_ENUM_FMT, &d, EINVAL);
    close(c.fd);
}
END_TEST

START_TEST(test_enum_sizes_and_intervals)
{
    static const uint32_t ws[] = {320, 352, 640, 800, 1280}, hs[] = {240, 288, 480, 600, 720};
    static const uint32_t dens[] = {60, 30, 25, 15, 10, 5}; /* shortest interval first */
    struct cam c;
    cam_open(&c, CAM2, 0); /* 352x288 @ 25 configured on top of the standard sets */
    for (uint32_t i = 0; i < 5; i++) {
        struct v4l2_frmsizeenum s = {.index = i, .pixel_format = V4L2_PIX_FMT_GREY};
        ck_ioctl_ok(c.fd, VIDIOC_ENUM_FRAMESIZES, &s);
        ck_assert_uint_eq(s.type, V4L2_FRMSIZE_TYPE_DISCRETE);
        ck_assert_uint_eq(s.discrete.width, ws[i]);
        ck_assert_uint_eq(s.discrete.height, hs[i]);
    }
    struct v4l2_frmsizeenum s = {.index = 5, .pixel_format = V4L2_PIX_FMT_GREY};
    ck_ioctl_err(c.fd, VIDIOC_ENUM_FRAMESIZES, &s, EINVAL);
    s.index = 0;
    s.pixel_format = V4L2_PIX_FMT_YUYV; /* not offered by this camera */
    ck_ioctl_err(c.fd, VIDIOC_ENUM_FRAMESIZES, &s, EINVAL);

    for (uint32_t i = 0; i < 6; i++) {
        struct v4l2_frmivalenum iv = {
            .index = i, .pixel_format = V4L2_PIX_FMT_GREY, .width = 640, .height = 480};
        ck_ioctl_ok(c.fd, VIDIOC_ENUM_FRAMEINTERVALS, &iv);
        ck_assert_uint_eq(iv.type, V4L2_FRMIVAL_TYPE_DISCRETE);
        ck_assert_uint_eq(iv.discrete.numerator, 1);
        ck_assert_uint_eq(iv.discrete.denominator, dens[i]);
    }
    struct v4l2_frmivalenum iv = {
        .index = 6, .pixel_format = V4L2_PIX_FMT_GREY, .width = 640, .height = 480};
    ck_ioctl_err(c.fd, VIDIOC_ENUM_FRAMEINTERVALS, &iv, EINVAL);
    iv.index = 0;
    iv.width = 641; /* not a supported size */
    ck_ioctl_err(c.fd, VIDIOC_ENUM_FRAMEINTERVALS, &iv, EINVAL);
    close(c.fd);
}
END_TEST

START_TEST(test_fmt_adjust_and_read_back)
{
    struct cam c;
    struct v4l2_format f = {.type = V4L2_BUF_TYPE_VIDEO_CAPTURE}, g;
    cam_open(&c, CAM0, 0);

    /* default: the configured size and the first configured format */
    ck_ioctl_ok(c.fd, VIDIOC_G_FMT, &f);
    ck_assert_uint_eq(f.fmt.pix.width, 640);
    ck_assert_uint_eq(f.fmt.pix.height, 480);
    ck_assert_uint_eq(f.fmt.pix.pixelformat, V4L2_PIX_FMT_YUYV);

    /* unsupported size and format: adjusted like a real driver, not refused */
    memset(&f, 0, sizeof f);
    f.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    f.fmt.pix.width = 700;
    f.fmt.pix.height = 500;
    f.fmt.pix.pixelformat = V4L2_PIX_FMT_NV12;
    f.fmt.pix.field = V4L2_FIELD_INTERLACED;
    ck_ioctl_ok(c.fd, VIDIOC_S_FMT, &f);
    ck_assert_uint_eq(f.fmt.pix.width, 640);
    ck_assert_uint_eq(f.fmt.pix.height, 480);
    ck_assert_uint_eq(f.fmt.pix.pixelformat, V4L2_PIX_FMT_YUYV);
    ck_assert_uint_eq(f.fmt.pix.field, V4L2_FIELD_NONE);
    ck_assert_uint_eq(f.fmt.pix.bytesperline, 1280);
    ck_assert_uint_eq(f.fmt.pix.sizeimage, 1280 * 480);

    /* a supported one is taken as is, and G_FMT reads back what was set */
    f.fmt.pix.width = 1280;
    f.fmt.pix.height = 720;
    f.fmt.pix.pixelformat = V4L2_PIX_FMT_RGB24;
    ck_ioctl_ok(c.fd, VIDIOC_S_FMT, &f);
    ck_assert_uint_eq(f.fmt.pix.bytesperline, 1280 * 3);
    ck_assert_uint_eq(f.fmt.pix.sizeimage, 1280 * 3 * 720);
    memset(&g, 0, sizeof g);
    g.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    ck_ioctl_ok(c.fd, VIDIOC_G_FMT, &g);
    ck_assert_mem_eq(&g.fmt.pix, &f.fmt.pix, sizeof f.fmt.pix);

    /* TRY_FMT adjusts but changes nothing */
    f.fmt.pix.width = 330;
    f.fmt.pix.height = 250;
    f.fmt.pix.pixelformat = V4L2_PIX_FMT_GREY;
    ck_ioctl_ok(c.fd, VIDIOC_TRY_FMT, &f);
    ck_assert_uint_eq(f.fmt.pix.width, 320);
    ck_assert_uint_eq(f.fmt.pix.height, 240);
    ck_assert_uint_eq(f.fmt.pix.bytesperline, 320);
    ck_ioctl_ok(c.fd, VIDIOC_G_FMT, &g);
    ck_assert_uint_eq(g.fmt.pix.pixelformat, V4L2_PIX_FMT_RGB24);
    ck_assert_uint_eq(g.fmt.pix.width, 1280);

    /* compressed: no pitch, a worst-case size */
    f.fmt.pix.pixelformat = V4L2_PIX_FMT_MJPEG;
    f.fmt.pix.width = 640;
    f.fmt.pix.height = 480;
    ck_ioctl_ok(c.fd, VIDIOC_S_FMT, &f);
    ck_assert_uint_eq(f.fmt.pix.pixelformat, V4L2_PIX_FMT_MJPEG);
    ck_assert_uint_eq(f.fmt.pix.bytesperline, 0);
    ck_assert_uint_ge(f.fmt.pix.sizeimage, 640 * 480);

    f.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
    ck_ioctl_err(c.fd, VIDIOC_S_FMT, &f, EINVAL);
    ck_ioctl_err(c.fd, VIDIOC_G_FMT, &f, EINVAL);

    /* no format change once buffers exist */
    cam_format(&c, V4L2_PIX_FMT_YUYV, 640, 480);
    cam_buffers(&c, 2, 0);
    f.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    ck_ioctl_err(c.fd, VIDIOC_S_FMT, &f, EBUSY);
    close(c.fd);
}
END_TEST

START_TEST(test_parm)
{
    struct cam c;
    struct v4l2_streamparm p = {.type = V4L2_BUF_TYPE_VIDEO_CAPTURE};
    cam_open(&c, CAM0, 0);
    ck_ioctl_ok(c.fd, VIDIOC_G_PARM, &p);
    ck_assert_uint_eq(p.parm.capture.capability & V4L2_CAP_TIMEPERFRAME, V4L2_CAP_TIMEPERFRAME);
    ck_assert_uint_eq(p.parm.capture.timeperframe.numerator, 1);
    ck_assert_uint_eq(p.parm.capture.timeperframe.denominator, 30);

    p.parm.capture.timeperframe = (struct v4l2_fract){1, 14};
    ck_ioctl_ok(c.fd, VIDIOC_S_PARM, &p);
    ck_assert_uint_eq(p.parm.capture.timeperframe.denominator, 15); /* nearest */
    memset(&p.parm, 0, sizeof p.parm);
    ck_ioctl_ok(c.fd, VIDIOC_G_PARM, &p);
    ck_assert_uint_eq(p.parm.capture.timeperframe.numerator, 1);
    ck_assert_uint_eq(p.parm.capture.timeperframe.denominator, 15);

    p.parm.capture.timeperframe = (struct v4l2_fract){1, 1000};
    ck_ioctl_ok(c.fd, VIDIOC_S_PARM, &p);
    ck_assert_uint_eq(p.parm.capture.timeperframe.denominator, 60);
    p.parm.capture.timeperframe = (struct v4l2_fract){0, 0}; /* back to nominal */
    ck_ioctl_ok(c.fd, VIDIOC_S_PARM, &p);
    ck_assert_uint_eq(p.parm.capture.timeperframe.denominator, 30);

    p.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
    ck_ioctl_err(c.fd, VIDIOC_G_PARM, &p, EINVAL);
    ck_ioctl_err(c.fd, VIDIOC_S_PARM, &p, EINVAL);

    /* the rate is part of the stream: fixed while streaming */
    cam_buffers(&c, 2, 1);
    cam_streamon(&c);
    p.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    p.parm.capture.timeperframe = (struct v4l2_fract){1, 10};
    ck_ioctl_err(c.fd, VIDIOC_S_PARM, &p, EBUSY);
    close(c.fd);
}
END_TEST

START_TEST(test_stream_rate_follows_parm)
{
    /* S_PARM 1/60 gives frames 1/60 s apart (a property of the output) */
    struct cam c;
    struct v4l2_streamparm p = {.type = V4L2_BUF_TYPE_VIDEO_CAPTURE};
    struct v4l2_buffer b;
    int64_t t0 = 0, gaps[15];
    uint32_t s0 = 0;
    cam_open(&c, CAM0, O_NONBLOCK);
    cam_format(&c, V4L2_PIX_FMT_GREY, 320, 240);
    p.parm.capture.timeperframe = (struct v4l2_fract){1, 60};
    ck_ioctl_ok(c.fd, VIDIOC_S_PARM, &p);
    cam_buffers(&c, 4, 1);
    cam_streamon(&c);
    for (int i = 0; i <= 15; i++) {
        next_frame(&c, WAIT_POLL, &b);
        if (i > 0) {
            ck_assert_uint_eq(b.sequence, s0 + 1);
            gaps[i - 1] = tv_us(b.timestamp) - t0;
        }
        t0 = tv_us(b.timestamp);
        s0 = b.sequence;
    }
    qsort(gaps, 15, sizeof gaps[0], cmp_i64);
    ck_assert_msg(gaps[7] > 0.7e6 / 60 && gaps[7] < 1.3e6 / 60, "median %lld us",
                  (long long)gaps[7]);
    cam_close(&c);
}
END_TEST

/* ---- buffers ---------------------------------------------------------------- */

START_TEST(test_reqbufs)
{
    struct cam c;
    struct v4l2_requestbuffers r = {.type = V4L2_BUF_TYPE_VIDEO_CAPTURE,
                                    .memory = V4L2_MEMORY_MMAP};
    cam_open(&c, CAM0, 0);
    r.count = 1;
    ck_ioctl_ok(c.fd, VIDIOC_REQBUFS, &r);
    ck_assert_uint_eq(r.count, 2); /* clamped up */
    ck_assert_uint_eq(r.capabilities & V4L2_BUF_CAP_SUPPORTS_MMAP, V4L2_BUF_CAP_SUPPORTS_MMAP);
    r.count = 100;
    ck_ioctl_ok(c.fd, VIDIOC_REQBUFS, &r);
    ck_assert_uint_eq(r.count, 8); /* clamped down */
    r.count = 4;
    ck_ioctl_ok(c.fd, VIDIOC_REQBUFS, &r);
    ck_assert_uint_eq(r.count, 4);
    struct v4l2_buffer b = {.index = 3, .type = V4L2_BUF_TYPE_VIDEO_CAPTURE};
    ck_ioctl_ok(c.fd, VIDIOC_QUERYBUF, &b);
    b.index = 4;
    ck_ioctl_err(c.fd, VIDIOC_QUERYBUF, &b, EINVAL);

    r.count = 0; /* frees them */
    ck_ioctl_ok(c.fd, VIDIOC_REQBUFS, &r);
    ck_assert_uint_eq(r.count, 0);
    b.index = 0;
    ck_ioctl_err(c.fd, VIDIOC_QUERYBUF, &b, EINVAL);
    int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    ck_ioctl_err(c.fd, VIDIOC_STREAMON, &type, EINVAL); /* no buffers */

    r.count = 2;
    r.memory = V4L2_MEMORY_USERPTR;
    ck_ioctl_err(c.fd, VIDIOC_REQBUFS, &r, EINVAL);
    r.memory = V4L2_MEMORY_DMABUF;
    ck_ioctl_err(c.fd, VIDIOC_REQBUFS, &r, EINVAL);
    r.memory = V4L2_MEMORY_MMAP;
    r.type = V4L2_BUF_TYPE_VIDEO_OUTPUT;
    ck_ioctl_err(c.fd, VIDIOC_REQBUFS, &r, EINVAL);

    /* not while streaming */
    cam_buffers(&c, 2, 1);
    cam_streamon(&c);
    r.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    r.count = 0;
    ck_ioctl_err(c.fd, VIDIOC_REQBUFS, &r, EBUSY);
    close(c.fd);
}
END_TEST

START_TEST(test_querybuf_and_mmap)
{
    struct cam c;
    cam_open(&c, CAM0, 0);
    cam_format(&c, V4L2_PIX_FMT_RGB24, 640, 480);
    cam_buffers(&c, 4, 0);
    ck_assert_uint_eq(c.nbuf, 4);
    uint32_t offs[4];
    for (uint32_t i = 0; i < 4; i++) {
        struct v4l2_buffer b = {.index = i, .type = V4L2_BUF_TYPE_VIDEO_CAPTURE};
        ck_ioctl_ok(c.fd, VIDIOC_QUERYBUF, &b);
        ck_assert_uint_eq(b.index, i);
        ck_assert_uint_eq(b.memory, V4L2_MEMORY_MMAP);
        ck_assert_uint_eq(b.length, c.pix.sizeimage);
        ck_assert_uint_eq(b.flags & (V4L2_BUF_FLAG_QUEUED | V4L2_BUF_FLAG_DONE), 0);
        offs[i] = b.m.offset;
        for (uint32_t j = 0; j < i; j++)
            ck_assert_uint_ne(offs[i], offs[j]);
        /* the mappings are real memory, distinct per buffer */
        memset(c.map[i], (int)(0x10 + i), c.len[i]);
    }
    for (uint32_t i = 0; i < 4; i++) {
        const uint8_t *p = c.map[i];
        ck_assert_uint_eq(p[0], 0x10 + i);
        ck_assert_uint_eq(p[c.len[i] - 1], 0x10 + i);
    }
    /* a second mapping of a buffer sees the same memory */
    void *again = mmap(NULL, c.len[1], PROT_READ, MAP_SHARED, c.fd, offs[1]);
    ck_assert_ptr_ne(again, MAP_FAILED);
    ck_assert_uint_eq(((uint8_t *)again)[100], 0x11);
    munmap(again, c.len[1]);

    errno = 0;
    ck_assert_ptr_eq(mmap(NULL, c.len[0], PROT_READ, MAP_PRIVATE, c.fd, offs[0]), MAP_FAILED);
    ck_assert_int_eq(errno, EINVAL); /* V4L2 buffers are MAP_SHARED only */
    errno = 0;
    ck_assert_ptr_eq(mmap(NULL, c.len[0], PROT_READ, MAP_SHARED, c.fd, offs[0] + 4096), MAP_FAILED);
    ck_assert_int_eq(errno, EINVAL); /* not a buffer's offset */

    /* QBUF: bad index/type/memory, or twice, is EINVAL */
    struct v4l2_buffer b = {
        .index = 9, .type = V4L2_BUF_TYPE_VIDEO_CAPTURE, .memory = V4L2_MEMORY_MMAP};
    ck_ioctl_err(c.fd, VIDIOC_QBUF, &b, EINVAL);
    b.index = 0;
    b.memory = V4L2_MEMORY_USERPTR;
    ck_ioctl_err(c.fd, VIDIOC_QBUF, &b, EINVAL);
    b.memory = V4L2_MEMORY_MMAP;
    ck_ioctl_ok(c.fd, VIDIOC_QBUF, &b);
    ck_assert_uint_eq(b.flags & V4L2_BUF_FLAG_QUEUED, V4L2_BUF_FLAG_QUEUED);
    ck_ioctl_err(c.fd, VIDIOC_QBUF, &b, EINVAL);

    /* freeing the buffers leaves the application's mappings valid (orphaned) */
    struct v4l2_requestbuffers r = {
        .count = 0, .type = V4L2_BUF_TYPE_VIDEO_CAPTURE, .memory = V4L2_MEMORY_MMAP};
    ck_ioctl_ok(c.fd, VIDIOC_REQBUFS, &r);
    ck_assert_uint_eq(((uint8_t *)c.map[3])[5], 0x13);
    for (uint32_t i = 0; i < 4; i++)
        munmap(c.map[i], c.len[i]);
    close(c.fd);
}
END_TEST

/* ---- streaming -------------------------------------------------------------- */

START_TEST(test_stream_poll)
{
    stream_and_check(WAIT_POLL, 30, 30);
}
END_TEST

START_TEST(test_stream_select)
{
    stream_and_check(WAIT_SELECT, 30, 30);
}
END_TEST

START_TEST(test_stream_epoll)
{
    stream_and_check(WAIT_EPOLL, 20, 30);
}
END_TEST

START_TEST(test_stream_blocking_dqbuf)
{
    stream_and_check(WAIT_BLOCK, 10, 30);
}
END_TEST

START_TEST(test_dqbuf_eagain_and_drops)
{
    struct cam c;
    struct v4l2_buffer b = {.type = V4L2_BUF_TYPE_VIDEO_CAPTURE, .memory = V4L2_MEMORY_MMAP};
    cam_open(&c, CAM0, O_NONBLOCK);
    cam_format(&c, V4L2_PIX_FMT_GREY, 640, 480);
    cam_buffers(&c, 3, 0);
    cam_streamon(&c); /* nothing queued: every frame is dropped */
    ck_ioctl_err(c.fd, VIDIOC_DQBUF, &b, EAGAIN);
    ck_assert_int_eq(wait_readable(c.fd, WAIT_POLL, 150), 0);
    ck_ioctl_err(c.fd, VIDIOC_DQBUF, &b, EAGAIN);
    for (uint32_t i = 0; i < c.nbuf; i++) {
        struct v4l2_buffer q = {
            .index = i, .type = V4L2_BUF_TYPE_VIDEO_CAPTURE, .memory = V4L2_MEMORY_MMAP};
        ck_ioctl_ok(c.fd, VIDIOC_QBUF, &q);
    }
    /* the dropped frames still counted: the first delivered one is not 0 */
    ck_assert(wait_readable(c.fd, WAIT_POLL, 2000));
    ck_ioctl_ok(c.fd, VIDIOC_DQBUF, &b);
    check_frame(&c, &b);
    ck_assert_uint_ge(b.sequence, 3);
    /* the fd is non-blocking by fcntl too, not only by open() flags */
    int fl = fcntl(c.fd, F_GETFL);
    ck_assert_int_eq(fcntl(c.fd, F_SETFL, fl & ~O_NONBLOCK), 0);
    struct v4l2_buffer b2 = {.type = V4L2_BUF_TYPE_VIDEO_CAPTURE, .memory = V4L2_MEMORY_MMAP};
    ck_ioctl_ok(c.fd, VIDIOC_DQBUF, &b2); /* blocks until the next one */
    check_frame(&c, &b2);
    ck_assert_uint_gt(b2.sequence, b.sequence);
    cam_close(&c);
}
END_TEST

START_TEST(test_streamoff)
{
    struct cam c;
    struct v4l2_buffer b;
    cam_start(&c, CAM0, V4L2_PIX_FMT_YUYV, 640, 480, 4, O_NONBLOCK);
    next_frame(&c, WAIT_POLL, &b);
    /* let buffers pile up as done, then stop */
    usleep(150 * 1000);
    int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    ck_ioctl_ok(c.fd, VIDIOC_STREAMOFF, &type);
    struct v4l2_buffer d = {.type = V4L2_BUF_TYPE_VIDEO_CAPTURE, .memory = V4L2_MEMORY_MMAP};
    ck_ioctl_err(c.fd, VIDIOC_DQBUF, &d, EINVAL);             /* not streaming */
    ck_assert_int_eq(wait_readable(c.fd, WAIT_POLL, 100), 0); /* nothing pending */
    for (uint32_t i = 0; i < c.nbuf; i++) {                   /* all back with the application */
        struct v4l2_buffer q = {.index = i, .type = V4L2_BUF_TYPE_VIDEO_CAPTURE};
        ck_ioctl_ok(c.fd, VIDIOC_QUERYBUF, &q);
        ck_assert_uint_eq(q.flags & (V4L2_BUF_FLAG_QUEUED | V4L2_BUF_FLAG_DONE), 0);
    }
    ck_ioctl_ok(c.fd, VIDIOC_STREAMOFF, &type); /* again: harmless */

    /* a blocking fd: still EINVAL, never a hang */
    ck_assert_int_eq(fcntl(c.fd, F_SETFL, 0), 0);
    ck_ioctl_err(c.fd, VIDIOC_DQBUF, &d, EINVAL);

    /* and it streams again, sequence restarting at 0 */
    ck_assert_int_eq(fcntl(c.fd, F_SETFL, O_NONBLOCK), 0);
    for (uint32_t i = 0; i < c.nbuf; i++) {
        struct v4l2_buffer q = {
            .index = i, .type = V4L2_BUF_TYPE_VIDEO_CAPTURE, .memory = V4L2_MEMORY_MMAP};
        ck_ioctl_ok(c.fd, VIDIOC_QBUF, &q);
    }
    cam_streamon(&c);
    next_frame(&c, WAIT_POLL, &b);
    ck_assert_uint_eq(b.sequence, 0);
    cam_close(&c);
}
END_TEST

START_TEST(test_second_fd_ebusy)
{
    struct cam a, b;
    struct v4l2_capability cap;
    struct v4l2_format f = {.type = V4L2_BUF_TYPE_VIDEO_CAPTURE};
    struct v4l2_buffer vb;
    cam_start(&a, CAM0, V4L2_PIX_FMT_YUYV, 640, 480, 2, O_NONBLOCK);
    cam_open(&b, CAM0, O_NONBLOCK);
    /* the second opener may look ... */
    ck_ioctl_ok(b.fd, VIDIOC_QUERYCAP, &cap);
    ck_ioctl_ok(b.fd, VIDIOC_G_FMT, &f);
    ck_assert_uint_eq(f.fmt.pix.pixelformat, V4L2_PIX_FMT_YUYV);
    /* ... but not take the stream */
    struct v4l2_requestbuffers r = {
        .count = 2, .type = V4L2_BUF_TYPE_VIDEO_CAPTURE, .memory = V4L2_MEMORY_MMAP};
    ck_ioctl_err(b.fd, VIDIOC_REQBUFS, &r, EBUSY);
    int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    ck_ioctl_err(b.fd, VIDIOC_STREAMON, &type, EBUSY);
    ck_ioctl_err(b.fd, VIDIOC_STREAMOFF, &type, EBUSY);
    struct v4l2_buffer q = {
        .index = 0, .type = V4L2_BUF_TYPE_VIDEO_CAPTURE, .memory = V4L2_MEMORY_MMAP};
    ck_ioctl_err(b.fd, VIDIOC_QBUF, &q, EBUSY);
    ck_ioctl_err(b.fd, VIDIOC_DQBUF, &q, EBUSY);
    ck_ioctl_err(b.fd, VIDIOC_S_FMT, &f, EBUSY);
    next_frame(&a, WAIT_POLL, &vb); /* the owner is unaffected */

    /* once the owner closes, the device is free */
    ck_assert_int_eq(close(a.fd), 0);
    cam_buffers(&b, 2, 1);
    cam_streamon(&b);
    next_frame(&b, WAIT_POLL, &vb);
    cam_close(&b);
}
END_TEST

START_TEST(test_second_process_ebusy)
{
    struct cam a;
    cam_start(&a, CAM0, V4L2_PIX_FMT_YUYV, 640, 480, 2, O_NONBLOCK);
    ck_assert_int_eq(run_probe("--probe-reqbufs", CAM0, NULL, NULL), EBUSY);
    ck_assert_int_eq(run_probe("--probe-reqbufs", CAM1, NULL, NULL), 0); /* another camera */
    cam_close(&a);
    ck_assert_int_eq(run_probe("--probe-reqbufs", CAM0, NULL, NULL), 0);
}
END_TEST

START_TEST(test_close_while_streaming)
{
    struct cam c;
    struct v4l2_buffer b;
    for (int round = 0; round < 3; round++) {
        cam_start(&c, CAM1, V4L2_PIX_FMT_RGB24, 320, 240, 3, O_NONBLOCK);
        next_frame(&c, WAIT_POLL, &b);
        ck_assert_int_eq(close(c.fd), 0); /* no STREAMOFF, no REQBUFS 0 */
        for (uint32_t i = 0; i < c.nbuf; i++)
            munmap(c.map[i], c.len[i]);
    }
}
END_TEST

START_TEST(test_fork_child)
{
    /* A fork child shares no emulator threads with its parent: its copies of
     * emulated fds fail with ENODEV (close works), and the camera the parent
     * streams from is busy for it, as for any other process. */
    struct cam c;
    struct v4l2_buffer b;
    cam_start(&c, CAM0, V4L2_PIX_FMT_YUYV, 640, 480, 3, O_NONBLOCK);
    next_frame(&c, WAIT_POLL, &b);
    pid_t pid = fork();
    ck_assert_int_ge(pid, 0);
    if (pid == 0) {
        struct v4l2_capability cap;
        int dead = ioctl(c.fd, VIDIOC_QUERYCAP, &cap) == -1 && errno == ENODEV;
        int closed = close(c.fd) == 0;
        int fd = open(CAM0, O_RDWR | O_NONBLOCK);
        struct v4l2_requestbuffers r = {
            .count = 2, .type = V4L2_BUF_TYPE_VIDEO_CAPTURE, .memory = V4L2_MEMORY_MMAP};
        int busy = fd >= 0 && ioctl(fd, VIDIOC_REQBUFS, &r) == -1 && errno == EBUSY;
        _exit(dead && closed && busy ? 0 : 1 + dead + 2 * closed + 4 * busy);
    }
    int st;
    ck_assert_int_eq(waitpid(pid, &st, 0), pid);
    ck_assert_int_eq(WEXITSTATUS(st), 0);
    next_frame(&c, WAIT_POLL, &b); /* the parent streams on */
    cam_close(&c);
}
END_TEST

/* ---- frame content ---------------------------------------------------------- */

static void check_code_in(uint32_t fourcc, uint32_t w, uint32_t h)
{
    struct cam c;
    struct v4l2_buffer b;
    cam_start(&c, CAM0, fourcc, w, h, 3, O_NONBLOCK);
    ck_assert_uint_eq(c.pix.pixelformat, fourcc);
    ck_assert_uint_eq(c.pix.width, w);
    for (int i = 0; i < 3; i++)
        next_frame(&c, WAIT_POLL, &b); /* check_frame decodes the code */
    cam_close(&c);
}

START_TEST(test_pattern_code_every_format)
{
    static const uint32_t fmts[] = {V4L2_PIX_FMT_YUYV, V4L2_PIX_FMT_RGB24, V4L2_PIX_FMT_GREY,
                                    V4L2_PIX_FMT_MJPEG};
    static const struct emu_size sizes[] = {{640, 480}, {320, 240}, {1280, 720}};
    for (size_t f = 0; f < 4; f++)
        for (size_t s = 0; s < 3; s++)
            check_code_in(fmts[f], sizes[s].width, sizes[s].height);
}
END_TEST

START_TEST(test_pattern_code_rejects_garbage)
{
    uint8_t grey[640 * 16];
    struct tars_pcode code;
    memset(grey, 0x80, sizeof grey);
    ck_assert_int_eq(tars_pcode_decode(grey, sizeof grey, V4L2_PIX_FMT_GREY, 640, 16, 0, &code),
                     -EBADMSG);
    ck_assert_int_eq(tars_pcode_decode(grey, sizeof grey, V4L2_PIX_FMT_NV12, 640, 16, 0, &code),
                     -EINVAL);
    ck_assert_int_eq(tars_pcode_decode(grey, 100, V4L2_PIX_FMT_GREY, 640, 16, 0, &code), -EINVAL);
    /* round trip through the encoder, and the documented test vector */
    uint8_t rgb[640 * 16 * 3], bytes[TARS_PCODE_BYTES];
    tars_pcode_draw_rgb24(rgb, 640, 16, 640 * 3, 123456789u, 987654321012345LL);
    ck_assert_int_eq(tars_pcode_decode(rgb, sizeof rgb, V4L2_PIX_FMT_RGB24, 640, 16, 0, &code), 0);
    ck_assert_uint_eq(code.sequence, 123456789u);
    ck_assert_int_eq(code.timestamp_us, 987654321012345LL);
    tars_pcode_pack(1, 1000000, bytes);
    static const uint8_t vec[TARS_PCODE_BYTES] = {0xC0, 0xDE, 0, 0,    0,    1,    0,    0,
                                                  0,    0,    0, 0x0F, 0x42, 0x40, 0x4C, 0x26};
    ck_assert_mem_eq(bytes, vec, TARS_PCODE_BYTES);
    ck_assert_uint_eq(tars_pcode_crc16((const uint8_t *)"123456789", 9), 0x29B1);
}
END_TEST

/* Mean RGB of a patch of an RGB24 frame. */
static void patch_mean(const struct cam *c, const struct v4l2_buffer *b, int x0, int y0, int n,
                       double out[3])
{
    const uint8_t *p = c->map[b->index];
    out[0] = out[1] = out[2] = 0;
    for (int y = y0; y < y0 + n; y++)
        for (int x = x0; x < x0 + n; x++)
            for (int k = 0; k < 3; k++)
                out[k] += p[(size_t)y * c->pix.bytesperline + 3 * (size_t)x + k];
    for (int k = 0; k < 3; k++)
        out[k] /= n * n;
}

START_TEST(test_two_devices)
{
    struct cam c[2];
    uint32_t last[2] = {0, 0};
    int got[2] = {0, 0};
    int64_t ts[2] = {0, 0};
    cam_start(&c[0], CAM0, V4L2_PIX_FMT_RGB24, 640, 480, 4, O_NONBLOCK);
    cam_start(&c[1], CAM1, V4L2_PIX_FMT_RGB24, 640, 480, 4, O_NONBLOCK);
    double colour[2][3];
    while (got[0] < 20 || got[1] < 20) { /* one thread, one poll over both */
        struct pollfd p[2] = {{.fd = c[0].fd, .events = POLLIN}, {.fd = c[1].fd, .events = POLLIN}};
        ck_assert_int_gt(poll(p, 2, 2000), 0);
        for (int i = 0; i < 2; i++) {
            if (!(p[i].revents & POLLIN))
                continue;
            struct v4l2_buffer b = {.type = V4L2_BUF_TYPE_VIDEO_CAPTURE,
                                    .memory = V4L2_MEMORY_MMAP};
            ck_ioctl_ok(c[i].fd, VIDIOC_DQBUF, &b);
            check_frame(&c[i], &b);
            if (got[i])
                ck_assert_uint_eq(b.sequence, last[i] + 1);
            last[i] = b.sequence;
            ts[i] = tv_us(b.timestamp);
            patch_mean(&c[i], &b, 20, 60, 16, colour[i]); /* first colour bar */
            got[i]++;
            ck_ioctl_ok(c[i].fd, VIDIOC_QBUF, &b);
        }
    }
    /* same rate, frame grids offset by right's phase_us = 4000 */
    double period = 1e6 / 30, off = fmod((double)(ts[1] - ts[0]), period);
    if (off < 0)
        off += period;
    ck_assert_msg(fabs(off - 4000) < 3, "phase offset %.1f us", off);
    /* left (hue 0) and right (hue 200) look different */
    double dist = fabs(colour[0][0] - colour[1][0]) + fabs(colour[0][1] - colour[1][1]) +
                  fabs(colour[0][2] - colour[1][2]);
    ck_assert_msg(dist > 100, "left and right look alike (%.0f)", dist);
    cam_close(&c[0]);
    cam_close(&c[1]);
}
END_TEST

/* ---- configuration ---------------------------------------------------------- */

struct lines {
    int n;
    char last[600];
};

static void collect(void *ctx, const char *line)
{
    struct lines *l = ctx;
    l->n++;
    snprintf(l->last, sizeof l->last, "%s", line);
}

START_TEST(test_config_parse)
{
    struct emu_dev_cfg d;
    char err[300];
    const char *s = "/dev/video4?width=800&height=600&fps=29.97&formats=GREY,yuyv&name=a%20b"
                    "&phase_us=-2500&hue=90";
    ck_assert_int_eq(emu_config_parse_spec(s, strlen(s), 4, &d, err, sizeof err), 0);
    ck_assert_str_eq(d.path, "/dev/video4");
    ck_assert_uint_eq(d.width, 800);
    ck_assert_uint_eq(d.height, 600);
    ck_assert_uint_eq(d.interval.num, 100);
    ck_assert_uint_eq(d.interval.den, 2997);
    ck_assert_int_eq(d.nformats, 2);
    ck_assert_uint_eq(d.formats[0], V4L2_PIX_FMT_GREY);
    ck_assert_uint_eq(d.formats[1], V4L2_PIX_FMT_YUYV);
    ck_assert_str_eq(d.name, "a b");
    ck_assert_int_eq(d.phase_us, -2500);
    ck_assert_int_eq(d.hue, 90);
    ck_assert_int_eq(d.nrates, 6); /* 60 30 29.97 15 10 5 */
    ck_assert_uint_eq(d.rates[2].den, 2997);

    s = "/dev/video0"; /* all defaults */
    ck_assert_int_eq(emu_config_parse_spec(s, strlen(s), 0, &d, err, sizeof err), 0);
    ck_assert_uint_eq(d.width, 640);
    ck_assert_uint_eq(d.interval.den, 30);
    ck_assert_int_eq(d.nformats, 3);
    ck_assert_int_eq(d.nsizes, 4);

    static const struct {
        const char *spec, *key;
    } bad[] = {
        {"/dev/video0?fps=0", "\"fps\""},
        {"/dev/video0?fps=abc", "\"fps\""},
        {"/dev/video0?width=641", "\"width\""},
        {"/dev/video0?height=9", "\"height\""},
        {"/dev/video0?formats=NV12", "\"formats\""},
        {"/dev/video0?colour=red", "\"colour\""},
        {"/dev/video0?fps=30&fps=60", "\"fps\""},
        {"/dev/video0?hue", "\"hue\""},
        {"video0?fps=30", "path"},
        {"/dev/video0?hue=400", "\"hue\""},
        {"/dev/video0?name=%zz", "\"name\""},
        {"/dev/video0?source=file", "\"source\""},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        ck_assert_int_eq(
            emu_config_parse_spec(bad[i].spec, strlen(bad[i].spec), 0, &d, err, sizeof err),
            -EINVAL);
        ck_assert_msg(strstr(err, bad[i].key), "%s: \"%s\" does not name %s", bad[i].spec, err,
                      bad[i].key);
    }
}
END_TEST

START_TEST(test_config_load)
{
    static struct emu_config cfg;
    struct lines l = {0};
    emu_config_load(&cfg, " /dev/video0?fps=15 ; /dev/video1?fps=x;;", "cams.conf",
                    "# cameras\n/dev/video2?name=file\n\n  # more\n/dev/video0?fps=5\n", collect,
                    &l);
    ck_assert_int_eq(cfg.ndev, 4);
    ck_assert_int_eq(l.n, 2); /* video1's bad fps, video0 given twice */
    ck_assert_ptr_nonnull(strstr(l.last, "TARS_V4L2EMU_CONFIG=cams.conf line 5"));
    ck_assert_ptr_nonnull(strstr(l.last, "twice"));
    const struct emu_dev_cfg *d = emu_config_find(&cfg, "/dev/video2");
    ck_assert_ptr_nonnull(d);
    ck_assert(d->ok);
    ck_assert_str_eq(d->name, "file");
    ck_assert_int_eq(d->index, 2);
    ck_assert(!emu_config_find(&cfg, "/dev/video1")->ok);
    ck_assert(!emu_config_find(&cfg, "/dev/video0")->ok); /* ambiguous */
    ck_assert_ptr_null(emu_config_find(&cfg, "/dev/video7"));
}
END_TEST

START_TEST(test_config_error_on_stderr)
{
    /* A child with a malformed spec: one line on stderr naming the variable,
     * the spec and the key; opening that path is ENODEV; nothing crashes. */
    char *env[8];
    int n = 0, errfd;
    char preload[600];
    snprintf(preload, sizeof preload, "LD_PRELOAD=%s", getenv("LD_PRELOAD"));
    env[n++] = preload;
    env[n++] = "TARS_V4L2EMU=/dev/video5?width=640&fps=abc";
    env[n++] = "TARS_V4L2EMU_TEST_REEXEC=1";
    env[n++] = "ASAN_OPTIONS=verify_asan_link_order=0";
    env[n] = NULL;
    ck_assert_int_eq(run_probe("--probe-open", "/dev/video5", env, &errfd), ENODEV);
    char buf[2048] = {0};
    ssize_t got = 0, r;
    while ((r = read(errfd, buf + got, sizeof buf - 1 - (size_t)got)) > 0)
        got += r;
    close(errfd);
    int lines = 0;
    for (ssize_t i = 0; i < got; i++)
        lines += buf[i] == '\n';
    ck_assert_int_eq(lines, 1);
    ck_assert_ptr_nonnull(strstr(buf, "TARS_V4L2EMU"));
    ck_assert_ptr_nonnull(strstr(buf, "/dev/video5?width=640&fps=abc"));
    ck_assert_ptr_nonnull(strstr(buf, "\"fps\""));
}
END_TEST

START_TEST(test_config_file)
{
    char path[] = "/tmp/test_v4l2emu_XXXXXX";
    int fd = mkstemp(path);
    ck_assert_int_ge(fd, 0);
    const char *text = "# two cameras\n/dev/video6?name=filecam&fps=10\n";
    ck_assert_int_eq(write(fd, text, strlen(text)), (ssize_t)strlen(text));
    close(fd);
    char preload[600], cfgvar[100];
    snprintf(preload, sizeof preload, "LD_PRELOAD=%s", getenv("LD_PRELOAD"));
    snprintf(cfgvar, sizeof cfgvar, "TARS_V4L2EMU_CONFIG=%s", path);
    char *env[] = {preload, cfgvar, "TARS_V4L2EMU_TEST_REEXEC=1",
                   "ASAN_OPTIONS=verify_asan_link_order=0", NULL};
    ck_assert_int_eq(run_probe("--probe-open", "/dev/video6", env, NULL), 0);
    ck_assert_int_eq(run_probe("--probe-open", CAM0, env, NULL), ENOENT); /* not in the file */
    unlink(path);
}
END_TEST

/* ---- main ----------------------------------------------------------------- */

static int probe(const char *mode, const char *path)
{
    int fd = open(path, O_RDWR | O_NONBLOCK);
    if (fd < 0)
        return errno;
    if (strcmp(mode, "--probe-reqbufs") == 0) {
        struct v4l2_requestbuffers r = {
            .count = 2, .type = V4L2_BUF_TYPE_VIDEO_CAPTURE, .memory = V4L2_MEMORY_MMAP};
        if (ioctl(fd, VIDIOC_REQBUFS, &r) < 0)
            return errno;
        struct v4l2_capability cap;
        if (ioctl(fd, VIDIOC_QUERYCAP, &cap) < 0)
            return 100;
    }
    close(fd);
    return 0;
}

static Suite *suite(void)
{
    Suite *s = suite_create("v4l2emu");
    TCase *t = tcase_create("device");
    tcase_add_test(t, test_querycap);
    tcase_add_test(t, test_open_errors);
    tcase_add_test(t, test_passthrough);
    tcase_add_test(t, test_inputs_and_unknown);
    suite_add_tcase(s, t);

    t = tcase_create("formats");
    tcase_add_test(t, test_enum_fmt);
    tcase_add_test(t, test_enum_sizes_and_intervals);
    tcase_add_test(t, test_fmt_adjust_and_read_back);
    tcase_add_test(t, test_parm);
    suite_add_tcase(s, t);

    t = tcase_create("buffers");
    tcase_add_test(t, test_reqbufs);
    tcase_add_test(t, test_querybuf_and_mmap);
    suite_add_tcase(s, t);

    t = tcase_create("streaming");
    tcase_set_timeout(t, 60);
    tcase_add_test(t, test_stream_poll);
    tcase_add_test(t, test_stream_select);
    tcase_add_test(t, test_stream_epoll);
    tcase_add_test(t, test_stream_blocking_dqbuf);
    tcase_add_test(t, test_stream_rate_follows_parm);
    tcase_add_test(t, test_dqbuf_eagain_and_drops);
    tcase_add_test(t, test_streamoff);
    tcase_add_test(t, test_second_fd_ebusy);
    tcase_add_test(t, test_second_process_ebusy);
    tcase_add_test(t, test_close_while_streaming);
    tcase_add_test(t, test_fork_child);
    tcase_add_test(t, test_two_devices);
    suite_add_tcase(s, t);

    t = tcase_create("pattern");
    tcase_set_timeout(t, 60);
    tcase_add_test(t, test_pattern_code_every_format);
    tcase_add_test(t, test_pattern_code_rejects_garbage);
    suite_add_tcase(s, t);

    suite_add_tcase(s, v4l2emu_faults_tcase());
    suite_add_tcase(s, v4l2emu_image_tcase());

    t = tcase_create("config");
    tcase_set_timeout(t, 30);
    tcase_add_test(t, test_config_parse);
    tcase_add_test(t, test_config_load);
    tcase_add_test(t, test_config_error_on_stderr);
    tcase_add_test(t, test_config_file);
    suite_add_tcase(s, t);
    return s;
}

/* Not preloaded yet: re-execute with the emulator and the test cameras. */
static void reexec_with_emulator(char **argv)
{
    if (getenv("TARS_V4L2EMU_TEST_REEXEC")) {
        fprintf(stderr, "test_v4l2emu: %s was not preloaded (LD_PRELOAD=%s)\n", TARS_V4L2EMU_SO,
                getenv("LD_PRELOAD") ? getenv("LD_PRELOAD") : "");
        exit(1);
    }
    char buf[1024], scope[64];
    const char *old = getenv("LD_PRELOAD");
    snprintf(buf, sizeof buf, "%s%s%s", TARS_V4L2EMU_SO, old && *old ? ":" : "", old ? old : "");
    setenv("LD_PRELOAD", buf, 1);
    setenv("TARS_V4L2EMU", TEST_CONFIG, 1);
    unsetenv("TARS_V4L2EMU_CONFIG");
    /* our own camera namespace: a parallel run elsewhere cannot make us busy */
    snprintf(scope, sizeof scope, "test_v4l2emu-%d", (int)getpid());
    setenv("TARS_V4L2EMU_SCOPE", scope, 1);
    setenv("TARS_V4L2EMU_TEST_REEXEC", "1", 1);
#if defined(__SANITIZE_ADDRESS__)
    /* the preloaded library links libasan too; it is not first in the list */
    const char *ao = getenv("ASAN_OPTIONS");
    snprintf(buf, sizeof buf, "%s%sverify_asan_link_order=0", ao ? ao : "", ao && *ao ? ":" : "");
    setenv("ASAN_OPTIONS", buf, 1);
#endif
    execv("/proc/self/exe", argv);
    fprintf(stderr, "test_v4l2emu: exec /proc/self/exe: %s\n", strerror(errno));
    exit(1);
}

int main(int argc, char **argv)
{
    if (!dlsym(RTLD_DEFAULT, "tars_v4l2emu_version"))
        reexec_with_emulator(argv);
    if (argc == 3 && strncmp(argv[1], "--probe-", 8) == 0)
        return probe(argv[1], argv[2]);
    /* Read the configuration once here, before Check forks a process per
     * test, so CAM_BAD's malformed spec is reported once, not per test. */
    close(open("/dev/null", O_RDONLY));
    SRunner *sr = srunner_create(suite());
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed ? 1 : 0;
}
