# Check suite of server/capture. The device tests run against the V4L2
# emulator, which the test binary preloads itself (it re-executes with
# LD_PRELOAD set to the library built here) and whose frame code
# (pattern_code.h) proves each copied image is the frame its metadata names.
tars_check_test(test_capture SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_capture.c LIBS tars_capture)
if(TARGET tars_v4l2emu AND TARGET tars_v4l2emu_pattern)
  target_compile_definitions(test_capture PRIVATE TARS_V4L2EMU_SO="$<TARGET_FILE:tars_v4l2emu>")
  target_link_libraries(test_capture PRIVATE tars_v4l2emu_pattern)
  add_dependencies(test_capture tars_v4l2emu)
else()
  message(WARNING "tests/capture.cmake: no tars_v4l2emu target; test_capture runs without device tests")
endif()
