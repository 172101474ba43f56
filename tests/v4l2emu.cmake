# The V4L2 emulator's conformance suite. The binary preloads the emulator
# itself (re-exec with LD_PRELOAD, see main() in test_v4l2emu.c), so it runs
# the same from tests/run_all.sh, ctest or by hand.
tars_check_test(test_v4l2emu
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_v4l2emu.c ${CMAKE_CURRENT_LIST_DIR}/test_v4l2emu_faults.c
  LIBS tars_v4l2emu_config tars_v4l2emu_pattern PkgConfig::TURBOJPEG ${CMAKE_DL_LIBS} m)
target_compile_definitions(test_v4l2emu PRIVATE
  TARS_V4L2EMU_SO="$<TARGET_FILE:tars_v4l2emu>"
  TARS_TEST_IMAGES="${CMAKE_CURRENT_LIST_DIR}/data/images")
add_dependencies(test_v4l2emu tars_v4l2emu)
