# tars-server's systemd notifications (server/app/sd_notify.c) with the real binary.
tars_check_test(test_service SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_service.c
                LIBS tars_test_proc)
target_compile_definitions(test_service PRIVATE TARS_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
                           TARS_PUMA_EMU="${CMAKE_BINARY_DIR}/bin/tars-puma-emu")
add_dependencies(test_service tars-server tars-puma-emu)
