/* A wrong key, as a lab meets it: tars-server --key A, and an operator's
 * tars-plan send --key B (another key id). Over real multicast with the
 * emulated controller. The operator must be told the likely cause (the key
 * id the server does not know); tars-plan must stop heartbeating when
 * nothing was accepted; and the server's log must stay at about one line a
 * second per sender and reason, with a count, instead of one per message.
 * Plus the limiter itself (server/app/auth_log.c) on injected time. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "auth_log.h"
#include "proc_util.h"

#include <check.h>
#include "check_main.h"

#if !defined(TARS_BIN_DIR) || !defined(TARS_PUMA_EMU)
#error "TARS_BIN_DIR and TARS_PUMA_EMU must be defined by the build"
#endif

static auth_result_t refusal(const char *sender, auth_code_t code)
{
    auth_result_t r;
    memset(&r, 0, sizeof r);
    r.code = code;
    snprintf(r.sender, sizeof r.sender, "%s", sender);
    snprintf(r.reason, sizeof r.reason, "%s: from '%s'", auth_code_name(code), sender);
    return r;
}

START_TEST(one_line_a_second_per_sender_and_reason)
{
    auth_log_t l;
    auth_log_init(&l);
    char line[640];
    auth_result_t a = refusal("op@a", AUTH_UNKNOWN_KEY), b = refusal("op@b", AUTH_UNKNOWN_KEY),
                  a2 = refusal("op@a", AUTH_BAD_MAC);
    int printed = 0;
    /* 20 Hz for 2 s from op@a: lines at 0 s and 1 s only. */
    for (int i = 0; i < 40; i++)
        printed += auth_log_refused(&l, &a, 1000000 + i * 50000, line, sizeof line);
    ck_assert_int_eq(printed, 2);
    ck_assert_msg(strstr(line, "(and 19 more like it from 'op@a' in the last 1.0 s)"), "%s", line);
    /* Another sender, or another reason, is not held back by op@a's flood. */
    ck_assert_int_eq(auth_log_refused(&l, &b, 3000000, line, sizeof line), 1);
    ck_assert_int_eq(auth_log_refused(&l, &a2, 3000000, line, sizeof line), 1);
    /* The flood stopped: its last 19 refusals are said once, a second later. */
    ck_assert_int_eq(auth_log_flush(&l, 2500000, line, sizeof line), 0);
    ck_assert_int_eq(auth_log_flush(&l, 3000001, line, sizeof line), 1);
    ck_assert_msg(strstr(line, "auth: 19 more UNKNOWN_KEY from 'op@a'"), "%s", line);
    ck_assert_int_eq(auth_log_flush(&l, 3000002, line, sizeof line), 0);
}
END_TEST

static void keygen(const char *path, const char *id)
{
    char *argv[] = {TARS_BIN_DIR "/tars-keygen", "--id", (char *)id, "--out", (char *)path, NULL};
    test_proc_t p;
    ck_assert_int_eq(test_proc_start(&p, argv, NULL, TEST_PROC_STDOUT), 0);
    ck_assert_int_eq(test_proc_wait(&p, 10000), 0);
}

/* Reads a child's merged output until it exits or ms pass. */
static void drain(test_proc_t *p, char *out, size_t outlen, int ms)
{
    size_t n = strlen(out);
    char line[1024];
    int rc;
    while ((rc = test_proc_wait_line(p, "", ms, line, sizeof line)) == 0 && n + 1 < outlen)
        n += (size_t)snprintf(out + n, outlen - n, "%s\n", line);
}

static int count(const char *hay, const char *needle)
{
    int n = 0;
    for (const char *p = hay; (p = strstr(p, needle)); p++)
        n++;
    return n;
}

START_TEST(wrong_key_names_the_cause_and_the_log_stays_short)
{
    char dir[] = "/tmp/tars-wrongkey-XXXXXX";
    ck_assert_ptr_nonnull(mkdtemp(dir));
    char server_key[256], op_key[256], plan[256], cmd[512];
    snprintf(server_key, sizeof server_key, "%s/server.key", dir);
    snprintf(op_key, sizeof op_key, "%s/operator.key", dir);
    snprintf(plan, sizeof plan, "%s/plan.yaml", dir);
    keygen(server_key, "1");
    keygen(op_key, "7");
    FILE *f = fopen(plan, "w");
    ck_assert_ptr_nonnull(f);
    fprintf(f, "robot: puma560\nplan_id: 42\nwaypoints:\n"
               "  - {q: [0, 0.785398, -3.141593, 0, 0.785398, 0], t: 0.0}\n"
               "  - {q: [0.2, 0.785398, -3.141593, 0, 0.785398, 0], t: 2.0}\n");
    fclose(f);

    test_proc_t emu, srv, op;
    char *emu_argv[] = {TARS_PUMA_EMU, NULL};
    ck_assert_int_eq(test_proc_start(&emu, emu_argv, NULL, TEST_PROC_STDOUT), 0);
    char line[256], pty[300];
    ck_assert_int_eq(test_proc_wait_line(&emu, "pty ", 10000, line, sizeof line), 0);
    snprintf(pty, sizeof pty, "serial:%s", line + 4);
    const char *url = "udpm://239.255.76.67:7763?ttl=0";
    char *srv_argv[] = {TARS_BIN_DIR "/tars-server", "--robot", pty, "--key", server_key,
                        "--lcm", (char *)url, NULL};
    ck_assert_int_eq(test_proc_start(&srv, srv_argv, NULL,
                                     TEST_PROC_STDOUT | TEST_PROC_MERGE_STDERR), 0);
    ck_assert_int_eq(test_proc_wait_line(&srv, "tars-server: running", 15000, line,
                                         sizeof line), 0);

    char *op_argv[] = {TARS_BIN_DIR "/tars-plan", "send", "--key", op_key, "--lcm", (char *)url,
                       "--timeout", "4", plan, NULL};
    ck_assert_int_eq(test_proc_start(&op, op_argv, NULL,
                                     TEST_PROC_STDOUT | TEST_PROC_MERGE_STDERR), 0);
    static char op_out[8192];
    op_out[0] = '\0';
    drain(&op, op_out, sizeof op_out, 15000);
    int op_rc = test_proc_wait(&op, 5000);
    /* The server's log over the whole attempt, plus 1.5 s for the closing count. */
    static char log[65536];
    log[0] = '\0';
    drain(&srv, log, sizeof log, 1500);
    test_proc_stop(&srv, 3000);
    test_proc_stop(&emu, 3000);
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    if (system(cmd)) { /* leftover temp dir */ }

    printf("tars-plan (exit %d):\n%s\nserver log:\n%s\n", op_rc, op_out, log);
    ck_assert_int_eq(op_rc, 3);
    ck_assert_msg(strstr(op_out, "tars-plan: plan 42: no status from tars-server for 4.0 s. "
                                 "Likely cause: the server does not know key id 7 of "),
                  "%s", op_out);
    /* Without the limiter and with heartbeats going on: ~80 lines in 4 s.
     * Now: one line, a count when the heartbeats stop, nothing after. */
    int lines = count(log, "UNKNOWN_KEY");
    ck_assert_msg(lines >= 1 && lines <= 3, "%d UNKNOWN_KEY lines:\n%s", lines, log);
    ck_assert_msg(strstr(log, "more UNKNOWN_KEY from 'tars-plan@") ||
                      strstr(log, "more like it from 'tars-plan@"), "no count:\n%s", log);
}
END_TEST

int main(void)
{
    Suite *s = suite_create("auth_log");
    TCase *unit = tcase_create("limiter");
    tcase_add_test(unit, one_line_a_second_per_sender_and_reason);
    suite_add_tcase(s, unit);
    TCase *e2e = tcase_create("wrong_key");
    tcase_set_timeout(e2e, 90);
    tcase_add_test(e2e, wrong_key_names_the_cause_and_the_log_stays_short);
    suite_add_tcase(s, e2e);
    return tars_check_run(s);
}
