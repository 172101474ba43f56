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

# The link under injected faults: line noise, dropped bytes, latency, a cut
# cable, a stuck joint, e-stop, kill -9 of the host (emulator --control/--log).
tars_check_test(test_robot_faults
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_robot_faults.c
  LIBS tars_robot tars_test_proc tars_test_puma_ctl m)
target_compile_definitions(test_robot_faults PRIVATE
  TARS_PUMA_EMU="$<TARGET_FILE:tars-puma-emu>")
add_dependencies(test_robot_faults tars-puma-emu)

# libFuzzer target of the frame decoder: clang only, off by default.
#   CC=clang CXX=clang++ cmake -S . -B /tmp/build-fuzz -G Ninja -DTARS_FUZZ=ON
#   ninja -C /tmp/build-fuzz fuzz_wire
#   /tmp/build-fuzz/tests/fuzz_wire -max_total_time=60 tests/fuzz/corpus/fuzz_wire
# The wire sources are compiled into the target itself so they carry the
# fuzzer's coverage instrumentation (tars_wire does not).
option(TARS_FUZZ "Build the libFuzzer target fuzz_wire (clang only)" OFF)
if(TARS_FUZZ)
  if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "TARS_FUZZ=ON needs clang (CC=clang); the C compiler is "
                        "${CMAKE_C_COMPILER_ID}")
  endif()
  add_executable(fuzz_wire ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/fuzz_wire.c
    ${PROJECT_SOURCE_DIR}/proto/wire/wire_codec.c ${PROJECT_SOURCE_DIR}/proto/wire/wire_decoder.c)
  target_include_directories(fuzz_wire PRIVATE ${PROJECT_SOURCE_DIR}/proto/wire)
  target_compile_options(fuzz_wire PRIVATE -fsanitize=fuzzer,address,undefined
    -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  target_link_options(fuzz_wire PRIVATE -fsanitize=fuzzer,address,undefined)
  set_target_properties(fuzz_wire PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${TARS_TEST_DIR})
endif()
