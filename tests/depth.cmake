# Stereo depth (docs/stereo.md): geometry on synthetic pairs, the filmed lab
# against its ground truth (libtars_lab_scene in process), the pointer,
# occlusion, the voxel map in the plan check, refusals.
tars_check_test(test_depth
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_depth.cpp
  LIBS tars_depth tars_operator tars_truth_ring tars_lab_scene tars_render tars_kin
       opencv_calib3d opencv_imgcodecs opencv_imgproc)
target_include_directories(test_depth PRIVATE ${CMAKE_SOURCE_DIR}/firmware_shims/lab_scene)
target_compile_definitions(test_depth PRIVATE TARS_LAB_DIR="${CMAKE_SOURCE_DIR}/firmware_shims/lab")

# tars-point and tars-client --point / --occlusion against tars-lab over LCM.
tars_check_test(test_point_cli SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_point_cli.cpp
                ${CMAKE_CURRENT_LIST_DIR}/window_test_support.cpp
                LIBS tars_test_proc tars_lab_scene tars_depth tars_render tars_kin PkgConfig::YAMLCPP
                     opencv_core opencv_imgproc opencv_imgcodecs opencv_calib3d)
target_include_directories(test_point_cli PRIVATE ${CMAKE_SOURCE_DIR}/firmware_shims/lab_scene)
target_compile_definitions(test_point_cli PRIVATE
  TARS_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
  TARS_LAB_CALIB="${CMAKE_SOURCE_DIR}/firmware_shims/lab"
  TARS_TEST_DATA="${CMAKE_CURRENT_LIST_DIR}/data")
add_dependencies(test_point_cli tars-lab tars-client tars-point tars-keygen)
