# Stereo layouts, the HUD and the client's draw roles (actual / phantom /
# limit highlight / scene) on top of the renderer.
tars_check_test(test_layout
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_layout.cpp
  LIBS tars_client_app tars_render tars_kin opencv_calib3d opencv_imgcodecs)
target_compile_definitions(test_layout PRIVATE TARS_TEST_DATA="${CMAKE_CURRENT_LIST_DIR}/data")
