/* tars-server's own modules: configuration parsing (every error names its
 * file, line and key), socket-buffer advice, and the JPEG encoder (decoded
 * back, the picture must survive). */
#include <check.h>
#include <errno.h>
#include <linux/videodev2.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <turbojpeg.h>
#include <unistd.h>

#include "config.h"
#include "encode.h"
#include "lcm_buffers.h"
#include "check_main.h"
#include "not_regular.h"

static char tmp_path[64];

static const char *write_tmp(const char *text)
{
    strcpy(tmp_path, "/tmp/tars-cfg-XXXXXX");
    int fd = mkstemp(tmp_path);
    ck_assert_int_ge(fd, 0);
    ck_assert_int_eq(write(fd, text, strlen(text)), (ssize_t)strlen(text));
    close(fd);
    return tmp_path;
}

START_TEST(config_file_sets_every_key)
{
    server_config_t c;
    char err[512] = "";
    server_config_defaults(&c);
    const char *p = write_tmp("# robot site\n"
                              "left = v4l2:/dev/video2   # the left eye\n"
                              "right=v4l2:/dev/video3\n"
                              "\n"
                              "robot = serial:/dev/ttyUSB0?baud=115200\n"
                              "lcm = udpm://239.255.76.67:7667?ttl=0\n"
                              "width = 320\nheight = 240\nfps = 15\nbuffers = 6\n"
                              "format = rgb24\nencoding = jpeg\njpeg_quality = 70\n"
                              "pair_tolerance_us = 5000\nstatus_hz = 5\n"
                              "master = usb:1209:0001?serial=EMU0001\n"
                              "master_calib = /etc/tars/master.cal\n"
                              "teleop_max_age_ms = 5000\n");
    ck_assert_msg(server_config_load(&c, p, err, sizeof err) == 0, "%s", err);
    unlink(p);
    ck_assert_str_eq(c.left, "v4l2:/dev/video2");
    ck_assert_str_eq(c.right, "v4l2:/dev/video3");
    ck_assert_str_eq(c.robot, "serial:/dev/ttyUSB0?baud=115200");
    ck_assert_str_eq(c.lcm, "udpm://239.255.76.67:7667?ttl=0");
    ck_assert_int_eq(c.width, 320);
    ck_assert_int_eq(c.height, 240);
    ck_assert_int_eq(c.fps, 15);
    ck_assert_int_eq(c.buffers, 6);
    ck_assert_uint_eq(c.fourcc, V4L2_PIX_FMT_RGB24);
    ck_assert_int_eq(c.jpeg, 1);
    ck_assert_int_eq(c.jpeg_quality, 70);
    ck_assert_int_eq(c.pair_tolerance_us, 5000);
    ck_assert_double_eq(c.status_hz, 5.0);
    ck_assert_str_eq(c.master, "usb:1209:0001?serial=EMU0001");
    ck_assert_str_eq(c.master_calib, "/etc/tars/master.cal");
    ck_assert_int_eq(c.teleop_max_age_ms, 5000);
    ck_assert_int_eq(server_config_check(&c, err, sizeof err), 0);
}
END_TEST

/* Each bad line: the error names file:line and the key, and the config
 * before that line is kept as it was read. */
START_TEST(config_errors_name_file_line_key)
{
    static const struct {
        const char *text;
        int line;
        const char *needle;
    } cases[] = {
        {"fps = 30\nfsp = 30\n", 2, "unknown key 'fsp'"},
        {"width = wide\n", 1, "width"},
        {"left = usb:/dev/video0\n", 1, "left"},
        {"robot = /dev/ttyUSB0\n", 1, "robot"},
        {"\n\nformat = H264\n", 3, "format"},
        {"jpeg_quality = 0\n", 1, "jpeg_quality"},
        {"encoding = png\n", 1, "encoding"},
        {"status_hz = nan\n", 1, "status_hz"},
        {"just some words\n", 1, "expected 'key = value'"},
        {"buffers = 1\n", 1, "buffers"},
        {"master = /dev/ttyACM0\n", 1, "usb:VID:PID[?serial=S] or serial:/path"},
        {"teleop_max_age_ms = 0\n", 1, "teleop_max_age_ms: '0' is not an age in ms (1..5000)"},
        {"teleop_max_age_ms = 5001\n", 1, "teleop_max_age_ms"},
        {"teleop_max_age_ms = 250ms\n", 1, "teleop_max_age_ms"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        server_config_t c;
        char err[512] = "", where[96];
        server_config_defaults(&c);
        const char *p = write_tmp(cases[i].text);
        ck_assert_int_ne(server_config_load(&c, p, err, sizeof err), 0);
        snprintf(where, sizeof where, "%s:%d:", p, cases[i].line);
        ck_assert_msg(strstr(err, where) && strstr(err, cases[i].needle),
                      "case %zu: '%s' lacks '%s' or '%s'", i, err, where, cases[i].needle);
        unlink(p);
    }
}
END_TEST

/* The teleop age window's default is the stream's own (250 ms), and a flag
 * sets it as the file does. */
START_TEST(config_teleop_max_age)
{
    server_config_t c;
    char err[256] = "";
    server_config_defaults(&c);
    ck_assert_int_eq(c.teleop_max_age_ms, 250);
    ck_assert_int_eq(server_config_set(&c, "teleop_max_age_ms", "1", err, sizeof err), 0);
    ck_assert_int_eq(c.teleop_max_age_ms, 1);
    ck_assert_int_ne(server_config_set(&c, "teleop_max_age_ms", "-5", err, sizeof err), 0);
    ck_assert_ptr_nonnull(strstr(err, "teleop_max_age_ms"));
    ck_assert_int_eq(c.teleop_max_age_ms, 1);
}
END_TEST

/* A FIFO, a directory or a device named as the config: refused at once, by
 * name (an fopen of a FIFO used to wait for a writer for ever). */
START_TEST(config_refuses_what_is_not_a_file)
{
    not_regular_t n;
    ck_assert_int_eq(not_regular_make(&n), 0);
    for (int i = 0; i < 3; i++) {
        server_config_t c;
        char err[512] = "";
        server_config_defaults(&c);
        ck_assert_int_ne(server_config_load(&c, n.path[i], err, sizeof err), 0);
        ck_assert_msg(strstr(err, n.path[i]) && strstr(err, n.what[i]), "%s: '%s' lacks '%s'",
                      n.path[i], err, n.what[i]);
    }
    not_regular_remove(&n);
}
END_TEST

START_TEST(config_whole_checks)
{
    server_config_t c;
    char err[256];
    server_config_defaults(&c);
    ck_assert_int_ne(server_config_check(&c, err, sizeof err), 0); /* nothing to serve */
    ck_assert_ptr_nonnull(strstr(err, "nothing to serve"));
    strcpy(c.left, "v4l2:/dev/video0");
    ck_assert_int_ne(server_config_check(&c, err, sizeof err), 0);
    ck_assert_ptr_nonnull(strstr(err, "--right"));
    strcpy(c.right, "v4l2:/dev/video0");
    ck_assert_int_ne(server_config_check(&c, err, sizeof err), 0);
    ck_assert_ptr_nonnull(strstr(err, "same device"));
    strcpy(c.right, "v4l2:/dev/video1");
    ck_assert_int_eq(server_config_check(&c, err, sizeof err), 0);
    /* an operator site: only the master arm */
    server_config_defaults(&c);
    strcpy(c.master, "usb:1209:0001");
    ck_assert_int_eq(server_config_check(&c, err, sizeof err), 0);
}
END_TEST

START_TEST(buffer_advice)
{
    char msg[400];
    size_t pair = 2 * 640 * 480 * 2; /* YUYV VGA stereo */
    lcm_buffer_advice("udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304", pair, 8388608, msg,
                      sizeof msg);
    ck_assert_str_eq(msg, "");
    lcm_buffer_advice("udpm://239.255.76.67:7667?ttl=0", pair, 212992, msg, sizeof msg);
    ck_assert_ptr_nonnull(strstr(msg, "net.core.rmem_max is 212992"));
    ck_assert_ptr_nonnull(strstr(msg, "sysctl -w net.core.rmem_max=2457600"));
    lcm_buffer_advice("udpm://239.255.76.67:7667?recv_buf_size=100000&ttl=0", pair, 8388608, msg,
                      sizeof msg);
    ck_assert_ptr_nonnull(strstr(msg, "recv_buf_size=100000"));
    lcm_buffer_advice("memq://", pair, 1000, msg, sizeof msg);
    ck_assert_str_eq(msg, "");
}
END_TEST

/* Mean absolute difference between the decoded JPEG and the source. */
static double jpeg_error(const unsigned char *jpeg, size_t n, const unsigned char *rgb, int w,
                         int h)
{
    tjhandle d = tjInitDecompress();
    int jw, jh, sub, cs;
    ck_assert_int_eq(tjDecompressHeader3(d, jpeg, n, &jw, &jh, &sub, &cs), 0);
    ck_assert_int_eq(jw, w);
    ck_assert_int_eq(jh, h);
    unsigned char *out = malloc((size_t)w * h * 3);
    ck_assert_int_eq(tjDecompress2(d, jpeg, n, out, w, 0, h, TJPF_RGB, 0), 0);
    double sum = 0;
    for (long i = 0; i < (long)w * h * 3; i++)
        sum += abs(out[i] - rgb[i]);
    free(out);
    tjDestroy(d);
    return sum / ((double)w * h * 3);
}

/* A smooth test picture, given as RGB and as the YUYV a camera would send. */
static void make_picture(int w, int h, unsigned char *rgb, unsigned char *yuyv)
{
    for (int y = 0; y < h; y++) {
        for (int x = 0; x < w; x++) {
            unsigned char *p = rgb + ((size_t)y * w + x) * 3;
            p[0] = (unsigned char)(x * 255 / w);
            p[1] = (unsigned char)(y * 255 / h);
            p[2] = (unsigned char)(128 + 100 * sin(x / 40.0) * cos(y / 30.0));
        }
    }
    for (int y = 0; y < h; y++) {
        for (int x = 0; x < w; x += 2) {
            double yy[2], u = 0, v = 0;
            for (int k = 0; k < 2; k++) {
                const unsigned char *p = rgb + ((size_t)y * w + x + k) * 3;
                yy[k] = 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2];
                u += (-0.168736 * p[0] - 0.331264 * p[1] + 0.5 * p[2]) / 2;
                v += (0.5 * p[0] - 0.418688 * p[1] - 0.081312 * p[2]) / 2;
            }
            unsigned char *q = yuyv + ((size_t)y * w + x) * 2;
            q[0] = (unsigned char)lround(yy[0]);
            q[1] = (unsigned char)lround(u + 128);
            q[2] = (unsigned char)lround(yy[1]);
            q[3] = (unsigned char)lround(v + 128);
        }
    }
}

START_TEST(jpeg_encoder_yuyv_and_rgb)
{
    enum { W = 320, H = 240 };
    unsigned char *rgb = malloc(W * H * 3), *yuyv = malloc(W * H * 2);
    make_picture(W, H, rgb, yuyv);
    char err[256];
    encoder_t *e = encoder_create(ENCODING_JPEG, 90, err, sizeof err);
    ck_assert_msg(e != NULL, "%s", err);
    encoded_image_t a, b;
    ck_assert_int_eq(encoder_encode(e, 0, yuyv, W * H * 2, W, H, W * 2, V4L2_PIX_FMT_YUYV, &a), 0);
    ck_assert_int_eq(encoder_encode(e, 1, rgb, W * H * 3, W, H, W * 3, V4L2_PIX_FMT_RGB24, &b), 0);
    ck_assert(a.jpeg && b.jpeg);
    ck_assert(a.data != b.data); /* both eyes stay valid together */
    ck_assert_uint_lt(a.size, W * H * 2 / 4);
    /* Both decode to the picture (YUYV also carries its own rounding). */
    double ea = jpeg_error(a.data, a.size, rgb, W, H), eb = jpeg_error(b.data, b.size, rgb, W, H);
    ck_assert_msg(ea < 4.0, "YUYV->JPEG mean error %.2f", ea);
    ck_assert_msg(eb < 3.0, "RGB->JPEG mean error %.2f", eb);
    /* YUYV goes out 4:2:0 (its chroma rows averaged in pairs), as RGB does. */
    tjhandle d = tjInitDecompress();
    int jw, jh, sub, cs;
    ck_assert_int_eq(tjDecompressHeader3(d, a.data, a.size, &jw, &jh, &sub, &cs), 0);
    ck_assert_int_eq(sub, TJSAMP_420);
    tjDestroy(d);
    /* An odd height: the last row's chroma is its own, nothing read past it. */
    {
        enum { HO = H - 1 };
        unsigned char *rgb_o = malloc(W * HO * 3), *yuyv_o = malloc(W * HO * 2);
        make_picture(W, HO, rgb_o, yuyv_o);
        encoded_image_t o;
        ck_assert_int_eq(
            encoder_encode(e, 0, yuyv_o, W * HO * 2, W, HO, W * 2, V4L2_PIX_FMT_YUYV, &o), 0);
        double eo = jpeg_error(o.data, o.size, rgb_o, W, HO);
        ck_assert_msg(eo < 4.0, "YUYV->JPEG mean error %.2f at height %d", eo, HO);
        free(rgb_o);
        free(yuyv_o);
        /* slot 0 again for the 240-row picture below: a's bytes are gone */
        ck_assert_int_eq(encoder_encode(e, 0, yuyv, W * H * 2, W, H, W * 2, V4L2_PIX_FMT_YUYV, &a),
                         0);
    }
    /* MJPEG from the camera and raw encoding pass the bytes through untouched. */
    encoded_image_t c;
    ck_assert_int_eq(encoder_encode(e, 0, b.data, b.size, W, H, 0, V4L2_PIX_FMT_MJPEG, &c), 0);
    ck_assert(c.data == b.data && c.size == b.size && c.jpeg);
    encoder_destroy(e);
    e = encoder_create(ENCODING_RAW, 0, err, sizeof err);
    ck_assert_int_eq(encoder_encode(e, 0, yuyv, W * H * 2, W, H, W * 2, V4L2_PIX_FMT_YUYV, &c), 0);
    ck_assert(c.data == yuyv && c.size == W * H * 2 && !c.jpeg);
    encoder_destroy(e);
    ck_assert_ptr_null(encoder_create(ENCODING_JPEG, 101, err, sizeof err));
    ck_assert_ptr_nonnull(strstr(err, "jpeg_quality"));
    free(rgb);
    free(yuyv);
}
END_TEST

START_TEST(jpeg_encoder_refuses_bad_input)
{
    char err[256];
    encoder_t *e = encoder_create(ENCODING_JPEG, 80, err, sizeof err);
    unsigned char buf[64 * 48 * 2] = {0};
    encoded_image_t o;
    /* stride * height larger than the data: never read past it */
    ck_assert_int_eq(encoder_encode(e, 0, buf, sizeof buf, 64, 48, 256, V4L2_PIX_FMT_YUYV, &o),
                     -EINVAL);
    ck_assert_int_eq(
        encoder_encode(e, 0, buf, sizeof buf, 64, 48, 128, v4l2_fourcc('H', '2', '6', '4'), &o),
        -ENOTSUP);
    ck_assert_int_eq(encoder_encode(e, 2, buf, sizeof buf, 64, 48, 128, V4L2_PIX_FMT_YUYV, &o),
                     -EINVAL);
    encoder_destroy(e);
    encoder_destroy(NULL);
}
END_TEST

/* A pair through encoder_encode_pair (the right eye on the encoder's
 * worker): each eye's bytes are what encoder_encode gives that image, pair
 * after pair (the worker reused, no eye's output overwritten by the
 * other's), and an eye it cannot encode fails the pair with its error. */
START_TEST(jpeg_encoder_pair_matches_single)
{
    enum { W = 320, H = 240 };
    unsigned char *rgb = malloc(W * H * 3), *yuyv = malloc(W * H * 2), *yuyv2 = malloc(W * H * 2);
    make_picture(W, H, rgb, yuyv);
    for (size_t i = 0; i < (size_t)W * H * 2; i++) /* a different right eye */
        yuyv2[i] = (unsigned char)(yuyv[i] ^ (i % 7 == 0 ? 0x20 : 0));
    char err[256];
    encoder_t *one = encoder_create(ENCODING_JPEG, 85, err, sizeof err),
              *two = encoder_create(ENCODING_JPEG, 85, err, sizeof err);
    ck_assert_msg(one && two, "%s", err);
    encoded_image_t ref[2];
    ck_assert_int_eq(
        encoder_encode(one, 0, yuyv, W * H * 2, W, H, W * 2, V4L2_PIX_FMT_YUYV, &ref[0]), 0);
    ck_assert_int_eq(
        encoder_encode(one, 1, yuyv2, W * H * 2, W, H, W * 2, V4L2_PIX_FMT_YUYV, &ref[1]), 0);
    ck_assert(ref[0].size != ref[1].size || memcmp(ref[0].data, ref[1].data, ref[0].size) != 0);
    const encoder_input_t in[2] = {{yuyv, W * H * 2, W, H, W * 2, V4L2_PIX_FMT_YUYV},
                                   {yuyv2, W * H * 2, W, H, W * 2, V4L2_PIX_FMT_YUYV}};
    for (int k = 0; k < 50; k++) {
        encoded_image_t out[2];
        ck_assert_int_eq(encoder_encode_pair(two, in, out), 0);
        for (int e = 0; e < 2; e++) {
            ck_assert(out[e].jpeg);
            ck_assert_msg(out[e].size == ref[e].size &&
                              memcmp(out[e].data, ref[e].data, ref[e].size) == 0,
                          "pair %d eye %d: %zu bytes, not the %zu of one encode", k, e, out[e].size,
                          ref[e].size);
        }
    }
    /* An eye the encoder cannot take fails the pair, with its error. */
    encoder_input_t bad[2] = {in[0], in[1]};
    bad[1].fourcc = v4l2_fourcc('H', '2', '6', '4');
    encoded_image_t out[2];
    ck_assert_int_eq(encoder_encode_pair(two, bad, out), -ENOTSUP);
    bad[1] = in[1];
    bad[0].stride = W * 4; /* stride * height past the data */
    ck_assert_int_eq(encoder_encode_pair(two, bad, out), -EINVAL);
    ck_assert_int_eq(encoder_encode_pair(two, in, out), 0); /* and on it goes */
    /* MJPEG and raw pass through, as one at a time. */
    const encoder_input_t mj[2] = {{ref[0].data, ref[0].size, W, H, 0, V4L2_PIX_FMT_MJPEG},
                                   {ref[1].data, ref[1].size, W, H, 0, V4L2_PIX_FMT_MJPEG}};
    ck_assert_int_eq(encoder_encode_pair(two, mj, out), 0);
    ck_assert(out[0].data == ref[0].data && out[1].data == ref[1].data);
    encoder_destroy(one);
    encoder_destroy(two);
    encoder_t *raw = encoder_create(ENCODING_RAW, 0, err, sizeof err);
    ck_assert_int_eq(encoder_encode_pair(raw, in, out), 0);
    ck_assert(out[0].data == yuyv && out[1].data == yuyv2 && !out[0].jpeg && !out[1].jpeg);
    encoder_destroy(raw);
    free(rgb);
    free(yuyv);
    free(yuyv2);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("server_app");
    TCase *tc = tcase_create("config");
    tcase_add_test(tc, config_file_sets_every_key);
    tcase_add_test(tc, config_errors_name_file_line_key);
    tcase_add_test(tc, config_whole_checks);
    tcase_add_test(tc, config_teleop_max_age);
    tcase_add_test(tc, config_refuses_what_is_not_a_file);
    tcase_add_test(tc, buffer_advice);
    suite_add_tcase(s, tc);
    TCase *enc = tcase_create("encode");
    tcase_add_test(enc, jpeg_encoder_yuyv_and_rgb);
    tcase_add_test(enc, jpeg_encoder_refuses_bad_input);
    tcase_add_test(enc, jpeg_encoder_pair_matches_single);
    suite_add_tcase(s, enc);
    return tars_check_run(s);
}
