# tars_robot: the server's link to a robot controller (serial wire protocol)
# and the state history sampled at camera capture times.
add_library(tars_robot STATIC robot_link.c robot_history.c)
target_include_directories(tars_robot PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tars_robot PUBLIC tars_wire tars_serial tars_base tars_host Threads::Threads)
