tars_check_test(test_render
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_render.cpp
          ${CMAKE_CURRENT_LIST_DIR}/test_render_accuracy.cpp
          ${CMAKE_CURRENT_LIST_DIR}/test_render_backends.cpp
  LIBS tars_render tars_kin opencv_calib3d opencv_imgcodecs)
target_compile_definitions(test_render PRIVATE
  TARS_TEST_DATA="${CMAKE_CURRENT_LIST_DIR}/data"
  TARS_RENDER_BIN="$<TARGET_FILE:tars-render>")
# The CLI tests run the built binary.
add_dependencies(test_render tars-render)
