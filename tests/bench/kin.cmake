# client/kin benchmarks: fk_ns, ik_all_ns and their baselines.
tars_bench(bench_kin SOURCES ${CMAKE_CURRENT_LIST_DIR}/bench_kin.cpp LIBS tars_kin)
