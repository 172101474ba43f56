tars_bench(bench_transport SOURCES ${CMAKE_CURRENT_LIST_DIR}/bench_transport.cpp
           LIBS tars_transport_harness)
target_compile_definitions(bench_transport PRIVATE TARS_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(bench_transport tars-lab)
