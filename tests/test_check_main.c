/* The suites' own harness (check_main.h): what a failing forked test printed
 * before its assertion reaches the log. Check ends a failed child with
 * _exit(), so with stdout on run_all.sh's pipe (fully buffered) those lines
 * used to vanish. Run with --failing, this program is a suite whose one test
 * prints and fails; the real test runs it through a pipe and reads both. */
#include <stdio.h>
#include <string.h>

#include "proc_util.h"

#include <check.h>
#include "check_main.h"

static const char *self_path;

START_TEST(prints_then_fails)
{
    printf("diagnostic: the value the failure needs\n");
    ck_assert_int_eq(1, 2);
}
END_TEST

START_TEST(a_failing_tests_printout_reaches_the_pipe)
{
    char *argv[] = {(char *)self_path, "--failing", NULL};
    test_proc_t p;
    ck_assert_int_eq(test_proc_start(&p, argv, NULL, TEST_PROC_STDOUT), 0);
    char line[512];
    int rc = test_proc_wait_line(&p, "diagnostic: the value", 10000, line, sizeof line);
    int st = test_proc_wait(&p, 10000);
    ck_assert_msg(rc == 0, "the failing test's printf did not reach the pipe (%d)", rc);
    ck_assert_int_eq(st, 1); /* and the suite still failed */
}
END_TEST

int main(int argc, char **argv)
{
    self_path = argv[0];
    Suite *s = suite_create("check_main");
    TCase *tc = tcase_create("harness");
    if (argc > 1 && !strcmp(argv[1], "--failing"))
        tcase_add_test(tc, prints_then_fails);
    else
        tcase_add_test(tc, a_failing_tests_printout_reaches_the_pipe);
    suite_add_tcase(s, tc);
    return tars_check_run(s);
}
