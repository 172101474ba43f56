/* The controller's side (firmware_shims/controller): the same ctrl.c that
 * the Cortex-M reference firmware is built from, on a host pty
 * (tars-ctrl-host), driven by the real tars-server over the serial
 * protocol: a signed plan sent with tars-plan over real multicast must
 * complete, and the robot must be where the plan ends. Plus the library on
 * its own: STOP latches, setpoints are refused until ENABLE, the watchdog
 * holds a move whose setpoints stop. */
#include <math.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include <lcm/lcm.h>

#include "ctrl.h"
#include "proc_util.h"
#include "tars_joint_state_t.h"

#include <check.h>
#include "check_main.h"

#if !defined(TARS_BIN_DIR)
#error "TARS_BIN_DIR must be defined by the build"
#endif

/* ---- the library alone: frames in, frames out, no OS ---- */

static uint8_t out[4096];
static size_t out_len;

static void tx(void *user, const uint8_t *f, uint32_t len)
{
    if (out_len + len <= sizeof out) {
        memcpy(out + out_len, f, len);
        out_len += len;
    }
}

static void feed(ctrl_t *c, wire_msg_t *m, uint16_t seq, uint32_t now)
{
    uint8_t frame[WIRE_MAX_FRAME];
    size_t n;
    m->seq = seq;
    ck_assert_int_eq(wire_encode(m, frame, sizeof frame, &n), 0);
    ctrl_rx(c, frame, (uint32_t)n, now);
}

/* The last reply (ACK/NAK) in the output so far. */
static int last_reply(wire_msg_t *r)
{
    wire_decoder_t d;
    uint8_t buf[WIRE_MAX_BODY];
    wire_decoder_init(&d, buf, sizeof buf);
    size_t off = 0, used;
    wire_msg_t m;
    int found = 0;
    while (off < out_len) {
        if (wire_decoder_feed(&d, out + off, out_len - off, &used, &m) == 1 &&
            (m.type == WIRE_MSG_ACK || m.type == WIRE_MSG_NAK)) {
            *r = m;
            found = 1;
        }
        off += used;
        if (!used)
            break;
    }
    return found;
}

START_TEST(rules_stop_enable_watchdog)
{
    ctrl_config_t cfg;
    ctrl_config_puma560(&cfg);
    int32_t q[CTRL_JOINTS] = {0};
    ctrl_t c;
    out_len = 0;
    ctrl_init(&c, &cfg, tx, NULL, q);
    wire_msg_t stop = {.type = WIRE_MSG_STOP}, sp = {.type = WIRE_MSG_SETPOINT},
               en = {.type = WIRE_MSG_ENABLE}, r;
    feed(&c, &stop, 1, 1000);
    ck_assert(last_reply(&r) && r.type == WIRE_MSG_ACK && r.u.ack.acked_type == WIRE_MSG_STOP);
    sp.u.setpoint.q_urad[0] = 1000;
    feed(&c, &sp, 2, 200000);
    ck_assert(last_reply(&r) && r.type == WIRE_MSG_NAK && r.u.ack.status == WIRE_STATUS_STOPPED);
    feed(&c, &en, 3, 400000);
    feed(&c, &sp, 4, 410000);
    ctrl_servo_cmd_t cmd;
    ctrl_tick(&c, 411000, &cmd);
    ck_assert(cmd.drives_on && !cmd.hold && cmd.target_urad[0] == 1000);
    /* A setpoint far beyond what a joint can do in 10 ms: refused as a jump. */
    sp.u.setpoint.q_urad[0] = 900000;
    feed(&c, &sp, 5, 420000);
    ck_assert(last_reply(&r) && r.type == WIRE_MSG_NAK && r.u.ack.status == WIRE_STATUS_JUMP);
    /* Still moving, and no setpoint for > 100 ms: hold where it is. */
    int16_t qd[CTRL_JOINTS] = {0};
    q[0] = 500;
    ctrl_set_measured(&c, q, qd, 128, true);
    ctrl_tick(&c, 600000, &cmd);
    ck_assert(cmd.hold && cmd.target_urad[0] == 500);
    ck_assert_int_eq(ctrl_counts(&c)->watchdog_holds, 1);
}
END_TEST

/* ---- the same sources against tars-server ---- */

static int64_t mono_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

static double last_q0 = NAN;
static void on_joints(const lcm_recv_buf_t *rb, const char *ch, const tars_joint_state_t *m,
                      void *u)
{
    if (m->num_joints == 6 && m->link_state == TARS_JOINT_STATE_T_LINK_OK)
        last_q0 = m->q[0];
}

/* The controller started by argv (it prints `marker` then its pty's path
 * on one line; merged stderr), tars-server --key on that pty, and a signed
 * plan of `seconds` from the emulators' start pose, sent settle_ms after the
 * link is up: the link must come up at that pose and the plan complete
 * with the arm at its last waypoint. */
static void plan_completes_on(char *const argv[], const char *marker, const char *who,
                              double seconds, int settle_ms)
{
    char dir[] = "/tmp/tars-ctrl-XXXXXX";
    ck_assert_ptr_nonnull(mkdtemp(dir));
    char key[256], plan[256], cmd[600];
    snprintf(key, sizeof key, "%s/key", dir);
    snprintf(plan, sizeof plan, "%s/plan.yaml", dir);
    snprintf(cmd, sizeof cmd, "%s/tars-keygen --out %s >/dev/null", TARS_BIN_DIR, key);
    ck_assert_int_eq(system(cmd), 0);
    FILE *f = fopen(plan, "w");
    ck_assert_ptr_nonnull(f);
    fprintf(f,
            "robot: puma560\nplan_id: 5\nwaypoints:\n"
            "  - {q: [0, 0.785398163, -3.141592654, 0, 0.785398163, 0], t: 0.0}\n"
            "  - {q: [0.3, 0.785398163, -3.141592654, 0, 0.785398163, 0], t: %.1f}\n",
            seconds);
    fclose(f);
    const char *url = "udpm://239.255.76.67:7765?ttl=0";
    lcm_t *lcm = lcm_create(url);
    ck_assert_ptr_nonnull(lcm);
    last_q0 = NAN;
    tars_joint_state_t_subscribe(lcm, "TARS_JOINT_STATE", on_joints, NULL);

    test_proc_t host, srv, op;
    ck_assert_int_eq(test_proc_start(&host, argv, NULL, TEST_PROC_STDOUT | TEST_PROC_MERGE_STDERR),
                     0);
    char line[512], robot[600], pty[256];
    ck_assert_msg(test_proc_wait_line(&host, marker, 20000, line, sizeof line) == 0,
                  "%s did not print its pty ('%s')", who, marker);
    const char *at = strstr(line, "/dev/");
    ck_assert_msg(at && sscanf(at, "%255[^ )]", pty) == 1, "no pty in '%s'", line);
    snprintf(robot, sizeof robot, "serial:%s", pty);
    char *srv_argv[] = {
        TARS_BIN_DIR "/tars-server", "--robot", robot, "--key", key, "--lcm", (char *)url, NULL};
    ck_assert_int_eq(test_proc_start(&srv, srv_argv, NULL, 0), 0);
    /* Wait for the link: joint states from the controller library. */
    for (int i = 0; i < 150 && isnan(last_q0); i++)
        lcm_handle_timeout(lcm, 100);
    ck_assert_msg(!isnan(last_q0), "no TARS_JOINT_STATE with link ok from %s", who);
    ck_assert_double_lt(fabs(last_q0), 1e-5);
    for (int64_t end = mono_ms() + settle_ms; mono_ms() < end;)
        lcm_handle_timeout(lcm, 50);
    char *op_argv[] = {
        TARS_BIN_DIR "/tars-plan", "send", "--key", key, "--lcm", (char *)url, plan, NULL};
    ck_assert_int_eq(test_proc_start(&op, op_argv, NULL, TEST_PROC_STDOUT | TEST_PROC_MERGE_STDERR),
                     0);
    /* Until its end state; `line` keeps the last status line for the message. */
    int completed = 0;
    snprintf(line, sizeof line, "(no status line)");
    for (int64_t end = mono_ms() + 30000; mono_ms() < end;) {
        char l[512];
        if (test_proc_wait_line(&op, "plan ", (int)(end - mono_ms()), l, sizeof l) != 0)
            break;
        snprintf(line, sizeof line, "%s", l);
        if (strstr(l, "COMPLETED"))
            completed = 1;
        if (completed || strstr(l, "ABORTED") || strstr(l, "REJECTED"))
            break;
    }
    int op_rc = test_proc_wait(&op, 10000);
    /* Joint states queued while we waited are old: drain for 1.5 s so the
     * last one read is from after the plan. */
    for (int64_t end = mono_ms() + 1500; mono_ms() < end;)
        lcm_handle_timeout(lcm, 50);
    test_proc_stop(&srv, 3000);
    test_proc_stop(&host, 3000);
    lcm_destroy(lcm);
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    if (system(cmd)) { /* leftover temp dir */
    }
    ck_assert_msg(completed && op_rc == 0, "%s: tars-plan exit %d, last line '%s'", who, op_rc,
                  line);
    ck_assert_msg(fabs(last_q0 - 0.3) < 0.01, "%s: q1 %.4f after the plan, want 0.3", who, last_q0);
}

START_TEST(plan_completes_on_the_firmware_sources)
{
    char *argv[] = {TARS_BIN_DIR "/tars-ctrl-host", NULL};
    plan_completes_on(argv, "pty ", "tars-ctrl-host", 1.5, 0);
}
END_TEST

/* The reference firmware itself, the ARM binary, on an emulated Cortex-M4
 * (QEMU's netduinoplus2, an STM32F405 like the reference board's F411 at
 * these addresses): its USART2 on a pty, its TIM2 servo clock, its
 * interrupt-driven UART, against the real server and a signed plan.
 * QEMU's USART hands the firmware its bytes one at a time and sends its
 * STATE frames a byte per write: until the server ticked once per frame
 * instead of once per wake, this plan aborted (FOLLOWING_ERROR) even on
 * an idle host. QEMU runs at SCHED_FIFO where the test may (root): it
 * stands in for a chip of its own, which no other process can starve. */
START_TEST(firmware_in_qemu_runs_a_plan)
{
    static char elf[512];
    snprintf(elf, sizeof elf, "%s/tars_ctrl_fw_qemu.elf", TARS_FIRMWARE_DIR);
    ck_assert_msg(access(elf, R_OK) == 0, "%s missing: run `make firmware` (make test does)", elf);
    ck_assert_msg(system("command -v qemu-system-arm >/dev/null") == 0,
                  "qemu-system-arm not found: apt-get install qemu-system-arm (make deps)");
    /* As test_puma_emu_start: through chrt when it may, else from argv + 3. */
    char *rt[] = {"/usr/bin/chrt", "-f", "10", "/usr/bin/env", "qemu-system-arm", "-M",
                  "netduinoplus2", "-nographic", "-monitor", "none", "-serial", "null",
                  "-serial", "pty", "-kernel", elf, NULL};
    char **argv = system("chrt -f 10 true 2>/dev/null") == 0 ? rt : rt + 3;
    /* QEMU's pty backend looks for the other end once a second and reads
     * nothing before it has seen it: the firmware's STATE reaches the server
     * at once, but the server's STOP and ENABLE waited 0.7 s in the pty and
     * the plan's first setpoints behind them (FOLLOWING_ERROR with the arm
     * at rest). A lab's UART has no such second; the test waits it out. */
    plan_completes_on(argv, "(label serial1)", "the firmware in qemu-system-arm", 1.5,
                      1500);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("controller");
    TCase *lib = tcase_create("library");
    tcase_add_test(lib, rules_stop_enable_watchdog);
    suite_add_tcase(s, lib);
    TCase *e2e = tcase_create("host");
    tcase_set_timeout(e2e, 90);
    tcase_add_test(e2e, plan_completes_on_the_firmware_sources);
    tcase_add_test(e2e, firmware_in_qemu_runs_a_plan);
    suite_add_tcase(s, e2e);
    return tars_check_run(s);
}
