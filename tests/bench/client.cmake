tars_bench(bench_client SOURCES ${CMAKE_CURRENT_LIST_DIR}/bench_client.cpp
           LIBS tars_transport_harness tars_test_proc)
target_compile_definitions(bench_client PRIVATE
  TARS_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
  TARS_LAB_CALIB="${CMAKE_SOURCE_DIR}/firmware_shims/lab")
add_dependencies(bench_client tars-lab tars-client)
