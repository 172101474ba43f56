# The emulated lab, filmed (docs/lab_scene.md): truth ring, scene spec keys,
# and source=scene frames read through V4L2 with the emulator preloaded (the
# binary re-executes itself with LD_PRELOAD, as test_v4l2emu does).
tars_check_test(test_lab_scene
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_lab_scene.cpp
  LIBS tars_truth_ring tars_v4l2emu_config tars_render tars_kin opencv_calib3d opencv_imgcodecs ${CMAKE_DL_LIBS})
target_include_directories(test_lab_scene PRIVATE ${CMAKE_SOURCE_DIR}/firmware_shims/lab_scene)
target_compile_definitions(test_lab_scene PRIVATE
  TARS_V4L2EMU_SO="$<TARGET_FILE:tars_v4l2emu>"
  TARS_LAB_DIR="${CMAKE_SOURCE_DIR}/firmware_shims/lab"
  TARS_TEST_DATA="${CMAKE_CURRENT_LIST_DIR}/data")
add_dependencies(test_lab_scene tars_v4l2emu tars_lab_scene)
