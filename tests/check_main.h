/* The tail of every suite's main(): run in Check's default (fork) mode and
 * turn the result into the exit status tests/run_all.sh reads. */
#ifndef TARS_TEST_CHECK_MAIN_H
#define TARS_TEST_CHECK_MAIN_H

#include <check.h>
#include <stdlib.h>

static inline int tars_check_run(Suite *s)
{
    SRunner *sr = srunner_create(s);
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}

#endif
