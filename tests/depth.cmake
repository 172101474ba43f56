# Stereo depth (docs/stereo.md): geometry on synthetic pairs, the filmed lab
# against its ground truth (libtars_lab_scene in process), the pointer,
# occlusion, the voxel map in the plan check, refusals.
tars_check_test(test_depth
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_depth.cpp
  LIBS tars_depth tars_operator tars_truth_ring tars_lab_scene tars_render tars_kin
       opencv_calib3d opencv_imgcodecs opencv_imgproc)
target_include_directories(test_depth PRIVATE ${CMAKE_SOURCE_DIR}/firmware_shims/lab_scene)
target_compile_definitions(test_depth PRIVATE TARS_LAB_DIR="${CMAKE_SOURCE_DIR}/firmware_shims/lab")
