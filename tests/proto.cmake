tars_check_test(test_proto SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_proto.c LIBS tars_proto)

# Golden vectors of every LCM type (tests/data/proto/*.hex, docs/protocol.md);
# the signed ones also through the verifier's hand parser (proto/auth).
tars_check_test(test_proto_golden SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_proto_golden.c
                LIBS tars_proto tars_auth PkgConfig::SODIUM)
target_compile_definitions(test_proto_golden PRIVATE
  TARS_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data" TARS_PROTO_DIR="${PROJECT_SOURCE_DIR}/proto")
