# tars-plan: plan files (YAML) validated with the server's own C code.
add_library(tars_plan_file STATIC plan_file.cpp)
target_include_directories(tars_plan_file PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tars_plan_file PUBLIC tars_plan PkgConfig::YAMLCPP)

add_executable(tars-plan tars_plan_main.cpp)
target_link_libraries(tars-plan PRIVATE tars_plan_file)
