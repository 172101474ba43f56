# Check suites of the serial wire protocol (proto/wire), the PUMA controller
# emulator (firmware_shims/puma_emu) and the server's robot link (server/robot).
tars_check_test(test_wire SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_wire.c LIBS tars_wire)
# The test vectors live in the protocol document; the test reads them there.
target_compile_definitions(test_wire PRIVATE
  TARS_SERIAL_DOC="${PROJECT_SOURCE_DIR}/docs/serial_protocol.md")

tars_check_test(test_robot_link
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_robot_link.c
  LIBS tars_robot tars_test_proc m)
target_compile_definitions(test_robot_link PRIVATE
  TARS_PUMA_EMU="$<TARGET_FILE:tars-puma-emu>")
add_dependencies(test_robot_link tars-puma-emu)
