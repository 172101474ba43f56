# bench_window: the operator's window under Xvfb on tars-lab at 640x480, 30 fps.
tars_bench(bench_window SOURCES ${CMAKE_CURRENT_LIST_DIR}/bench_window.cpp
           ${CMAKE_SOURCE_DIR}/tests/window_test_support.cpp
           LIBS tars_test_proc opencv_core opencv_imgcodecs)
target_include_directories(bench_window PRIVATE ${CMAKE_SOURCE_DIR}/tests)
target_compile_definitions(bench_window PRIVATE TARS_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
  TARS_LAB_CALIB="${CMAKE_SOURCE_DIR}/firmware_shims/lab")
add_dependencies(bench_window tars-lab tars-client)
