# Host-setup diagnostics (proto/host): multicast route in real network
# namespaces, device-group hints; and the tools that print them.
tars_check_test(test_host SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_host.c
                LIBS tars_host tars_test_proc PkgConfig::LCM)
target_compile_definitions(test_host PRIVATE TARS_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(test_host tars-server tars-status)
