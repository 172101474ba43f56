# server/exec: the executor as a pure state machine (test_exec, no threads or
# devices), and end to end with real processes (test_exec_e2e: tars-puma-emu
# on a pty + tars-server + tars-plan over real multicast).
tars_check_test(test_exec SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_exec.c LIBS tars_exec m)

tars_check_test(test_exec_e2e SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_exec_e2e.c
                LIBS tars_auth tars_robot tars_proto tars_test_proc tars_test_puma_ctl m)
target_compile_definitions(test_exec_e2e PRIVATE
  TARS_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
  TARS_PUMA_EMU="$<TARGET_FILE:tars-puma-emu>")
add_dependencies(test_exec_e2e tars-server tars-plan tars-puma-emu)

# server/exec/stream.c: direct teleoperation's streaming executor, pure.
tars_check_test(test_stream SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_stream.c LIBS tars_exec m)

# Direct teleoperation end to end: tars-puma-emu + tars-server + tars-teleop
# over real multicast, the test playing the master arm.
tars_check_test(test_teleop_e2e SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_teleop_e2e.c
                LIBS tars_auth tars_plan tars_proto tars_test_proc m)
target_compile_definitions(test_teleop_e2e PRIVATE
  TARS_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
  TARS_PUMA_EMU="$<TARGET_FILE:tars-puma-emu>")
add_dependencies(test_teleop_e2e tars-server tars-plan tars-teleop tars-puma-emu)
