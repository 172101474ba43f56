/* Check suite of server/master against the emulated DAQ board
 * (firmware_shims/master_emu): the real libusb reads an emulated usbfs
 * device served by umockdev in this process, and the serial variant reads a
 * pty. Samples flow at the board rate (checked on device time, not wall
 * time), the dead-man gates the output, every fault holds the last live
 * values on the very sample that shows it and never resumes until the
 * enable is released and pressed again, and an unplugged board reconnects.
 *
 * umockdev redirects /sys and /dev only for processes running with
 * libumockdev-preload, so main() re-executes this binary with it preloaded
 * (the same thing umockdev-wrapper does). Each test forks (CK_FORK) and
 * builds its own testbed. Waits are bounded generously and never asserted
 * as durations. */
#include <check.h>
#include <errno.h>
#include <math.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "master.h"
#include "master_emu.h"

#define WAIT_MS 5000 /* upper bound for any wait; a healthy run needs a few ms */

static master_emu_t *emu;
static master_t *m;
static emu_board_config_t bc;

/* The default 10 ms cycle timeout is right for a real board; on a loaded
 * 2-core CI machine the emulator thread can be descheduled for longer, and
 * a spurious timeout would disarm the arm mid-test. Faults are still judged
 * per sample; only the silence needed for a TIMEOUT grows. */
static void test_calib(master_calib_t *cal)
{
    master_calib_default(cal);
    cal->timeout_ms = 250;
}

static void teardown(void)
{
    master_destroy(m);
    m = NULL;
    master_emu_destroy(emu);
    emu = NULL;
}

static emu_board_t *board(void)
{
    return master_emu_board(emu);
}

static void start_usb(const char *spec)
{
    char err[256] = "";
    emu_board_config_default(&bc);
    bc.sway_counts = 50; /* a slowly moving arm: ~1 deg, far below the jump limit */
    emu = master_emu_usb_create(&bc, 0x1209, 0x0001, "EMU0001", err, sizeof(err));
    ck_assert_msg(emu != NULL, "%s", err);
    master_calib_t cal;
    test_calib(&cal);
    m = master_create(spec, &cal, err, sizeof(err));
    ck_assert_msg(m != NULL, "master_create(%s): %s", spec, err);
}

static void start_serial(void)
{
    char err[256] = "", spec[160];
    emu_board_config_default(&bc);
    bc.sway_counts = 50;
    emu = master_emu_serial_create(&bc, err, sizeof(err));
    ck_assert_msg(emu != NULL, "%s", err);
    master_calib_t cal;
    test_calib(&cal);
    snprintf(spec, sizeof(spec), "serial:%s?baud=115200", master_emu_path(emu));
    m = master_create(spec, &cal, err, sizeof(err));
    ck_assert_msg(m != NULL, "master_create(%s): %s", spec, err);
}

/* The next queued sample, waiting on master_fd() like a server loop. */
static void next(master_sample_t *s)
{
    for (int waited = 0; waited < WAIT_MS; waited += 10) {
        if (master_read(m, s) == 0)
            return;
        struct pollfd p = {.fd = master_fd(m), .events = POLLIN};
        poll(&p, 1, 10);
    }
    ck_abort_msg("%s: no sample within %d ms", master_name(m), WAIT_MS);
}

/* Reads samples until pred holds; aborts after about WAIT_MS worth. */
static void until(master_sample_t *s, bool (*pred)(const master_sample_t *), const char *what)
{
    for (int i = 0; i < WAIT_MS / 2; i++) { /* >= 2 ms per sample at 250 Hz */
        next(s);
        if (pred(s))
            return;
    }
    ck_abort_msg("%s: never %s (link %d, holding %d, latched %s)", master_name(m), what, s->link_state,
                 s->holding, master_fault_name(s->latched));
}

static bool is_ok(const master_sample_t *s) { return s->link_state == MASTER_LINK_OK; }
static bool is_live(const master_sample_t *s) { return !s->holding; }
static bool is_fault(const master_sample_t *s) { return s->link_state == MASTER_LINK_FAULT; }
static bool is_released(const master_sample_t *s)
{
    return s->link_state == MASTER_LINK_OK && !(s->buttons & MASTER_BTN_ENABLE);
}

/* Operator presses the dead-man (after a release) and the output goes live. */
static master_sample_t go_live(void)
{
    master_sample_t s;
    until(&s, is_ok, "OK");
    emu_board_inject(board(), EMU_FAULT_DEADMAN_RELEASE);
    until(&s, is_released, "showing the enable released");
    emu_board_inject(board(), EMU_FAULT_DEADMAN_PRESS);
    until(&s, is_live, "live after pressing enable");
    return s;
}

static void assert_held(const master_sample_t *s, const master_sample_t *live)
{
    ck_assert(s->holding);
    for (int j = 0; j < MASTER_JOINTS; j++) {
        ck_assert_int_eq(s->counts[j], live->counts[j]);
        ck_assert_double_eq(s->q[j], live->q[j]);
    }
}

/* ------------------------------------------------------------ flow */

START_TEST(usb_samples_flow)
{
    start_usb("usb:1209:0001");
    master_sample_t s, prev;
    until(&prev, is_ok, "OK");
    master_stats_t st;
    master_stats(m, &st);
    ck_assert(st.have_identity);
    ck_assert_str_eq(st.identity.model, "TARSDAQ");
    ck_assert_uint_eq(st.identity.rate_hz, 250);
    int64_t period = 1000000 / st.identity.rate_hz;
    for (int i = 0; i < 250; i++) {
        next(&s);
        ck_assert_msg(s.link_state == MASTER_LINK_OK, "fault %s", master_fault_name(s.fault));
        ck_assert_uint_eq(s.seq, prev.seq + 1);
        /* Device time: every sample one board period apart, and that period
         * meets the >= 100 Hz contract of TARS_MASTER_ARM. */
        ck_assert_int_eq(s.device_us - prev.device_us, period);
        ck_assert_int_le(s.device_us - prev.device_us, 10000);
        ck_assert(s.holding); /* nobody pressed the dead-man */
        prev = s;
    }
}
END_TEST

START_TEST(usb_serial_number)
{
    start_usb("usb:1209:0001?serial=EMU0001");
    master_sample_t s;
    until(&s, is_ok, "OK with the right serial number");
    master_destroy(m);
    master_calib_t cal;
    test_calib(&cal);
    char err[256];
    m = master_create("usb:1209:0001?serial=OTHER", &cal, err, sizeof(err));
    ck_assert_msg(m != NULL, "%s", err);
    for (int i = 0; i < 20; i++) {
        next(&s);
        ck_assert_int_eq(s.link_state, MASTER_LINK_FAULT);
        ck_assert_int_eq(s.fault, MASTER_FAULT_UNPLUG);
        ck_assert(s.holding);
    }
}
END_TEST

/* ------------------------------------------------------------ dead-man */

START_TEST(usb_deadman_gating)
{
    start_usb("usb:1209:0001");
    master_sample_t s;
    /* Held from power-up: a switch found pressed does not make the arm live. */
    emu_board_inject(board(), EMU_FAULT_DEADMAN_PRESS);
    until(&s, is_ok, "OK");
    for (int i = 0; i < 50; i++) {
        next(&s);
        ck_assert(s.holding);
    }
    master_sample_t live = go_live();
    ck_assert_uint_eq(live.buttons & MASTER_BTN_ENABLE, MASTER_BTN_ENABLE);
    /* Live output follows the board. */
    int32_t c[MASTER_JOINTS] = {100, 200, -200, 0, 0, 0}; /* a step below the jump limit */
    emu_board_set_counts(board(), c);
    do
        next(&s);
    while (!s.holding && abs(s.counts[1] - 200) > 60);
    ck_assert(!s.holding);
    ck_assert_double_eq_tol(s.q[1], 200 * 2 * M_PI / 16384, 60 * 2 * M_PI / 16384);
    live = s;
    /* Release: held at once, values frozen while the master moves on. */
    emu_board_inject(board(), EMU_FAULT_DEADMAN_RELEASE);
    do {
        live = s;
        next(&s);
    } while (!s.holding);
    ck_assert_uint_eq(s.seq, live.seq + 1);
    assert_held(&s, &live);
    int32_t c2[MASTER_JOINTS] = {0, 0, 0, 0, 0, 0};
    emu_board_set_counts(board(), c2);
    for (int i = 0; i < 50; i++) {
        next(&s);
        assert_held(&s, &live);
    }
}
END_TEST

/* ------------------------------------------------------------ faults */

static const struct {
    emu_fault_t inject;
    master_fault_t want;
    unsigned seq_after; /* seq step from the last live to the fault sample; 0: held seq */
} faults[] = {
    {EMU_FAULT_CORRUPT_CRC, MASTER_FAULT_CRC, 0},
    {EMU_FAULT_OUT_OF_RANGE, MASTER_FAULT_RANGE, 1},
    {EMU_FAULT_JUMP, MASTER_FAULT_JUMP, 1},
    {EMU_FAULT_SEQ_GAP, MASTER_FAULT_SEQ_GAP, 11},
    {EMU_FAULT_ENCODER, MASTER_FAULT_ENCODER, 1},
    {EMU_FAULT_STALL, MASTER_FAULT_TIMEOUT, 0},
};

/* Injects faults[i]; checks the first non-live sample is that fault, comes
 * right after the last live one, and holds its values; then that nothing
 * resumes with the enable still held, and that release + press does. */
static void check_fault(int i)
{
    master_sample_t live = go_live(), s;
    emu_board_inject(board(), faults[i].inject);
    for (;;) {
        next(&s);
        if (s.holding)
            break;
        live = s;
    }
    ck_assert_msg(s.fault == faults[i].want, "fault %s, want %s", master_fault_name(s.fault),
                  master_fault_name(faults[i].want));
    ck_assert_int_eq(s.link_state, MASTER_LINK_FAULT);
    ck_assert_uint_eq(s.seq, live.seq + faults[i].seq_after);
    assert_held(&s, &live);
    if (faults[i].inject == EMU_FAULT_STALL)
        emu_board_inject(board(), EMU_FAULT_RESUME);
    /* The board is healthy again and the operator still holds the enable:
     * the link recovers, the output does not. */
    until(&s, is_ok, "OK again after the fault");
    for (int k = 0; k < 50; k++) {
        next(&s);
        ck_assert_uint_eq(s.buttons & MASTER_BTN_ENABLE, MASTER_BTN_ENABLE);
        assert_held(&s, &live);
    }
    go_live();
}

START_TEST(usb_fault_holds)
{
    start_usb("usb:1209:0001");
    check_fault(_i);
}
END_TEST

START_TEST(usb_unplug_reconnect)
{
    start_usb("usb:1209:0001");
    master_sample_t live = go_live(), s;
    emu_board_inject(board(), EMU_FAULT_UNPLUG);
    for (;;) {
        next(&s);
        if (s.holding)
            break;
        live = s;
    }
    ck_assert_msg(s.fault == MASTER_FAULT_UNPLUG, "fault %s", master_fault_name(s.fault));
    assert_held(&s, &live);
    /* While unplugged the stream of held samples continues (reopen fails). */
    for (int k = 0; k < 20; k++) {
        next(&s);
        ck_assert_int_eq(s.link_state, MASTER_LINK_FAULT);
        assert_held(&s, &live);
    }
    emu_board_inject(board(), EMU_FAULT_REPLUG);
    until(&s, is_ok, "OK after replug");
    master_stats_t st;
    master_stats(m, &st);
    ck_assert_uint_eq(st.reconnects, 1);
    ck_assert_uint_ge(st.faults[MASTER_FAULT_UNPLUG], 1);
    for (int k = 0; k < 20; k++) {
        next(&s);
        assert_held(&s, &live); /* enable still held from before: not live */
    }
    go_live();
}
END_TEST

/* ------------------------------------------------------------ serial */

START_TEST(serial_flow_and_faults)
{
    start_serial();
    master_sample_t s, prev;
    until(&prev, is_ok, "OK on the pty");
    for (int i = 0; i < 100; i++) {
        next(&s);
        ck_assert_msg(s.link_state == MASTER_LINK_OK, "fault %s", master_fault_name(s.fault));
        ck_assert_uint_eq(s.seq, prev.seq + 1);
        ck_assert_int_eq(s.device_us - prev.device_us, 1000000 / 250);
        prev = s;
    }
    check_fault(0); /* CRC */
    check_fault(2); /* jump */
    check_fault(5); /* stall */
}
END_TEST

/* ------------------------------------------------------------ specs */

START_TEST(bad_specs)
{
    static const char *const bad[] = {"usb:12", "usb:1209:zz", "usb:1209:0001?bogus=1", "serial:",
                                      "serial:/dev/ttyX?baud=12", "sim:", "hid:1:2"};
    master_calib_t cal;
    test_calib(&cal);
    for (size_t i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
        char err[256] = "";
        master_t *x = master_create(bad[i], &cal, err, sizeof(err));
        ck_assert_msg(x == NULL, "%s accepted", bad[i]);
        ck_assert_msg(strstr(err, bad[i]) != NULL, "error '%s' does not name '%s'", err, bad[i]);
    }
    /* the serial variant has the tty layer's whole baud table (to 4 Mbaud) */
    char err[256] = "";
    master_t *fast = master_create("serial:/dev/tars-no-such-tty?baud=3000000", &cal, err,
                                   sizeof(err));
    ck_assert_msg(fast != NULL, "%s", err);
    master_destroy(fast);
    cal.joint[2].direction = 0;
    ck_assert(master_create("usb:1209:0001", &cal, err, sizeof(err)) == NULL);
    ck_assert_msg(strstr(err, "joint3.direction") != NULL, "%s", err);
}
END_TEST

START_TEST(absent_device_holds)
{
    char err[256];
    master_calib_t cal;
    master_calib_default(&cal);
    m = master_create("serial:/dev/nonexistent-master", &cal, err, sizeof(err));
    ck_assert_msg(m != NULL, "%s", err);
    master_sample_t s;
    until(&s, is_fault, "FAULT");
    ck_assert_int_eq(s.fault, MASTER_FAULT_UNPLUG);
    ck_assert(s.holding);
}
END_TEST

static Suite *suite(void)
{
    Suite *s = suite_create("master");
    TCase *t = tcase_create("usb");
    tcase_add_checked_fixture(t, NULL, teardown);
    tcase_set_timeout(t, 60);
    tcase_add_test(t, usb_samples_flow);
    tcase_add_test(t, usb_serial_number);
    tcase_add_test(t, usb_deadman_gating);
    tcase_add_loop_test(t, usb_fault_holds, 0, (int)(sizeof(faults) / sizeof(faults[0])));
    tcase_add_test(t, usb_unplug_reconnect);
    suite_add_tcase(s, t);
    t = tcase_create("serial");
    tcase_add_checked_fixture(t, NULL, teardown);
    tcase_set_timeout(t, 60);
    tcase_add_test(t, serial_flow_and_faults);
    suite_add_tcase(s, t);
    t = tcase_create("specs");
    tcase_add_checked_fixture(t, NULL, teardown);
    tcase_add_test(t, bad_specs);
    tcase_add_test(t, absent_device_holds);
    suite_add_tcase(s, t);
    return s;
}

int main(int argc, char **argv)
{
    (void)argc;
    const char *pre = getenv("LD_PRELOAD");
    if (!pre || !strstr(pre, "umockdev-preload")) {
        char buf[1024];
        snprintf(buf, sizeof(buf), "libumockdev-preload.so.0%s%s", pre ? ":" : "", pre ? pre : "");
        setenv("LD_PRELOAD", buf, 1);
        execv("/proc/self/exe", argv);
        fprintf(stderr, "test_master: re-exec under libumockdev-preload: %s\n", strerror(errno));
        return 1;
    }
    SRunner *r = srunner_create(suite());
    srunner_run_all(r, CK_NORMAL);
    int failed = srunner_ntests_failed(r);
    srunner_free(r);
    return failed ? 1 : 0;
}
