# Transport over real multicast: the 30 s zero-loss test (make test) and
# its 10-minute soak (make soak sets TARS_TRANSPORT_SECONDS=600).
add_library(tars_transport_harness STATIC ${CMAKE_CURRENT_SOURCE_DIR}/transport_harness.cpp)
target_include_directories(tars_transport_harness PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tars_transport_harness PUBLIC tars_proto_cpp tars_base tars_test_proc)

tars_check_test(test_transport SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_transport.cpp
                LIBS tars_transport_harness)
target_compile_definitions(test_transport PRIVATE TARS_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(test_transport tars-lab)
