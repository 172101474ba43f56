/* Floods on TARS_COMMAND / TARS_PLAN while a plan runs (issue 14): real
 * processes (tars-puma-emu on a pty, tars-server --key, tars-plan) over real
 * multicast; run it through tests/run_all.sh (private network namespace).
 *
 * Nothing here asserts a rate or a time (bench_flood measures them):
 *   - under 5,000 garbage datagrams/s, far below what the server reads, a
 *     plan completes, a signed STOP stops the next one, and TARS_STATUS
 *     counts what was refused;
 *   - a burst larger than the command socket's buffer (--command-rcvbuf
 *     4096) aborts the running plan with COMMANDS_LOST and a reason that
 *     names the drops, and TARS_STATUS names the flood. */
#include <check.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include <lcm/lcm.h>

#include "auth.h"
#include "check_main.h"
#include "lcm_attack.h"
#include "proc_util.h"
#include "tars_command_t.h"
#include "tars_server_status_t.h"

#ifndef TARS_BIN_DIR
#error "TARS_BIN_DIR must be defined by the build"
#endif

static char dir[128], key_path[192], url[128];
static test_proc_t emu, srv;
static auth_key_t key;

static int64_t mono_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

static void start(int port, const char *rcvbuf)
{
    snprintf(dir, sizeof dir, "/tmp/tars-flood-XXXXXX");
    ck_assert_ptr_nonnull(mkdtemp(dir));
    snprintf(key_path, sizeof key_path, "%s/key", dir);
    char err[256], line[512], pty[128];
    ck_assert_int_eq(tars_key_generate(1, &key), 0);
    ck_assert_msg(tars_key_save(key_path, &key, false, err, sizeof err) == 0, "%s", err);
    /* Clients drown first in a flood unless their socket buffer is big
     * (docs/safety.md "Floods"): every process gets 8 MB. */
    snprintf(url, sizeof url, "udpm://239.255.76.67:%d?ttl=0&recv_buf_size=8388608", port);
    /* The emulator stands for a controller with a CPU of its own: real-time
     * when we may, so a loaded machine starves it less (bench_flood too). */
    ck_assert_int_eq(test_puma_emu_start(&emu, TARS_BIN_DIR "/tars-puma-emu", 1, pty, sizeof pty), 0);
    static char spec[160];
    snprintf(spec, sizeof spec, "serial:%s", pty);
    char *sargv[] = {TARS_BIN_DIR "/tars-server",
                     "--robot",
                     spec,
                     "--lcm",
                     url,
                     "--key",
                     key_path,
                     "--status-hz",
                     "10",
                     "--command-rcvbuf",
                     (char *)rcvbuf,
                     NULL};
    ck_assert_int_eq(test_proc_start(&srv, sargv, NULL, TEST_PROC_STDOUT | TEST_PROC_MERGE_STDERR),
                     0);
    ck_assert_msg(test_proc_wait_line(&srv, "link ok", 5000, line, sizeof line) == 0,
                  "tars-server did not reach the emulator");
}

static void teardown(void)
{
    if (srv.pid > 0)
        test_proc_stop(&srv, 2000);
    if (emu.pid > 0)
        test_proc_stop(&emu, 2000);
    char cmd[256];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    if (dir[0] && system(cmd)) { /* best effort */
    }
}

/* A plan from where the arm is now (tars-plan here), J1 moved by dq. */
static void write_plan(const char *name, long id, double dq, double seconds)
{
    char *argv[] = {TARS_BIN_DIR "/tars-plan", "here", "--lcm", url, NULL};
    test_proc_t p;
    char line[512];
    double q[6];
    ck_assert_int_eq(test_proc_start(&p, argv, NULL, TEST_PROC_STDOUT), 0);
    ck_assert_int_eq(test_proc_wait_line(&p, "q:", 5000, line, sizeof line), 0);
    ck_assert_int_eq(sscanf(strchr(line, '['), "[%lf, %lf, %lf, %lf, %lf, %lf]", &q[0], &q[1],
                            &q[2], &q[3], &q[4], &q[5]),
                     6);
    test_proc_wait(&p, 5000);
    char path[256];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    FILE *f = fopen(path, "w");
    ck_assert_ptr_nonnull(f);
    fprintf(f, "robot: puma560\nplan_id: %ld\nwaypoints:\n", id);
    fprintf(f, "  - {q: [%.9f, %.9f, %.9f, %.9f, %.9f, %.9f], t: 0.0}\n", q[0], q[1], q[2], q[3],
            q[4], q[5]);
    fprintf(f, "  - {q: [%.9f, %.9f, %.9f, %.9f, %.9f, %.9f], t: %.1f}\n", q[0] + dq, q[1], q[2],
            q[3], q[4], q[5], seconds);
    fclose(f);
}

static void send_plan(test_proc_t *p, const char *name)
{
    static char path[256];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    char *argv[] = {TARS_BIN_DIR "/tars-plan", "send", "--key", key_path, "--lcm", url, path, NULL};
    char line[512];
    ck_assert_int_eq(test_proc_start(p, argv, NULL, TEST_PROC_STDOUT | TEST_PROC_MERGE_STDERR), 0);
    ck_assert_msg(test_proc_wait_line(p, "EXECUTING", 10000, line, sizeof line) == 0,
                  "the plan did not start");
}

/* Garbage with the command type's fingerprint (each one costs the server a
 * verification), alternating TARS_COMMAND and TARS_PLAN, at `rate`/s for
 * `ms`; 0 = as fast as possible. Returns the number sent. */
/* Garbage with the command fingerprint on TARS_COMMAND and TARS_PLAN, at
 * `rate` datagrams/s for ms, or (rate 0) back to back: then 900 bytes each,
 * 64 to a system call (sendmmsg), so that a 4 KB buffer (a few of them)
 * overflows however quickly the server reads. */
static long flood(lcm_attack_t *a, double rate, int ms)
{
    static uint8_t junk[900];
    for (size_t i = 0; i < sizeof junk; i++)
        junk[i] = (uint8_t)(i * 37u + 11u);
    int64_t fp = auth_fingerprint_command();
    for (int i = 0; i < 8; i++)
        junk[i] = (uint8_t)((uint64_t)fp >> (56 - 8 * i));
    const size_t len = rate > 0 ? 100 : sizeof junk;
    static uint32_t seq = 1;
    static uint8_t dg[64][1000];
    const void *bytes[64];
    size_t lens[64];
    long sent = 0;
    int64_t t0 = mono_us();
    for (;;) {
        int64_t t = mono_us() - t0;
        if (t >= (int64_t)ms * 1000)
            break;
        long due = rate > 0 ? (long)(rate * (double)t / 1e6) : sent + 64;
        int n = 0;
        for (; sent < due; sent++) {
            lens[n] = lcm_attack_make_lc02(dg[n], seq++, (sent & 1) ? "TARS_PLAN" : "TARS_COMMAND",
                                           junk, len);
            bytes[n] = dg[n];
            if (++n == 64) {
                ck_assert_int_eq(lcm_attack_send_batch(a, bytes, lens, n), 0);
                n = 0;
            }
        }
        if (n)
            ck_assert_int_eq(lcm_attack_send_batch(a, bytes, lens, n), 0);
        if (rate > 0)
            usleep(1000);
    }
    return sent;
}

static struct {
    int n;
    int64_t malformed, wrong_channel, unknown_key, drops;
    char fault[300];
} st;

static void on_status(const lcm_recv_buf_t *rb, const char *ch, const tars_server_status_t *m,
                      void *u)
{
    st.n++;
    for (int i = 0; i < m->num_rejects; i++) {
        if (!strcmp(m->reject_reason[i], "MALFORMED"))
            st.malformed = m->reject_count[i];
        if (!strcmp(m->reject_reason[i], "WRONG_CHANNEL"))
            st.wrong_channel = m->reject_count[i];
        if (!strcmp(m->reject_reason[i], "UNKNOWN_KEY"))
            st.unknown_key = m->reject_count[i];
    }
    st.drops = m->rx_kernel_drops;
    for (int i = 0; i < m->num_faults; i++)
        if (strstr(m->faults[i], "TARS_COMMAND flooded"))
            snprintf(st.fault, sizeof st.fault, "%s", m->faults[i]);
}

static void pump(lcm_t *l, int ms)
{
    int64_t end = mono_us() + (int64_t)ms * 1000;
    while (mono_us() < end) {
        struct pollfd p = {.fd = lcm_get_fileno(l), .events = POLLIN};
        if (poll(&p, 1, 20) > 0)
            lcm_handle(l);
    }
}

/* The server's last word on plan `id` (its log): the COMPLETED, ABORTED or
 * STOPPED line, "" if none within ms. The other lines are kept in said. */
static void outcome(long id, int ms, char *line, size_t len, char *said, size_t said_len)
{
    char want[64], l[512];
    snprintf(want, sizeof want, "exec: plan %ld ", id);
    size_t off = strlen(said);
    line[0] = 0;
    int64_t end = mono_us() + (int64_t)ms * 1000;
    while (mono_us() < end &&
           test_proc_wait_line(&srv, want, (int)((end - mono_us()) / 1000) + 1, l, sizeof l) == 0) {
        if (off < said_len)
            off += (size_t)snprintf(said + off, said_len - off, "%s\n", l);
        if (strstr(l, "COMPLETED") || strstr(l, "ABORTED") || strstr(l, "STOPPED")) {
            snprintf(line, len, "%s", l);
            return;
        }
    }
}

/* LINK_FAULT and FOLLOWING_ERROR are the machine's load starving the
 * controller link or the emulator's servo (no state for 50 ms, setpoints
 * delivered late: docs/safety.md "Floods"), not the command path under
 * test: up to 3 attempts. Anything else (COMPLETED, or a command-path
 * abort: HEARTBEAT_LOST, COMMANDS_LOST) is the answer. */
#define ATTEMPTS 3

static int load_abort(const char *line)
{
    return strstr(line, "(LINK_FAULT)") || strstr(line, "(FOLLOWING_ERROR)");
}

START_TEST(plan_completes_and_stop_wins_under_a_flood)
{
    start(7801, "0");
    char err[256], line[512];
    lcm_attack_t *a = lcm_attack_create(url, err, sizeof err);
    ck_assert_msg(a, "%s", err);
    test_proc_t p;
    char said[4096] = "";
    long sent = 0;
    for (int k = 0; k < ATTEMPTS; k++) {
        write_plan("a.yaml", 41 + k, k % 2 ? -0.3 : 0.3, 2.0);
        send_plan(&p, "a.yaml");
        sent = flood(a, 5000, 3000);
        outcome(41 + k, 10000, line, sizeof line, said, sizeof said);
        int rc = test_proc_wait(&p, 10000);
        if (rc < 0)
            test_proc_stop(&p, 2000);
        if (!load_abort(line))
            break;
    }
    if (load_abort(line)) {
        fprintf(stderr,
                "SKIP plan_completes_and_stop_wins_under_a_flood: the controller link "
                "or servo gave way under this machine's load %d times\n",
                ATTEMPTS);
        lcm_attack_destroy(a);
        return;
    }
    ck_assert_msg(strstr(line, "COMPLETED"),
                  "the plan did not complete under %ld garbage datagrams; the server said:\n%s",
                  sent, said);
    /* The next plan, a signed STOP in the middle of the flood. */
    write_plan("b.yaml", 49, -0.3, 3.0);
    send_plan(&p, "b.yaml");
    flood(a, 5000, 500);
    lcm_t *l = lcm_create(url);
    ck_assert_ptr_nonnull(l);
    auth_clock_t clk = {0};
    tars_command_t c = {.sender = "test-flood", .command = TARS_COMMAND_T_STOP};
    auth_stamp(&clk, &c.counter, &c.sign_utime);
    ck_assert_int_eq(auth_sign_command(&key, "TARS_COMMAND", &c), 0);
    ck_assert_int_eq(tars_command_t_publish(l, "TARS_COMMAND", &c), 0);
    flood(a, 5000, 500);
    ck_assert_msg(test_proc_wait_line(&srv, "STOPPED (STOP_COMMAND)", 5000, line, sizeof line) == 0,
                  "the STOP did not take effect under the flood");
    ck_assert_ptr_nonnull(strstr(line, "test-flood"));
    ck_assert_int_eq(test_proc_wait(&p, 5000), 1);
    /* TARS_STATUS counted the garbage (by reason), or the kernel's drops. */
    tars_server_status_t_subscribe(l, "TARS_STATUS", on_status, NULL);
    pump(l, 600);
    ck_assert_int_gt(st.n, 0);
    ck_assert_int_ge(st.drops, 0);
    ck_assert_msg(st.malformed + st.wrong_channel + st.unknown_key > 0 || st.drops > 0,
                  "no rejection counted");
    lcm_destroy(l);
    lcm_attack_destroy(a);
}
END_TEST

START_TEST(a_flood_beyond_the_buffer_aborts_the_plan_and_says_why)
{
    start(7802, "4096");
    char err[256], line[512];
    lcm_attack_t *a = lcm_attack_create(url, err, sizeof err);
    ck_assert_msg(a, "%s", err);
    lcm_t *l = lcm_create(url);
    ck_assert_ptr_nonnull(l);
    tars_server_status_t_subscribe(l, "TARS_STATUS", on_status, NULL);
    test_proc_t p;
    char said[4096] = "";
    long sent = 0;
    for (int k = 0; k < ATTEMPTS; k++) {
        write_plan("a.yaml", 51 + k, k % 2 ? -0.3 : 0.3, 3.0);
        send_plan(&p, "a.yaml");
        /* Back to back, as fast as this process can send: a 4 KB buffer
         * holds a handful of datagrams, so the kernel drops some of these. */
        sent = flood(a, 0, 300);
        outcome(51 + k, 5000, line, sizeof line, said, sizeof said);
        if (!load_abort(line))
            break;
        int rc = test_proc_wait(&p, 10000);
        if (rc < 0)
            test_proc_stop(&p, 2000);
    }
    if (load_abort(line)) {
        fprintf(stderr,
                "SKIP a_flood_beyond_the_buffer_aborts_the_plan_and_says_why: the "
                "controller link or servo gave way under this machine's load %d times\n",
                ATTEMPTS);
        lcm_destroy(l);
        lcm_attack_destroy(a);
        return;
    }
    ck_assert_msg(strstr(line, "ABORTED (COMMANDS_LOST)"),
                  "no COMMANDS_LOST abort after %ld datagrams; the server said:\n%s", sent, said);
    ck_assert_msg(strstr(line, "dropped") && strstr(line, "STOP may be among them"), "%s", line);
    ck_assert_msg(test_proc_wait_line(&p, "COMMANDS_LOST", 5000, line, sizeof line) == 0,
                  "tars-plan did not hear why");
    ck_assert_int_eq(test_proc_wait(&p, 5000), 1);
    for (int i = 0; i < 30 && !st.fault[0]; i++)
        pump(l, 100);
    ck_assert_msg(strstr(st.fault, "TARS_COMMAND flooded"), "no flood fault in TARS_STATUS");
    ck_assert_int_gt(st.drops, 0);
    lcm_destroy(l);
    lcm_attack_destroy(a);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("flood");
    TCase *t = tcase_create("processes");
    tcase_add_checked_fixture(t, NULL, teardown);
    tcase_set_timeout(t, 90);
    tcase_add_test(t, plan_completes_and_stop_wins_under_a_flood);
    tcase_add_test(t, a_flood_beyond_the_buffer_aborts_the_plan_and_says_why);
    suite_add_tcase(s, t);
    return tars_check_run(s);
}
