/* No datagram crashes a TARS process (issue 14). Every process that
 * subscribes is running at once on real UDP multicast (tests/run_all.sh's
 * private namespace): tars-lab (tars-server --key with the emulated robot
 * and cameras), tars-client --headless, tars-plan send with its plan
 * executing, and tars-plan here still waiting for a first joint state on a
 * second group. Then the attack of lcm_attack.c goes to every channel of
 * both groups: LCM 1.3.1's fragment-offset overflow (two datagrams that
 * wrote attacker bytes ~4 GB past a heap buffer) and malformed LC02/LC03
 * packets. Each process must still be alive and still do its job: the plan
 * completes, the server takes the next plan, the client writes new pairs,
 * tars-plan here prints the joint state that comes after. */
#include <check.h>
#include <errno.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <lcm/lcm.h>

#include "auth.h"
#include "lcm_attack.h"
#include "proc_util.h"
#include "tars_clock_pong_t.h"
#include "tars_joint_state_t.h"
#include "tars_latency_stamps_t.h"
#include "tars_master_arm_t.h"
#include "tars_command_t.h"
#include "tars_server_status_t.h"
#include "tars_stereo_frame_t.h"

#if !defined(TARS_BIN_DIR) || !defined(TARS_LAB_CALIB)
#error "TARS_BIN_DIR and TARS_LAB_CALIB must be defined by the build"
#endif

#define URL_A "udpm://239.255.76.67:7761?ttl=0&recv_buf_size=4194304"
#define URL_B "udpm://239.255.76.67:7762?ttl=0"
#define URL_C "udpm://239.255.76.67:7763?ttl=0"
#define URL_D "udpm://239.255.76.67:7764?ttl=0&recv_buf_size=4194304"

static const char *const kChannels[] = {"TARS_PLAN",        "TARS_COMMAND",  "TARS_STEREO",
                                        "TARS_JOINT_STATE", "TARS_PLAN_STATUS", "TARS_STATUS",
                                        "TARS_MASTER_ARM"};

static char dir[128], key_path[192];

static void make_dir_and_key(void)
{
    snprintf(dir, sizeof dir, "/tmp/tars-lcm-attack-XXXXXX");
    ck_assert_ptr_nonnull(mkdtemp(dir));
    snprintf(key_path, sizeof key_path, "%s/key", dir);
    auth_key_t k;
    char err[256];
    ck_assert_int_eq(tars_key_generate(1, &k), 0);
    ck_assert_msg(tars_key_save(key_path, &k, false, err, sizeof err) == 0, "%s", err);
}

/* Alive: not exited, not killed by a signal (reaped here if it did). */
static void assert_alive(test_proc_t *p, const char *name)
{
    int st;
    pid_t r = waitpid(p->pid, &st, WNOHANG);
    ck_assert_msg(r == 0, "%s died: %s %d", name,
                  r > 0 && WIFSIGNALED(st) ? "signal" : "exit",
                  r > 0 ? (WIFSIGNALED(st) ? WTERMSIG(st) : WEXITSTATUS(st)) : -1);
}

/* Runs argv to its end; its merged output into out. Returns its exit code. */
static int run(char *const argv[], char *out, size_t outlen, int timeout_ms)
{
    test_proc_t p;
    ck_assert_int_eq(test_proc_start(&p, argv, NULL, TEST_PROC_STDOUT | TEST_PROC_MERGE_STDERR),
                     0);
    size_t off = 0;
    char line[512];
    out[0] = 0;
    while (test_proc_wait_line(&p, "", timeout_ms, line, sizeof line) == 0 && off < outlen)
        off += (size_t)snprintf(out + off, outlen - off, "%s\n", line);
    return test_proc_wait(&p, 5000);
}

/* A plan from the waypoint line `here` printed to that pose + dq on joint 1. */
static void write_plan(const char *path, long id, const char *here_line, double dq1)
{
    double q[6];
    const char *b = strchr(here_line, '[');
    ck_assert_ptr_nonnull(b);
    ck_assert_int_eq(sscanf(b, "[%lf, %lf, %lf, %lf, %lf, %lf]", &q[0], &q[1], &q[2], &q[3],
                            &q[4], &q[5]),
                     6);
    FILE *f = fopen(path, "w");
    ck_assert_ptr_nonnull(f);
    fprintf(f, "robot: puma560\nplan_id: %ld\nwaypoints:\n", id);
    fprintf(f, "  - {q: [%.6f, %.6f, %.6f, %.6f, %.6f, %.6f], t: 0.0}\n", q[0], q[1], q[2], q[3],
            q[4], q[5]);
    fprintf(f, "  - {q: [%.6f, %.6f, %.6f, %.6f, %.6f, %.6f], t: 3.0}\n", q[0] + dq1, q[1], q[2],
            q[3], q[4], q[5]);
    fclose(f);
}

static int here(const char *url, char *line, size_t len)
{
    char *argv[] = {TARS_BIN_DIR "/tars-plan", "here", "--lcm", (char *)url, "--timeout", "5",
                    NULL};
    return run(argv, line, len, 8000);
}

static void attack_everything(lcm_attack_t *a, lcm_attack_t *b, uint32_t round)
{
    for (size_t c = 0; c < sizeof kChannels / sizeof kChannels[0]; c++) {
        uint32_t seq = 0x40000000u + round * 0x10000u + (uint32_t)c * 0x100u;
        ck_assert_int_gt(lcm_attack_barrage(a, kChannels[c], seq), 0);
        ck_assert_int_gt(lcm_attack_barrage(b, kChannels[c], seq), 0);
    }
}

START_TEST(every_subscriber_survives_malformed_lcm_and_still_works)
{
    make_dir_and_key();
    char line[512], out[4096], err[256];

    test_proc_t lab;
    char *lab_argv[] = {TARS_BIN_DIR "/tars-lab", "--lcm", URL_A, "--key", key_path, NULL};
    ck_assert_int_eq(test_proc_start(&lab, lab_argv, NULL, TEST_PROC_STDOUT), 0);
    ck_assert_msg(test_proc_wait_line(&lab, "ready", 20000, line, sizeof line) == 0,
                  "tars-lab did not become ready");

    char client_out[192];
    snprintf(client_out, sizeof client_out, "%s/client", dir);
    test_proc_t client;
    char *client_argv[] = {TARS_BIN_DIR "/tars-client", "--headless", "--lcm", URL_A,
                           "--calib", TARS_LAB_CALIB, "--out", client_out, "--timeout", "30",
                           "--no-hud", NULL};
    ck_assert_int_eq(test_proc_start(&client, client_argv, NULL,
                                     TEST_PROC_STDOUT | TEST_PROC_MERGE_STDERR),
                     0);
    ck_assert_msg(test_proc_wait_line(&client, "wrote", 30000, line, sizeof line) == 0,
                  "tars-client wrote no pair before the attack");

    /* tars-plan here, waiting on group B where nobody publishes yet. */
    test_proc_t waiting;
    char *here_argv[] = {TARS_BIN_DIR "/tars-plan", "here", "--lcm", URL_B, "--timeout", "60",
                         NULL};
    ck_assert_int_eq(test_proc_start(&waiting, here_argv, NULL, TEST_PROC_STDOUT), 0);

    /* A plan executing on the server while the attack runs. */
    ck_assert_msg(here(URL_A, out, sizeof out) == 0, "tars-plan here: %s", out);
    char plan1[256], plan2[256];
    snprintf(plan1, sizeof plan1, "%s/there.yaml", dir);
    snprintf(plan2, sizeof plan2, "%s/back.yaml", dir);
    write_plan(plan1, 1401, out, 0.3);
    test_proc_t send;
    char *send_argv[] = {TARS_BIN_DIR "/tars-plan", "send", "--key", key_path, "--lcm", URL_A,
                         plan1, NULL};
    ck_assert_int_eq(test_proc_start(&send, send_argv, NULL,
                                     TEST_PROC_STDOUT | TEST_PROC_MERGE_STDERR),
                     0);
    ck_assert_msg(test_proc_wait_line(&send, "EXECUTING", 10000, line, sizeof line) == 0,
                  "the plan did not start executing");

    lcm_attack_t *a = lcm_attack_create(URL_A, err, sizeof err);
    ck_assert_msg(a != NULL, "%s", err);
    lcm_attack_t *b = lcm_attack_create(URL_B, err, sizeof err);
    ck_assert_msg(b != NULL, "%s", err);
    for (uint32_t round = 0; round < 3; round++) {
        attack_everything(a, b, round);
        usleep(100000);
    }
    lcm_attack_destroy(a);
    lcm_attack_destroy(b);
    usleep(300000);

    assert_alive(&lab, "tars-lab (tars-server)");
    assert_alive(&client, "tars-client");
    assert_alive(&waiting, "tars-plan here");
    assert_alive(&send, "tars-plan send");

    /* The plan that ran through the attack completes. */
    size_t off = 0;
    out[0] = 0;
    while (test_proc_wait_line(&send, "", 15000, line, sizeof line) == 0 && off < sizeof out)
        off += (size_t)snprintf(out + off, sizeof out - off, "%s\n", line);
    int send_rc = test_proc_wait(&send, 5000);
    /* It completes, or, on a machine too loaded to read the barrage in
     * time, its heartbeats arrive late and the server stops it safely
     * (HEARTBEAT_LOST; floods are bench_flood's subject). Anything else --
     * no final status, a crash -- fails. */
    bool completed = send_rc == 0 && strstr(out, "COMPLETED");
    bool failed_safe = send_rc == 1 && strstr(out, "HEARTBEAT_LOST");
    ck_assert_msg(completed || failed_safe,
                  "the plan neither completed nor stopped safely after the attack (exit %d):\n%s",
                  send_rc, out);
    if (failed_safe)
        fprintf(stderr, "test_lcm_attack: the attack delayed heartbeats: HEARTBEAT_LOST\n");
    /* The garbage on TARS_PLAN_STATUS is counted, not printed: the operator's
     * terminal shows the plan's progress, not one line per bad datagram. */
    ck_assert_msg(!strstr(out, "decoding"), "tars-plan send printed decode errors:\n%s", out);

    /* The server takes and runs the next plan. */
    ck_assert_msg(here(URL_A, out, sizeof out) == 0, "tars-plan here after the attack: %s", out);
    write_plan(plan2, 1402, out, -0.3);
    char *send2_argv[] = {TARS_BIN_DIR "/tars-plan", "send", "--key", key_path, "--lcm", URL_A,
                          plan2, NULL};
    int rc = run(send2_argv, out, sizeof out, 15000);
    ck_assert_msg(rc == 0 && strstr(out, "COMPLETED"), "second plan: exit %d\n%s", rc, out);

    /* The client writes pairs that arrived after the attack: the newest
     * progress line now, then a later one with more pairs. */
    long before = -1, after = -1;
    while (test_proc_wait_line(&client, "wrote", 50, line, sizeof line) == 0)
        ck_assert_int_eq(sscanf(strstr(line, "wrote"), "wrote %ld", &before), 1);
    ck_assert_int_eq(test_proc_wait_line(&client, "wrote", 10000, line, sizeof line), 0);
    ck_assert_int_eq(sscanf(strstr(line, "wrote"), "wrote %ld", &after), 1);
    ck_assert_int_gt(before, 0);
    ck_assert_int_gt(after, before);
    assert_alive(&client, "tars-client");

    /* tars-plan here, which waited through the attack, prints the first
     * real joint state that arrives on its group. */
    lcm_t *pub = lcm_create(URL_B);
    ck_assert_ptr_nonnull(pub);
    double q[6] = {0.125, 0.25, -0.5, 0, 0.75, 1.0}, qd[6] = {0};
    tars_joint_state_t js = {.link_state = TARS_JOINT_STATE_T_LINK_OK,
                             .num_joints = 6, .q = q, .qd = qd, .gripper = 0.5};
    for (int i = 0; i < 20; i++) {
        tars_joint_state_t_publish(pub, "TARS_JOINT_STATE", &js);
        if (test_proc_wait_line(&waiting, "q:", 100, line, sizeof line) == 0)
            break;
        line[0] = 0;
    }
    lcm_destroy(pub);
    ck_assert_msg(strstr(line, "0.125000, 0.250000, -0.500000"), "tars-plan here printed '%s'",
                  line);
    ck_assert_int_eq(test_proc_wait(&waiting, 5000), 0);

    ck_assert_int_eq(test_proc_stop(&client, 5000), 0);
    ck_assert_int_eq(test_proc_stop(&lab, 5000), 0);
    snprintf(line, sizeof line, "rm -rf '%s'", dir);
    if (system(line)) { /* best effort */
    }
}
END_TEST

/* A W x H RGB24 stereo frame as the server would send it, joints q. */
static uint8_t *encode_frame(int w, int h, double q5, int *len)
{
    static uint8_t px[2][640 * 480 * 3];
    double q[6] = {0, 0.7, -3.0, 0, 0.7, q5}, qd[6] = {0};
    tars_stereo_frame_t f = {.pair_id = 999999};
    tars_image_t *im[2] = {&f.left, &f.right};
    for (int e = 0; e < 2; e++) {
        memset(px[e], 90, sizeof px[e]);
        *im[e] = (tars_image_t){.width = (int16_t)w, .height = (int16_t)h, .stride = w * 3,
                                .format = TARS_IMAGE_T_FORMAT_RGB24, .size = w * h * 3,
                                .data = px[e]};
    }
    f.joints = (tars_joint_state_t){.link_state = TARS_JOINT_STATE_T_LINK_OK, .num_joints = 6,
                                    .q = q, .qd = qd, .gripper = 0.5};
    *len = tars_stereo_frame_t_encoded_size(&f);
    uint8_t *b = malloc((size_t)*len);
    ck_assert_ptr_nonnull(b);
    ck_assert_int_eq(tars_stereo_frame_t_encode(b, 0, *len, &f), *len);
    return b;
}

static void put_be32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v >> 24);
    p[1] = (uint8_t)(v >> 16);
    p[2] = (uint8_t)(v >> 8);
    p[3] = (uint8_t)v;
}

/* tars-client gets well-formed LCM messages on TARS_STEREO and
 * TARS_JOINT_STATE whose contents lie: negative and huge sizes, random bytes
 * behind the fingerprint, non-finite joints, an image size the calibration
 * does not fit. It skips and counts each and goes on writing pairs. */
START_TEST(client_survives_lying_frames_and_counts_them)
{
    make_dir_and_key();
    char line[512];
    test_proc_t lab;
    /* 5 fps: a frame of ours stays the newest long enough to be drawn
     * (the client renders only the newest pair). */
    char *lab_argv[] = {TARS_BIN_DIR "/tars-lab", "--lcm", URL_A, "--fps", "5", NULL};
    ck_assert_int_eq(test_proc_start(&lab, lab_argv, NULL, TEST_PROC_STDOUT), 0);
    ck_assert_msg(test_proc_wait_line(&lab, "ready", 20000, line, sizeof line) == 0,
                  "tars-lab did not become ready");
    char client_out[192];
    snprintf(client_out, sizeof client_out, "%s/client", dir);
    test_proc_t client;
    char *client_argv[] = {TARS_BIN_DIR "/tars-client", "--headless", "--lcm", URL_A,
                           "--calib", TARS_LAB_CALIB, "--out", client_out, "--timeout", "30",
                           NULL};
    ck_assert_int_eq(test_proc_start(&client, client_argv, NULL,
                                     TEST_PROC_STDOUT | TEST_PROC_MERGE_STDERR),
                     0);
    ck_assert_msg(test_proc_wait_line(&client, "wrote", 30000, line, sizeof line) == 0,
                  "tars-client wrote no pair before the attack");

    lcm_t *pub = lcm_create(URL_A);
    ck_assert_ptr_nonnull(pub);
    int len;
    uint8_t *good = encode_frame(64, 48, 0.1, &len);
    const size_t left_size_at = 8 + 40 + 29;
    for (int round = 0; round < 3; round++) {
        uint32_t sizes[] = {0xFFFFFFFFu, 0x80000000u, 0x7FFFFFFFu};
        for (size_t i = 0; i < 3; i++) {
            uint8_t *c = malloc((size_t)len);
            memcpy(c, good, (size_t)len);
            put_be32(c + left_size_at, sizes[i]);
            ck_assert_int_eq(lcm_publish(pub, "TARS_STEREO", c, (unsigned)len), 0);
            free(c);
        }
        uint8_t junk[2000];
        uint32_t x = 14u + (uint32_t)round;
        for (size_t i = 0; i < sizeof junk; i++)
            junk[i] = (uint8_t)((x = x * 1103515245u + 12345u) >> 24);
        memcpy(junk, good, 8); /* stereo_frame_t's fingerprint */
        ck_assert_int_eq(lcm_publish(pub, "TARS_STEREO", junk, sizeof junk), 0);
        int l2;
        uint8_t *nan_frame = encode_frame(64, 48, NAN, &l2);
        ck_assert_int_eq(lcm_publish(pub, "TARS_STEREO", nan_frame, (unsigned)l2), 0);
        free(nan_frame);
        uint8_t *wrong = encode_frame(640, 360, 0.1, &l2); /* calibration is 640x480 */
        for (int k = 0; k < 3; k++) {
            ck_assert_int_eq(lcm_publish(pub, "TARS_STEREO", wrong, (unsigned)l2), 0);
            usleep(100000);
        }
        free(wrong);
        double q[6] = {0, INFINITY, 0, 0, 0, 0}, qd[6] = {0};
        tars_joint_state_t js = {.num_joints = 6, .q = q, .qd = qd};
        ck_assert_int_eq(tars_joint_state_t_publish(pub, "TARS_JOINT_STATE", &js), 0);
        usleep(200000);
    }
    free(good);
    lcm_destroy(pub);
    assert_alive(&client, "tars-client");

    long before = -1, after = -1;
    while (test_proc_wait_line(&client, "wrote", 50, line, sizeof line) == 0)
        ck_assert_int_eq(sscanf(strstr(line, "wrote"), "wrote %ld", &before), 1);
    ck_assert_int_eq(test_proc_wait_line(&client, "wrote", 10000, line, sizeof line), 0);
    ck_assert_int_eq(sscanf(strstr(line, "wrote"), "wrote %ld", &after), 1);
    ck_assert_int_gt(after, before);

    /* The exit summary counts what was skipped, by reason. */
    ck_assert_int_eq(kill(client.pid, SIGTERM), 0);
    ck_assert_msg(test_proc_wait_line(&client, "received", 10000, line, sizeof line) == 0,
                  "no exit summary");
    long und = -1, nonfinite = -1, badsize = -1, badjs = -1;
    const char *p = strstr(line, "without joint state, ");
    ck_assert_msg(p && sscanf(p, "without joint state, %ld undecodable, %ld with non-finite "
                                 "joints, %ld of a size",
                              &und, &nonfinite, &badsize) == 3,
                  "summary: %s", line);
    p = strstr(line, "fit; ");
    ck_assert_msg(p && sscanf(p, "fit; %ld bad TARS_JOINT_STATE", &badjs) == 1, "%s", line);
    ck_assert_msg(und >= 1 && nonfinite >= 1 && badsize >= 1 && badjs >= 1, "%s", line);
    ck_assert_int_eq(test_proc_wait(&client, 5000), 0);
    ck_assert_int_eq(test_proc_stop(&lab, 5000), 0);
    snprintf(line, sizeof line, "rm -rf '%s'", dir);
    if (system(line)) { /* best effort */
    }
}
END_TEST

/* One message of each type the C++ programs subscribe to, well-formed but
 * for one count or string length, patched at `at` to `v` (4 bytes, or 1
 * when one is set). The generated C++ decoders alone would resize to it
 * (std::length_error) or assign a string of length -1 and end the process. */
static void publish_patched(lcm_t *l, const char *channel, uint8_t *buf, int n, size_t at,
                            uint32_t v, int one)
{
    uint8_t *c = malloc((size_t)n);
    memcpy(c, buf, (size_t)n);
    if (one)
        c[at] = (uint8_t)v;
    else
        put_be32(c + at, v);
    ck_assert_int_eq(lcm_publish(l, channel, c, (unsigned)n), 0);
    free(c);
}

/* Every C++ process that subscribes decodes typed messages through
 * untrusted_decode.hpp: lying TARS_MASTER_ARM (num_joints -1, -128),
 * TARS_STATUS (num_faults -1 and 0x7fffffff, a fault string of length 0),
 * TARS_CLOCK_PONG and TARS_LATENCY (the string's length 0 and -5) and a
 * TARS_STEREO whose image claims 0x7fffffff bytes end none of tars-client,
 * tars-status and tars-latency: the client goes on writing pairs, tars-status
 * keeps printing, tars-latency finishes its measurement and says how many it
 * skipped. */
START_TEST(cpp_subscribers_survive_lying_typed_messages)
{
    make_dir_and_key();
    char line[512];
    test_proc_t lab, client, status, latency;
    char *lab_argv[] = {TARS_BIN_DIR "/tars-lab", "--lcm", URL_D, "--fps", "5", NULL};
    ck_assert_int_eq(test_proc_start(&lab, lab_argv, NULL, TEST_PROC_STDOUT), 0);
    ck_assert_msg(test_proc_wait_line(&lab, "ready", 20000, line, sizeof line) == 0,
                  "tars-lab did not become ready");
    char client_out[192], json[192];
    snprintf(client_out, sizeof client_out, "%s/client", dir);
    snprintf(json, sizeof json, "%s/latency.json", dir);
    char *client_argv[] = {TARS_BIN_DIR "/tars-client", "--headless", "--lcm", URL_D,
                           "--calib", TARS_LAB_CALIB, "--out", client_out, "--timeout", "30",
                           NULL};
    char *status_argv[] = {TARS_BIN_DIR "/tars-status", "--lcm", URL_D, "--interval", "0.5", NULL};
    char *latency_argv[] = {TARS_BIN_DIR "/tars-latency", "--lcm", URL_D, "--duration", "8",
                            "--json", json, "--quiet", NULL};
    ck_assert_int_eq(test_proc_start(&client, client_argv, NULL,
                                     TEST_PROC_STDOUT | TEST_PROC_MERGE_STDERR),
                     0);
    ck_assert_int_eq(test_proc_start(&status, status_argv, NULL,
                                     TEST_PROC_STDOUT | TEST_PROC_MERGE_STDERR),
                     0);
    ck_assert_int_eq(test_proc_start(&latency, latency_argv, NULL,
                                     TEST_PROC_STDOUT | TEST_PROC_MERGE_STDERR),
                     0);
    ck_assert_msg(test_proc_wait_line(&client, "wrote", 30000, line, sizeof line) == 0,
                  "tars-client wrote no pair before the attack");

    lcm_t *pub = lcm_create(URL_D);
    ck_assert_ptr_nonnull(pub);
    uint8_t buf[4096];
    int32_t counts[6] = {0};
    double q[6] = {0};
    tars_master_arm_t ma = {.num_joints = 6, .counts = counts, .q = q};
    int n_ma = tars_master_arm_t_encode(buf, 0, sizeof buf, &ma);
    ck_assert_int_gt(n_ma, 34);
    uint8_t ma_bytes[4096];
    memcpy(ma_bytes, buf, (size_t)n_ma);
    char *no_faults[1] = {"x"};
    tars_server_status_t ss = {.num_faults = 1, .faults = no_faults, .lease_holder = ""};
    int n_ss = tars_server_status_t_encode(buf, 0, sizeof buf, &ss);
    ck_assert_int_gt(n_ss, 67);
    uint8_t ss_bytes[4096];
    memcpy(ss_bytes, buf, (size_t)n_ss);
    tars_clock_pong_t cp = {.sender = "x"};
    int n_cp = tars_clock_pong_t_encode(buf, 0, sizeof buf, &cp);
    uint8_t cp_bytes[256];
    memcpy(cp_bytes, buf, (size_t)n_cp);
    tars_latency_stamps_t ls = {.client = "x"};
    int n_ls = tars_latency_stamps_t_encode(buf, 0, sizeof buf, &ls);
    uint8_t ls_bytes[512];
    memcpy(ls_bytes, buf, (size_t)n_ls);
    int n_fr;
    uint8_t *frame = encode_frame(64, 48, 0.1, &n_fr);
    for (int round = 0; round < 3; round++) {
        /* master_arm_t: fingerprint, utime, sample_us, seq, link_state,
         * holding, buttons, then num_joints at 34 */
        publish_patched(pub, "TARS_MASTER_ARM", ma_bytes, n_ma, 34, 0xFF, 1);
        publish_patched(pub, "TARS_MASTER_ARM", ma_bytes, n_ma, 34, 0x80, 1);
        /* server_status_t with no camera: num_faults at 63, its first
         * string's length at 67 */
        publish_patched(pub, "TARS_STATUS", ss_bytes, n_ss, 63, 0xFFFFFFFFu, 0);
        publish_patched(pub, "TARS_STATUS", ss_bytes, n_ss, 63, 0x7FFFFFFFu, 0);
        publish_patched(pub, "TARS_STATUS", ss_bytes, n_ss, 67, 0, 0);
        /* clock_pong_t and latency_stamps_t: the string's length at 16 */
        publish_patched(pub, "TARS_CLOCK_PONG", cp_bytes, n_cp, 16, 0, 0);
        publish_patched(pub, "TARS_CLOCK_PONG", cp_bytes, n_cp, 16, 0xFFFFFFFBu, 0);
        publish_patched(pub, "TARS_LATENCY", ls_bytes, n_ls, 16, 0, 0);
        publish_patched(pub, "TARS_LATENCY", ls_bytes, n_ls, 16, 0xFFFFFFFBu, 0);
        publish_patched(pub, "TARS_STEREO", frame, n_fr, 8 + 40 + 29, 0x7FFFFFFFu, 0);
        usleep(300000);
    }
    free(frame);
    lcm_destroy(pub);
    assert_alive(&client, "tars-client");
    assert_alive(&status, "tars-status");
    assert_alive(&lab, "tars-lab (tars-server)");
    /* Still working: a new pair written, a new snapshot printed. */
    while (test_proc_wait_line(&client, "wrote", 50, line, sizeof line) == 0) {
    }
    ck_assert_msg(test_proc_wait_line(&client, "wrote", 10000, line, sizeof line) == 0,
                  "tars-client wrote nothing after the lies");
    while (test_proc_wait_line(&status, "", 50, line, sizeof line) == 0) {
    }
    ck_assert_msg(test_proc_wait_line(&status, "", 5000, line, sizeof line) == 0,
                  "tars-status printed nothing after the lies");
    char said[4096] = "";
    ck_assert_msg(test_proc_wait_line(&latency, "did not decode", 20000, said, sizeof said) == 0,
                  "tars-latency did not say it skipped the lies");
    ck_assert_int_eq(test_proc_wait(&latency, 10000), 0);
    ck_assert_int_eq(kill(status.pid, SIGINT), 0);
    ck_assert_int_eq(test_proc_wait(&status, 5000), 0);
    ck_assert_int_eq(kill(client.pid, SIGTERM), 0);
    ck_assert_int_eq(test_proc_wait(&client, 10000), 0);
    ck_assert_int_eq(test_proc_stop(&lab, 5000), 0);
    snprintf(line, sizeof line, "rm -rf '%s'", dir);
    if (system(line)) { /* best effort */
    }
}
END_TEST

static struct {
    int64_t n, malformed, bad_mac, unknown_key, accepted, kernel_drops;
} st;

static void on_status(const lcm_recv_buf_t *rb, const char *ch, const tars_server_status_t *m,
                      void *u)
{
    st.n++;
    st.accepted = m->auth_accepted;
    st.kernel_drops = m->rx_kernel_drops;
    for (int i = 0; i < m->num_rejects; i++) {
        if (!strcmp(m->reject_reason[i], "MALFORMED"))
            st.malformed = m->reject_count[i];
        else if (!strcmp(m->reject_reason[i], "BAD_MAC"))
            st.bad_mac = m->reject_count[i];
        else if (!strcmp(m->reject_reason[i], "UNKNOWN_KEY"))
            st.unknown_key = m->reject_count[i];
    }
}

/* TARS_STATUS counts what the server refused, by reason: 40 truncated
 * datagrams on TARS_COMMAND and 20 on TARS_PLAN, and one 100 KB TARS_PLAN
 * (the plan type's fingerprint, then garbage) that LCM sends in two
 * fragments (the server reassembles it: one message, MALFORMED once), 61
 * MALFORMED in all; 25 commands signed with
 * another key of the same id (BAD_MAC), 10 with a key id the server does
 * not have (UNKNOWN_KEY). Each count is what was sent, unless the kernel
 * reports drops. */
START_TEST(status_counts_rejections_by_reason)
{
    make_dir_and_key();
    char line[512];
    test_proc_t lab;
    char *lab_argv[] = {TARS_BIN_DIR "/tars-lab", "--lcm", URL_C, "--key", key_path, NULL};
    ck_assert_int_eq(test_proc_start(&lab, lab_argv, NULL, TEST_PROC_STDOUT), 0);
    ck_assert_msg(test_proc_wait_line(&lab, "ready", 20000, line, sizeof line) == 0,
                  "tars-lab did not become ready");
    lcm_t *l = lcm_create(URL_C);
    ck_assert_ptr_nonnull(l);
    tars_server_status_t_subscribe(l, "TARS_STATUS", on_status, NULL);
    for (int i = 0; i < 40; i++)
        ck_assert_int_eq(lcm_publish(l, "TARS_COMMAND", "garbage", 7), 0);
    for (int i = 0; i < 20; i++)
        ck_assert_int_eq(lcm_publish(l, "TARS_PLAN", "garbage", 7), 0);
    static uint8_t big[100000];
    memset(big, 0x5a, sizeof big);
    for (int i = 0; i < 8; i++) /* a plan's type, then garbage: MALFORMED, not WRONG_CHANNEL */
        big[i] = (uint8_t)((uint64_t)auth_fingerprint_plan() >> (56 - 8 * i));
    ck_assert_int_eq(lcm_publish(l, "TARS_PLAN", big, sizeof big), 0);
    auth_key_t other, stranger;
    ck_assert_int_eq(tars_key_generate(1, &other), 0);
    ck_assert_int_eq(tars_key_generate(9, &stranger), 0);
    for (int i = 0; i < 35; i++) {
        tars_command_t c = {.counter = 100 + i, .sign_utime = 0, .sender = "mallory",
                            .command = TARS_COMMAND_T_STOP};
        struct timespec ts;
        clock_gettime(CLOCK_REALTIME, &ts);
        c.sign_utime = (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
        ck_assert_int_eq(auth_sign_command(i < 25 ? &other : &stranger, "TARS_COMMAND", &c), 0);
        ck_assert_int_eq(tars_command_t_publish(l, "TARS_COMMAND", &c), 0);
        usleep(2000);
    }
    /* Statuses come at 1-10 Hz: wait for one that has counted everything. */
    for (int i = 0; i < 100; i++) {
        struct pollfd p = {.fd = lcm_get_fileno(l), .events = POLLIN};
        if (poll(&p, 1, 100) > 0)
            lcm_handle(l);
        if (st.malformed + st.bad_mac + st.unknown_key >= 96 && st.n > 0)
            break;
    }
    lcm_destroy(l);
    ck_assert_msg(st.n > 0, "no TARS_STATUS");
    ck_assert_msg(st.kernel_drops >= 0, "kernel drops unreadable");
    if (st.kernel_drops == 0) {
        ck_assert_int_eq(st.malformed, 61);
        ck_assert_int_eq(st.bad_mac, 25);
        ck_assert_int_eq(st.unknown_key, 10);
    } else {
        ck_assert_int_ge(st.malformed + st.bad_mac + st.unknown_key + st.kernel_drops, 96);
    }
    ck_assert_int_eq(st.accepted, 0);
    ck_assert_int_eq(test_proc_stop(&lab, 5000), 0);
    snprintf(line, sizeof line, "rm -rf '%s'", dir);
    if (system(line)) { /* best effort */
    }
}
END_TEST

int main(void)
{
    Suite *s = suite_create("lcm_attack");
    TCase *tc = tcase_create("network");
    tcase_set_timeout(tc, 120);
    tcase_add_test(tc, every_subscriber_survives_malformed_lcm_and_still_works);
    tcase_add_test(tc, client_survives_lying_frames_and_counts_them);
    tcase_add_test(tc, cpp_subscribers_survive_lying_typed_messages);
    tcase_add_test(tc, status_counts_rejections_by_reason);
    suite_add_tcase(s, tc);
    SRunner *sr = srunner_create(s);
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed ? 1 : 0;
}
