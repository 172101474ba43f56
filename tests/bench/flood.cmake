# bench_flood: garbage on the command channels at rising rates while a plan
# runs (flood_max_rate_plan_survives) and a signed STOP under the flood.
tars_bench(bench_flood SOURCES ${CMAKE_CURRENT_LIST_DIR}/bench_flood.c
           LIBS tars_lcm_attack tars_auth tars_plan tars_proto tars_test_proc)
target_compile_definitions(bench_flood PRIVATE TARS_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(bench_flood tars-server tars-puma-emu tars-plan)
