# TARS_STATUS end to end: camera faults injected by the emulator, seen by a client.
tars_check_test(test_status SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_status.cpp
                LIBS tars_test_proc tars_proto_cpp)
target_compile_definitions(test_status PRIVATE TARS_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
add_dependencies(test_status tars-lab tars-server)
if(TARGET tars-master-emu)
  add_dependencies(test_status tars-master-emu)
endif()
