# Kinematics: robot models, FK / IK / Jacobian, jog commands, and tars-kin.
add_library(tars_kin STATIC
  robot_model.cpp
  robot_file.cpp
  forward.cpp
  arm_geometry.cpp
  ik_analytic.cpp
  ik_numeric.cpp
  jacobian.cpp
  jog.cpp
)
target_include_directories(tars_kin PUBLIC ${CMAKE_SOURCE_DIR}/client)
target_link_libraries(tars_kin PUBLIC PkgConfig::EIGEN PkgConfig::YAMLCPP)

add_executable(tars-kin tars_kin_main.cpp)
target_link_libraries(tars-kin PRIVATE tars_kin)
