# The operator's window under Xvfb: a real X server, real key presses
# (xdotool), screenshots (ImageMagick import), against tars-lab over LCM.
tars_check_test(test_window SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_window.cpp
                ${CMAKE_CURRENT_SOURCE_DIR}/window_test_support.cpp
                LIBS tars_test_proc PkgConfig::YAMLCPP opencv_core opencv_imgproc opencv_imgcodecs)
target_compile_definitions(test_window PRIVATE
  TARS_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
  TARS_LAB_CALIB="${CMAKE_SOURCE_DIR}/firmware_shims/lab"
  TARS_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
add_dependencies(test_window tars-lab tars-client tars-keygen tars-plan)

# The window's kept picture against a whole redraw, pixel for pixel (SDL's
# software renderer on a surface: no X server).
tars_check_test(test_frame_cache SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_frame_cache.cpp
                LIBS tars_ui)
target_include_directories(test_frame_cache PRIVATE ${CMAKE_SOURCE_DIR}/client/ui)

# Where the window's parts go at any size (pure: no SDL, no ImGui).
tars_check_test(test_window_layout SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_window_layout.cpp
                LIBS tars_ui)
target_include_directories(test_window_layout PRIVATE ${CMAKE_SOURCE_DIR}/client/ui)
