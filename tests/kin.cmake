# client/kin: kinematics library suite and the tars-kin CLI suite.
tars_check_test(test_kin SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_kin.cpp LIBS tars_kin)
target_compile_definitions(test_kin PRIVATE
  TARS_KIN_ROBOT_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data/robots")

tars_check_test(test_kin_cli SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_kin_cli.cpp LIBS tars_kin)
add_dependencies(test_kin_cli tars-kin)
target_compile_definitions(test_kin_cli PRIVATE
  TARS_KIN_BIN="$<TARGET_FILE:tars-kin>"
  TARS_KIN_ROBOT_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data/robots")
