# tars-plan: plan files (YAML) validated with the server's own C code.
add_library(tars_plan_file STATIC plan_file.cpp)
target_include_directories(tars_plan_file PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tars_plan_file PUBLIC tars_plan PkgConfig::YAMLCPP)

# send/stop/here: signing (tars_auth), reason names (tars_exec), LCM. A
# library so that tars-calib register sends its plans through the same code.
add_library(tars_plan_net STATIC plan_net.cpp)
target_include_directories(tars_plan_net PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tars_plan_net PUBLIC tars_plan_file tars_auth tars_exec tars_proto)

add_executable(tars-plan tars_plan_main.cpp)
target_link_libraries(tars-plan PRIVATE tars_plan_net)
