/* Round trip of every LCM type of proto/ (DESIGN.md's channel table):
 * encode -> decode -> re-encode gives the same bytes and the same fields,
 * truncated input is refused, and one message crosses a real LCM instance
 * (memq://, the in-process transport) through the generated subscribe API.
 * The golden vectors that pin every type's wire format are test_proto_golden.c. */
#include <check.h>
#include <lcm/lcm.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tars_camera_status_t.h"
#include "tars_command_t.h"
#include "tars_image_t.h"
#include "tars_joint_state_t.h"
#include "tars_master_arm_t.h"
#include "tars_plan_status_t.h"
#include "tars_plan_t.h"
#include "tars_server_status_t.h"
#include "tars_stereo_frame_t.h"
#include "check_main.h"
#include "proto_samples.h"

/* encode x; decode into *y; re-encode y; both encodings must be identical;
 * every shorter buffer must be refused by decode. Leaves y decoded (caller
 * compares fields and cleans up). */
#define ROUNDTRIP(T, x, y)                                                          \
    do {                                                                            \
        int n_ = T##_encoded_size(x);                                               \
        ck_assert_int_gt(n_, 0);                                                    \
        unsigned char *a_ = malloc(n_), *b_ = malloc(n_);                           \
        ck_assert_int_eq(T##_encode(a_, 0, n_, x), n_);                             \
        ck_assert_int_eq(T##_decode(a_, 0, n_, y), n_);                             \
        ck_assert_int_eq(T##_encoded_size(y), n_);                                  \
        ck_assert_int_eq(T##_encode(b_, 0, n_, y), n_);                             \
        ck_assert_mem_eq(a_, b_, n_);                                               \
        for (int cut_ = 0; cut_ < n_; cut_ += (n_ > 4096 ? 997 : 1)) {              \
            T tmp_;                                                                 \
            ck_assert_msg(T##_decode(a_, 0, cut_, &tmp_) < 0,                       \
                          #T " decoded from %d of %d bytes", cut_, n_);             \
            /* lcm-gen's decode keeps what it allocated when it fails, and a      \
             * partial message cannot be cleaned up safely: tests/lsan.supp. */   \
        }                                                                           \
        free(a_);                                                                   \
        free(b_);                                                                   \
    } while (0)

START_TEST(joint_state_roundtrip)
{
    tars_joint_state_t js = make_joint_state(), out;
    ROUNDTRIP(tars_joint_state_t, &js, &out);
    check_joint_state_eq(&js, &out);
    tars_joint_state_t_decode_cleanup(&out);
}
END_TEST

static tars_image_t make_image(int w, int h, int8_t fmt, unsigned char *pixels, int seed)
{
    tars_image_t im = {0};
    im.capture_us = 1000000 + seed;
    im.dequeue_us = 1000500 + seed;
    im.sequence = 7 + seed;
    im.width = (int16_t)w;
    im.height = (int16_t)h;
    im.stride = w * 3;
    im.format = fmt;
    im.size = w * h * 3;
    for (int i = 0; i < im.size; i++)
        pixels[i] = (unsigned char)(i * 31 + seed);
    im.data = pixels;
    return im;
}

START_TEST(stereo_frame_roundtrip_vga)
{
    enum { W = 640, H = 480 };
    unsigned char *l = malloc(W * H * 3), *r = malloc(W * H * 3);
    tars_stereo_frame_t f = {0}, out;
    f.utime = 1765670400000000LL;
    f.pair_id = 99;
    f.paired_us = 1001000;
    f.publish_us = 1001200;
    f.skew_us = -350;
    f.dropped_pairs = 3;
    f.left = make_image(W, H, TARS_IMAGE_T_FORMAT_RGB24, l, 1);
    f.right = make_image(W, H, TARS_IMAGE_T_FORMAT_RGB24, r, 2);
    f.joints = make_joint_state();
    ROUNDTRIP(tars_stereo_frame_t, &f, &out);
    ck_assert_int_eq(out.pair_id, 99);
    ck_assert_int_eq(out.skew_us, -350);
    ck_assert_int_eq(out.left.sequence, 8);
    ck_assert_int_eq(out.right.capture_us, 1000002);
    ck_assert_int_eq(out.left.size, W * H * 3);
    ck_assert_mem_eq(out.left.data, l, W * H * 3);
    ck_assert_mem_eq(out.right.data, r, W * H * 3);
    check_joint_state_eq(&f.joints, &out.joints);
    tars_stereo_frame_t_decode_cleanup(&out);
    free(l);
    free(r);
}
END_TEST

START_TEST(master_arm_roundtrip)
{
    int32_t counts[6] = {0, -1, 65535, -65536, 12345, 2147483647};
    tars_master_arm_t m = {0}, out;
    m.utime = 5;
    m.sample_us = 6;
    m.seq = 7;
    m.link_state = TARS_MASTER_ARM_T_LINK_FAULT;
    m.holding = 1;
    m.buttons = TARS_MASTER_ARM_T_BUTTON_ENABLE;
    m.num_joints = 6;
    m.counts = counts;
    m.q = q6;
    ROUNDTRIP(tars_master_arm_t, &m, &out);
    ck_assert_int_eq(out.holding, 1);
    ck_assert_int_eq(out.buttons, TARS_MASTER_ARM_T_BUTTON_ENABLE);
    for (int i = 0; i < 6; i++) {
        ck_assert_int_eq(out.counts[i], counts[i]);
        ck_assert_double_eq(out.q[i], q6[i]);
    }
    tars_master_arm_t_decode_cleanup(&out);
}
END_TEST

START_TEST(plan_roundtrip)
{
    enum { N = 4 };
    double t[N] = {0, 0.5, 1.25, 2.0}, g[N] = {0, 0.5, 1, 1};
    double rows[N][6], *q[N];
    for (int i = 0; i < N; i++) {
        for (int j = 0; j < 6; j++)
            rows[i][j] = 0.01 * (i * 6 + j) - 0.1;
        q[i] = rows[i];
    }
    tars_plan_t p = {0}, out;
    p.key_id = 3;
    p.counter = 1000001;
    p.sign_utime = 1765670400000000LL;
    p.sender = "operator-a";
    for (int i = 0; i < 32; i++)
        p.mac[i] = (uint8_t)(0xA0 + i);
    p.plan_id = 17;
    p.robot = "puma560";
    p.num_joints = 6;
    p.num_points = N;
    p.t = t;
    p.q = q;
    p.gripper = g;
    ROUNDTRIP(tars_plan_t, &p, &out);
    ck_assert_str_eq(out.sender, "operator-a");
    ck_assert_str_eq(out.robot, "puma560");
    ck_assert_int_eq(out.counter, 1000001);
    ck_assert_mem_eq(out.mac, p.mac, 32);
    for (int i = 0; i < N; i++) {
        ck_assert_double_eq(out.t[i], t[i]);
        ck_assert_double_eq(out.gripper[i], g[i]);
        for (int j = 0; j < 6; j++)
            ck_assert_double_eq(out.q[i][j], rows[i][j]);
    }
    tars_plan_t_decode_cleanup(&out);
}
END_TEST

START_TEST(plan_status_roundtrip)
{
    tars_plan_status_t s = {0}, out;
    s.utime = 1;
    s.plan_id = 17;
    for (int i = 0; i < 32; i++)
        s.plan_hash[i] = (uint8_t)i;
    s.state = TARS_PLAN_STATUS_T_REJECTED;
    s.reason_code = 12;
    s.reason = "joint 2 velocity 3.1 rad/s exceeds 2.0 rad/s at waypoint 4";
    s.waypoint = 4;
    s.progress = 0.25;
    s.seq = 41;
    s.request_sender = "alice@lab";
    s.request_counter = 1234567;
    ROUNDTRIP(tars_plan_status_t, &s, &out);
    ck_assert_int_eq(out.state, TARS_PLAN_STATUS_T_REJECTED);
    ck_assert_int_eq(out.seq, 41);
    ck_assert_str_eq(out.request_sender, "alice@lab");
    ck_assert_int_eq(out.request_counter, 1234567);
    ck_assert_str_eq(out.reason, s.reason);
    ck_assert_mem_eq(out.plan_hash, s.plan_hash, 32);
    ck_assert_double_eq(out.progress, 0.25);
    tars_plan_status_t_decode_cleanup(&out);
}
END_TEST

START_TEST(command_roundtrip)
{
    tars_command_t c = {0}, out;
    c.key_id = 1;
    c.counter = 2;
    c.sign_utime = 3;
    c.sender = "";
    c.command = TARS_COMMAND_T_STOP;
    c.plan_id = 0;
    ROUNDTRIP(tars_command_t, &c, &out);
    ck_assert_int_eq(out.command, TARS_COMMAND_T_STOP);
    ck_assert_str_eq(out.sender, "");
    tars_command_t_decode_cleanup(&out);
}
END_TEST

START_TEST(server_status_roundtrip)
{
    tars_camera_status_t cams[2] = {
        {.name = "left", .device = "v4l2:/dev/video0", .state = 1, .fps = 30.0f,
         .frames = 900, .error_frames = 1, .sequence_gaps = 2},
        {.name = "right", .device = "v4l2:/dev/video1", .state = 3, .fps = 0.0f},
    };
    char *faults[1] = {"right camera v4l2:/dev/video1: unplugged"};
    tars_server_status_t s = {0}, out;
    s.utime = 10;
    s.uptime_us = 11;
    s.num_cameras = 2;
    s.cameras = cams;
    s.pairs = 800;
    s.unpaired = 4;
    s.published = 790;
    s.skew_us_last = 120;
    s.skew_us_max = 900;
    s.robot_link = TARS_JOINT_STATE_T_LINK_OK;
    s.master_link = TARS_MASTER_ARM_T_LINK_CONNECTING;
    s.num_faults = 1;
    s.faults = faults;
    s.lease_holder = "op2@lab";
    s.lease_expires_us = 1500000;
    ROUNDTRIP(tars_server_status_t, &s, &out);
    ck_assert_str_eq(out.cameras[0].device, "v4l2:/dev/video0");
    ck_assert_int_eq(out.cameras[1].state, 3);
    ck_assert_int_eq(out.cameras[0].frames, 900);
    ck_assert_str_eq(out.faults[0], faults[0]);
    ck_assert_str_eq(out.lease_holder, "op2@lab");
    ck_assert_int_eq(out.lease_expires_us, 1500000);
    tars_server_status_t_decode_cleanup(&out);
}
END_TEST

/* Through a real lcm_t (memq://) with the generated publish/subscribe. */
static void on_joint_state(const lcm_recv_buf_t *rbuf, const char *channel,
                           const tars_joint_state_t *msg, void *user)
{
    tars_joint_state_t **got = user;
    *got = tars_joint_state_t_copy(msg);
}

START_TEST(joint_state_through_memq)
{
    lcm_t *lcm = lcm_create("memq://");
    ck_assert_ptr_nonnull(lcm);
    tars_joint_state_t *got = NULL;
    tars_joint_state_t_subscribe(lcm, "TARS_JOINT_STATE", on_joint_state, &got);
    tars_joint_state_t js = make_joint_state();
    ck_assert_int_eq(tars_joint_state_t_publish(lcm, "TARS_JOINT_STATE", &js), 0);
    ck_assert_int_eq(lcm_handle_timeout(lcm, 1000), 1);
    ck_assert_ptr_nonnull(got);
    check_joint_state_eq(&js, got);
    tars_joint_state_t_destroy(got);
    lcm_destroy(lcm);
}
END_TEST

/* Decoding a message of one type as another is refused (fingerprints). */
START_TEST(wrong_type_refused)
{
    tars_command_t c = {0};
    c.sender = "x";
    c.command = TARS_COMMAND_T_HEARTBEAT;
    int n = tars_command_t_encoded_size(&c);
    unsigned char *buf = malloc(n);
    ck_assert_int_eq(tars_command_t_encode(buf, 0, n, &c), n);
    tars_plan_t p;
    ck_assert_int_lt(tars_plan_t_decode(buf, 0, n, &p), 0);
    free(buf);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("proto");
    TCase *tc = tcase_create("roundtrip");
    tcase_add_test(tc, joint_state_roundtrip);
    tcase_add_test(tc, stereo_frame_roundtrip_vga);
    tcase_add_test(tc, master_arm_roundtrip);
    tcase_add_test(tc, plan_roundtrip);
    tcase_add_test(tc, plan_status_roundtrip);
    tcase_add_test(tc, command_roundtrip);
    tcase_add_test(tc, server_status_roundtrip);
    tcase_add_test(tc, joint_state_through_memq);
    tcase_add_test(tc, wrong_type_refused);
    suite_add_tcase(s, tc);
    return tars_check_run(s);
}
