# No datagram crashes a TARS process: LCM's fragment-offset overflow and
# malformed LC02/LC03 packets sent over real multicast to tars-server (in
# tars-lab), tars-client --headless, tars-plan send and tars-plan here.
add_library(tars_lcm_attack STATIC ${CMAKE_CURRENT_LIST_DIR}/lcm_attack.c)
target_include_directories(tars_lcm_attack PUBLIC ${CMAKE_CURRENT_LIST_DIR})
tars_check_test(test_lcm_attack SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_lcm_attack.c
                LIBS tars_lcm_attack tars_auth tars_proto tars_test_proc m)
target_compile_definitions(test_lcm_attack PRIVATE
  TARS_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
  TARS_LAB_CALIB="${CMAKE_SOURCE_DIR}/firmware_shims/lab")
add_dependencies(test_lcm_attack tars-lab tars-server tars-puma-emu tars-client tars-plan tars-status
                 tars-latency)
