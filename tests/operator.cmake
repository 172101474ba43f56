# client/operator: the input state machine, plan authoring and scripts, no window.
tars_check_test(test_operator SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_operator.cpp
                ${CMAKE_CURRENT_LIST_DIR}/test_operator_plan.cpp
                LIBS tars_operator tars_kin)
target_compile_definitions(test_operator PRIVATE TARS_TEST_DATA="${CMAKE_CURRENT_LIST_DIR}/data")
