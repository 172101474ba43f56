# tars-plan: plan files (YAML) validated with the server's own C code.
add_library(tars_plan_file STATIC plan_file.cpp)
target_include_directories(tars_plan_file PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tars_plan_file PUBLIC tars_plan PkgConfig::YAMLCPP)

# Signing, publishing and status-following of plans and commands: one
# implementation for tars-plan and the operator's window. Reason names: tars_exec.
add_library(tars_plan_link STATIC plan_link.cpp)
target_include_directories(tars_plan_link PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tars_plan_link PUBLIC tars_plan tars_auth tars_exec tars_proto)

# send/stop/here over LCM.
add_executable(tars-plan tars_plan_main.cpp plan_net.cpp)
target_link_libraries(tars-plan PRIVATE tars_plan_file tars_plan_link tars_proto)
