tars_bench(bench_depth
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/bench_depth.cpp
  LIBS tars_depth tars_truth_ring tars_lab_scene tars_kin opencv_imgproc)
target_include_directories(bench_depth PRIVATE ${CMAKE_SOURCE_DIR}/firmware_shims/lab_scene)
target_compile_definitions(bench_depth PRIVATE TARS_LAB_DIR="${CMAKE_SOURCE_DIR}/firmware_shims/lab")
