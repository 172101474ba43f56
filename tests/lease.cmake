# The control lease in TARS_STATUS, two senders over real multicast: the
# statuses, tars-status and the operator session (the HUD's feed).
tars_check_test(test_lease SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_lease.cpp
                LIBS tars_test_proc tars_proto_cpp)
target_compile_definitions(test_lease PRIVATE
  TARS_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
  TARS_LAB_CALIB="${CMAKE_SOURCE_DIR}/firmware_shims/lab")
add_dependencies(test_lease tars-lab tars-server tars-puma-emu tars-plan tars-status tars-client
                 tars-keygen)
