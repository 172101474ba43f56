# The controller library of the Cortex-M reference firmware, alone and on a
# host pty against tars-server (tars-ctrl-host).
tars_check_test(test_controller SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_controller.c
                LIBS tars_ctrl tars_proto tars_test_proc m)
target_compile_definitions(test_controller PRIVATE TARS_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(test_controller tars-ctrl-host tars-server tars-plan tars-keygen)
