/* The tail of every suite's main(): run in Check's default (fork) mode and
 * turn the result into the exit status tests/run_all.sh reads.
 *
 * stdout is line-buffered first: a forked test that fails leaves by
 * _exit(), so whatever it had printf()ed into a full pipe buffer (run_all.sh
 * reads the suites through a pipe) was lost, exactly when it was wanted. */
#ifndef TARS_TEST_CHECK_MAIN_H
#define TARS_TEST_CHECK_MAIN_H

#include <check.h>
#include <stdio.h>
#include <stdlib.h>

static inline int tars_check_run(Suite *s)
{
    setvbuf(stdout, NULL, _IOLBF, 0);
    SRunner *sr = srunner_create(s);
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}

#endif
