# tars-status against tars-lab over real multicast.
tars_check_test(test_status_tool SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_status_tool.c
                LIBS tars_test_proc)
target_compile_definitions(test_status_tool PRIVATE TARS_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(test_status_tool tars-status tars-lab tars-server tars-puma-emu)
