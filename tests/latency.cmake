# tars-latency: clock offset vs a skewed fake clock, stage arithmetic, and
# stage accounting on the lab with injected delays (emulator, tars-netem).
tars_check_test(test_latency SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_latency.cpp
                LIBS tars_latency tars_server_app tars_test_proc PkgConfig::LCM
                     opencv_core opencv_imgcodecs)
target_compile_definitions(test_latency PRIVATE
  TARS_BIN_DIR="${CMAKE_BINARY_DIR}/bin" TARS_LCM_BIN="${TARS_LCM_ROOT}/bin"
  TARS_LAB_CALIB="${CMAKE_SOURCE_DIR}/firmware_shims/lab")
add_dependencies(test_latency tars-lab tars-client tars-netem tars-latency)
