# lcm-logger / lcm-logplayer on the TARS channels, tars-client --log.
tars_check_test(test_log_replay SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_log_replay.cpp
                LIBS tars_test_proc)
target_compile_definitions(test_log_replay PRIVATE
  TARS_BIN_DIR="${CMAKE_BINARY_DIR}/bin" TARS_LCM_BIN="${TARS_LCM_ROOT}/bin"
  TARS_LAB_CALIB="${CMAKE_SOURCE_DIR}/firmware_shims/lab")
add_dependencies(test_log_replay tars-lab tars-client)
