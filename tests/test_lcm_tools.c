/* LCM's own tools on TARS data (docs/lcm_tools.md), over real multicast:
 * lcm-logger records what tars-lab publishes (video, joint states, status),
 * lcm-logplayer replays the file on another URL with no server running,
 * and tars-client --headless renders pairs from the replay: the log holds
 * everything a client needs. The log's TARS_STEREO events are counted from
 * the file itself (LCM log format: sync word, event number, timestamp,
 * channel and data lengths, big-endian). */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "proc_util.h"

#include <check.h>
#include "check_main.h"

#if !defined(TARS_BIN_DIR) || !defined(TARS_LAB_CALIB)
#error "TARS_BIN_DIR and TARS_LAB_CALIB must be defined by the build"
#endif

static uint32_t be32(const uint8_t *p)
{
    return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3];
}

/* Events on `channel` in an LCM log file; -1 if the file is malformed. */
static long count_events(const char *path, const char *channel)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return -1;
    long n = 0;
    uint8_t h[28];
    while (fread(h, 1, sizeof h, f) == sizeof h) {
        if (be32(h) != 0xEDA1DA01u) {
            n = -1;
            break;
        }
        uint32_t cl = be32(h + 20), dl = be32(h + 24);
        char ch[256] = "";
        if (cl >= sizeof ch || fread(ch, 1, cl, f) != cl) {
            n = -1;
            break;
        }
        n += strcmp(ch, channel) == 0;
        if (fseek(f, (long)dl, SEEK_CUR) != 0) {
            n = -1;
            break;
        }
    }
    fclose(f);
    return n;
}

START_TEST(record_replay_render)
{
    char dir[] = "/tmp/tars-lcmlog-XXXXXX";
    ck_assert_ptr_nonnull(mkdtemp(dir));
    char log[256], out[256], url_opt[160], play_opt[160];
    snprintf(log, sizeof log, "%s/lab.lcmlog", dir);
    snprintf(out, sizeof out, "%s/pairs", dir);
    const char *url = "udpm://239.255.76.67:7772?ttl=0&recv_buf_size=8388608";
    const char *play = "udpm://239.255.76.67:7773?ttl=0&recv_buf_size=8388608";
    snprintf(url_opt, sizeof url_opt, "--lcm-url=%s", url);
    snprintf(play_opt, sizeof play_opt, "--lcm-url=%s", play);

    test_proc_t lab, logger, player, client;
    char *lab_argv[] = {TARS_BIN_DIR "/tars-lab", "--lcm", (char *)url, NULL};
    ck_assert_int_eq(test_proc_start(&lab, lab_argv, NULL, TEST_PROC_STDOUT), 0);
    char line[512];
    ck_assert_int_eq(test_proc_wait_line(&lab, "ready", 30000, line, sizeof line), 0);
    char *logger_argv[] = {TARS_LCM_BIN "/lcm-logger", "-q", url_opt, log, NULL};
    ck_assert_int_eq(test_proc_start(&logger, logger_argv, NULL, 0), 0);
    sleep(4);
    test_proc_stop(&logger, 3000); /* SIGTERM: lcm-logger closes the file */
    ck_assert_int_eq(test_proc_stop(&lab, 5000), 0);
    long pairs = count_events(log, "TARS_STEREO"), joints = count_events(log, "TARS_JOINT_STATE");
    printf("lcm-logger: %ld TARS_STEREO, %ld TARS_JOINT_STATE events in 4 s\n", pairs, joints);
    ck_assert_int_ge(pairs, 3);
    ck_assert_int_gt(joints, 0);

    /* Replay with nothing else running: the client renders from the file. */
    char *client_argv[] = {TARS_BIN_DIR "/tars-client", "--headless", "--lcm", (char *)play,
                           "--calib", TARS_LAB_CALIB, "--out", out, "--count", "2",
                           "--timeout", "20", NULL};
    ck_assert_int_eq(test_proc_start(&client, client_argv, NULL,
                                     TEST_PROC_STDOUT | TEST_PROC_MERGE_STDERR), 0);
    ck_assert_int_eq(test_proc_wait_line(&client, "waiting for TARS_STEREO", 20000, line,
                                         sizeof line), 0);
    char *player_argv[] = {TARS_LCM_BIN "/lcm-logplayer", play_opt, log, NULL};
    ck_assert_int_eq(test_proc_start(&player, player_argv, NULL, 0), 0);
    int got = test_proc_wait_line(&client, "received", 30000, line, sizeof line);
    int rc = test_proc_wait(&client, 10000);
    test_proc_stop(&player, 3000);
    char png[320];
    snprintf(png, sizeof png, "%s/pairs.csv", out);
    int have_csv = access(png, R_OK) == 0;
    char cmd[300];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    if (system(cmd)) { /* leftover temp dir */ }
    ck_assert_msg(got == 0 && rc == 0, "tars-client on the replay: exit %d, '%s'", rc, line);
    ck_assert_msg(strstr(line, "wrote 2 to"), "%s", line);
    ck_assert(have_csv);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("lcm_tools");
    TCase *tc = tcase_create("logger");
    tcase_set_timeout(tc, 120);
    tcase_add_test(tc, record_replay_render);
    suite_add_tcase(s, tc);
    return tars_check_run(s);
}
