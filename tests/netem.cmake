# tars-netem over real multicast: each impairment against its setting.
tars_check_test(test_netem SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_netem.cpp
                LIBS tars_test_proc PkgConfig::LCM)
target_compile_definitions(test_netem PRIVATE TARS_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(test_netem tars-netem)
