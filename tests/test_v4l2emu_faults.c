/* test_v4l2emu, part 2: fault injection (drop, drop_every, late_us,
 * jitter_us, error_every, unplug_after + replug_after_ms, slow_dqbuf_us),
 * caps= for nodes that are not cameras, and the image-file source. Each
 * fault is measured on what an application sees: sequence numbers, flags,
 * timestamps, errno and poll events. The cameras are TEST_FAULT_CONFIG in
 * test_v4l2emu.h. */
#include <fcntl.h>
#include <math.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <sys/mman.h>
#include <time.h>
#include <unistd.h>
#include <turbojpeg.h>

#include "emu_config.h"
#include "tars_time.h"
#include "test_v4l2emu.h"

/* DQBUF of the next buffer, whatever its flags (poll first, 2 s). */
static void dq(struct cam *c, struct v4l2_buffer *b)
{
    struct pollfd p = {.fd = c->fd, .events = POLLIN};
    ck_assert_msg(poll(&p, 1, 2000) == 1, "no frame within 2 s");
    memset(b, 0, sizeof *b);
    b->type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b->memory = V4L2_MEMORY_MMAP;
    ck_ioctl_ok(c->fd, VIDIOC_DQBUF, b);
}

static void q(struct cam *c, struct v4l2_buffer *b)
{
    ck_ioctl_ok(c->fd, VIDIOC_QBUF, b);
}

static void nap_ms(int ms)
{
    struct timespec t = {ms / 1000, (long)(ms % 1000) * 1000000L};
    while (nanosleep(&t, &t) != 0)
        ;
}

/* Sequence numbers delivered while streaming until one reaches `until`. */
static int collect_sequences(const char *path, uint32_t until, uint32_t *seq, int max)
{
    struct cam c;
    struct v4l2_buffer b;
    int n = 0;
    cam_start(&c, path, V4L2_PIX_FMT_YUYV, 320, 240, 4, O_NONBLOCK);
    do {
        dq(&c, &b);
        ck_assert_uint_eq(b.flags & V4L2_BUF_FLAG_ERROR, 0);
        ck_assert_int_lt(n, max);
        seq[n++] = b.sequence;
        q(&c, &b);
    } while (b.sequence < until);
    cam_close(&c);
    return n;
}

START_TEST(test_fault_config_parse)
{
    struct emu_dev_cfg d;
    char err[300];
    const char *s = "/dev/video4?drop=0.25&drop_every=5&late_us=1500&jitter_us=200&seed=42"
                    "&error_every=7&unplug_after=90&replug_after_ms=250&slow_dqbuf_us=3000&caps=m2m";
    ck_assert_int_eq(emu_config_parse_spec(s, strlen(s), 4, &d, err, sizeof err), 0);
    ck_assert_uint_eq(d.drop_ppm, 250000);
    ck_assert_uint_eq(d.drop_every, 5);
    ck_assert_int_eq(d.late_us, 1500);
    ck_assert_int_eq(d.jitter_us, 200);
    ck_assert_uint_eq(d.seed, 42);
    ck_assert_uint_eq(d.error_every, 7);
    ck_assert_int_eq(d.unplug_after, 90);
    ck_assert_int_eq(d.replug_after_ms, 250);
    ck_assert_int_eq(d.slow_dqbuf_us, 3000);
    ck_assert_int_eq(d.kind, EMU_KIND_M2M);
    s = "/dev/video0"; /* faults off by default, never unplugged */
    ck_assert_int_eq(emu_config_parse_spec(s, strlen(s), 0, &d, err, sizeof err), 0);
    ck_assert_uint_eq(d.drop_ppm + d.drop_every + d.error_every, 0);
    ck_assert_int_eq(d.unplug_after, -1);
    ck_assert_int_eq(d.replug_after_ms, -1);
    ck_assert_int_eq(d.kind, EMU_KIND_CAPTURE);

    static const struct {
        const char *spec, *key;
    } bad[] = {
        {"/dev/video0?drop=1.5", "\"drop\""},
        {"/dev/video0?drop=0.1234567", "\"drop\""},
        {"/dev/video0?drop=", "\"drop\""},
        {"/dev/video0?drop_every=1", "\"drop_every\""},
        {"/dev/video0?late_us=-1", "\"late_us\""},
        {"/dev/video0?jitter_us=2000000", "\"jitter_us\""},
        {"/dev/video0?error_every=0", "\"error_every\""},
        {"/dev/video0?unplug_after=x", "\"unplug_after\""},
        {"/dev/video0?replug_after_ms=10", "\"replug_after_ms\": needs unplug_after"},
        {"/dev/video0?slow_dqbuf_us=1e3", "\"slow_dqbuf_us\""},
        {"/dev/video0?caps=radio", "\"caps\""},
        {"/dev/video0?source=image:relative.ppm", "\"source\""},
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

START_TEST(test_drop_every)
{
    uint32_t seq[64];
    int n = collect_sequences(CAM_DROP_EVERY, 20, seq, 64);
    for (int i = 0; i < n; i++) {
        ck_assert_msg((seq[i] + 1) % 3 != 0, "frame %u should have been dropped", seq[i]);
        if (i > 0) /* exactly the dropped frames are missing: a gap of one each time */
            ck_assert_uint_eq(seq[i], seq[i - 1] + ((seq[i - 1] + 2) % 3 == 0 ? 2 : 1));
    }
}
END_TEST

START_TEST(test_drop_random_is_seeded)
{
    uint32_t a[128], b[128];
    int na = collect_sequences(CAM_DROP_RANDOM, 60, a, 128);
    int nb = collect_sequences(CAM_DROP_RANDOM, 60, b, 128);
    /* drop=0.5: about half of 60 frames arrive (binomial, 5 sigma ~ 20) */
    ck_assert_msg(na >= 12 && na <= 50, "%d of 61 frames delivered at drop=0.5", na);
    /* the same seed drops the same sequence numbers in every stream */
    ck_assert_int_eq(na, nb);
    for (int i = 0; i < na; i++)
        ck_assert_uint_eq(a[i], b[i]);
}
END_TEST

START_TEST(test_late_and_jitter)
{
    struct cam c;
    struct v4l2_buffer b;
    const double period = 1e6 / 30;
    int64_t max_off = 0, prev = 0;
    cam_start(&c, CAM_LATE, V4L2_PIX_FMT_GREY, 320, 240, 4, O_NONBLOCK);
    for (int i = 0; i < 15; i++) {
        dq(&c, &b);
        int64_t got = tars_mono_us(), ts = tv_us(b.timestamp);
        /* late_us: never handed over before timestamp + late_us */
        ck_assert_msg(got - ts >= LATE_US, "frame %u ready %lld us after its timestamp", b.sequence,
                      (long long)(got - ts));
        /* jitter_us: within +-J of the 30 fps grid (phase 0), stamps still rising */
        int64_t k = (int64_t)((double)ts / period + 0.5);
        int64_t off = ts - (int64_t)((double)k * period);
        ck_assert_msg(llabs(off) <= JITTER_US + 1, "timestamp %lld us off the grid", (long long)off);
        if (llabs(off) > max_off)
            max_off = llabs(off);
        ck_assert_int_gt(ts, prev);
        prev = ts;
        /* the picture carries the jittered timestamp */
        struct tars_pcode code;
        ck_assert_int_eq(decode_code(&c, &b, &code), 0);
        ck_assert_int_eq(code.timestamp_us, ts);
        q(&c, &b);
    }
    ck_assert_msg(max_off > JITTER_US / 6, "no jitter seen (max %lld us)", (long long)max_off);
    cam_close(&c);
}
END_TEST

START_TEST(test_error_every)
{
    struct cam c;
    struct v4l2_buffer b;
    cam_start(&c, CAM_ERROR, V4L2_PIX_FMT_YUYV, 320, 240, 4, O_NONBLOCK);
    uint32_t prev = 0;
    for (int i = 1; i <= 16; i++) {
        dq(&c, &b);
        if (i > 1) /* error buffers carry their sequence: no gap */
            ck_assert_uint_eq(b.sequence, prev + 1);
        prev = b.sequence;
        if (i % 4 == 0) {
            ck_assert_msg(b.flags & V4L2_BUF_FLAG_ERROR, "buffer %d not flagged", i);
            ck_assert_uint_eq(b.bytesused, (i / 4) % 2 ? 0 : c.pix.sizeimage / 2);
        } else {
            ck_assert_uint_eq(b.flags & V4L2_BUF_FLAG_ERROR, 0);
            ck_assert_uint_eq(b.bytesused, c.pix.sizeimage);
            struct tars_pcode code;
            ck_assert_int_eq(decode_code(&c, &b, &code), 0);
            ck_assert_uint_eq(code.sequence, b.sequence);
        }
        q(&c, &b);
    }
    cam_close(&c);
}
END_TEST

START_TEST(test_unplug_and_replug)
{
    struct cam c;
    struct v4l2_buffer b;
    int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    cam_start(&c, CAM_UNPLUG, V4L2_PIX_FMT_YUYV, 320, 240, 4, O_NONBLOCK);
    uint32_t last = 0;
    int frames = 0, rc;
    struct pollfd p = {.fd = c.fd, .events = POLLIN};
    for (;;) { /* frames until the device goes */
        ck_assert_int_eq(poll(&p, 1, 2000), 1);
        memset(&b, 0, sizeof b);
        b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        b.memory = V4L2_MEMORY_MMAP;
        if ((rc = xioctl(c.fd, VIDIOC_DQBUF, &b)) != 0)
            break;
        last = b.sequence;
        frames++;
        q(&c, &b);
    }
    ck_assert_int_eq(errno, ENODEV);
    ck_assert_int_ge(frames, 1);
    ck_assert_uint_le(last, UNPLUG_AFTER - 1); /* no frame with sequence >= N */
    /* as uvcvideo after a disconnect */
    ck_assert_uint_eq(p.revents & (POLLERR | POLLHUP), POLLERR | POLLHUP);
    struct v4l2_capability cap;
    ck_ioctl_err(c.fd, VIDIOC_QUERYCAP, &cap, ENODEV);
    ck_ioctl_err(c.fd, VIDIOC_QBUF, &b, ENODEV);
    ck_ioctl_err(c.fd, VIDIOC_STREAMOFF, &type, ENODEV);
    struct v4l2_buffer qb = {.index = 0, .type = V4L2_BUF_TYPE_VIDEO_CAPTURE, .memory = V4L2_MEMORY_MMAP};
    ck_ioctl_err(c.fd, VIDIOC_QUERYBUF, &qb, ENODEV);
    errno = 0;
    ck_assert_ptr_eq(mmap(NULL, c.len[0], PROT_READ, MAP_SHARED, c.fd, 0), MAP_FAILED);
    ck_assert_int_eq(errno, ENODEV);
    /* existing mappings stay valid (orphaned) */
    ck_assert_uint_le(((volatile uint8_t *)c.map[0])[0], 255);
    /* the node is gone: ENOENT until replug_after_ms */
    errno = 0;
    ck_assert_int_eq(open(CAM_UNPLUG, O_RDWR | O_NONBLOCK), -1);
    ck_assert_int_eq(errno, ENOENT);

    nap_ms(REPLUG_MS + 50);
    struct cam c2;
    cam_start(&c2, CAM_UNPLUG, V4L2_PIX_FMT_YUYV, 320, 240, 4, O_NONBLOCK); /* not busy */
    dq(&c2, &b);
    ck_assert_uint_eq(b.flags & V4L2_BUF_FLAG_ERROR, 0);
    ck_assert_uint_eq(b.sequence, 0);
    q(&c2, &b);
    /* the old fd stays dead; closing it is fine and leaves the new one alone */
    ck_ioctl_err(c.fd, VIDIOC_QUERYCAP, &cap, ENODEV);
    for (uint32_t i = 0; i < c.nbuf; i++)
        munmap(c.map[i], c.len[i]);
    ck_assert_int_eq(close(c.fd), 0);
    for (int i = 0; i < UNPLUG_AFTER + 5; i++) { /* unplug_after acts once per process */
        dq(&c2, &b);
        q(&c2, &b);
    }
    cam_close(&c2);
}
END_TEST

START_TEST(test_slow_dqbuf)
{
    struct cam c;
    cam_start(&c, CAM_SLOW, V4L2_PIX_FMT_GREY, 320, 240, 4, O_NONBLOCK);
    for (int i = 0; i < 3; i++) {
        struct pollfd p = {.fd = c.fd, .events = POLLIN};
        ck_assert_int_eq(poll(&p, 1, 2000), 1);
        struct v4l2_buffer b = {.type = V4L2_BUF_TYPE_VIDEO_CAPTURE, .memory = V4L2_MEMORY_MMAP};
        int64_t t0 = tars_mono_us();
        ck_ioctl_ok(c.fd, VIDIOC_DQBUF, &b);
        /* a lower bound on how long the call blocked: a property, not speed */
        ck_assert_int_ge(tars_mono_us() - t0, SLOW_DQBUF_US);
        q(&c, &b);
    }
    cam_close(&c);
}
END_TEST

START_TEST(test_not_a_capture_device)
{
    struct v4l2_capability cap;
    int fd = open(CAM_OUTPUT, O_RDWR | O_NONBLOCK);
    ck_assert_int_ge(fd, 0);
    ck_ioctl_ok(fd, VIDIOC_QUERYCAP, &cap);
    ck_assert_str_eq((char *)cap.card, "out");
    ck_assert_uint_eq(cap.device_caps & V4L2_CAP_VIDEO_CAPTURE, 0);
    ck_assert_uint_ne(cap.device_caps & V4L2_CAP_VIDEO_OUTPUT, 0);
    struct v4l2_fmtdesc fd0 = {.index = 0, .type = V4L2_BUF_TYPE_VIDEO_CAPTURE};
    ck_ioctl_err(fd, VIDIOC_ENUM_FMT, &fd0, EINVAL);
    struct v4l2_requestbuffers r = {
        .count = 2, .type = V4L2_BUF_TYPE_VIDEO_CAPTURE, .memory = V4L2_MEMORY_MMAP};
    ck_ioctl_err(fd, VIDIOC_REQBUFS, &r, EINVAL);
    ck_ioctl_err(fd, VIDIOC_QUERYCTRL, &r, ENOTTY);
    ck_assert_int_eq(close(fd), 0);
}
END_TEST

/* ---- image source ------------------------------------------------------------- */

/* The fixture PPM (P6, no comments, maxval 255). */
static uint8_t *load_ppm(const char *path, uint32_t *w, uint32_t *h)
{
    FILE *f = fopen(path, "rb");
    ck_assert_msg(f != NULL, "%s: %s", path, strerror(errno));
    int maxval = 0;
    ck_assert_int_eq(fscanf(f, "P6 %u %u %d", w, h, &maxval), 3);
    ck_assert_int_eq(maxval, 255);
    fgetc(f);
    size_t n = (size_t)*w * *h * 3;
    uint8_t *rgb = malloc(n);
    ck_assert_uint_eq(fread(rgb, 1, n, f), n);
    fclose(f);
    return rgb;
}

static uint8_t *load_jpeg(const char *path, uint32_t *w, uint32_t *h)
{
    FILE *f = fopen(path, "rb");
    ck_assert_msg(f != NULL, "%s: %s", path, strerror(errno));
    static uint8_t file[1 << 20];
    size_t len = fread(file, 1, sizeof file, f);
    fclose(f);
    tjhandle tj = tjInitDecompress();
    int iw, ih, sub, cs;
    ck_assert_int_eq(tjDecompressHeader3(tj, file, len, &iw, &ih, &sub, &cs), 0);
    uint8_t *rgb = malloc((size_t)iw * ih * 3);
    ck_assert_int_eq(tjDecompress2(tj, file, len, rgb, iw, iw * 3, ih, TJPF_RGB, 0), 0);
    tjDestroy(tj);
    *w = (uint32_t)iw;
    *h = (uint32_t)ih;
    return rgb;
}

/* One RGB24 frame of path at w x h, checked to carry its frame code. */
static uint8_t *grab_rgb(const char *path, uint32_t w, uint32_t h)
{
    struct cam c;
    struct v4l2_buffer b;
    cam_start(&c, path, V4L2_PIX_FMT_RGB24, w, h, 2, O_NONBLOCK);
    ck_assert_uint_eq(c.pix.width, w);
    ck_assert_uint_eq(c.pix.height, h);
    dq(&c, &b);
    struct tars_pcode code;
    ck_assert_int_eq(decode_code(&c, &b, &code), 0); /* the code is stamped on the image */
    ck_assert_uint_eq(code.sequence, b.sequence);
    uint8_t *rgb = malloc((size_t)w * h * 3);
    memcpy(rgb, c.map[b.index], (size_t)w * h * 3);
    q(&c, &b);
    cam_close(&c);
    return rgb;
}

/* Below the code rows, the frame is the picture exactly. */
static void assert_same_below_code(const uint8_t *frame, const uint8_t *pic, uint32_t w, uint32_t h)
{
    size_t row = (size_t)w * 3;
    for (uint32_t y = TARS_PCODE_ROWS; y < h; y++)
        ck_assert_msg(memcmp(frame + y * row, pic + y * row, row) == 0, "row %u differs", y);
}

START_TEST(test_image_ppm_native_size)
{
    uint32_t w, h;
    uint8_t *pic = load_ppm(TARS_TEST_IMAGES "/fruits_160x120.ppm", &w, &h);
    ck_assert_uint_eq(w, 160);
    uint8_t *frame = grab_rgb(CAM_IMAGE_PPM, w, h);
    assert_same_below_code(frame, pic, w, h);
    free(frame);
    free(pic);
}
END_TEST

START_TEST(test_image_jpeg_native_size)
{
    uint32_t w, h;
    uint8_t *pic = load_jpeg(TARS_TEST_IMAGES "/fruits_320x240.jpg", &w, &h);
    ck_assert_uint_eq(w, 320);
    uint8_t *frame = grab_rgb(CAM_IMAGE_JPEG, w, h);
    assert_same_below_code(frame, pic, w, h);
    free(frame);
    free(pic);
}
END_TEST

START_TEST(test_image_scaled_to_the_negotiated_size)
{
    uint32_t w, h;
    uint8_t *pic = load_ppm(TARS_TEST_IMAGES "/fruits_160x120.ppm", &w, &h);
    uint8_t *frame = grab_rgb(CAM_IMAGE_PPM, 320, 240); /* twice the picture */
    /* each 2x2 block of the frame averages to its picture pixel (bilinear) */
    double sum = 0;
    long n = 0;
    for (uint32_t y = TARS_PCODE_ROWS / 2; y < h; y++)
        for (uint32_t x = 0; x < w; x++)
            for (int k = 0; k < 3; k++) {
                const uint8_t *f0 = frame + ((size_t)(2 * y) * 320 + 2 * x) * 3 + k;
                double mean = (f0[0] + f0[3] + f0[320 * 3] + f0[320 * 3 + 3]) / 4.0;
                sum += fabs(mean - pic[((size_t)y * w + x) * 3 + k]);
                n++;
            }
    ck_assert_msg(sum / n < 8, "mean difference %.1f levels", sum / n);
    free(frame);
    free(pic);
}
END_TEST

TCase *v4l2emu_faults_tcase(void)
{
    TCase *t = tcase_create("faults");
    tcase_set_timeout(t, 30);
    tcase_add_test(t, test_fault_config_parse);
    tcase_add_test(t, test_drop_every);
    tcase_add_test(t, test_drop_random_is_seeded);
    tcase_add_test(t, test_late_and_jitter);
    tcase_add_test(t, test_error_every);
    tcase_add_test(t, test_unplug_and_replug);
    tcase_add_test(t, test_slow_dqbuf);
    tcase_add_test(t, test_not_a_capture_device);
    return t;
}

TCase *v4l2emu_image_tcase(void)
{
    TCase *t = tcase_create("image");
    tcase_set_timeout(t, 30);
    tcase_add_test(t, test_image_ppm_native_size);
    tcase_add_test(t, test_image_jpeg_native_size);
    tcase_add_test(t, test_image_scaled_to_the_negotiated_size);
    return t;
}
