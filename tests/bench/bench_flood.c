/* bench_flood: a flood of garbage datagrams on the command channels while a
 * plan runs (issue 14). tars-puma-emu on a pty, tars-server --key and
 * tars-plan send run as processes over real multicast (tests/bench/
 * run_bench.sh provides the namespace); this bench sends garbage on
 * TARS_COMMAND and TARS_PLAN (the command type's fingerprint, then junk:
 * each costs the server a verification) at rising rates (sendmmsg batches),
 * each for the whole of a 3 s plan, until a plan does not complete. Then,
 * under the highest rate a plan survived, three signed STOPs mid-plan.
 * The server's own log decides (tars-plan's socket drowns like everyone's).
 *
 *   flood_max_rate_plan_survives  highest offered rate (datagrams/s) at which
 *                                 the server completed the plan (0: none)
 *   flood_sent_rate_at_max        what this bench managed to send at that rate
 *   flood_max_rate_client_hears   ... at which tars-plan send also heard the
 *                                 COMPLETED (exit 0)
 *   flood_stop_to_stopped_ms      signed STOP published -> the server's log says
 *                                 STOPPED, the slowest of three under
 *                                 flood_max_rate_plan_survives (-1: one did not)
 *   flood_failsafe_rate           the first offered rate the plan did not
 *                                 survive (0: all did), and what was sent
 *   flood_failsafe_ms             flood start -> the server's ABORTED (-1: none)
 *   flood_failsafe_code           that abort's reason code (119 COMMANDS_LOST)
 *   flood_kernel_drops            the server's UDP receive-buffer drops, from
 *                                 its last TARS_STATUS
 *   flood_server_cpu_us_per_datagram  tars-server's CPU time (user + system, from
 *                                 /proc) during the flood at the highest rate
 *                                 survived, per datagram sent: the cost of
 *                                 rejecting garbage (the kernel's delivery to
 *                                 its socket is charged to the sender)
 *   flood_alone_sent_rate, flood_alone_plan_completed, flood_alone_cpu_us_per_datagram
 *                                 the same at the highest offered rate with
 *                                 this process as the plan's operator (no
 *                                 tars-plan reading the garbage too) and two
 *                                 sending processes: what
 *                                 was sent, whether the plan completed, the
 *                                 server's CPU a datagram
 *   flood_beyond_failsafe_ms, flood_beyond_failsafe_code, flood_beyond_sent_rate
 *                                 beyond what the server can read (a server
 *                                 with a 4 KB inbound buffer, the same two
 *                                 senders): flood start -> the server's
 *                                 ABORTED (-1: it did not), its code (119
 *                                 COMMANDS_LOST), the rate sent
 *   flood_load_aborts             plans ended by LINK_FAULT / FOLLOWING_ERROR (the
 *                                 machine's load, not the command path) and run
 *                                 again at the same rate (up to 3 tries a rate) */
#include <errno.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <lcm/lcm.h>

#include "auth.h"
#include "exec_codes.h"
#include "lcm_attack.h"
#include "proc_util.h"
#include "tars_command_t.h"
#include "tars_plan_t.h"
#include "tars_server_status_t.h"

#ifndef TARS_BIN_DIR
#error "TARS_BIN_DIR must be defined by the build"
#endif

/* Every process asks for a 16 MB receive buffer (DESIGN.md: the URL's
 * recv_buf_size); without it tars-plan's own socket overflows at ~3e4/s and
 * it hears no status although the server completed the plan. */
#define URL "udpm://239.255.76.67:7781?ttl=0&recv_buf_size=16777216"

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
static int64_t stopped_at, aborted_at, completed_at, kernel_drops = -1;
static char abort_line[512];

static void on_server(const lcm_recv_buf_t *rb, const char *ch, const tars_server_status_t *m,
                      void *u)
{
    kernel_drops = m->rx_kernel_drops;
}

/* CPU time (user + system) process pid has used, in microseconds
 * (/proc/PID/stat fields 14 and 15, in clock ticks); -1 if unreadable. */
static double cpu_us(pid_t pid)
{
    char path[64], buf[1024];
    snprintf(path, sizeof path, "/proc/%d/stat", (int)pid);
    FILE *f = fopen(path, "r");
    if (!f)
        return -1;
    size_t n = fread(buf, 1, sizeof buf - 1, f);
    fclose(f);
    buf[n] = '\0';
    const char *p = strrchr(buf, ')'); /* the name may hold spaces */
    unsigned long long ut, st;
    if (!p || sscanf(p + 2, "%*c %*d %*d %*d %*d %*d %*u %*u %*u %*u %*u %llu %llu", &ut, &st) != 2)
        return -1;
    return (double)(ut + st) * 1e6 / (double)sysconf(_SC_CLK_TCK);
}

/* The bench's own signed commands, as "bench-flood" (one counter). */
static auth_clock_t g_clk;
static void publish_command(lcm_t *l, const auth_key_t *key, int8_t what, int64_t plan_id)
{
    tars_command_t c = {.sender = "bench-flood", .command = what, .plan_id = plan_id};
    auth_stamp(&g_clk, &c.counter, &c.sign_utime);
    if (auth_sign_command(key, "TARS_COMMAND", &c) == 0)
        tars_command_t_publish(l, "TARS_COMMAND", &c);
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

/* Between rounds: every receiver's socket (16 MB each) still holds garbage
 * of the last flood; 2 s lets them drain, so the next round starts clean. */
static void settle(void)
{
    struct timespec ts = {2, 0};
    nanosleep(&ts, NULL);
}

/* Starts tars-plan send on the plan file; 0 once it says EXECUTING, else
 * -1 after printing what it said instead. */
static int start_send(test_proc_t *send, const char *plan)
{
    char *argv[] = {
        TARS_BIN_DIR "/tars-plan", "send", "--key", key_path, "--lcm", URL, (char *)plan, NULL};
    char line[512];
    if (test_proc_start(send, argv, NULL, TEST_PROC_STDOUT | TEST_PROC_MERGE_STDERR) < 0)
        return -1;
    int64_t end = now_us() + 10000000;
    while (now_us() < end && test_proc_wait_line(send, "", 1000, line, sizeof line) != -EPIPE) {
        if (strstr(line, "EXECUTING"))
            return 0;
        if (line[0])
            fprintf(stderr, "bench_flood: tars-plan: %s\n", line);
        line[0] = 0;
    }
    test_proc_stop(send, 2000);
    return -1;
}

/* A line of the server's executor log: the STOP's effect, or an abort. */
static void server_said(const char *line, int64_t stop_sent)
{
    fprintf(stderr, "bench_flood: server: %s\n", line);
    if (stop_sent && !stopped_at && strstr(line, "STOPPED"))
        stopped_at = now_us();
    if (!completed_at && strstr(line, "COMPLETED"))
        completed_at = now_us();
    if (!aborted_at && strstr(line, "ABORTED")) {
        aborted_at = now_us();
        snprintf(abort_line, sizeof abort_line, "%s", line);
    }
}

/* The reason code an "ABORTED (NAME)" line names, 0 if none. */
static int abort_code(const char *line)
{
    const char *p = strstr(line, "ABORTED (");
    for (int c = EXEC_ERR_LEASE_HELD; p && c < EXEC_ERR_MAX; c++) {
        char want[64];
        snprintf(want, sizeof want, "ABORTED (%s)", exec_code_name(c));
        if (!strncmp(p, want, strlen(want)))
            return c;
    }
    return 0;
}

/* Garbage at `rate` per second for `us`, paced per millisecond and sent in
 * batches (sendmmsg); returns the rate actually sent. If stop_after_us >= 0,
 * publishes a signed STOP then. */
static double flood(lcm_attack_t *a, double rate, int64_t us, lcm_t *l, const auth_key_t *key,
                    int64_t stop_after_us, int64_t *stop_sent, test_proc_t *srv,
                    int64_t heartbeat_plan)
{
    int64_t next_hb = 0;
    char line[512];
    uint8_t junk[100];
    for (size_t i = 0; i < sizeof junk; i++)
        junk[i] = (uint8_t)(i * 37u + 11u);
    int64_t fp = auth_fingerprint_command();
    for (int i = 0; i < 8; i++)
        junk[i] = (uint8_t)((uint64_t)fp >> (56 - 8 * i));
    enum { BATCH = 256 };
    static uint8_t dgram[BATCH][160];
    const void *ptr[BATCH];
    size_t len[BATCH];
    static uint32_t seq = 1;
    int64_t t0 = now_us(), sent = 0, skipped = 0;
    for (;;) {
        int64_t t = now_us() - t0;
        if (t >= us)
            break;
        int64_t due = (int64_t)(rate * (double)t / 1e6) - skipped;
        /* One batch a turn, so the STOP below goes out on time even when
         * this sender cannot keep up with the offered rate (then it sends
         * what it can, and says so in the rate it returns). */
        if (sent < due) {
            int k = due - sent < BATCH ? (int)(due - sent) : BATCH;
            for (int i = 0; i < k; i++) {
                len[i] = lcm_attack_make_lc02(dgram[i], seq++,
                                              ((sent + i) & 1) ? "TARS_PLAN" : "TARS_COMMAND", junk,
                                              sizeof junk);
                ptr[i] = dgram[i];
            }
            if (lcm_attack_send_batch(a, ptr, len, k) < 0)
                die("sendmmsg failed");
            sent += k;
            if (due - sent > (int64_t)(rate / 100)) /* > 10 ms behind: drop the backlog */
                skipped += due - sent - (int64_t)(rate / 100);
        }
        if (stop_after_us >= 0 && !*stop_sent && t >= stop_after_us) {
            *stop_sent = now_us();
            publish_command(l, key, TARS_COMMAND_T_STOP, 0);
        }
        /* The plan's operator is this process (server_alone): 20 Hz. */
        if (heartbeat_plan >= 0 && t >= next_hb) {
            publish_command(l, key, TARS_COMMAND_T_HEARTBEAT, heartbeat_plan);
            next_hb = t + 50000;
        }
        /* The server says what it did on its log (our own socket drowns in
         * the flood like everyone's: TARS_PLAN_STATUS may be lost here).
         * A look without waiting: a 1 ms wait here every turn was what
         * held this sender below ~9e4/s (session 10). */
        while (srv && test_proc_wait_line(srv, "exec: plan", 0, line, sizeof line) == 0)
            server_said(line, *stop_sent);
        struct timespec ts = {0, 200000};
        if (sent >= (int64_t)(rate * (double)(now_us() - t0) / 1e6) - skipped)
            nanosleep(&ts, NULL); /* caught up: wait for the next datagrams' time */
    }
    return (double)sent * 1e6 / (double)(now_us() - t0);
}

/* The server alone: this process is the plan's operator (the plan and its
 * heartbeats signed here, no tars-plan), so no other process reads the
 * garbage and the sender gets all the CPU the server leaves. 1 if the
 * server logged the plan COMPLETED; the rate sent and the server's CPU a
 * datagram out. */
static int server_alone(lcm_attack_t *a, lcm_t *l, const auth_key_t *key, test_proc_t *srv,
                        double rate, int64_t plan_id, double *sent, double *us_per,
                        int64_t *flood_t0)
{
    char line[512];
    settle();
    double q0[6], q1[6], t[2] = {0.0, 3.0}, grip[2] = {1, 1};
    here(q0);
    memcpy(q1, q0, sizeof q1);
    q1[0] += q0[0] > 0 ? -0.3 : 0.3;
    double *rows[2] = {q0, q1};
    tars_plan_t m = {.sender = "bench-flood", .plan_id = plan_id, .robot = "puma560",
                     .num_joints = 6, .num_points = 2, .t = t, .q = rows, .gripper = grip};
    auth_stamp(&g_clk, &m.counter, &m.sign_utime);
    while (test_proc_wait_line(srv, "", 1, line, sizeof line) == 0) {
    }
    if (auth_sign_plan(key, "TARS_PLAN", &m) < 0 || tars_plan_t_publish(l, "TARS_PLAN", &m) < 0)
        die("cannot sign or publish the server-alone plan");
    int executing = 0;
    char want[64];
    snprintf(want, sizeof want, "exec: plan %lld ", (long long)plan_id);
    for (int64_t end = now_us() + 5000000; !executing && now_us() < end;) {
        publish_command(l, key, TARS_COMMAND_T_HEARTBEAT, plan_id);
        if (test_proc_wait_line(srv, want, 50, line, sizeof line) == 0)
            executing = strstr(line, "EXECUTING") != NULL;
    }
    if (!executing) {
        fprintf(stderr, "bench_flood: plan %lld did not start executing\n", (long long)plan_id);
        return 0;
    }
    aborted_at = completed_at = 0;
    int64_t unused = 0;
    /* Two sending processes, half the rate each: one process tops out
     * below 1e5/s here (sendmmsg, and the kernel's loopback delivery,
     * charged to the sender). The second one's rate comes back on a pipe. */
    int pfd[2];
    if (pipe(pfd) < 0)
        die("pipe");
    const double cpu0 = cpu_us(srv->pid);
    const int64_t f0 = now_us();
    *flood_t0 = f0;
    pid_t kid = fork();
    if (kid < 0)
        die("fork");
    if (kid == 0) {
        char err[256];
        lcm_attack_t *a2 = lcm_attack_create(URL, err, sizeof err);
        double r2 = a2 ? flood(a2, rate / 2, 4000000, NULL, key, -1, &unused, NULL, -1) : 0;
        _exit(write(pfd[1], &r2, sizeof r2) == sizeof r2 ? 0 : 1);
    }
    *sent = flood(a, rate / 2, 4000000, l, key, -1, &unused, srv, plan_id);
    double r2 = 0;
    if (read(pfd[0], &r2, sizeof r2) != sizeof r2)
        r2 = 0;
    waitpid(kid, NULL, 0);
    close(pfd[0]);
    close(pfd[1]);
    *sent += r2;
    *us_per = (cpu_us(srv->pid) - cpu0) / (*sent * (double)(now_us() - f0) / 1e6);
    while (!aborted_at && !completed_at &&
           test_proc_wait_line(srv, "exec: plan", 2000, line, sizeof line) == 0)
        server_said(line, 0);
    fprintf(stderr,
            "bench_flood: server alone: %.0f datagrams/s offered (%.0f sent; tars-server %.2f us "
            "of CPU a datagram): plan %lld %s\n",
            rate, *sent, *us_per, (long long)plan_id,
            completed_at ? "COMPLETED" : aborted_at ? abort_line : "no outcome logged");
    return completed_at != 0;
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
    /* The emulator stands for the controller, which has a CPU of its own:
     * on this one shared machine it runs SCHED_FIFO (when we may), so a
     * state it is late with is not blamed on the server under test. */
    char line[512], pty[128], spec[160];
    if (test_puma_emu_start(&emu, TARS_BIN_DIR "/tars-puma-emu", 1, pty, sizeof pty) < 0)
        die("tars-puma-emu did not start");
    snprintf(spec, sizeof spec, "serial:%s", pty);
    char *sargv[] = {
        TARS_BIN_DIR "/tars-server", "--robot", spec, "--lcm", URL, "--key", key_path, NULL};
    if (test_proc_start(&srv, sargv, NULL, TEST_PROC_STDOUT | TEST_PROC_MERGE_STDERR) < 0 ||
        test_proc_wait_line(&srv, "link ok", 5000, line, sizeof line) < 0)
        die("tars-server did not reach the emulator");
    lcm_attack_t *a = lcm_attack_create(URL, err, sizeof err);
    /* Publishing only (the STOPs): a handle that subscribes reads every
     * datagram on the group in a thread of its own, and on this 2-core
     * machine that thread took CPU from the sender, not from the server
     * under test. The server's log decides; TARS_STATUS is read at the end. */
    lcm_t *l = lcm_create(URL);
    if (!a || !l)
        die("cannot open the flood sender or LCM");

    /* Rising rates until a plan does not complete; that one says how the
     * server failed safe (which abort, how long after the flood began). */
    const double rates[] = {1e3, 1e4, 3e4, 1e5, 2e5, 4e5};
    double best = 0, best_client = 0, best_sent = 0, fail_rate = 0, fail_sent = 0, fail_ms = -1;
    double best_us_per = -1;
    int fail_code = 0;
    char plan[256];
    snprintf(plan, sizeof plan, "%s/plan.yaml", dir);
    int load_aborts = 0, attempt = 0;
    for (size_t r = 0; r < sizeof rates / sizeof rates[0]; r++) {
        settle();
        write_plan(plan, 1500 + 10 * (long)r + attempt, (r + attempt) % 2 ? -0.3 : 0.3);
        test_proc_t send;
        if (start_send(&send, plan) < 0) {
            while (test_proc_wait_line(&srv, "", 500, line, sizeof line) == 0)
                fprintf(stderr, "bench_flood: server: %s\n", line);
            fprintf(stderr, "bench_flood: the plan at %.0f/s did not start\n", rates[r]);
            fail_rate = rates[r];
            break;
        }
        while (test_proc_wait_line(&srv, "", 1, line, sizeof line) == 0) {
        }
        int64_t unused = 0, t0 = now_us();
        aborted_at = completed_at = 0;
        abort_line[0] = 0;
        const double cpu0 = cpu_us(srv.pid);
        const int64_t f0 = now_us();
        double got = flood(a, rates[r], 4000000, l, &key, -1, &unused, &srv, -1);
        const double us_per = (cpu_us(srv.pid) - cpu0) / (got * (double)(now_us() - f0) / 1e6);
        /* its final status line: COMPLETED, or why it stopped (fail-safe) */
        char last[512] = "";
        while (test_proc_wait_line(&send, "plan ", 10000, line, sizeof line) == 0)
            snprintf(last, sizeof last, "%s", line);
        int rc = test_proc_wait(&send, 10000);
        while (!aborted_at && !completed_at &&
               test_proc_wait_line(&srv, "exec: plan", 2000, line, sizeof line) == 0)
            server_said(line, 0);
        fprintf(stderr,
                "bench_flood: %.0f datagrams/s offered (%.0f sent; tars-server %.2f us of CPU "
                "a datagram): %s\n",
                rates[r], got, us_per, last);
        /* The server's word decides (its log): the plan ran to the end.
         * tars-plan's exit says whether the operator's client heard it. */
        if (rc == 0 && best_client == best)
            best_client = rates[r];
        if (rc < 0)
            test_proc_stop(&send, 2000);
        /* LINK_FAULT / FOLLOWING_ERROR: the machine's load starved the
         * controller link or the emulator's servo, not the command path
         * under test; the same rate again, up to 3 times, counted. */
        int code = aborted_at ? abort_code(abort_line) : 0;
        if (!completed_at && (code == EXEC_ERR_LINK_FAULT || code == EXEC_ERR_FOLLOWING) &&
            ++attempt < 3) {
            load_aborts++;
            r--;
            continue;
        }
        attempt = 0;
        if (!completed_at) {
            fail_rate = rates[r];
            fail_sent = got;
            if (aborted_at) {
                fail_ms = (double)(aborted_at - t0) / 1000.0;
                fail_code = abort_code(abort_line);
                fprintf(stderr, "bench_flood: failed safe %.1f ms into the flood: %s\n", fail_ms,
                        abort_line);
            }
            break;
        }
        best = rates[r];
        best_sent = got;
        best_us_per = us_per;
    }

    /* STOP under the highest rate a plan survived, three times: a plan, the
     * flood, a signed STOP at 1 s; the slowest of the three is reported. */
    double stop_ms = -1;
    int stops_seen = 0;
    for (int k = 0; k < 3; k++) {
        settle();
        write_plan(plan, 1600 + k, k % 2 ? -0.3 : 0.3);
        test_proc_t send;
        if (start_send(&send, plan) < 0) {
            while (test_proc_wait_line(&srv, "", 500, line, sizeof line) == 0)
                fprintf(stderr, "bench_flood: server: %s\n", line);
            fprintf(stderr, "bench_flood: the STOP plan did not start executing\n");
            break;
        }
        int64_t stop_sent = 0;
        stopped_at = 0;
        aborted_at = 0;
        /* what the server logged before the STOP is not the answer */
        while (test_proc_wait_line(&srv, "", 1, line, sizeof line) == 0) {
        }
        const double stop_rate =
            flood(a, best > 0 ? best : rates[0], 2000000, l, &key, 1000000, &stop_sent, &srv, -1);
        while (!stopped_at && test_proc_wait_line(&srv, "exec: plan", 1000, line, sizeof line) == 0)
            server_said(line, stop_sent);
        if (stopped_at && stop_sent) {
            double ms = (double)(stopped_at - stop_sent) / 1000.0;
            stop_ms = ms > stop_ms ? ms : stop_ms;
            stops_seen++;
        }
        int rc = test_proc_wait(&send, 5000);
        fprintf(stderr,
                "bench_flood: STOP %d under the flood (%.0f datagrams/s sent): %s, tars-plan send "
                "exit %d\n",
                k + 1, stop_rate, stopped_at ? "STOPPED logged" : "no STOPPED logged", rc);
        if (rc < 0)
            test_proc_stop(&send, 2000);
    }
    if (stops_seen < 3)
        stop_ms = -1;            /* a STOP that never took effect is no latency */
    double alone_sent = 0, alone_us = -1;
    int64_t alone_t0 = 0;
    const double top = rates[sizeof rates / sizeof rates[0] - 1];
    int alone_done =
        server_alone(a, l, &key, &srv, top, 1700, &alone_sent, &alone_us, &alone_t0);

    /* The server's drops over all of the above, from its TARS_STATUS. */
    lcm_t *ls = lcm_create(URL);
    if (ls) {
        tars_server_status_t_subscribe(ls, "TARS_STATUS", on_server, NULL);
        for (int i = 0; i < 20 && kernel_drops < 0; i++)
            lcm_handle_timeout(ls, 100);
        lcm_destroy(ls);
    }

    /* Beyond what the server can read. On this machine the senders cannot
     * outrun it (above), so a server whose inbound socket holds only a few
     * datagrams (--command-rcvbuf 4096) stands for one whose reader falls
     * behind: the kernel must drop, and the running plan must end ABORTED
     * (COMMANDS_LOST) with the reason, STOP sent. flood_beyond_ms: the
     * flood's start to that ABORTED in the server's log. */
    test_proc_stop(&srv, 3000);
    char *small_argv[] = {TARS_BIN_DIR "/tars-server", "--robot", spec, "--lcm", URL, "--key",
                          key_path, "--command-rcvbuf", "4096", NULL};
    double beyond_ms = -1, beyond_sent = 0, beyond_us = -1;
    int beyond_code = 0;
    if (test_proc_start(&srv, small_argv, NULL, TEST_PROC_STDOUT | TEST_PROC_MERGE_STDERR) == 0 &&
        test_proc_wait_line(&srv, "link ok", 5000, line, sizeof line) == 0) {
        int64_t t0 = 0;
        if (!server_alone(a, l, &key, &srv, top, 1800, &beyond_sent, &beyond_us, &t0) &&
            aborted_at) {
            beyond_ms = (double)(aborted_at - t0) / 1000.0;
            beyond_code = abort_code(abort_line);
            fprintf(stderr, "bench_flood: beyond the buffer: failed safe %.1f ms into the flood\n",
                    beyond_ms);
        }
    } else {
        fprintf(stderr, "bench_flood: the small-buffer tars-server did not reach the emulator\n");
    }

    printf("{\"flood_max_rate_plan_survives\": %.0f, \"flood_sent_rate_at_max\": %.0f, "
           "\"flood_stop_to_stopped_ms\": %.2f, \"flood_kernel_drops\": %lld, "
           "\"flood_failsafe_rate\": %.0f, \"flood_failsafe_sent_rate\": %.0f, "
           "\"flood_failsafe_ms\": %.1f, \"flood_failsafe_code\": %d, "
           "\"flood_max_rate_client_hears\": %.0f, \"flood_load_aborts\": %d, "
           "\"flood_server_cpu_us_per_datagram\": %.2f, \"flood_alone_sent_rate\": %.0f, "
           "\"flood_alone_plan_completed\": %d, \"flood_alone_cpu_us_per_datagram\": %.2f, "
           "\"flood_beyond_failsafe_ms\": %.1f, \"flood_beyond_failsafe_code\": %d, "
           "\"flood_beyond_sent_rate\": %.0f}\n",
           best, best_sent, stop_ms, (long long)kernel_drops, fail_rate, fail_sent, fail_ms,
           fail_code, best_client, load_aborts, best_us_per, alone_sent, alone_done, alone_us,
           beyond_ms, beyond_code, beyond_sent);
    lcm_destroy(l);
    lcm_attack_destroy(a);
    test_proc_stop(&srv, 3000);
    test_proc_stop(&emu, 3000);
    snprintf(line, sizeof line, "rm -rf '%s'", dir);
    if (system(line)) { /* best effort */
    }
    return 0;
}
