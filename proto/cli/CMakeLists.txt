# tars_cli: what every tool's command line shares (docs/conventions.md).
add_library(tars_cli STATIC joint_list.c)
target_include_directories(tars_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tars_cli PUBLIC m)
