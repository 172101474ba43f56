# tars-calib (client/calib, docs/calibration.md).
# The calibration suites' shared helpers (lab cameras, rendered boards),
# compiled once: one copy per suite was 4 x ~1 min of CI's build.
add_library(tars_calib_test_support STATIC ${CMAKE_CURRENT_LIST_DIR}/calib_test_support.cpp)
target_include_directories(tars_calib_test_support PUBLIC ${CMAKE_CURRENT_LIST_DIR})
target_link_libraries(tars_calib_test_support PUBLIC tars_calib tars_test_proc opencv_imgcodecs)
tars_check_test(test_calib
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_calib.cpp
  LIBS tars_calib_test_support)
target_compile_definitions(test_calib PRIVATE
  TARS_CALIB_BIN="$<TARGET_FILE:tars-calib>"
  TARS_OPENCV_SAMPLES="/usr/share/doc/opencv-doc/examples/data")
add_dependencies(test_calib tars-calib)

tars_check_test(test_calib_register
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_calib_register.cpp
  LIBS tars_calib_test_support tars_calib_live tars_client_app)
target_compile_definitions(test_calib_register PRIVATE
  TARS_CALIB_BIN="$<TARGET_FILE:tars-calib>"
  TARS_LAB_CALIB="${CMAKE_SOURCE_DIR}/firmware_shims/lab"
  TARS_TEST_DATA="${CMAKE_CURRENT_LIST_DIR}/data")
add_dependencies(test_calib_register tars-calib)

# End to end in the emulated lab (tars-lab --video scene, real LCM).
tars_check_test(test_calib_lab
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_calib_lab.cpp
  LIBS tars_calib_test_support)
target_compile_definitions(test_calib_lab PRIVATE
  TARS_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
  TARS_LAB_CALIB="${CMAKE_SOURCE_DIR}/firmware_shims/lab")
add_dependencies(test_calib_lab tars-calib tars-lab tars-client tars-keygen)

# tars-calib stereo --lcm: pairs published over real LCM multicast.
tars_check_test(test_calib_live
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_calib_live.cpp
  LIBS tars_calib_test_support tars_client_app PkgConfig::LCM)
target_compile_definitions(test_calib_live PRIVATE TARS_CALIB_BIN="$<TARGET_FILE:tars-calib>")
add_dependencies(test_calib_live tars-calib)
