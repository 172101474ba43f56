# client/kin: kinematics library suite and the tars-kin CLI suite.
tars_check_test(test_kin SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_kin.cpp LIBS tars_kin)
target_compile_definitions(test_kin PRIVATE
  TARS_KIN_ROBOT_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data/robots")

tars_check_test(test_kin_cli SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_kin_cli.cpp LIBS tars_kin)
add_dependencies(test_kin_cli tars-kin)
target_compile_definitions(test_kin_cli PRIVATE
  TARS_KIN_BIN="$<TARGET_FILE:tars-kin>"
  TARS_KIN_ROBOT_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data/robots")

# URDF models: the suite also reads the fixtures with urdfdom directly, as the
# independent evaluation of the chain the loader's FK is checked against.
pkg_check_modules(URDFDOM REQUIRED IMPORTED_TARGET urdfdom)
tars_check_test(test_kin_urdf SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_kin_urdf.cpp LIBS tars_kin)
target_link_libraries(test_kin_urdf PRIVATE PkgConfig::URDFDOM)
target_compile_definitions(test_kin_urdf PRIVATE
  TARS_KIN_ROBOT_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data/robots")
