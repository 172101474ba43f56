# proto/plan (validation, interpolation, hash, C FK cross-checked against
# the client's tars-kin) and the tars-plan validate CLI.
tars_check_test(test_plan SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_plan.c LIBS tars_plan m)
target_compile_definitions(test_plan PRIVATE
  TARS_KIN_BIN="$<TARGET_FILE:tars-kin>"
  TARS_PLAN_BIN="$<TARGET_FILE:tars-plan>"
  TARS_PLAN_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data/plans")
add_dependencies(test_plan tars-kin tars-plan)

# One PUMA 560 table (proto/base/puma560.h): the server's model, the client's
# kinematics, the controller emulator's servos and the master arm's ranges agree.
tars_check_test(test_robot_tables
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_robot_tables.cpp
          ${CMAKE_SOURCE_DIR}/firmware_shims/puma_emu/servo.c
  LIBS tars_plan tars_kin tars_master m)
target_include_directories(test_robot_tables PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
  ${CMAKE_SOURCE_DIR}/firmware_shims/puma_emu ${CMAKE_SOURCE_DIR}/client)
