/* tars-status over real multicast: tars-lab (emulated cameras, controller
 * and server) on a private URL, and `tars-status --once --json` must show
 * what a person checks first: both cameras streaming with a rate, the
 * robot link ok, and TARS_STEREO / TARS_JOINT_STATE / TARS_STATUS arriving
 * (rates > 0; no rate is asserted). The page view names the same. With no
 * server on the URL it says so and exits 1. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "proc_util.h"

#include <check.h>
#include "check_main.h"

#ifndef TARS_BIN_DIR
#error "TARS_BIN_DIR must be defined by the build"
#endif

static const char *url = "udpm://239.255.76.67:7766?ttl=0&recv_buf_size=4194304";

/* Runs tars-status with args; all its output (stdout + stderr) into out. */
static int run_status(char *const argv[], char *out, size_t outlen)
{
    test_proc_t p;
    ck_assert_int_eq(test_proc_start(&p, argv, NULL, TEST_PROC_STDOUT | TEST_PROC_MERGE_STDERR),
                     0);
    size_t n = 0;
    char line[8192];
    out[0] = '\0';
    while (n + 1 < outlen && test_proc_wait_line(&p, "", 20000, line, sizeof line) == 0)
        n += (size_t)snprintf(out + n, outlen - n, "%s\n", line);
    return test_proc_wait(&p, 10000);
}

/* The number after `key` (e.g. "\"TARS_STEREO\":{\"hz\":"), or -1. */
static double number_after(const char *s, const char *key)
{
    const char *p = strstr(s, key);
    return p ? strtod(p + strlen(key), NULL) : -1;
}

START_TEST(once_json_and_page_show_the_lab)
{
    char *lab[] = {TARS_BIN_DIR "/tars-lab", "--lcm", (char *)url, NULL};
    test_proc_t p;
    ck_assert_int_eq(test_proc_start(&p, lab, NULL, TEST_PROC_STDOUT), 0);
    char line[256];
    if (test_proc_wait_line(&p, "ready", 30000, line, sizeof line) != 0) {
        test_proc_stop(&p, 3000);
        ck_abort_msg("tars-lab did not become ready");
    }
    static char json[16384], page[16384];
    char *st_json[] = {TARS_BIN_DIR "/tars-status", "--lcm", (char *)url, "--once", "--json",
                       "--interval", "2", NULL};
    int rc_json = run_status(st_json, json, sizeof json);
    char *st_page[] = {TARS_BIN_DIR "/tars-status", "--lcm", (char *)url, "--once", NULL};
    int rc_page = run_status(st_page, page, sizeof page);
    int rc_lab = test_proc_stop(&p, 5000);
    printf("tars-status --once --json:\n%s\ntars-status --once:\n%s\n", json, page);
    ck_assert_int_eq(rc_lab, 0);
    ck_assert_int_eq(rc_json, 0);
    ck_assert_msg(json[0] == '{' && strchr(json, '\n') == json + strlen(json) - 1,
                  "not one JSON line: %s", json);
    ck_assert_ptr_nonnull(strstr(json, "{\"name\":\"left\",\"device\":\"v4l2:/dev/video0\","
                                       "\"state\":\"streaming\",\"fps\":"));
    ck_assert_ptr_nonnull(strstr(json, "{\"name\":\"right\",\"device\":\"v4l2:/dev/video1\","
                                       "\"state\":\"streaming\",\"fps\":"));
    ck_assert_ptr_nonnull(strstr(json, "\"robot\":{\"link\":\"ok\",\"seen\":true,\"enabled\":"));
    /* The lab has no master arm: the server says CONNECTING, nothing is heard. */
    ck_assert_ptr_nonnull(strstr(json, "\"master\":{\"link\":\"connecting\",\"seen\":false"));
    ck_assert_ptr_nonnull(strstr(json, "\"auth\":{\"accepted\":0,\"refused\":{"));
    ck_assert_double_gt(number_after(json, "\"fps\":"), 0);
    ck_assert_double_gt(number_after(json, "\"TARS_STEREO\":{\"hz\":"), 0);
    ck_assert_double_gt(number_after(json, "\"TARS_JOINT_STATE\":{\"hz\":"), 0);
    ck_assert_double_gt(number_after(json, "\"TARS_STATUS\":{\"hz\":"), 0);
    ck_assert_int_eq(rc_page, 0);
    ck_assert_ptr_nonnull(strstr(page, "camera   left   v4l2:/dev/video0"));
    ck_assert_ptr_nonnull(strstr(page, "robot    link ok; enabled"));
    ck_assert_ptr_nonnull(strstr(page, "master   link connecting (no TARS_MASTER_ARM seen"));
    ck_assert_ptr_nonnull(strstr(page, "TARS_STEREO"));
    ck_assert_ptr_nonnull(strstr(page, "auth     0 accepted on TARS_PLAN/TARS_COMMAND"));
}
END_TEST

START_TEST(no_server_says_so)
{
    char out[4096];
    char *argv[] = {TARS_BIN_DIR "/tars-status", "--lcm", "udpm://239.255.76.67:7767?ttl=0",
                    "--once", "--timeout", "1", NULL};
    int rc = run_status(argv, out, sizeof out);
    ck_assert_int_eq(rc, 1);
    ck_assert_msg(strstr(out, "tars-status: no TARS_STATUS within 1.0 s on "
                              "'udpm://239.255.76.67:7767?ttl=0' (is tars-server running"),
                  "%s", out);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("status_tool");
    TCase *tc = tcase_create("tars-status");
    tcase_set_timeout(tc, 120);
    tcase_add_test(tc, no_server_says_so);
    tcase_add_test(tc, once_json_and_page_show_the_lab);
    suite_add_tcase(s, tc);
    return tars_check_run(s);
}
