# server/plan (validation, interpolation, hash, C FK cross-checked against
# the client's tars-kin) and the tars-plan validate CLI.
tars_check_test(test_plan SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_plan.c LIBS tars_plan m)
target_compile_definitions(test_plan PRIVATE
  TARS_KIN_BIN="$<TARGET_FILE:tars-kin>"
  TARS_PLAN_BIN="$<TARGET_FILE:tars-plan>"
  TARS_PLAN_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data/plans")
add_dependencies(test_plan tars-kin tars-plan)
