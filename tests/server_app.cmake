tars_check_test(test_server_app SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_server_app.c
                LIBS tars_server_app PkgConfig::TURBOJPEG m)
