/* Check suite of server/capture: the pure pairing decision on synthetic
 * timestamps, then V4L2 negotiation, streaming and stereo pairing against
 * the V4L2 emulator (firmware_shims/v4l2emu), which main() preloads by
 * re-executing itself with LD_PRELOAD and TARS_V4L2EMU set.
 *
 * Emulated devices (EMU_CONFIG below): video0 "left" and video1 "right"
 * 640x480 30 fps YUYV/RGB24/GREY, right 4 ms behind left; video2 320x240
 * offering only RGB24 and GREY; video3 offering MJPEG; video4..9 with faults
 * (FAULT_CONFIG). /dev/video7 is deliberately not configured.
 */
#include <check.h>
#include <errno.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "camera.h"
#include "pairing.h"
#include "stereo_capture.h"
#ifdef TARS_V4L2EMU_SO
#include "pattern_code.h"
#endif

#define EMU_CONFIG                                                                  \
    "/dev/video0?fps=30&width=640&height=480&formats=YUYV,RGB24,GREY&name=left;"    \
    "/dev/video1?fps=30&width=640&height=480&formats=YUYV,RGB24,GREY&name=right"    \
    "&phase_us=4000;"                                                               \
    "/dev/video2?fps=30&width=320&height=240&formats=RGB24,GREY&name=rgbgrey;"      \
    "/dev/video3?fps=30&width=640&height=480&formats=MJPEG,YUYV&name=jpeg;"         \
    FAULT_CONFIG

/* Faulty cameras (the emulator's fault keys, docs/v4l2emu.md): video4/5 a
 * pair whose right camera is unplugged after 20 frames and back 300 ms
 * later; video6 returns every 5th buffer flagged V4L2_BUF_FLAG_ERROR; video8
 * delivers each frame 700 ms after its timestamp; video9 is a video output
 * node, not a camera; video10 is the right camera of video0 delivering each
 * frame 40 ms (more than a period) after its exposure. */
#define FAULT_CONFIG                                                                \
    "/dev/video4?fps=30&name=uleft;"                                                \
    "/dev/video5?fps=30&name=uright&phase_us=4000&unplug_after=20&replug_after_ms=300;" \
    "/dev/video6?fps=60&name=err&error_every=5;"                                    \
    "/dev/video8?fps=30&name=late&late_us=700000;"                                  \
    "/dev/video10?fps=30&width=640&height=480&name=lateright&phase_us=4000&late_us=40000;" \
    "/dev/video9?caps=output&name=out"

#define PERIOD_30FPS_US 33333

/* ---------------------------------------------------------------- pairing */

START_TEST(pair_in_sync_streams_all_match)
{
    pairer_t p;
    pairer_init(&p, 16000);
    for (int k = 0; k < 10; k++) {
        int64_t t = (int64_t)k * PERIOD_30FPS_US, skew = 99;
        ck_assert_int_eq(pairer_offer(&p, PAIR_LEFT, t, &skew), PAIR_KEEP);
        ck_assert_int_eq(pairer_offer(&p, PAIR_RIGHT, t + 300, &skew), PAIR_MATCH);
        ck_assert_int_eq(skew, 300);
    }
    ck_assert_int_eq(p.pairs, 10);
    ck_assert_int_eq(p.unpaired[PAIR_LEFT] + p.unpaired[PAIR_RIGHT], 0);
}
END_TEST

START_TEST(pair_skew_is_right_minus_left_either_order)
{
    pairer_t p;
    pairer_init(&p, 16000);
    int64_t skew = 0;
    /* right arrives first, left 5 ms later: right - left = -5000 */
    ck_assert_int_eq(pairer_offer(&p, PAIR_RIGHT, 100000, &skew), PAIR_KEEP);
    ck_assert_int_eq(pairer_offer(&p, PAIR_LEFT, 105000, &skew), PAIR_MATCH);
    ck_assert_int_eq(skew, -5000);
    /* exactly at the tolerance still pairs */
    ck_assert_int_eq(pairer_offer(&p, PAIR_LEFT, 200000, &skew), PAIR_KEEP);
    ck_assert_int_eq(pairer_offer(&p, PAIR_RIGHT, 216000, &skew), PAIR_MATCH);
    ck_assert_int_eq(skew, 16000);
    /* one microsecond beyond does not */
    ck_assert_int_eq(pairer_offer(&p, PAIR_LEFT, 300000, &skew), PAIR_KEEP);
    ck_assert_int_eq(pairer_offer(&p, PAIR_RIGHT, 316001, &skew), PAIR_KEEP);
    ck_assert_int_eq(p.unpaired[PAIR_LEFT], 1);
    ck_assert_int_eq(p.pairs, 2);
}
END_TEST

START_TEST(pair_missing_frame_counts_unpaired)
{
    pairer_t p;
    pairer_init(&p, 16000);
    const int64_t P = PERIOD_30FPS_US;
    ck_assert_int_eq(pairer_offer(&p, PAIR_LEFT, 0, NULL), PAIR_KEEP);
    ck_assert_int_eq(pairer_offer(&p, PAIR_RIGHT, 1000, NULL), PAIR_MATCH);
    /* right frame 1 lost by the driver: left 1 waits in the window until
     * right 2 shows that its partner can no longer come */
    ck_assert_int_eq(pairer_offer(&p, PAIR_LEFT, P, NULL), PAIR_KEEP);
    ck_assert_int_eq(pairer_offer(&p, PAIR_LEFT, 2 * P, NULL), PAIR_KEEP);
    ck_assert_int_eq(pairer_offer(&p, PAIR_RIGHT, 2 * P + 1000, NULL), PAIR_MATCH);
    ck_assert_int_eq(p.unpaired[PAIR_LEFT], 1);
    ck_assert_int_eq(pairer_pending(&p), 0);
    ck_assert_int_eq(p.pairs, 2);
    ck_assert_int_eq(p.unpaired[PAIR_RIGHT], 0);
}
END_TEST

START_TEST(pair_too_old_frames_are_dropped_not_matched)
{
    pairer_t p;
    pairer_init(&p, 10000);
    /* pending left at 100 ms; a right frame from 50 ms can never pair */
    ck_assert_int_eq(pairer_offer(&p, PAIR_LEFT, 100000, NULL), PAIR_KEEP);
    ck_assert_int_eq(pairer_offer(&p, PAIR_RIGHT, 50000, NULL), PAIR_DISCARD);
    ck_assert_int_eq(p.unpaired[PAIR_RIGHT], 1);
    /* a right frame from 150 ms makes the pending left hopeless: it is
     * dropped and the right frame waits instead */
    ck_assert_int_eq(pairer_offer(&p, PAIR_RIGHT, 150000, NULL), PAIR_KEEP);
    ck_assert_int_eq(p.unpaired[PAIR_LEFT], 1);
    ck_assert(p.n[PAIR_LEFT] == 0 && p.n[PAIR_RIGHT] == 1 && p.pending_us[PAIR_RIGHT][0] == 150000);
    ck_assert_int_eq(pairer_offer(&p, PAIR_LEFT, 155000, NULL), PAIR_MATCH);
    pairer_flush(&p);
    ck_assert_int_eq(p.unpaired[PAIR_LEFT] + p.unpaired[PAIR_RIGHT], 2); /* nothing pending */
    ck_assert_int_eq(pairer_offer(&p, PAIR_LEFT, 200000, NULL), PAIR_KEEP);
    pairer_flush(&p);
    ck_assert_int_eq(p.unpaired[PAIR_LEFT], 2);
}
END_TEST

/* Two synthetic 30 fps streams with a phase offset, jitter and random
 * drops, merged in timestamp order like the capture loop does. Every frame
 * whose partner survived must pair; everything else is counted unpaired. */
START_TEST(pair_random_drops_match_brute_force)
{
    const int64_t P = PERIOD_30FPS_US, tol = P / 2;
    const int64_t phases[] = {0, 4000, -7000, 12000};
    uint32_t lcg = 12345u + (uint32_t)_i;
    int64_t phase = phases[_i];
    enum { N = 600 };
    bool alive[2][N];
    int64_t ts[2][N];
    int expected_pairs = 0, frames = 0;
    for (int k = 0; k < N; k++) {
        for (int e = 0; e < 2; e++) {
            lcg = lcg * 1664525u + 1013904223u;
            alive[e][k] = (lcg >> 24) % 10 != 0; /* ~10 % of frames lost */
            lcg = lcg * 1664525u + 1013904223u;
            int64_t jitter = (int64_t)((lcg >> 16) % 1001) - 500; /* ±0.5 ms */
            ts[e][k] = 1000000 + (int64_t)k * P + (e == PAIR_RIGHT ? phase : 0) + jitter;
            frames += alive[e][k];
        }
        expected_pairs += alive[0][k] && alive[1][k];
    }
    pairer_t p;
    pairer_init(&p, tol);
    int i0 = 0, i1 = 0, matched = 0;
    while (i0 < N || i1 < N) {
        while (i0 < N && !alive[0][i0])
            i0++;
        while (i1 < N && !alive[1][i1])
            i1++;
        if (i0 >= N && i1 >= N)
            break;
        int e = (i1 >= N || (i0 < N && ts[0][i0] <= ts[1][i1])) ? PAIR_LEFT : PAIR_RIGHT;
        int k = e == PAIR_LEFT ? i0++ : i1++;
        int64_t skew = 0;
        if (pairer_offer(&p, e, ts[e][k], &skew) == PAIR_MATCH) {
            matched++;
            ck_assert_int_le(skew < 0 ? -skew : skew, tol);
            ck_assert_int_le(llabs(skew - phase), 1000); /* partner of the same period */
        }
    }
    pairer_flush(&p);
    ck_assert_int_eq(matched, expected_pairs);
    ck_assert_int_eq(p.pairs, expected_pairs);
    ck_assert_int_eq(p.unpaired[0] + p.unpaired[1], frames - 2 * expected_pairs);
}
END_TEST

/* One camera delivers every frame 40 ms after its exposure, more than a
 * 30 fps period: its frame t arrives after the other camera's t + P. Every
 * frame still pairs with its partner of the same exposure, the window
 * buffers are handed out without two pending frames sharing one. */
START_TEST(pair_late_camera_pairs_out_of_arrival_order)
{
    const int64_t P = PERIOD_30FPS_US, late = 40000;
    pairer_t p;
    pairer_init(&p, pairer_default_tolerance_us(30, 30));
    /* Arrival times: left k at kP, right k (exposed kP + 4 ms) at kP + 4 ms + late. */
    int next[2] = {0, 0}, matched = 0;
    enum { N = 300 };
    while (next[0] < N || next[1] < N) {
        int64_t arrive_l = next[0] * P, arrive_r = next[1] * P + 4000 + late;
        int e = next[1] >= N || (next[0] < N && arrive_l <= arrive_r) ? PAIR_LEFT : PAIR_RIGHT;
        int64_t ts = next[e] * P + (e == PAIR_RIGHT ? 4000 : 0);
        next[e]++;
        int64_t skew = 0;
        pair_verdict_t v = pairer_offer(&p, e, ts, &skew);
        ck_assert_int_ne(v, PAIR_DISCARD);
        if (v == PAIR_MATCH) {
            matched++;
            ck_assert_int_eq(skew, 4000);
        }
        for (int a = 0; a < p.n[e]; a++)
            for (int b = a + 1; b < p.n[e]; b++)
                ck_assert_int_ne(p.pending_slot[e][a], p.pending_slot[e][b]);
    }
    ck_assert_int_eq(matched, N);
    ck_assert_int_eq(p.unpaired[0] + p.unpaired[1], 0);
}
END_TEST

START_TEST(pair_default_tolerance_is_half_the_slower_period)
{
    ck_assert_int_eq(pairer_default_tolerance_us(30, 30), 16666);
    ck_assert_int_eq(pairer_default_tolerance_us(30, 15), 33333);
    ck_assert_int_eq(pairer_default_tolerance_us(0, 60), 8333);
    ck_assert_int_eq(pairer_default_tolerance_us(0, 0), 16666);
}
END_TEST

/* ------------------------------------------------------------ camera (emu) */
#ifdef TARS_V4L2EMU_SO

/* The emulator stamps each frame's sequence and timestamp into its top rows
 * (firmware_shims/v4l2emu/pattern_code.h): the image must be the frame its
 * metadata names, after every copy. */
static void assert_image_is_frame(const uint8_t *data, size_t size, uint32_t fourcc, uint32_t w, uint32_t h,
                                  uint32_t stride, uint32_t sequence, int64_t capture_us)
{
    struct tars_pcode code;
    int r = tars_pcode_decode(data, size, fourcc, w, h, stride, &code);
    ck_assert_msg(r == 0, "no frame code in the image: %s", strerror(-r));
    ck_assert_uint_eq(code.sequence, sequence);
    ck_assert_int_eq(code.timestamp_us, capture_us);
}


static camera_t *open_cam(const char *name, const char *spec, uint32_t w, uint32_t h, const uint32_t *fourccs,
                          char *err, size_t errlen)
{
    camera_config_t cfg;
    camera_config_default(&cfg);
    cfg.width = w;
    cfg.height = h;
    if (fourccs) {
        memset(cfg.fourcc, 0, sizeof cfg.fourcc);
        for (int i = 0; fourccs[i] && i < CAMERA_MAX_FOURCC; i++)
            cfg.fourcc[i] = fourccs[i];
    }
    return camera_create(name, spec, &cfg, err, errlen);
}

/* Blocks (poll, 2 s) until the camera hands out a frame. */
static int next_frame(camera_t *cam, camera_frame_t *f)
{
    for (int tries = 0; tries < 20; tries++) {
        int r = camera_dequeue(cam, f);
        if (r != -EAGAIN)
            return r;
        struct pollfd pfd = {.fd = camera_fd(cam), .events = POLLIN};
        if (poll(&pfd, 1, 100) < 0)
            return -errno;
    }
    return -ETIMEDOUT;
}

static void check_format(const uint32_t *pref, const char *spec, uint32_t w, uint32_t h, uint32_t want,
                         uint32_t bpp)
{
    char err[256];
    camera_t *cam = open_cam("test", spec, w, h, pref, err, sizeof err);
    ck_assert_msg(cam != NULL, "%s", err);
    camera_format_t fmt;
    camera_get_format(cam, &fmt);
    char a[5], b[5];
    ck_assert_msg(fmt.fourcc == want, "chose %s, expected %s", camera_fourcc_str(fmt.fourcc, a),
                  camera_fourcc_str(want, b));
    ck_assert_uint_eq(fmt.width, w);
    ck_assert_uint_eq(fmt.height, h);
    ck_assert_uint_ge(fmt.stride, w * bpp);
    ck_assert_uint_ge(fmt.buffers, 2);
    ck_assert_int_eq(camera_state(cam), CAMERA_READY);
    /* a frame really comes in that format: a full image of stride*height */
    ck_assert_int_eq(camera_start(cam), 0);
    camera_frame_t f;
    ck_assert_int_eq(next_frame(cam, &f), 0);
    ck_assert_uint_eq(f.fourcc, want);
    ck_assert_uint_ge(f.bytesused, (size_t)fmt.stride * h);
    assert_image_is_frame(f.data, f.bytesused, f.fourcc, f.width, f.height, f.stride, f.sequence, f.capture_us);
    ck_assert_int_eq(camera_requeue(cam, &f), 0);
    ck_assert_int_eq(camera_stop(cam), 0);
    camera_destroy(cam);
}

START_TEST(format_preference_order_is_honoured)
{
    const uint32_t yuyv_first[] = {V4L2_PIX_FMT_YUYV, V4L2_PIX_FMT_RGB24, 0};
    const uint32_t mjpeg_then_rgb[] = {V4L2_PIX_FMT_MJPEG, V4L2_PIX_FMT_RGB24, V4L2_PIX_FMT_YUYV, 0};
    const uint32_t grey_first[] = {V4L2_PIX_FMT_GREY, V4L2_PIX_FMT_YUYV, 0};
    check_format(yuyv_first, "v4l2:/dev/video0", 640, 480, V4L2_PIX_FMT_YUYV, 2);
    check_format(mjpeg_then_rgb, "v4l2:/dev/video0", 640, 480, V4L2_PIX_FMT_RGB24, 3);
    check_format(grey_first, "v4l2:/dev/video0", 640, 480, V4L2_PIX_FMT_GREY, 1);
    /* the default list (YUYV, MJPEG, GREY, RGB24) on a device without YUYV */
    check_format(NULL, "v4l2:/dev/video2", 320, 240, V4L2_PIX_FMT_GREY, 1);
}
END_TEST

START_TEST(format_mjpeg_frames_are_whole_jpegs)
{
    char err[256];
    const uint32_t mjpeg[] = {V4L2_PIX_FMT_MJPEG, V4L2_PIX_FMT_YUYV, 0};
    camera_t *cam = open_cam("jpeg", "v4l2:/dev/video3", 640, 480, mjpeg, err, sizeof err);
    ck_assert_msg(cam != NULL, "%s", err);
    camera_format_t fmt;
    camera_get_format(cam, &fmt);
    ck_assert_uint_eq(fmt.fourcc, V4L2_PIX_FMT_MJPEG);
    ck_assert_uint_eq(fmt.stride, 0); /* compressed: no rows */
    ck_assert_int_eq(camera_start(cam), 0);
    for (int i = 0; i < 3; i++) {
        camera_frame_t f;
        ck_assert_int_eq(next_frame(cam, &f), 0);
        ck_assert_uint_gt(f.bytesused, 4);
        ck_assert_uint_le(f.bytesused, fmt.frame_bytes);
        /* SOI at the start; the image is complete, not a fixed-size blob */
        ck_assert_uint_eq(f.data[0], 0xFF);
        ck_assert_uint_eq(f.data[1], 0xD8);
        ck_assert_int_eq(camera_requeue(cam, &f), 0);
    }
    camera_destroy(cam);
}
END_TEST

START_TEST(format_unsupported_size_lists_what_is_offered)
{
    char err[256] = "";
    const uint32_t yuyv[] = {V4L2_PIX_FMT_YUYV, 0};
    camera_t *cam = open_cam("left", "v4l2:/dev/video0", 1024, 768, yuyv, err, sizeof err);
    ck_assert_ptr_null(cam);
    ck_assert_msg(strstr(err, "left camera v4l2:/dev/video0: S_FMT: YUYV 1024x768 not offered; ") == err,
                  "%s", err);
    ck_assert_msg(strstr(err, "the device offers only YUYV ") != NULL, "%s", err);
    ck_assert_msg(strstr(err, "640x480") != NULL, "%s", err);
    /* the list of what is offered does not claim the size that failed */
    const char *offers = strstr(err, "offers only");
    ck_assert_msg(offers && strstr(offers, "1024x768") == NULL, "%s", err);
    ck_assert_ptr_null(strchr(err, '\n'));
}
END_TEST

START_TEST(format_unsupported_fourcc_lists_what_is_offered)
{
    char err[256] = "";
    const uint32_t want[] = {V4L2_PIX_FMT_MJPEG, V4L2_PIX_FMT_YUYV, 0};
    camera_t *cam = open_cam("aux", "v4l2:/dev/video2", 320, 240, want, err, sizeof err);
    ck_assert_ptr_null(cam);
    ck_assert_str_eq(err, "aux camera v4l2:/dev/video2: S_FMT: none of MJPG, YUYV offered; "
                          "the device offers only RGB3, GREY");
}
END_TEST

START_TEST(unconfigured_device_is_named_in_the_error)
{
    char err[256] = "";
    camera_t *cam = open_cam("left", "v4l2:/dev/video7", 640, 480, NULL, err, sizeof err);
    ck_assert_ptr_null(cam);
    ck_assert_str_eq(err, "left camera v4l2:/dev/video7: open: No such file or directory");
    cam = open_cam("left", "usb:1234:5678", 640, 480, NULL, err, sizeof err);
    ck_assert_ptr_null(cam);
    ck_assert_str_eq(err, "left camera usb:1234:5678: spec: expected v4l2:/dev/videoN");
    camera_destroy(NULL);
}
END_TEST

START_TEST(stream_sequence_and_timestamps_increase)
{
    char err[256];
    camera_t *cam = open_cam("left", "v4l2:/dev/video0", 640, 480, NULL, err, sizeof err);
    ck_assert_msg(cam != NULL, "%s", err);
    ck_assert_int_eq(camera_start(cam), 0);
    ck_assert_int_eq(camera_state(cam), CAMERA_STREAMING);
    enum { N = 20 };
    camera_frame_t prev = {0};
    int64_t first_us = 0, gaps = 0;
    for (int i = 0; i < N; i++) {
        camera_frame_t f;
        int r = next_frame(cam, &f);
        ck_assert_msg(r == 0, "frame %d: %s", i, strerror(-r));
        ck_assert_uint_eq(f.width, 640);
        ck_assert_uint_eq(f.height, 480);
        ck_assert_uint_eq(f.fourcc, V4L2_PIX_FMT_YUYV);
        ck_assert_int_le(f.capture_us, f.dequeue_us);
        if (i == 0) {
            first_us = f.capture_us;
        } else {
            ck_assert_uint_gt(f.sequence, prev.sequence);
            ck_assert_int_gt(f.capture_us, prev.capture_us);
            gaps += f.sequence - prev.sequence - 1;
        }
        /* a buffer handed back twice is refused */
        ck_assert_int_eq(camera_requeue(cam, &f), 0);
        ck_assert_int_eq(camera_requeue(cam, &f), -EINVAL);
        prev = f;
    }
    /* timestamps spaced by about one frame period per sequence step (loose:
     * a property of the stamps, not of how fast this machine ran) */
    double per_step = (double)(prev.capture_us - first_us) / (double)(N - 1 + gaps);
    ck_assert_msg(per_step > PERIOD_30FPS_US * 0.8 && per_step < PERIOD_30FPS_US * 1.2,
                  "%.0f us between frames at 30 fps", per_step);
    camera_stats_t st;
    camera_get_stats(cam, &st);
    ck_assert_int_eq(st.frames, N);
    ck_assert_int_eq(st.sequence_gaps, gaps);
    ck_assert_int_eq(st.clock_fallbacks, 0); /* the emulator stamps CLOCK_MONOTONIC */

    /* stop, start again, and reopen: the camera keeps working */
    ck_assert_int_eq(camera_stop(cam), 0);
    ck_assert_int_eq(camera_state(cam), CAMERA_READY);
    ck_assert_int_eq(camera_start(cam), 0);
    camera_frame_t f;
    ck_assert_int_eq(next_frame(cam, &f), 0);
    ck_assert_int_eq(camera_requeue(cam, &f), 0);
    ck_assert_int_eq(camera_reopen(cam, err, sizeof err), 0);
    ck_assert_int_eq(camera_state(cam), CAMERA_READY);
    ck_assert_int_eq(camera_start(cam), 0);
    ck_assert_int_eq(next_frame(cam, &f), 0);
    ck_assert_int_eq(camera_requeue(cam, &f), 0);
    camera_destroy(cam);
}
END_TEST

START_TEST(stream_held_buffers_show_as_sequence_gaps)
{
    char err[256];
    camera_config_t cfg;
    camera_config_default(&cfg);
    cfg.buffers = 3;
    camera_t *cam = camera_create("left", "v4l2:/dev/video0", &cfg, err, sizeof err);
    ck_assert_msg(cam != NULL, "%s", err);
    camera_format_t fmt;
    camera_get_format(cam, &fmt);
    ck_assert_int_eq(camera_start(cam), 0);
    /* hold every buffer: the driver has nowhere to write and drops frames */
    camera_frame_t held[8];
    for (uint32_t i = 0; i < fmt.buffers; i++)
        ck_assert_int_eq(next_frame(cam, &held[i]), 0);
    struct timespec nap = {0, 300 * 1000000L};
    while (nanosleep(&nap, &nap) != 0)
        ;
    for (uint32_t i = 0; i < fmt.buffers; i++)
        ck_assert_int_eq(camera_requeue(cam, &held[i]), 0);
    camera_frame_t f;
    ck_assert_int_eq(next_frame(cam, &f), 0);
    uint32_t jump = f.sequence - held[fmt.buffers - 1].sequence - 1;
    ck_assert_uint_gt(jump, 0);
    camera_stats_t st;
    camera_get_stats(cam, &st);
    ck_assert_int_eq(st.sequence_gaps, jump);
    ck_assert_int_eq(camera_requeue(cam, &f), 0);
    camera_destroy(cam);
}
END_TEST

/* ------------------------------------------------------------ stereo (emu) */

typedef struct rig {
    camera_t *left, *right;
    stereo_capture_t *sc;
} rig_t;

static void rig_open_on(rig_t *r, const char *left, const char *right, const stereo_config_t *cfg)
{
    char err[256];
    r->left = open_cam("left", left, 640, 480, NULL, err, sizeof err);
    ck_assert_msg(r->left != NULL, "%s", err);
    r->right = open_cam("right", right, 640, 480, NULL, err, sizeof err);
    ck_assert_msg(r->right != NULL, "%s", err);
    r->sc = stereo_capture_create(r->left, r->right, cfg, err, sizeof err);
    ck_assert_msg(r->sc != NULL, "%s", err);
}

static void rig_open(rig_t *r, int64_t tolerance_us)
{
    stereo_config_t cfg;
    stereo_config_default(&cfg);
    cfg.tolerance_us = tolerance_us;
    rig_open_on(r, "v4l2:/dev/video0", "v4l2:/dev/video1", &cfg);
}

static void rig_close(rig_t *r)
{
    stereo_capture_destroy(r->sc);
    camera_destroy(r->left);
    camera_destroy(r->right);
}

static uint64_t checksum(const stereo_image_t *img)
{
    uint64_t h = 1469598103934665603ull;
    for (size_t i = 0; i < img->size; i += 61)
        h = (h ^ img->data[i]) * 1099511628211ull;
    return h ^ (uint64_t)img->capture_us ^ ((uint64_t)img->sequence << 32);
}

START_TEST(stereo_pairs_within_tolerance)
{
    rig_t r;
    rig_open(&r, 0);
    stereo_stats_t st;
    stereo_capture_stats(r.sc, &st);
    ck_assert_int_eq(st.tolerance_us, 16666); /* half a 30 fps period by default */
    int64_t prev_id = 0, prev_left = 0;
    for (int i = 0; i < 40; i++) {
        const stereo_pair_t *p;
        int rc = stereo_capture_wait(r.sc, 2000, &p);
        ck_assert_msg(rc == 0, "pair %d: %s", i, strerror(-rc));
        ck_assert_int_le(llabs(p->skew_us), st.tolerance_us);
        ck_assert_int_eq(p->skew_us, p->right.capture_us - p->left.capture_us);
        ck_assert_int_gt(p->skew_us, 0); /* the right camera runs 4 ms behind */
        ck_assert_int_gt(p->pair_id, prev_id);
        ck_assert_int_gt(p->left.capture_us, prev_left);
        ck_assert_int_ge(p->paired_us, p->left.dequeue_us);
        ck_assert_int_ge(p->paired_us, p->right.dequeue_us);
        ck_assert_uint_eq(p->left.width, 640);
        ck_assert_uint_eq(p->right.height, 480);
        ck_assert_uint_eq(p->left.size, (size_t)p->left.stride * 480);
        assert_image_is_frame(p->left.data, p->left.size, p->left.fourcc, p->left.width, p->left.height,
                              p->left.stride, p->left.sequence, p->left.capture_us);
        assert_image_is_frame(p->right.data, p->right.size, p->right.fourcc, p->right.width, p->right.height,
                              p->right.stride, p->right.sequence, p->right.capture_us);
        /* a second wait without release is refused, not a silent swap */
        const stereo_pair_t *q;
        ck_assert_int_eq(stereo_capture_wait(r.sc, 0, &q), -EBUSY);
        prev_id = p->pair_id;
        prev_left = p->left.capture_us;
        ck_assert_int_eq(stereo_capture_release(r.sc, p), 0);
        ck_assert_int_eq(stereo_capture_release(r.sc, p), -EINVAL);
    }
    stereo_capture_stats(r.sc, &st);
    ck_assert(st.running);
    ck_assert_int_ge(st.pairs, 40);
    ck_assert_int_eq(st.taken, 40);
    ck_assert_int_le(st.skew_us_max, st.tolerance_us);
    ck_assert_int_ge(st.copy.count, 80);
    ck_assert_int_ge(st.dequeue_to_ready.count, 40);
    /* a frame of each camera at most is left over when streaming starts;
     * beyond that, only the partners of frames the driver skipped (a
     * capture thread starved past the queue's depth on a loaded machine:
     * the sequence gaps say so) */
    ck_assert_msg(st.unpaired[0] + st.unpaired[1] <=
                      2 + st.left.sequence_gaps + st.right.sequence_gaps,
                  "%lld + %lld unpaired, sequence gaps %lld + %lld", (long long)st.unpaired[0],
                  (long long)st.unpaired[1], (long long)st.left.sequence_gaps,
                  (long long)st.right.sequence_gaps);
    ck_assert_int_eq(st.left.error_frames + st.right.error_frames, 0);
    /* over > 1 s of streaming the measured rate is the configured one */
    ck_assert_msg(st.left.fps > 24 && st.left.fps < 36, "left fps %.1f", st.left.fps);
    stereo_capture_stop(r.sc);
    const stereo_pair_t *p;
    int rc;
    while ((rc = stereo_capture_wait(r.sc, 100, &p)) == 0)
        stereo_capture_release(r.sc, p); /* a pair formed before stop may remain */
    ck_assert_int_eq(rc, -ESHUTDOWN);
    rig_close(&r);
}
END_TEST

/* The emulator's late_us=40000 on the right camera (issue 14: 0 pairs
 * forever, no fault): the pairs form, with the right images of the same
 * exposure, and no pairing fault is reported. */
START_TEST(stereo_late_camera_still_pairs)
{
    rig_t r;
    stereo_config_t cfg;
    stereo_config_default(&cfg);
    rig_open_on(&r, "v4l2:/dev/video0", "v4l2:/dev/video10", &cfg);
    for (int i = 0; i < 20; i++) {
        const stereo_pair_t *p;
        int rc = stereo_capture_wait(r.sc, 3000, &p);
        ck_assert_msg(rc == 0, "pair %d: %s", i, strerror(-rc));
        ck_assert_int_eq(p->skew_us, p->right.capture_us - p->left.capture_us);
        ck_assert_int_le(llabs(p->skew_us - 4000), 1000);
        assert_image_is_frame(p->right.data, p->right.size, p->right.fourcc, p->right.width,
                              p->right.height, p->right.stride, p->right.sequence,
                              p->right.capture_us);
        assert_image_is_frame(p->left.data, p->left.size, p->left.fourcc, p->left.width,
                              p->left.height, p->left.stride, p->left.sequence,
                              p->left.capture_us);
        ck_assert_int_eq(stereo_capture_release(r.sc, p), 0);
    }
    stereo_stats_t st;
    stereo_capture_stats(r.sc, &st);
    ck_assert_int_ge(st.pairs, 20);
    ck_assert_msg(strstr(st.error_msg, "pairing") == NULL, "%s", st.error_msg);
    rig_close(&r);
}
END_TEST

START_TEST(stereo_phase_beyond_tolerance_is_unpaired)
{
    rig_t r;
    rig_open(&r, 2000); /* the 4 ms phase is beyond a 2 ms tolerance */
    const stereo_pair_t *p;
    ck_assert_int_eq(stereo_capture_wait(r.sc, 1000, &p), -ETIMEDOUT);
    /* Both cameras stream and nothing pairs: after 30 frame periods the
     * status names a pairing fault (issue 14: it said nothing). */
    stereo_stats_t st;
    for (int i = 0; i < 40; i++) {
        stereo_capture_stats(r.sc, &st);
        if (strstr(st.error_msg, "pairing"))
            break;
        usleep(50000);
    }
    ck_assert_msg(strstr(st.error_msg, "pairing: no stereo pair"), "error_msg '%s'", st.error_msg);
    ck_assert_int_ne(st.error, 0);
    ck_assert_int_eq(st.pairs, 0);
    ck_assert_int_ge(st.unpaired[0] + st.unpaired[1], 30); /* ~60 frames in 1 s */
    ck_assert_int_ge(st.left.frames, 15);
    ck_assert_int_ge(st.right.frames, 15);
    rig_close(&r);
}
END_TEST

START_TEST(stereo_slow_publisher_gets_latest_pair)
{
    rig_t r;
    rig_open(&r, 0);
    const stereo_pair_t *p;
    ck_assert_int_eq(stereo_capture_wait(r.sc, 2000, &p), 0);
    for (int round = 0; round < 3; round++) {
        /* publishing "takes" 300 ms while the pair is held: it must stay
         * intact, and capture must keep going meanwhile */
        uint64_t sum_l = checksum(&p->left), sum_r = checksum(&p->right);
        int64_t id = p->pair_id, dropped = p->dropped;
        stereo_stats_t before;
        stereo_capture_stats(r.sc, &before);
        struct timespec nap = {0, 300 * 1000000L};
        while (nanosleep(&nap, &nap) != 0)
            ;
        ck_assert_uint_eq(checksum(&p->left), sum_l);
        ck_assert_uint_eq(checksum(&p->right), sum_r);
        ck_assert_int_eq(p->pair_id, id);
        assert_image_is_frame(p->left.data, p->left.size, p->left.fourcc, p->left.width, p->left.height,
                              p->left.stride, p->left.sequence, p->left.capture_us);
        ck_assert_int_eq(stereo_capture_release(r.sc, p), 0);

        stereo_stats_t mid;
        stereo_capture_stats(r.sc, &mid);
        ck_assert_int_gt(mid.pairs, before.pairs); /* capture did not stall */
        ck_assert_int_eq(stereo_capture_wait(r.sc, 2000, &p), 0);
        /* no queue: the pair we get is at least as new as any pair formed
         * before we asked, and every pair in between was dropped */
        ck_assert_int_ge(p->pair_id, mid.pairs);
        ck_assert_int_gt(p->pair_id, id + 1);
        ck_assert_int_eq(p->dropped - dropped, p->pair_id - id - 1);
    }
    stereo_stats_t st;
    stereo_capture_stats(r.sc, &st);
    ck_assert_int_ge(st.dropped, 3);
    ck_assert_int_eq(st.left.error_frames + st.right.error_frames, 0);
    /* buffers go back right after the copy: a slow publisher never makes
     * the driver drop a frame */
    ck_assert_int_eq(st.left.sequence_gaps + st.right.sequence_gaps, 0);
    ck_assert_int_eq(stereo_capture_release(r.sc, p), 0);
    rig_close(&r);
}
END_TEST

START_TEST(stereo_needs_two_ready_cameras)
{
    char err[256];
    camera_t *left = open_cam("left", "v4l2:/dev/video0", 640, 480, NULL, err, sizeof err);
    ck_assert_msg(left != NULL, "%s", err);
    ck_assert_ptr_null(stereo_capture_create(left, left, NULL, err, sizeof err));
    ck_assert_str_eq(err, "stereo capture: needs two distinct cameras");
    camera_t *right = open_cam("right", "v4l2:/dev/video1", 640, 480, NULL, err, sizeof err);
    ck_assert_msg(right != NULL, "%s", err);
    ck_assert_int_eq(camera_start(right), 0);
    ck_assert_ptr_null(stereo_capture_create(left, right, NULL, err, sizeof err));
    ck_assert_str_eq(err, "stereo capture: right camera v4l2:/dev/video1: is streaming, expected ready");
    stereo_capture_destroy(NULL);
    camera_destroy(left);
    camera_destroy(right);
}
END_TEST

/* ------------------------------------------------------------ faults (emu) */

/* --probe-open: what a second process sees when it opens a camera. */
static int probe_open(const char *path)
{
    char spec[300], err[256] = "";
    snprintf(spec, sizeof spec, "v4l2:%s", path);
    camera_t *cam = open_cam("probe", spec, 640, 480, NULL, err, sizeof err);
    printf("%s\n", cam ? "opened" : err);
    camera_destroy(cam);
    return cam ? 0 : 1;
}

START_TEST(fault_not_a_capture_device_is_named)
{
    char err[256] = "";
    ck_assert_ptr_null(open_cam("aux", "v4l2:/dev/video9", 640, 480, NULL, err, sizeof err));
    ck_assert_str_eq(err, "aux camera v4l2:/dev/video9: QUERYCAP: out (tars-v4l2emu) is a video "
                          "output device, not a camera");
}
END_TEST

START_TEST(fault_busy_device_is_named)
{
    char err[256];
    camera_t *cam = open_cam("left", "v4l2:/dev/video0", 640, 480, NULL, err, sizeof err);
    ck_assert_msg(cam != NULL, "%s", err);
    ck_assert_int_eq(camera_start(cam), 0);
    /* another process opens the camera this one streams from */
    int p[2];
    ck_assert_int_eq(pipe(p), 0);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_adddup2(&fa, p[1], 1);
    posix_spawn_file_actions_addclose(&fa, p[0]);
    char *argv[] = {"test_capture", "--probe-open", "/dev/video0", NULL};
    extern char **environ;
    pid_t pid;
    ck_assert_int_eq(posix_spawn(&pid, "/proc/self/exe", &fa, NULL, argv, environ), 0);
    posix_spawn_file_actions_destroy(&fa);
    close(p[1]);
    char out[300] = "";
    ssize_t n = read(p[0], out, sizeof out - 1);
    close(p[0]);
    int st;
    ck_assert_int_eq(waitpid(pid, &st, 0), pid);
    ck_assert_int_gt(n, 0);
    out[n] = '\0';
    ck_assert_str_eq(out, "probe camera v4l2:/dev/video0: REQBUFS: busy: another process is "
                          "streaming from it\n");
    ck_assert(WIFEXITED(st) && WEXITSTATUS(st) == 1);
    camera_destroy(cam);
}
END_TEST

START_TEST(fault_error_frames_are_counted_and_skipped)
{
    char err[256];
    camera_t *cam = open_cam("err", "v4l2:/dev/video6", 640, 480, NULL, err, sizeof err);
    ck_assert_msg(cam != NULL, "%s", err);
    ck_assert_int_eq(camera_start(cam), 0);
    for (int i = 0; i < 20; i++) {
        camera_frame_t f;
        ck_assert_int_eq(next_frame(cam, &f), 0);
        /* only whole, good frames are handed out */
        ck_assert_uint_eq(f.bytesused, (size_t)f.stride * f.height);
        assert_image_is_frame(f.data, f.bytesused, f.fourcc, f.width, f.height, f.stride, f.sequence,
                              f.capture_us);
        ck_assert_int_eq(camera_requeue(cam, &f), 0);
    }
    camera_stats_t st;
    camera_get_stats(cam, &st);
    ck_assert_int_eq(st.frames, 20);
    /* buffers 5, 10, 15, 20 of the 24 that held those 20 frames were flagged */
    ck_assert_int_eq(st.error_frames, 4);
    ck_assert_int_eq(st.state, CAMERA_STREAMING);
    camera_destroy(cam);
}
END_TEST

START_TEST(fault_watchdog_marks_a_late_camera_stalled)
{
    rig_t r;
    stereo_config_t cfg;
    stereo_config_default(&cfg);
    cfg.watchdog_ms = 300; /* the right camera's first frame comes 700 ms late */
    rig_open_on(&r, "v4l2:/dev/video0", "v4l2:/dev/video8", &cfg);
    stereo_stats_t st;
    bool stalled = false, back = false;
    for (int i = 0; i < 150 && !back; i++) {
        struct timespec nap = {0, 20 * 1000000L};
        nanosleep(&nap, NULL);
        stereo_capture_stats(r.sc, &st);
        ck_assert_int_eq(st.watchdog_us, 300000);
        if (st.right.state == CAMERA_STALLED) {
            stalled = true;
            ck_assert_int_eq(st.error, -ETIMEDOUT);
            ck_assert_str_eq(st.error_msg, "right camera v4l2:/dev/video8: stalled: no frame for 300 ms");
            ck_assert_int_eq(st.left.state, CAMERA_STREAMING);
        }
        back = stalled && st.right.state == CAMERA_STREAMING;
    }
    ck_assert_msg(stalled, "the right camera was never reported stalled");
    ck_assert_msg(back, "the right camera did not come back to streaming");
    ck_assert_int_gt(st.right.frames, 0);
    ck_assert_int_eq(st.error, 0); /* the fault is over */
    ck_assert_str_eq(st.error_msg, "");
    rig_close(&r);
}
END_TEST

START_TEST(fault_unplugged_camera_is_reopened)
{
    rig_t r;
    rig_open_on(&r, "v4l2:/dev/video4", "v4l2:/dev/video5", NULL);
    const stereo_pair_t *p;
    int64_t last_id = 0;
    stereo_stats_t st, gone, last_gone;
    stereo_capture_stats(r.sc, &st);
    ck_assert_int_eq(st.watchdog_us, 1000000); /* 1 s > 3 periods at 30 fps */
    /* pairs first; the right camera unplugs after 20 frames (~0.7 s) */
    ck_assert_int_eq(stereo_capture_wait(r.sc, 2000, &p), 0);
    last_id = p->pair_id;
    ck_assert_int_eq(stereo_capture_release(r.sc, p), 0);
    bool seen_gone = false, recovered = false;
    for (int i = 0; i < 300 && !recovered; i++) {
        if (stereo_capture_wait(r.sc, 20, &p) == 0) {
            ck_assert_int_gt(p->pair_id, last_id);
            last_id = p->pair_id;
            ck_assert_int_eq(stereo_capture_release(r.sc, p), 0);
        }
        stereo_capture_stats(r.sc, &st);
        ck_assert(st.running); /* the capture thread survives the unplug */
        if (st.right.state == CAMERA_GONE) {
            if (!seen_gone)
                gone = st;
            seen_gone = true;
            last_gone = st;
            ck_assert_int_eq(st.error, -ENODEV);
            ck_assert_str_eq(st.error_msg, "right camera v4l2:/dev/video5: unplugged (ENODEV); reopening");
            ck_assert_int_eq(st.left.state, CAMERA_STREAMING);
        }
        recovered = seen_gone && st.right.state == CAMERA_STREAMING && st.reopens[1] == 1;
    }
    ck_assert_msg(seen_gone, "the unplug was never reported");
    ck_assert_msg(recovered, "the right camera was not reopened");
    /* meanwhile the left camera kept streaming, its frames counted unpaired */
    ck_assert_int_gt(last_gone.left.frames, gone.left.frames);
    ck_assert_int_gt(last_gone.unpaired[0], gone.unpaired[0]);
    ck_assert_int_eq(st.error, 0);
    ck_assert_str_eq(st.error_msg, "");
    ck_assert_int_eq(st.reopens[0], 0);
    /* pairing resumes: ids keep increasing, skew back within tolerance */
    for (int i = 0; i < 10; i++) {
        ck_assert_int_eq(stereo_capture_wait(r.sc, 2000, &p), 0);
        ck_assert_int_gt(p->pair_id, last_id);
        last_id = p->pair_id;
        ck_assert_int_le(llabs(p->skew_us), st.tolerance_us);
        ck_assert_int_gt(p->skew_us, 0); /* 4 ms phase, as before the unplug */
        assert_image_is_frame(p->right.data, p->right.size, p->right.fourcc, p->right.width,
                              p->right.height, p->right.stride, p->right.sequence, p->right.capture_us);
        ck_assert_int_eq(stereo_capture_release(r.sc, p), 0);
    }
    rig_close(&r);
}
END_TEST

#endif /* TARS_V4L2EMU_SO */

static Suite *capture_suite(bool with_emulator)
{
    Suite *s = suite_create("capture");
    TCase *tc = tcase_create("pairing");
    tcase_add_test(tc, pair_in_sync_streams_all_match);
    tcase_add_test(tc, pair_skew_is_right_minus_left_either_order);
    tcase_add_test(tc, pair_missing_frame_counts_unpaired);
    tcase_add_test(tc, pair_too_old_frames_are_dropped_not_matched);
    tcase_add_loop_test(tc, pair_random_drops_match_brute_force, 0, 4);
    tcase_add_test(tc, pair_late_camera_pairs_out_of_arrival_order);
    tcase_add_test(tc, pair_default_tolerance_is_half_the_slower_period);
    suite_add_tcase(s, tc);
    if (!with_emulator)
        return s;
#ifdef TARS_V4L2EMU_SO

    tc = tcase_create("camera");
    tcase_set_timeout(tc, 30);
    tcase_add_test(tc, unconfigured_device_is_named_in_the_error);
    tcase_add_test(tc, format_preference_order_is_honoured);
    tcase_add_test(tc, format_mjpeg_frames_are_whole_jpegs);
    tcase_add_test(tc, format_unsupported_size_lists_what_is_offered);
    tcase_add_test(tc, format_unsupported_fourcc_lists_what_is_offered);
    tcase_add_test(tc, stream_sequence_and_timestamps_increase);
    tcase_add_test(tc, stream_held_buffers_show_as_sequence_gaps);
    suite_add_tcase(s, tc);

    tc = tcase_create("stereo");
    tcase_set_timeout(tc, 30);
    tcase_add_test(tc, stereo_needs_two_ready_cameras);
    tcase_add_test(tc, stereo_pairs_within_tolerance);
    tcase_add_test(tc, stereo_late_camera_still_pairs);
    tcase_add_test(tc, stereo_phase_beyond_tolerance_is_unpaired);
    tcase_add_test(tc, stereo_slow_publisher_gets_latest_pair);
    suite_add_tcase(s, tc);

    tc = tcase_create("faults");
    tcase_set_timeout(tc, 30);
    tcase_add_test(tc, fault_not_a_capture_device_is_named);
    tcase_add_test(tc, fault_busy_device_is_named);
    tcase_add_test(tc, fault_error_frames_are_counted_and_skipped);
    tcase_add_test(tc, fault_watchdog_marks_a_late_camera_stalled);
    tcase_add_test(tc, fault_unplugged_camera_is_reopened);
    suite_add_tcase(s, tc);
#endif
    return s;
}

int main(int argc, char **argv)
{
    if (argc > 1 && (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0)) {
        printf("usage: %s\n"
               "Check suite of server/capture: pairing logic, V4L2 negotiation and stereo capture.\n"
               "Loads the V4L2 emulator itself (LD_PRELOAD + TARS_V4L2EMU) and re-executes;\n"
               "CK_FORK, CK_RUN_CASE and CK_RUN_SUITE work as usual.\n"
               "--probe-open PATH (internal): camera_create on PATH in this process, print the error.\n",
               argv[0]);
        return 0;
    }
    bool with_emulator = false;
#ifdef TARS_V4L2EMU_SO
    if (argc == 3 && strcmp(argv[1], "--probe-open") == 0)
        return probe_open(argv[2]);
    const char *pre = getenv("LD_PRELOAD");
    if (!pre || !strstr(pre, TARS_V4L2EMU_SO)) {
        /* The emulator must be loaded before main() to interpose open/ioctl/
         * mmap/poll, so set the environment and start over. */
        setenv("LD_PRELOAD", TARS_V4L2EMU_SO, 1);
        setenv("TARS_V4L2EMU", EMU_CONFIG, 1);
        /* Our own camera namespace: a parallel run cannot make ours busy;
         * the --probe-open children inherit it and share our cameras. */
        char scope[64];
        snprintf(scope, sizeof scope, "test_capture-%d", (int)getpid());
        setenv("TARS_V4L2EMU_SCOPE", scope, 1);
        /* Under ASan the preloaded emulator links libasan but is not first
         * in the library list; tell ASan that is fine. Harmless otherwise. */
        const char *ao = getenv("ASAN_OPTIONS");
        char opts[512];
        snprintf(opts, sizeof opts, "%s%sverify_asan_link_order=0", ao ? ao : "",
                 ao && *ao ? ":" : "");
        setenv("ASAN_OPTIONS", opts, 1);
        execv("/proc/self/exe", argv);
        fprintf(stderr, "test_capture: re-exec with %s: %s\n", TARS_V4L2EMU_SO, strerror(errno));
        return 2;
    }
    with_emulator = true;
#else
    fprintf(stderr, "test_capture: built without the V4L2 emulator: device tests skipped\n");
#endif
    SRunner *sr = srunner_create(capture_suite(with_emulator));
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed ? 1 : 0;
}
