# tars-plan: plan files (YAML) validated with the server's own C code.
add_library(tars_plan_file STATIC plan_file.cpp)
target_include_directories(tars_plan_file PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tars_plan_file PUBLIC tars_plan PkgConfig::YAMLCPP)

# send/stop/here: signing (tars_auth), reason names (tars_exec), LCM.
add_executable(tars-plan tars_plan_main.cpp plan_net.cpp)
target_link_libraries(tars-plan PRIVATE tars_plan_file tars_auth tars_exec tars_proto tars_cli tars_host)
