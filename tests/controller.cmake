# The controller library of the Cortex-M reference firmware, alone and on a
# host pty against tars-server (tars-ctrl-host), and the firmware itself
# in qemu-system-arm (built by `make firmware`, which `make test` runs first).
tars_check_test(test_controller SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_controller.c
                LIBS tars_ctrl tars_proto tars_test_proc m)
target_compile_definitions(test_controller PRIVATE TARS_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
                           TARS_FIRMWARE_DIR="${CMAKE_BINARY_DIR}/firmware")
add_dependencies(test_controller tars-ctrl-host tars-server tars-plan tars-keygen)
