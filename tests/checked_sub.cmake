# The C programs' raw, counted subscriptions (client/plan/checked_sub.hpp):
# lying messages counted, and what their failed decode allocated freed
# (LeakSanitizer holds it under make test-asan-safety).
tars_check_test(test_checked_sub SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_checked_sub.cpp
                LIBS tars_plan_net)
