/* bench_flood: a flood of garbage datagrams on the command channels while a
 * plan runs (issue 14). tars-puma-emu on a pty, tars-server --key and
 * tars-plan send run as processes over real multicast (tests/bench/
 * run_bench.sh provides the namespace); this bench sends garbage on
 * TARS_COMMAND and TARS_PLAN (the command type's fingerprint, then junk:
 * each costs the server a verification) at rising rates, each for the
 * whole of a 3 s plan, and sees whether the plan completes. At the last
 * rate it also sends a signed STOP mid-plan and times it to the STOPPED
 * status.
 *
 *   flood_max_rate_plan_survives  highest offered rate (datagrams/s) at which
 *                                 the plan completed (0: none)
 *   flood_sent_rate_at_max        what this bench managed to send at that rate
 *   flood_stop_to_stopped_ms      signed STOP published -> the server's log says
 *                                 STOPPED, under flood_max_rate_plan_survives (-1:
 *                                 none within 1 s of the flood's end)
 *   flood_kernel_drops            the server's UDP receive-buffer drops, from
 *                                 its last TARS_STATUS */
#include <errno.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <lcm/lcm.h>

#include "auth.h"
#include "lcm_attack.h"
#include "proc_util.h"
#include "tars_command_t.h"
#include "tars_plan_status_t.h"
#include "tars_server_status_t.h"

#ifndef TARS_BIN_DIR
#error "TARS_BIN_DIR must be defined by the build"
#endif

#define URL "udpm://239.255.76.67:7781?ttl=0"

static int64_t now_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

static void die(const char *what)
{
    fprintf(stderr, "bench_flood: %s\n", what);
    exit(1);
}

static char dir[128], key_path[192];
static int64_t stopped_at, kernel_drops = -1;

static void on_status(const lcm_recv_buf_t *rb, const char *ch, const tars_plan_status_t *m,
                      void *u)
{
    if (m->state == TARS_PLAN_STATUS_T_STOPPED && !stopped_at)
        stopped_at = now_us();
}

static void on_server(const lcm_recv_buf_t *rb, const char *ch, const tars_server_status_t *m,
                      void *u)
{
    kernel_drops = m->rx_kernel_drops;
}

/* The arm's pose (tars-plan here) into q. */
static void here(double q[6])
{
    test_proc_t p;
    char *argv[] = {TARS_BIN_DIR "/tars-plan", "here", "--lcm", URL, NULL};
    if (test_proc_start(&p, argv, NULL, TEST_PROC_STDOUT) < 0)
        die("cannot start tars-plan here");
    char line[512];
    if (test_proc_wait_line(&p, "q:", 10000, line, sizeof line) < 0 ||
        sscanf(strchr(line, '['), "[%lf, %lf, %lf, %lf, %lf, %lf]", &q[0], &q[1], &q[2], &q[3],
               &q[4], &q[5]) != 6)
        die("tars-plan here printed no pose");
    test_proc_wait(&p, 5000);
}

static void write_plan(const char *path, long id, double dq)
{
    double q[6];
    here(q);
    FILE *f = fopen(path, "w");
    if (!f)
        die("cannot write the plan");
    fprintf(f, "robot: puma560\nplan_id: %ld\nwaypoints:\n", id);
    fprintf(f, "  - {q: [%.6f, %.6f, %.6f, %.6f, %.6f, %.6f], t: 0.0}\n", q[0], q[1], q[2], q[3],
            q[4], q[5]);
    fprintf(f, "  - {q: [%.6f, %.6f, %.6f, %.6f, %.6f, %.6f], t: 3.0}\n", q[0] + dq, q[1], q[2],
            q[3], q[4], q[5]);
    fclose(f);
}

/* Garbage at `rate` per second for `us`, paced per millisecond; returns the
 * rate actually sent. If stop_after_us >= 0, publishes a signed STOP then. */
static double flood(lcm_attack_t *a, double rate, int64_t us, lcm_t *l, const auth_key_t *key,
                    int64_t stop_after_us, int64_t *stop_sent, test_proc_t *srv)
{
    char line[512];
    uint8_t junk[100];
    for (size_t i = 0; i < sizeof junk; i++)
        junk[i] = (uint8_t)(i * 37u + 11u);
    int64_t fp = auth_fingerprint_command();
    for (int i = 0; i < 8; i++)
        junk[i] = (uint8_t)((uint64_t)fp >> (56 - 8 * i));
    int64_t t0 = now_us(), sent = 0;
    uint32_t seq = 1;
    for (;;) {
        int64_t t = now_us() - t0;
        if (t >= us)
            break;
        int64_t due = (int64_t)(rate * (double)t / 1e6);
        while (sent < due) {
            lcm_attack_send_lc02(a, seq++, (sent & 1) ? "TARS_PLAN" : "TARS_COMMAND", junk,
                                 sizeof junk);
            sent++;
        }
        if (stop_after_us >= 0 && !*stop_sent && t >= stop_after_us) {
            static auth_clock_t clk;
            tars_command_t c = {.sender = "bench-flood", .command = TARS_COMMAND_T_STOP};
            auth_stamp(&clk, &c.counter, &c.sign_utime);
            if (auth_sign_command(key, "TARS_COMMAND", &c) == 0) {
                *stop_sent = now_us();
                tars_command_t_publish(l, "TARS_COMMAND", &c);
            }
        }
        /* The server says what it did on its log (our own socket drowns in
         * the flood like everyone's: TARS_PLAN_STATUS may be lost here). */
        if (srv && *stop_sent && !stopped_at &&
            test_proc_wait_line(srv, "STOPPED", 1, line, sizeof line) == 0)
            stopped_at = now_us();
        struct timespec ts = {0, 500000};
        nanosleep(&ts, NULL);
    }
    return (double)sent * 1e6 / (double)(now_us() - t0);
}

int main(void)
{
    snprintf(dir, sizeof dir, "/tmp/tars-bench-flood-XXXXXX");
    if (!mkdtemp(dir))
        die("mkdtemp");
    snprintf(key_path, sizeof key_path, "%s/key", dir);
    auth_key_t key;
    char err[256];
    if (tars_key_generate(1, &key) < 0 || tars_key_save(key_path, &key, false, err, sizeof err) < 0)
        die("cannot make a key");

    test_proc_t emu, srv;
    char *eargv[] = {TARS_BIN_DIR "/tars-puma-emu", NULL};
    char line[512], pty[128], spec[160];
    if (test_proc_start(&emu, eargv, NULL, TEST_PROC_STDOUT) < 0 ||
        test_proc_wait_line(&emu, "pty ", 5000, line, sizeof line) < 0 ||
        sscanf(line, "pty %127s", pty) != 1)
        die("tars-puma-emu did not start");
    snprintf(spec, sizeof spec, "serial:%s", pty);
    char *sargv[] = {TARS_BIN_DIR "/tars-server", "--robot", spec, "--lcm", URL, "--key",
                     key_path, NULL};
    if (test_proc_start(&srv, sargv, NULL, TEST_PROC_STDOUT | TEST_PROC_MERGE_STDERR) < 0 ||
        test_proc_wait_line(&srv, "link ok", 5000, line, sizeof line) < 0)
        die("tars-server did not reach the emulator");
    lcm_attack_t *a = lcm_attack_create(URL, err, sizeof err);
    lcm_t *l = lcm_create(URL);
    if (!a || !l)
        die("cannot open the flood sender or LCM");
    tars_plan_status_t_subscribe(l, "TARS_PLAN_STATUS", on_status, NULL);
    tars_server_status_t_subscribe(l, "TARS_STATUS", on_server, NULL);

    const double rates[] = {1e3, 1e4, 3e4, 1e5};
    double best = 0, best_sent = 0;
    char plan[256];
    snprintf(plan, sizeof plan, "%s/plan.yaml", dir);
    for (size_t r = 0; r < sizeof rates / sizeof rates[0]; r++) {
        write_plan(plan, 1500 + (long)r, r % 2 ? -0.3 : 0.3);
        test_proc_t send;
        char *pargv[] = {TARS_BIN_DIR "/tars-plan", "send", "--key", key_path, "--lcm", URL, plan,
                         NULL};
        if (test_proc_start(&send, pargv, NULL, TEST_PROC_STDOUT | TEST_PROC_MERGE_STDERR) < 0 ||
            test_proc_wait_line(&send, "EXECUTING", 10000, line, sizeof line) < 0)
            die("the plan did not start");
        int64_t unused = 0;
        double got = flood(a, rates[r], 4000000, l, &key, -1, &unused, NULL);
        /* its final status line: COMPLETED, or why it stopped (fail-safe) */
        char last[512] = "";
        while (test_proc_wait_line(&send, "plan ", 10000, line, sizeof line) == 0)
            snprintf(last, sizeof last, "%s", line);
        int rc = test_proc_wait(&send, 10000);
        fprintf(stderr, "bench_flood: %.0f datagrams/s offered (%.0f sent): %s\n", rates[r], got,
                last);
        if (rc != 0) {
            if (rc < 0)
                test_proc_stop(&send, 2000);
            break;
        }
        best = rates[r];
        best_sent = got;
    }

    /* STOP under the highest rate a plan survived: a plan, the flood, a
     * signed STOP at 1 s. */
    double stop_ms = -1;
    write_plan(plan, 1600, 0.3);
    test_proc_t send;
    char *pargv[] = {TARS_BIN_DIR "/tars-plan", "send", "--key", key_path, "--lcm", URL, plan,
                     NULL};
    if (test_proc_start(&send, pargv, NULL, TEST_PROC_STDOUT | TEST_PROC_MERGE_STDERR) == 0 &&
        test_proc_wait_line(&send, "EXECUTING", 10000, line, sizeof line) == 0) {
        int64_t stop_sent = 0;
        stopped_at = 0;
        /* what the server logged before the STOP is not the answer */
        while (test_proc_wait_line(&srv, "", 1, line, sizeof line) == 0) {
        }
        flood(a, best > 0 ? best : rates[0], 2000000, l, &key, 1000000, &stop_sent, &srv);
        if (!stopped_at && test_proc_wait_line(&srv, "STOPPED", 1000, line, sizeof line) == 0)
            stopped_at = now_us();
        if (stopped_at && stop_sent)
            stop_ms = (double)(stopped_at - stop_sent) / 1000.0;
        int rc = test_proc_wait(&send, 5000);
        fprintf(stderr, "bench_flood: STOP under the flood: %s, tars-plan send exit %d\n",
                stopped_at ? "STOPPED logged" : "no STOPPED logged", rc);
    } else {
        fprintf(stderr, "bench_flood: the STOP plan did not start executing\n");
    }
    for (int i = 0; i < 20; i++) /* a TARS_STATUS with the drops */
        lcm_handle_timeout(l, 100);
    printf("{\"flood_max_rate_plan_survives\": %.0f, \"flood_sent_rate_at_max\": %.0f, "
           "\"flood_stop_to_stopped_ms\": %.2f, \"flood_kernel_drops\": %lld}\n",
           best, best_sent, stop_ms, (long long)kernel_drops);
    lcm_destroy(l);
    lcm_attack_destroy(a);
    test_proc_stop(&srv, 3000);
    test_proc_stop(&emu, 3000);
    snprintf(line, sizeof line, "rm -rf '%s'", dir);
    if (system(line)) { /* best effort */
    }
    return 0;
}
