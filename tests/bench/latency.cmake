# bench_latency: clock_offset_error_us, netem_delay_error_ms,
# glass_to_glass_code_p99_ms and every tars-latency stage on the lab.
tars_bench(bench_latency SOURCES ${CMAKE_CURRENT_LIST_DIR}/bench_latency.cpp
           LIBS tars_latency tars_server_app tars_test_proc PkgConfig::LCM opencv_core)
target_compile_definitions(bench_latency PRIVATE
  TARS_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
  TARS_LAB_CALIB="${CMAKE_SOURCE_DIR}/firmware_shims/lab")
add_dependencies(bench_latency tars-lab tars-client tars-netem tars-latency)
