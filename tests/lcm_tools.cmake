# lcm-logger / lcm-logplayer on TARS channels, rendered by tars-client.
tars_check_test(test_lcm_tools SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_lcm_tools.c
                LIBS tars_test_proc)
target_compile_definitions(test_lcm_tools PRIVATE TARS_BIN_DIR="${CMAKE_BINARY_DIR}/bin" TARS_LCM_BIN="${TARS_LCM_ROOT}/bin"
                           TARS_LAB_CALIB="${CMAKE_SOURCE_DIR}/firmware_shims/lab")
add_dependencies(test_lcm_tools tars-lab tars-server tars-puma-emu tars-client)
