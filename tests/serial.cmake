# The one tty layer (server/serial/) on real pseudo-terminals.
tars_check_test(test_serial SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_serial.c LIBS tars_serial)

# The robot tty going away and coming back: the link in-process, then
# tars-server with TARS_STATUS (emulator "unplug", "cut", a restarted pty).
tars_check_test(test_robot_reopen SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_robot_reopen.c
                LIBS tars_auth tars_robot tars_proto tars_test_proc tars_test_puma_ctl m)
target_compile_definitions(test_robot_reopen PRIVATE
  TARS_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
  TARS_PUMA_EMU="$<TARGET_FILE:tars-puma-emu>")
add_dependencies(test_robot_reopen tars-server tars-plan tars-puma-emu)
