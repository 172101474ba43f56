# End-to-end: tars-lab -> LCM multicast -> tars-client, and bad-input errors.
tars_check_test(test_integration SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_integration.cpp
                LIBS tars_test_proc PkgConfig::EIGEN PkgConfig::YAMLCPP
                     opencv_core opencv_imgproc opencv_imgcodecs opencv_calib3d)
target_compile_definitions(test_integration PRIVATE
  TARS_BIN_DIR="${CMAKE_BINARY_DIR}/bin"
  TARS_LAB_CALIB="${CMAKE_SOURCE_DIR}/firmware_shims/lab")
add_dependencies(test_integration tars-lab tars-client)
