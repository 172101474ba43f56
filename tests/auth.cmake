# server/auth: signing, raw-bytes verification, replay, key files, tars-keygen.
tars_check_test(test_auth SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_auth.c
                LIBS tars_auth tars_test_proc PkgConfig::SODIUM)
target_compile_definitions(test_auth PRIVATE TARS_KEYGEN_BIN="$<TARGET_FILE:tars-keygen>")
add_dependencies(test_auth tars-keygen)
