# The suites' harness itself: a failing forked test's printout is kept.
tars_check_test(test_check_main SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_check_main.c
                LIBS tars_test_proc)
