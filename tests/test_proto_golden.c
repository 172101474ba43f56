/* Golden vectors of every LCM type of proto/ (docs/protocol.md, "Golden
 * vectors"): a fully specified message (every field set, no two alike) is
 * encoded and compared byte for byte with tests/data/proto/<type>.hex, and
 * the checked-in vector decodes back to exactly those fields. If one of
 * these fails, the wire format of that type changed, which breaks every
 * deployed peer: a change in meaning is a new type, never an edit.
 *
 * plan_t and command_t are signed, and the server's verifier reads their
 * header (and the plan's array sizes) by hand from the raw bytes before the
 * generated decoder runs (proto/auth/auth_verify.c). Their vectors are
 * signed with the fixed test key of docs/protocol.md, and the tests check
 * that the hand parser reads the same fields from the vector as the
 * generated decoder, that the MAC in it is the documented HMAC (recomputed
 * here with libsodium directly), and that the verifier accepts it. */
#include <check.h>
#include <glob.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <sodium.h>

#include "auth.h"
#include "auth_internal.h"
#include "tars_camera_status_t.h"
#include "tars_clock_ping_t.h"
#include "tars_clock_pong_t.h"
#include "tars_command_t.h"
#include "tars_image_t.h"
#include "tars_joint_state_t.h"
#include "tars_latency_stamps_t.h"
#include "tars_master_arm_t.h"
#include "tars_plan_status_t.h"
#include "tars_plan_t.h"
#include "tars_server_status_t.h"
#include "tars_stereo_frame_t.h"
#include "tars_teleop_t.h"
#include "check_main.h"
#include "proto_samples.h"

#if !defined(TARS_TEST_DATA) || !defined(TARS_PROTO_DIR)
#error "TARS_TEST_DATA (tests/data) and TARS_PROTO_DIR (proto/) must be defined by the build"
#endif

/* ------------------------------------------------------------ vectors */

typedef struct {
    unsigned char *b;
    int n;
} bytes_t;

/* Reads tests/data/proto/<name>.hex: hex pairs, whitespace ignored. */
static bytes_t load_vector(const char *name)
{
    char path[512];
    snprintf(path, sizeof path, "%s/proto/%s.hex", TARS_TEST_DATA, name);
    FILE *f = fopen(path, "r");
    ck_assert_msg(f != NULL, "cannot open %s", path);
    bytes_t v = {malloc(65536), 0};
    unsigned x;
    while (v.n < 65536 && fscanf(f, "%2x", &x) == 1)
        v.b[v.n++] = (unsigned char)x;
    ck_assert_msg(feof(f), "%s: not hex after byte %d", path, v.n);
    fclose(f);
    ck_assert_int_gt(v.n, 8);
    return v;
}

/* Compares an encoding with the vector; on a mismatch prints the encoding
 * as it is now (16 bytes a line, the file's format) to show what moved. */
static void expect_vector(const char *name, const unsigned char *got, int n, bytes_t want)
{
    bool same = n == want.n && memcmp(got, want.b, (size_t)n) == 0;
    if (!same) {
        int at = 0;
        while (at < n && at < want.n && got[at] == want.b[at])
            at++;
        fprintf(stderr, "%s: encoding differs from the vector at byte %d (%d vs %d bytes):\n", name,
                at, n, want.n);
        for (int i = 0; i < n; i++)
            fprintf(stderr, "%02x%s", got[i], i % 16 == 15 || i == n - 1 ? "\n" : "");
    }
    ck_assert_msg(same, "%s: the wire format changed", name);
}

/* encode x, compare with the vector, decode the vector into *y, re-encode y
 * and compare again. Leaves y decoded (caller checks fields, cleans up). */
#define GOLDEN(T, name, x, y)                                                                      \
    do {                                                                                           \
        bytes_t v_ = load_vector(name);                                                            \
        int n_ = T##_encoded_size(x);                                                              \
        unsigned char *a_ = malloc((size_t)n_);                                                    \
        ck_assert_int_eq(T##_encode(a_, 0, n_, x), n_);                                            \
        expect_vector(name, a_, n_, v_);                                                           \
        ck_assert_int_eq(T##_decode(v_.b, 0, v_.n, y), v_.n);                                      \
        ck_assert_int_eq(T##_encode(a_, 0, n_, y), n_);                                            \
        expect_vector(name " (re-encoded from the vector)", a_, n_, v_);                           \
        free(a_);                                                                                  \
        free(v_.b);                                                                                \
    } while (0)

/* ------------------------------------------------------------ the messages */

static unsigned char pix_rgb[2 * 2 * 3] = {255, 0, 0, 0, 255, 0, 0, 0, 255, 16, 128, 240};
static unsigned char pix_jpeg[6] = {0xFF, 0xD8, 0xFF, 0xE0, 0xFF, 0xD9}; /* SOI APP0 EOI */

static tars_image_t make_image_rgb(void)
{
    return (tars_image_t){.capture_us = 1000001,
                          .dequeue_us = 1000502,
                          .sequence = 77,
                          .width = 2,
                          .height = 2,
                          .stride = 6,
                          .format = TARS_IMAGE_T_FORMAT_RGB24,
                          .size = sizeof pix_rgb,
                          .data = pix_rgb};
}

static tars_image_t make_image_jpeg(void)
{
    return (tars_image_t){.capture_us = 1000003,
                          .dequeue_us = 1000604,
                          .sequence = 78,
                          .width = 640,
                          .height = 480,
                          .stride = 0,
                          .format = TARS_IMAGE_T_FORMAT_JPEG,
                          .size = sizeof pix_jpeg,
                          .data = pix_jpeg};
}

static void check_image(const tars_image_t *a, const tars_image_t *b)
{
    ck_assert_int_eq(a->capture_us, b->capture_us);
    ck_assert_int_eq(a->dequeue_us, b->dequeue_us);
    ck_assert_int_eq(a->sequence, b->sequence);
    ck_assert_int_eq(a->width, b->width);
    ck_assert_int_eq(a->height, b->height);
    ck_assert_int_eq(a->stride, b->stride);
    ck_assert_int_eq(a->format, b->format);
    ck_assert_int_eq(a->size, b->size);
    ck_assert_mem_eq(a->data, b->data, (size_t)a->size);
}

/* ------------------------------------------------------------ unsigned types */

START_TEST(joint_state_t_vector)
{
    tars_joint_state_t js = make_joint_state(), out;
    GOLDEN(tars_joint_state_t, "joint_state_t", &js, &out);
    check_joint_state_eq(&js, &out);
    tars_joint_state_t_decode_cleanup(&out);
}
END_TEST

START_TEST(image_t_vector)
{
    tars_image_t im = make_image_rgb(), out;
    GOLDEN(tars_image_t, "image_t", &im, &out);
    check_image(&im, &out);
    tars_image_t_decode_cleanup(&out);
}
END_TEST

START_TEST(stereo_frame_t_vector)
{
    tars_stereo_frame_t f = {.utime = 1765670400123456LL,
                             .pair_id = 99,
                             .paired_us = 1001000,
                             .publish_us = 1001200,
                             .skew_us = -2,
                             .dropped_pairs = 3,
                             .left = make_image_rgb(),
                             .right = make_image_jpeg(),
                             .joints = make_joint_state()},
                        out;
    GOLDEN(tars_stereo_frame_t, "stereo_frame_t", &f, &out);
    ck_assert_int_eq(out.utime, f.utime);
    ck_assert_int_eq(out.pair_id, 99);
    ck_assert_int_eq(out.paired_us, 1001000);
    ck_assert_int_eq(out.publish_us, 1001200);
    ck_assert_int_eq(out.skew_us, -2);
    ck_assert_int_eq(out.dropped_pairs, 3);
    check_image(&f.left, &out.left);
    check_image(&f.right, &out.right);
    check_joint_state_eq(&f.joints, &out.joints);
    tars_stereo_frame_t_decode_cleanup(&out);
}
END_TEST

START_TEST(master_arm_t_vector)
{
    int32_t counts[6] = {0, -1, 65535, -65536, 12345, 2147483647};
    tars_master_arm_t m = {.utime = 1765670400000005LL,
                           .sample_us = 6000006,
                           .seq = 7,
                           .link_state = TARS_MASTER_ARM_T_LINK_FAULT,
                           .holding = 1,
                           .buttons =
                               TARS_MASTER_ARM_T_BUTTON_ENABLE | TARS_MASTER_ARM_T_BUTTON_GRIPPER,
                           .num_joints = 6,
                           .counts = counts,
                           .q = q6},
                      out;
    GOLDEN(tars_master_arm_t, "master_arm_t", &m, &out);
    ck_assert_int_eq(out.utime, m.utime);
    ck_assert_int_eq(out.sample_us, m.sample_us);
    ck_assert_int_eq(out.seq, 7);
    ck_assert_int_eq(out.link_state, TARS_MASTER_ARM_T_LINK_FAULT);
    ck_assert_int_eq(out.holding, 1);
    ck_assert_int_eq(out.buttons, 3);
    ck_assert_int_eq(out.num_joints, 6);
    for (int i = 0; i < 6; i++) {
        ck_assert_int_eq(out.counts[i], counts[i]);
        ck_assert_double_eq(out.q[i], q6[i]);
    }
    tars_master_arm_t_decode_cleanup(&out);
}
END_TEST

START_TEST(plan_status_t_vector)
{
    tars_plan_status_t s = {.utime = 1765670400000001LL,
                            .plan_id = 17,
                            .state = TARS_PLAN_STATUS_T_ABORTED,
                            .reason_code = 106,
                            .reason = "LINK_FAULT: controller link lost",
                            .waypoint = 4,
                            .progress = 0.25,
                            .seq = 31,
                            .request_sender = "op1@lab",
                            .request_counter = 1765670399000123LL},
                       out;
    for (int i = 0; i < 32; i++)
        s.plan_hash[i] = (uint8_t)(0xC0 + i);
    GOLDEN(tars_plan_status_t, "plan_status_t", &s, &out);
    ck_assert_int_eq(out.utime, s.utime);
    ck_assert_int_eq(out.plan_id, 17);
    ck_assert_mem_eq(out.plan_hash, s.plan_hash, 32);
    ck_assert_int_eq(out.state, TARS_PLAN_STATUS_T_ABORTED);
    ck_assert_int_eq(out.reason_code, 106);
    ck_assert_str_eq(out.reason, s.reason);
    ck_assert_int_eq(out.waypoint, 4);
    ck_assert_double_eq(out.progress, 0.25);
    ck_assert_int_eq(out.seq, 31);
    ck_assert_str_eq(out.request_sender, "op1@lab");
    ck_assert_int_eq(out.request_counter, 1765670399000123LL);
    tars_plan_status_t_decode_cleanup(&out);
}
END_TEST

static tars_camera_status_t cams[2] = {
    {.name = "left",
     .device = "v4l2:/dev/video0",
     .state = TARS_CAMERA_STATUS_T_STATE_STREAMING,
     .fps = 30.0f,
     .frames = 900,
     .error_frames = 1,
     .sequence_gaps = 2},
    {.name = "right",
     .device = "v4l2:/dev/video1",
     .state = TARS_CAMERA_STATUS_T_STATE_GONE,
     .fps = 12.5f,
     .frames = 375,
     .error_frames = 4,
     .sequence_gaps = 5},
};

static void check_camera_status(const tars_camera_status_t *a, const tars_camera_status_t *b)
{
    ck_assert_str_eq(a->name, b->name);
    ck_assert_str_eq(a->device, b->device);
    ck_assert_int_eq(a->state, b->state);
    ck_assert_float_eq(a->fps, b->fps);
    ck_assert_int_eq(a->frames, b->frames);
    ck_assert_int_eq(a->error_frames, b->error_frames);
    ck_assert_int_eq(a->sequence_gaps, b->sequence_gaps);
}

START_TEST(camera_status_t_vector)
{
    tars_camera_status_t out;
    GOLDEN(tars_camera_status_t, "camera_status_t", &cams[0], &out);
    check_camera_status(&cams[0], &out);
    tars_camera_status_t_decode_cleanup(&out);
}
END_TEST

START_TEST(server_status_t_vector)
{
    char *faults[2] = {"right camera v4l2:/dev/video1: unplugged (ENODEV); reopening",
                       "robot serial:/dev/ttyUSB0: tty gone, reopening (open: No such file or "
                       "directory)"};
    char *reasons[2] = {"MALFORMED", "BAD_MAC"};
    int64_t counts[2] = {1200, 3};
    tars_server_status_t s = {.utime = 1765670400000010LL,
                              .uptime_us = 11000011,
                              .num_cameras = 2,
                              .cameras = cams,
                              .pairs = 800,
                              .unpaired = 4,
                              .published = 790,
                              .skew_us_last = 120,
                              .skew_us_max = 900,
                              .robot_link = TARS_JOINT_STATE_T_LINK_FAULT,
                              .robot_reconnects = 2,
                              .master_link = TARS_MASTER_ARM_T_LINK_CONNECTING,
                              .num_faults = 2,
                              .faults = faults,
                              .auth_accepted = 41,
                              .num_rejects = 2,
                              .reject_reason = reasons,
                              .reject_count = counts,
                              .rx_kernel_drops = 7,
                              .lease_holder = "op1@lab",
                              .lease_age_us = 3200000,
                              .lease_expires_us = -1},
                         out;
    GOLDEN(tars_server_status_t, "server_status_t", &s, &out);
    ck_assert_int_eq(out.utime, s.utime);
    ck_assert_int_eq(out.uptime_us, s.uptime_us);
    ck_assert_int_eq(out.num_cameras, 2);
    check_camera_status(&cams[0], &out.cameras[0]);
    check_camera_status(&cams[1], &out.cameras[1]);
    ck_assert_int_eq(out.pairs, 800);
    ck_assert_int_eq(out.unpaired, 4);
    ck_assert_int_eq(out.published, 790);
    ck_assert_int_eq(out.skew_us_last, 120);
    ck_assert_int_eq(out.skew_us_max, 900);
    ck_assert_int_eq(out.robot_link, TARS_JOINT_STATE_T_LINK_FAULT);
    ck_assert_int_eq(out.robot_reconnects, 2);
    ck_assert_int_eq(out.master_link, TARS_MASTER_ARM_T_LINK_CONNECTING);
    ck_assert_int_eq(out.num_faults, 2);
    ck_assert_str_eq(out.faults[0], faults[0]);
    ck_assert_str_eq(out.faults[1], faults[1]);
    ck_assert_int_eq(out.auth_accepted, 41);
    ck_assert_int_eq(out.num_rejects, 2);
    ck_assert_str_eq(out.reject_reason[1], "BAD_MAC");
    ck_assert_int_eq(out.reject_count[0], 1200);
    ck_assert_int_eq(out.rx_kernel_drops, 7);
    ck_assert_str_eq(out.lease_holder, "op1@lab");
    ck_assert_int_eq(out.lease_age_us, 3200000);
    ck_assert_int_eq(out.lease_expires_us, -1);
    tars_server_status_t_decode_cleanup(&out);
}
END_TEST

/* ------------------------------------------------------------ signed types */

/* The fixed test key of docs/protocol.md: id 3, bytes 00 01 02 .. 1f. Never
 * a deployed key: every reader of this repository knows it. */
static auth_key_t test_key(void)
{
    auth_key_t k = {.id = 3};
    for (int i = 0; i < AUTH_KEY_BYTES; i++)
        k.bytes[i] = (uint8_t)i;
    return k;
}

#define SIGN_UTIME 1765670400000000LL /* 2025-12-14 00:00:00 UTC */

static int64_t fixed_clock(void *ctx)
{
    (void)ctx;
    return SIGN_UTIME;
}

/* The documented MAC rule, computed here without proto/auth:
 * HMAC-SHA256(key, channel || 0x00 || encoding with the 32 MAC bytes zeroed). */
static void documented_mac(const char *channel, const bytes_t *v, size_t mac_offset,
                           uint8_t out[32])
{
    auth_key_t k = test_key();
    size_t clen = strlen(channel) + 1;
    unsigned char *m = malloc(clen + (size_t)v->n);
    memcpy(m, channel, clen);
    memcpy(m + clen, v->b, (size_t)v->n);
    memset(m + clen + mac_offset, 0, 32);
    ck_assert_int_ge(sodium_init(), 0);
    crypto_auth_hmacsha256(out, m, clen + (size_t)v->n, k.bytes);
    free(m);
}

/* Header fields as auth_parse_header() reads them from the raw vector. */
static auth_header_t hand_header(const bytes_t *v, int64_t fingerprint)
{
    auth_header_t h;
    const char *why = "";
    ck_assert_msg(auth_parse_header(v->b, (size_t)v->n, &h, &why) == 0, "%s", why);
    ck_assert_int_eq(h.fingerprint, fingerprint);
    return h;
}

static auth_verifier_t *verifier_for(const char *channel, int64_t fingerprint)
{
    auth_config_t cfg = {.now_utime = fixed_clock};
    auth_verifier_t *v = auth_verifier_create(&cfg);
    auth_key_t k = test_key();
    ck_assert_ptr_nonnull(v);
    ck_assert_int_eq(auth_verifier_add_key(v, &k), 0);
    ck_assert_int_eq(auth_verifier_add_channel(v, channel, fingerprint), 0);
    return v;
}

static double plan_t_s[3] = {0.0, 0.5, 1.25};
static double plan_g[3] = {1.0, 0.5, 0.0};
static double plan_rows[3][6] = {{0.0, 0.785, -3.14, 0.0, 0.785, 0.0},
                                 {0.1, 0.8, -3.0, 0.05, 0.7, -0.1},
                                 {0.2, 0.9, -2.9, 0.1, 0.6, -0.2}};

static tars_plan_t make_plan(void)
{
    static double *rows[3] = {plan_rows[0], plan_rows[1], plan_rows[2]};
    tars_plan_t p = {.key_id = 3,
                     .counter = 1765670400000001LL,
                     .sign_utime = SIGN_UTIME,
                     .sender = "operator-a",
                     .plan_id = 17,
                     .robot = "puma560",
                     .num_joints = 6,
                     .num_points = 3,
                     .t = plan_t_s,
                     .q = rows,
                     .gripper = plan_g};
    auth_key_t k = test_key();
    ck_assert_int_eq(auth_sign_plan(&k, "TARS_PLAN", &p), 0);
    return p;
}

START_TEST(plan_t_vector_and_the_hand_parser)
{
    tars_plan_t p = make_plan(), out;
    GOLDEN(tars_plan_t, "plan_t", &p, &out);
    ck_assert_int_eq(out.key_id, 3);
    ck_assert_int_eq(out.counter, p.counter);
    ck_assert_int_eq(out.sign_utime, SIGN_UTIME);
    ck_assert_str_eq(out.sender, "operator-a");
    ck_assert_mem_eq(out.mac, p.mac, 32);
    ck_assert_int_eq(out.plan_id, 17);
    ck_assert_str_eq(out.robot, "puma560");
    ck_assert_int_eq(out.num_joints, 6);
    ck_assert_int_eq(out.num_points, 3);
    for (int i = 0; i < 3; i++) {
        ck_assert_double_eq(out.t[i], plan_t_s[i]);
        ck_assert_double_eq(out.gripper[i], plan_g[i]);
        for (int j = 0; j < 6; j++)
            ck_assert_double_eq(out.q[i][j], plan_rows[i][j]);
    }

    /* the verifier's hand parser reads the same header from the bytes */
    bytes_t v = load_vector("plan_t");
    auth_header_t h = hand_header(&v, auth_fingerprint_plan());
    ck_assert_int_eq(h.key_id, out.key_id);
    ck_assert_int_eq(h.counter, out.counter);
    ck_assert_int_eq(h.sign_utime, out.sign_utime);
    ck_assert_str_eq(h.sender, out.sender);
    ck_assert_uint_eq(h.mac_offset, 32 + strlen("operator-a") + 1);
    ck_assert_mem_eq(v.b + h.mac_offset, out.mac, 32);
    /* the payload after the header: plan_id, then the robot string */
    ck_assert_int_eq((int64_t)auth_be64(v.b + h.header_end), out.plan_id);
    ck_assert_int_eq(auth_be32(v.b + h.header_end + 8), strlen("puma560") + 1);
    /* the MAC in the vector is the documented one */
    uint8_t mac[32];
    documented_mac("TARS_PLAN", &v, h.mac_offset, mac);
    ck_assert_mem_eq(mac, out.mac, 32);

    /* and the whole verifier, header + layout check + decode, accepts it */
    auth_verifier_t *ver = verifier_for("TARS_PLAN", auth_fingerprint_plan());
    tars_plan_t opened;
    auth_result_t why;
    ck_assert_msg(auth_open_plan(ver, "TARS_PLAN", v.b, (size_t)v.n, &opened, &why) == AUTH_OK,
                  "%s", why.reason);
    ck_assert_int_eq(why.key_id, 3);
    ck_assert_int_eq(why.counter, p.counter);
    ck_assert_str_eq(why.sender, "operator-a");
    ck_assert_int_eq(opened.num_points, 3);
    ck_assert_double_eq(opened.q[2][2], plan_rows[2][2]);
    tars_plan_t_decode_cleanup(&opened);
    auth_verifier_destroy(ver);
    free(v.b);
    tars_plan_t_decode_cleanup(&out);
}
END_TEST

static tars_command_t make_command(void)
{
    tars_command_t c = {.key_id = 3,
                        .counter = 1765670400000002LL,
                        .sign_utime = SIGN_UTIME,
                        .sender = "operator-a",
                        .command = TARS_COMMAND_T_STOP,
                        .plan_id = 17};
    auth_key_t k = test_key();
    ck_assert_int_eq(auth_sign_command(&k, "TARS_COMMAND", &c), 0);
    return c;
}

START_TEST(command_t_vector_and_the_hand_parser)
{
    tars_command_t c = make_command(), out;
    GOLDEN(tars_command_t, "command_t", &c, &out);
    ck_assert_int_eq(out.key_id, 3);
    ck_assert_int_eq(out.counter, c.counter);
    ck_assert_int_eq(out.sign_utime, SIGN_UTIME);
    ck_assert_str_eq(out.sender, "operator-a");
    ck_assert_mem_eq(out.mac, c.mac, 32);
    ck_assert_int_eq(out.command, TARS_COMMAND_T_STOP);
    ck_assert_int_eq(out.plan_id, 17);

    bytes_t v = load_vector("command_t");
    auth_header_t h = hand_header(&v, auth_fingerprint_command());
    ck_assert_int_eq(h.key_id, out.key_id);
    ck_assert_int_eq(h.counter, out.counter);
    ck_assert_int_eq(h.sign_utime, out.sign_utime);
    ck_assert_str_eq(h.sender, out.sender);
    ck_assert_mem_eq(v.b + h.mac_offset, out.mac, 32);
    /* the 9-byte payload auth_open_command insists on: command, plan_id */
    ck_assert_int_eq(v.n - (int)h.header_end, 9);
    ck_assert_int_eq((int8_t)v.b[h.header_end], out.command);
    ck_assert_int_eq((int64_t)auth_be64(v.b + h.header_end + 1), out.plan_id);
    uint8_t mac[32];
    documented_mac("TARS_COMMAND", &v, h.mac_offset, mac);
    ck_assert_mem_eq(mac, out.mac, 32);

    auth_verifier_t *ver = verifier_for("TARS_COMMAND", auth_fingerprint_command());
    tars_command_t opened;
    auth_result_t why;
    ck_assert_msg(auth_open_command(ver, "TARS_COMMAND", v.b, (size_t)v.n, &opened, &why) ==
                      AUTH_OK,
                  "%s", why.reason);
    ck_assert_int_eq(opened.command, TARS_COMMAND_T_STOP);
    ck_assert_int_eq(opened.plan_id, 17);
    tars_command_t_decode_cleanup(&opened);
    /* the same bytes on the plan channel's name do not verify: the channel is signed */
    uint8_t other[32];
    documented_mac("TARS_PLAN", &v, h.mac_offset, other);
    ck_assert_int_ne(memcmp(other, out.mac, 32), 0);
    auth_verifier_destroy(ver);
    free(v.b);
    tars_command_t_decode_cleanup(&out);
}
END_TEST

/* Direct teleoperation's stream target (docs/protocol.md, "Teleoperation stream"). */
START_TEST(teleop_t_vector_and_the_hand_parser)
{
    tars_teleop_t t = {.key_id = 3,
                       .counter = 1765670400000003LL,
                       .sign_utime = SIGN_UTIME,
                       .sender = "operator-a",
                       .session_id = 1765670400000000LL,
                       .seq = 42,
                       .sample_us = 123456789,
                       .deadman = 1,
                       .q = {0.1, 0.785, -3.1416, 0, 0.785, -0.5},
                       .gripper = 1.0},
                  out;
    auth_key_t k = test_key();
    ck_assert_int_eq(auth_sign_teleop(&k, "TARS_TELEOP", &t), 0);
    GOLDEN(tars_teleop_t, "teleop_t", &t, &out);
    ck_assert_int_eq(out.seq, 42);
    ck_assert_int_eq(out.deadman, 1);
    ck_assert_double_eq(out.q[2], -3.1416);

    bytes_t v = load_vector("teleop_t");
    auth_header_t h = hand_header(&v, auth_fingerprint_teleop());
    ck_assert_str_eq(h.sender, "operator-a");
    /* the fixed 81-byte payload auth_open_teleop insists on */
    ck_assert_int_eq(v.n - (int)h.header_end, 81);
    ck_assert_int_eq((int64_t)auth_be64(v.b + h.header_end), t.session_id);
    ck_assert_int_eq((int64_t)auth_be64(v.b + h.header_end + 8), 42);
    uint8_t mac[32];
    documented_mac("TARS_TELEOP", &v, h.mac_offset, mac);
    ck_assert_mem_eq(mac, out.mac, 32);

    auth_verifier_t *ver = verifier_for("TARS_TELEOP", auth_fingerprint_teleop());
    tars_teleop_t opened;
    auth_result_t why;
    ck_assert_msg(auth_open_teleop(ver, "TARS_TELEOP", v.b, (size_t)v.n, &opened, &why) == AUTH_OK,
                  "%s", why.reason);
    ck_assert_double_eq(opened.q[5], -0.5);
    tars_teleop_t_decode_cleanup(&opened);
    /* the same bytes again: a replay */
    ck_assert_int_eq(auth_open_teleop(ver, "TARS_TELEOP", v.b, (size_t)v.n, &opened, &why),
                     AUTH_REPLAY);
    /* one byte short: refused (the MAC covers every byte), never decoded */
    ck_assert_int_ne(auth_open_teleop(ver, "TARS_TELEOP", v.b, (size_t)v.n - 1, &opened, &why),
                     AUTH_OK);
    /* a command channel does not take teleop bytes */
    auth_verifier_add_channel(ver, "TARS_COMMAND", auth_fingerprint_command());
    tars_command_t cmd;
    ck_assert_int_eq(auth_open_command(ver, "TARS_COMMAND", v.b, (size_t)v.n, &cmd, &why),
                     AUTH_WRONG_CHANNEL);
    auth_verifier_destroy(ver);
    free(v.b);
    tars_teleop_t_decode_cleanup(&out);
}
END_TEST

/* The latency harness's types (docs/latency.md). */
START_TEST(clock_ping_t_vector)
{
    tars_clock_ping_t p = {.utime = 1765670400000020LL,
                           .sender = "opstation:4242",
                           .seq = 7,
                           .t1_us = 123456789012LL},
                      out;
    GOLDEN(tars_clock_ping_t, "clock_ping_t", &p, &out);
    ck_assert_int_eq(out.utime, p.utime);
    ck_assert_str_eq(out.sender, p.sender);
    ck_assert_int_eq(out.seq, 7);
    ck_assert_int_eq(out.t1_us, p.t1_us);
    tars_clock_ping_t_decode_cleanup(&out);
}
END_TEST

START_TEST(clock_pong_t_vector)
{
    tars_clock_pong_t p = {.utime = 1765670400000030LL,
                           .sender = "opstation:4242",
                           .seq = 7,
                           .t1_us = 123456789012LL,
                           .t2_us = 987654321098LL,
                           .t3_us = 987654321140LL},
                      out;
    GOLDEN(tars_clock_pong_t, "clock_pong_t", &p, &out);
    ck_assert_int_eq(out.utime, p.utime);
    ck_assert_str_eq(out.sender, p.sender);
    ck_assert_int_eq(out.seq, 7);
    ck_assert_int_eq(out.t1_us, p.t1_us);
    ck_assert_int_eq(out.t2_us, p.t2_us);
    ck_assert_int_eq(out.t3_us, p.t3_us);
    tars_clock_pong_t_decode_cleanup(&out);
}
END_TEST

START_TEST(latency_stamps_t_vector)
{
    tars_latency_stamps_t s = {.utime = 1765670400000040LL,
                               .client = "opstation:4242",
                               .pair_id = 901,
                               .capture_us = 5000001,
                               .publish_us = 5003502,
                               .received_us = 9005603,
                               .decoded_us = 9006104,
                               .rendered_us = 9009105,
                               .composited_us = 9009806,
                               .displayed_us = 9016007,
                               .code_capture_us = 4999808,
                               .clock_offset_us = 4000009,
                               .clock_uncertainty_us = 41},
                          out;
    GOLDEN(tars_latency_stamps_t, "latency_stamps_t", &s, &out);
    ck_assert_int_eq(out.utime, s.utime);
    ck_assert_str_eq(out.client, s.client);
    ck_assert_int_eq(out.pair_id, 901);
    ck_assert_int_eq(out.capture_us, s.capture_us);
    ck_assert_int_eq(out.publish_us, s.publish_us);
    ck_assert_int_eq(out.received_us, s.received_us);
    ck_assert_int_eq(out.decoded_us, s.decoded_us);
    ck_assert_int_eq(out.rendered_us, s.rendered_us);
    ck_assert_int_eq(out.composited_us, s.composited_us);
    ck_assert_int_eq(out.displayed_us, s.displayed_us);
    ck_assert_int_eq(out.code_capture_us, s.code_capture_us);
    ck_assert_int_eq(out.clock_offset_us, s.clock_offset_us);
    ck_assert_int_eq(out.clock_uncertainty_us, 41);
    tars_latency_stamps_t_decode_cleanup(&out);
}
END_TEST

/* Every type in proto/ has a vector: a new .lcm without one fails here. */
START_TEST(every_lcm_type_has_a_vector)
{
    static const char *const types[] = {
        "camera_status_t", "clock_ping_t",     "clock_pong_t", "command_t",     "image_t",
        "joint_state_t",   "latency_stamps_t", "master_arm_t", "plan_status_t", "plan_t",
        "server_status_t", "stereo_frame_t",   "teleop_t"};
    glob_t g;
    ck_assert_int_eq(glob(TARS_PROTO_DIR "/*.lcm", 0, NULL, &g), 0);
    int n = 0;
    for (size_t k = 0; k < g.gl_pathc; k++) {
        const char *base = strrchr(g.gl_pathv[k], '/') + 1;
        char name[128];
        snprintf(name, sizeof name, "%.*s", (int)(strlen(base) - 4), base);
        bool known = false;
        for (size_t i = 0; i < sizeof types / sizeof types[0]; i++)
            known |= strcmp(types[i], name) == 0;
        ck_assert_msg(known, "proto/%s.lcm has no golden vector test", name);
        char path[640];
        snprintf(path, sizeof path, "%s/proto/%s.hex", TARS_TEST_DATA, name);
        FILE *f = fopen(path, "r");
        ck_assert_msg(f != NULL, "no %s", path);
        fclose(f);
        n++;
    }
    globfree(&g);
    ck_assert_int_eq(n, (int)(sizeof types / sizeof types[0]));
}
END_TEST

int main(void)
{
    Suite *s = suite_create("proto_golden");
    TCase *tc = tcase_create("vectors");
    tcase_add_test(tc, joint_state_t_vector);
    tcase_add_test(tc, image_t_vector);
    tcase_add_test(tc, stereo_frame_t_vector);
    tcase_add_test(tc, master_arm_t_vector);
    tcase_add_test(tc, plan_status_t_vector);
    tcase_add_test(tc, camera_status_t_vector);
    tcase_add_test(tc, server_status_t_vector);
    tcase_add_test(tc, plan_t_vector_and_the_hand_parser);
    tcase_add_test(tc, command_t_vector_and_the_hand_parser);
    tcase_add_test(tc, teleop_t_vector_and_the_hand_parser);
    tcase_add_test(tc, clock_ping_t_vector);
    tcase_add_test(tc, clock_pong_t_vector);
    tcase_add_test(tc, latency_stamps_t_vector);
    tcase_add_test(tc, every_lcm_type_has_a_vector);
    suite_add_tcase(s, tc);
    return tars_check_run(s);
}
