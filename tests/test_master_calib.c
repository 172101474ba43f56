/* Check suite of server/master without a device: the DAQ packet codec,
 * counts -> angle calibration (direction, offset, wrap), calibration files
 * good and bad (fixtures in tests/data/master/), and the fault / dead-man
 * state machine driven packet by packet. The device suites are in
 * test_master.c. */
#include <check.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "master_calib.h"
#include "master_internal.h"
#include "master_packet.h"
#include "wire.h"

#include "not_regular.h"

#ifndef TARS_MASTER_DATA
#error "TARS_MASTER_DATA (tests/data/master) must be defined by the build"
#endif

#define DEG (M_PI / 180.0)

/* ------------------------------------------------------------ packet */

START_TEST(packet_roundtrip)
{
    master_packet_t p = {.seq = 0xfffe, .device_us = 0xdeadbeef, .buttons = 3, .flags = 0};
    for (int j = 0; j < MASTER_JOINTS; j++)
        p.counts[j] = (j - 3) * 123456789;
    uint8_t b[MASTER_PKT_LEN];
    master_packet_encode(&p, b);
    ck_assert_int_eq(b[0], 0x54); /* "TM", little-endian magic */
    ck_assert_int_eq(b[1], 0x4D);
    master_packet_t d;
    ck_assert_int_eq(master_packet_decode(b, sizeof(b), &d), 0);
    ck_assert_uint_eq(d.seq, p.seq);
    ck_assert_uint_eq(d.device_us, p.device_us);
    ck_assert_uint_eq(d.buttons, 3);
    for (int j = 0; j < MASTER_JOINTS; j++)
        ck_assert_int_eq(d.counts[j], p.counts[j]);
}
END_TEST

START_TEST(packet_errors)
{
    master_packet_t p = {.seq = 1}, d;
    uint8_t b[MASTER_PKT_LEN];
    master_packet_encode(&p, b);
    ck_assert_int_eq(master_packet_decode(b, sizeof(b) - 1, &d), -EMSGSIZE);
    for (size_t i = 0; i < sizeof(b); i++) { /* every single-bit error is caught */
        b[i] ^= 0x01;
        ck_assert_int_eq(master_packet_decode(b, sizeof(b), &d), -EBADMSG);
        b[i] ^= 0x01;
    }
    /* A wrong version with a correct CRC is a protocol error, not noise. */
    b[2] = 2;
    uint16_t crc = wire_crc16(b, MASTER_PKT_LEN - 2);
    b[38] = (uint8_t)crc;
    b[39] = (uint8_t)(crc >> 8);
    ck_assert_int_eq(master_packet_decode(b, sizeof(b), &d), -EPROTO);
}
END_TEST

START_TEST(identity_roundtrip)
{
    master_identity_t id = {.version = 1, .num_joints = 6, .firmware = 0x0203, .rate_hz = 500,
                            .model = "LONGMODEL"}, d;
    uint8_t b[MASTER_IDENTITY_LEN];
    master_identity_encode(&id, b);
    ck_assert_int_eq(master_identity_decode(b, sizeof(b), &d), 0);
    ck_assert_str_eq(d.model, "LONGMODE"); /* 8 bytes on the wire */
    ck_assert_uint_eq(d.firmware, 0x0203);
    ck_assert_uint_eq(d.rate_hz, 500);
    ck_assert_int_eq(master_identity_decode(b, 8, &d), -EMSGSIZE);
}
END_TEST

/* ------------------------------------------------------------ calibration */

START_TEST(counts_direction_offset)
{
    master_joint_calib_t j = {.counts_per_rev = 4000, .zero = 1000, .direction = 1,
                              .min_rad = -M_PI, .max_rad = M_PI};
    ck_assert_double_eq_tol(master_counts_to_rad(&j, 1000), 0, 1e-12);
    ck_assert_double_eq_tol(master_counts_to_rad(&j, 2000), M_PI / 2, 1e-12);
    ck_assert_double_eq_tol(master_counts_to_rad(&j, 0), -M_PI / 2, 1e-12);
    j.direction = -1;
    ck_assert_double_eq_tol(master_counts_to_rad(&j, 2000), -M_PI / 2, 1e-12);
    /* Multi-turn counts are not wrapped. */
    j.direction = 1;
    ck_assert_double_eq_tol(master_counts_to_rad(&j, 1000 + 6000), 3 * M_PI, 1e-12);
}
END_TEST

START_TEST(counts_wrap)
{
    /* Single-turn absolute encoder, joint range 0..300 deg: counts repeat
     * every turn; the angle lands in [centre - 180, centre + 180). */
    master_joint_calib_t j = {.counts_per_rev = 3600, .zero = 100, .direction = 1,
                              .min_rad = 0, .max_rad = 300 * DEG, .wrap = true};
    ck_assert_double_eq_tol(master_counts_to_rad(&j, 100), 0, 1e-12);
    ck_assert_double_eq_tol(master_counts_to_rad(&j, 100 + 2900), 290 * DEG, 1e-12);
    /* 5 deg below zero is -5, not 355: the window is [-30, 330). */
    ck_assert_double_eq_tol(master_counts_to_rad(&j, 50), -5 * DEG, 1e-12);
    ck_assert(!master_angle_in_range(&j, master_counts_to_rad(&j, 50)));
    /* Past the encoder's rollover (counts 3599 -> 0) the angle continues. */
    j.zero = 3500;
    ck_assert_double_eq_tol(master_counts_to_rad(&j, 3590), 9 * DEG, 1e-12);
    ck_assert_double_eq_tol(master_counts_to_rad(&j, 50), 15 * DEG, 1e-12);
    j.zero = 100;
    ck_assert_double_eq_tol(master_counts_to_rad(&j, 100 + 3600 * 5 + 10), 1 * DEG, 1e-12);
    /* Direction -1 around a symmetric range: 10 counts below zero -> +1 deg. */
    master_joint_calib_t k = {.counts_per_rev = 3600, .zero = 0, .direction = -1,
                              .min_rad = -170 * DEG, .max_rad = 170 * DEG, .wrap = true};
    ck_assert_double_eq_tol(master_counts_to_rad(&k, 3590), 1 * DEG, 1e-12);
    ck_assert_double_eq_tol(master_counts_to_rad(&k, 10), -1 * DEG, 1e-12);
    ck_assert(!master_angle_in_range(&k, master_counts_to_rad(&k, 1780))); /* -178 deg */
}
END_TEST

START_TEST(calib_default_valid)
{
    master_calib_t c;
    char err[256] = "";
    master_calib_default(&c);
    ck_assert_int_eq(master_calib_validate(&c, err, sizeof(err)), 0);
    ck_assert_double_eq_tol(c.joint[5].max_rad, 266 * DEG, 1e-12);
}
END_TEST

START_TEST(calib_load_good)
{
    master_calib_t c;
    char err[256] = "";
    ck_assert_msg(master_calib_load(TARS_MASTER_DATA "/good.cal", &c, err, sizeof(err)) == 0, "%s", err);
    ck_assert_int_eq(c.joint[0].counts_per_rev, 4096);
    ck_assert_int_eq(c.joint[0].zero, 1024);
    ck_assert_int_eq(c.joint[0].direction, -1);
    ck_assert(c.joint[0].wrap);
    ck_assert_double_eq_tol(c.joint[0].min_rad, -170 * DEG, 1e-12);
    ck_assert_int_eq(c.joint[1].counts_per_rev, 20000);
    ck_assert_int_eq(c.joint[1].zero, -500);
    ck_assert_double_eq_tol(c.joint[1].max_rad, 225 * DEG, 1e-12);
    ck_assert_int_eq(c.joint[2].counts_per_rev, 16384); /* not in the file: default */
    ck_assert_double_eq_tol(c.max_step_rad, 4 * DEG, 1e-12);
    ck_assert_int_eq(c.max_seq_gap, 3);
    ck_assert_int_eq(c.timeout_ms, 12);
}
END_TEST

static const struct {
    const char *file, *want;
} bad_files[] = {
    {"bad_direction.cal", "bad_direction.cal:1: joint2.direction: must be 1 or -1"},
    {"bad_cpr.cal", "bad_cpr.cal:3: joint3.counts_per_rev: must be > 0"},
    {"bad_range.cal", "bad_range.cal:1: joint1.min_deg: must be below max_deg"},
    {"bad_joint.cal", "bad_joint.cal:1: joint7.zero: unknown key"},
    {"bad_number.cal", "bad_number.cal:1: joint1.zero: not a 32-bit integer: '12abc'"},
    {"bad_duplicate.cal", "bad_duplicate.cal:2: joint1.zero: set twice (first on line 1)"},
    {"bad_syntax.cal", "bad_syntax.cal:1: expected 'key = value'"},
    {"bad_wrap.cal", "bad_wrap.cal:1: joint6.wrap: a single-turn encoder"},
    {"bad_bool.cal", "bad_bool.cal:1: joint4.wrap: must be true or false"},
    {"bad_timeout.cal", "bad_timeout.cal:1: timeout_ms: must be 1..10000"},
    {"bad_step.cal", "bad_step.cal:1: max_step_deg: must be > 0"},
    {"missing.cal", "missing.cal: open: No such file or directory"},
};

START_TEST(calib_load_bad)
{
    char path[512], err[512] = "";
    master_calib_t c;
    snprintf(path, sizeof(path), "%s/%s", TARS_MASTER_DATA, bad_files[_i].file);
    int rc = master_calib_load(path, &c, err, sizeof(err));
    ck_assert_msg(rc < 0, "%s loaded", bad_files[_i].file);
    ck_assert_msg(strstr(err, bad_files[_i].want) != NULL, "error '%s' lacks '%s'", err, bad_files[_i].want);
    ck_assert_msg(strchr(err, '\n') == NULL, "error is not one line");
}
END_TEST

/* A FIFO, a directory or a device named as the calibration: refused at
 * once, by name. */
START_TEST(calib_refuses_what_is_not_a_file)
{
    not_regular_t n;
    ck_assert_int_eq(not_regular_make(&n), 0);
    for (int i = 0; i < 3; i++) {
        master_calib_t c;
        char err[512] = "";
        ck_assert_int_lt(master_calib_load(n.path[i], &c, err, sizeof(err)), 0);
        ck_assert_msg(strstr(err, n.path[i]) && strstr(err, n.what[i]), "%s: '%s' lacks '%s'",
                      n.path[i], err, n.what[i]);
    }
    not_regular_remove(&n);
}
END_TEST

/* ------------------------------------------------------------ state machine */

static master_sm_t sm;
static master_packet_t pk;

static void sm_setup(void)
{
    master_calib_t c;
    master_calib_default(&c);
    master_sm_init(&sm, &c);
    memset(&pk, 0, sizeof(pk));
    pk.seq = 65530; /* exercise the 16-bit wrap */
    pk.device_us = 0xffffffffu - 10000;
}

/* Feeds the next packet (seq +1, 4 ms later) with the given buttons and
 * joint-1 counts. */
static master_sample_t feed(uint16_t buttons, int32_t c0)
{
    master_sample_t s;
    pk.buttons = buttons;
    pk.counts[0] = c0;
    master_sm_on_packet(&sm, &pk, 0, &s);
    pk.seq++;
    pk.device_us += 4000;
    return s;
}

START_TEST(sm_enable_edge_arms)
{
    master_sample_t s = feed(MASTER_BTN_ENABLE, 0);
    ck_assert_int_eq(s.link_state, MASTER_LINK_OK);
    ck_assert_msg(s.holding, "a switch held at connect must not make the arm live");
    s = feed(MASTER_BTN_ENABLE, 10);
    ck_assert(s.holding);
    s = feed(0, 20);
    ck_assert(s.holding);
    s = feed(MASTER_BTN_ENABLE, 30);
    ck_assert(!s.holding);
    ck_assert_int_eq(s.counts[0], 30);
    s = feed(MASTER_BTN_ENABLE | MASTER_BTN_GRIPPER, 40);
    ck_assert(!s.holding);
    ck_assert_uint_eq(s.buttons, MASTER_BTN_ENABLE | MASTER_BTN_GRIPPER);
    /* Release: held at the last live value while the master moves on. */
    s = feed(0, 50);
    ck_assert(s.holding);
    ck_assert_int_eq(s.counts[0], 40);
    ck_assert_double_eq_tol(s.q[0], 40 * 2 * M_PI / 16384, 1e-12);
    ck_assert_int_eq(s.fault, MASTER_FAULT_NONE);
    /* seq and device time unwrap across 16 / 32 bits */
    ck_assert_uint_eq(s.seq, 65530u + 5);
    ck_assert_int_eq(s.device_us, (int64_t)0xffffffffu - 10000 + 5 * 4000);
}
END_TEST

static void go_live(void)
{
    feed(0, 0);
    master_sample_t s = feed(MASTER_BTN_ENABLE, 0);
    ck_assert(!s.holding);
}

START_TEST(sm_jump_holds_until_repress)
{
    go_live();
    master_sample_t s = feed(MASTER_BTN_ENABLE, 100);
    ck_assert(!s.holding);
    s = feed(MASTER_BTN_ENABLE, 100 + 1000); /* 22 deg in one sample */
    ck_assert(s.holding);
    ck_assert_int_eq(s.fault, MASTER_FAULT_JUMP);
    ck_assert_int_eq(s.link_state, MASTER_LINK_FAULT);
    ck_assert_int_eq(s.counts[0], 100);
    /* Plausible again: link OK, but never live until release + press. */
    for (int i = 0; i < 5; i++) {
        s = feed(MASTER_BTN_ENABLE, 1100 + i);
        ck_assert_int_eq(s.link_state, MASTER_LINK_OK);
        ck_assert(s.holding);
        ck_assert_int_eq(s.latched, MASTER_FAULT_JUMP);
        ck_assert_int_eq(s.counts[0], 100);
    }
    feed(0, 1110);
    s = feed(MASTER_BTN_ENABLE, 1111);
    ck_assert(!s.holding);
    ck_assert_int_eq(s.counts[0], 1111);
    ck_assert_int_eq(s.latched, MASTER_FAULT_NONE);
}
END_TEST

START_TEST(sm_seq_gap_and_repeat)
{
    go_live();
    pk.seq += 2; /* 2 lost: tolerated (max_seq_gap 2) */
    master_sample_t s = feed(MASTER_BTN_ENABLE, 0);
    ck_assert(!s.holding);
    pk.seq += 3; /* 3 lost: fault */
    s = feed(MASTER_BTN_ENABLE, 0);
    ck_assert_int_eq(s.fault, MASTER_FAULT_SEQ_GAP);
    ck_assert(s.holding);
    feed(0, 0);
    feed(MASTER_BTN_ENABLE, 0);
    pk.seq--; /* the same seq again */
    s = feed(MASTER_BTN_ENABLE, 0);
    ck_assert_int_eq(s.fault, MASTER_FAULT_SEQ_GAP);
}
END_TEST

START_TEST(sm_range_and_encoder)
{
    go_live();
    master_sample_t s = feed(MASTER_BTN_ENABLE, 8000); /* 175.8 deg > 160: but also a jump */
    ck_assert(s.holding);
    ck_assert_int_eq(s.fault, MASTER_FAULT_RANGE); /* range is checked first */
    ck_assert_int_eq(s.counts[0], 0);
    feed(0, 0);
    feed(MASTER_BTN_ENABLE, 0);
    pk.flags = MASTER_PKT_FLAG_ENCODER_FAULT;
    s = feed(MASTER_BTN_ENABLE, 0);
    ck_assert_int_eq(s.fault, MASTER_FAULT_ENCODER);
    ck_assert(s.holding);
}
END_TEST

START_TEST(sm_transport_fault_holds)
{
    go_live();
    master_sample_t s = feed(MASTER_BTN_ENABLE, 42);
    master_sm_on_fault(&sm, MASTER_FAULT_TIMEOUT, 7, &s);
    ck_assert(s.holding);
    ck_assert_int_eq(s.link_state, MASTER_LINK_FAULT);
    ck_assert_int_eq(s.counts[0], 42);
    ck_assert_int_eq(s.sample_us, 7);
    /* The board answers again with the switch still held: not live. */
    s = feed(MASTER_BTN_ENABLE, 43);
    ck_assert(s.holding);
    ck_assert_int_eq(s.link_state, MASTER_LINK_OK);
    /* A new session (reconnect) starts CONNECTING and disarmed. */
    master_sm_new_session(&sm);
    master_sm_on_fault(&sm, MASTER_FAULT_UNPLUG, 8, &s);
    ck_assert_int_eq(s.counts[0], 42);
}
END_TEST

/* A held sample repeats the board's newest seq, also when a timeout is what
 * is published: the held pose's own seq (that of the packet it was taken
 * from, 189 packets back in the run where test_status saw it) would make
 * the stream go backwards. */
START_TEST(sm_fault_repeats_the_newest_seq)
{
    master_sample_t s = feed(MASTER_BTN_ENABLE, 0); /* held at connect: the first pose held */
    const uint64_t first = s.seq;
    for (int i = 0; i < 20; i++)
        s = feed(MASTER_BTN_ENABLE, 0);
    ck_assert(s.holding);
    const uint64_t newest = s.seq;
    const int64_t newest_dev = s.device_us;
    ck_assert_uint_eq(newest, first + 20);
    master_sm_on_fault(&sm, MASTER_FAULT_TIMEOUT, 9, &s);
    ck_assert(s.holding);
    ck_assert_uint_eq(s.seq, newest);
    ck_assert_int_eq(s.device_us, newest_dev);
    /* Live, then a timeout: the same. */
    feed(0, 0);
    s = feed(MASTER_BTN_ENABLE, 5);
    ck_assert(!s.holding);
    for (int i = 0; i < 3; i++)
        s = feed(MASTER_BTN_ENABLE, 5);
    master_sample_t f;
    master_sm_on_fault(&sm, MASTER_FAULT_TIMEOUT, 10, &f);
    ck_assert_uint_eq(f.seq, s.seq);
}
END_TEST

static Suite *suite(void)
{
    Suite *s = suite_create("master_calib");
    TCase *t = tcase_create("packet");
    tcase_add_test(t, packet_roundtrip);
    tcase_add_test(t, packet_errors);
    tcase_add_test(t, identity_roundtrip);
    suite_add_tcase(s, t);
    t = tcase_create("calibration");
    tcase_add_test(t, counts_direction_offset);
    tcase_add_test(t, counts_wrap);
    tcase_add_test(t, calib_default_valid);
    tcase_add_test(t, calib_load_good);
    tcase_add_test(t, calib_refuses_what_is_not_a_file);
    tcase_add_loop_test(t, calib_load_bad, 0, (int)(sizeof(bad_files) / sizeof(bad_files[0])));
    suite_add_tcase(s, t);
    t = tcase_create("state_machine");
    tcase_add_checked_fixture(t, sm_setup, NULL);
    tcase_add_test(t, sm_enable_edge_arms);
    tcase_add_test(t, sm_jump_holds_until_repress);
    tcase_add_test(t, sm_seq_gap_and_repeat);
    tcase_add_test(t, sm_range_and_encoder);
    tcase_add_test(t, sm_transport_fault_holds);
    tcase_add_test(t, sm_fault_repeats_the_newest_seq);
    suite_add_tcase(s, t);
    return s;
}

int main(void)
{
    SRunner *r = srunner_create(suite());
    srunner_run_all(r, CK_NORMAL);
    int failed = srunner_ntests_failed(r);
    srunner_free(r);
    return failed ? 1 : 0;
}
