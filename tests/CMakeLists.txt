# Each module registers its Check suites in tests/<module>.cmake with
# tars_check_test(), and its benchmarks in tests/bench/<module>.cmake with
# tars_bench(); tests/run_all.sh and tests/bench/run_bench.sh run them all.
set(TARS_BENCH_DIR ${CMAKE_BINARY_DIR}/bench)
file(WRITE ${TARS_BENCH_DIR}/benches.txt "")
# tars_bench(NAME SOURCES... LIBS ...): an executable printing one flat JSON
# object of metrics on stdout.
function(tars_bench name)
  cmake_parse_arguments(B "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${B_SOURCES})
  target_link_libraries(${name} PRIVATE ${B_LIBS} tars_base Threads::Threads)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${TARS_BENCH_DIR})
  file(APPEND ${TARS_BENCH_DIR}/benches.txt "${name}\n")
endfunction()

# Child-process helpers shared by the suites that start built binaries.
add_library(tars_test_proc STATIC ${CMAKE_CURRENT_SOURCE_DIR}/proc_util.c)
target_include_directories(tars_test_proc PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# The PUMA emulator's --control socket, for the suites that inject faults.
add_library(tars_test_puma_ctl STATIC ${CMAKE_CURRENT_SOURCE_DIR}/puma_ctl.c)
target_include_directories(tars_test_puma_ctl PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tars_test_puma_ctl PUBLIC PkgConfig::CHECK)

file(GLOB TARS_TEST_PARTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(part ${TARS_TEST_PARTS})
  include(${part})
endforeach()
file(GLOB TARS_BENCH_PARTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cmake)
foreach(part ${TARS_BENCH_PARTS})
  include(${part})
endforeach()
