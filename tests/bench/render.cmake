tars_bench(bench_render
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/bench_render.cpp
  LIBS tars_render tars_kin)
target_compile_definitions(bench_render PRIVATE TARS_TEST_DATA="${CMAKE_SOURCE_DIR}/tests/data")
