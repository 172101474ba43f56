# The server's refusal log (server/app/auth_log.c) and the wrong-key case
# end to end: tars-puma-emu, tars-server --key, tars-plan send with another key.
tars_check_test(test_auth_log SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_auth_log.c
                LIBS tars_server_app tars_test_proc)
target_compile_definitions(test_auth_log PRIVATE TARS_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
                           TARS_PUMA_EMU="${CMAKE_BINARY_DIR}/bin/tars-puma-emu")
add_dependencies(test_auth_log tars-server tars-plan tars-keygen tars-puma-emu)
