tars_check_test(test_proto SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_proto.c LIBS tars_proto)
target_compile_definitions(test_proto PRIVATE TARS_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
