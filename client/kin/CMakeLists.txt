# Kinematics: robot models, FK / IK / Jacobian, jog commands, and tars-kin.
# URDF through Debian's liburdfdom-dev (pkg-config urdfdom), searched here
# because only this module needs it.
pkg_check_modules(URDFDOM REQUIRED IMPORTED_TARGET urdfdom)

add_library(tars_kin STATIC
  robot_model.cpp
  robot_file.cpp
  urdf_file.cpp
  chain_to_dh.cpp
  forward.cpp
  arm_geometry.cpp
  collision.cpp
  ik_analytic.cpp
  ik_numeric.cpp
  jacobian.cpp
  jog.cpp
)
target_include_directories(tars_kin PUBLIC ${CMAKE_SOURCE_DIR}/client)
# TinyXML (libtinyxml-dev, a dependency of liburdfdom-dev) for XML error rows.
pkg_check_modules(TINYXML REQUIRED IMPORTED_TARGET tinyxml)
target_link_libraries(tars_kin PUBLIC tars_base PkgConfig::EIGEN PkgConfig::YAMLCPP
                      PRIVATE PkgConfig::URDFDOM PkgConfig::TINYXML)

add_executable(tars-kin tars_kin_main.cpp)
target_link_libraries(tars-kin PRIVATE tars_kin tars_cli)
