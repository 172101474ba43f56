# tars_serial: the one tty layer (serial:PATH?baud=N, baud table, raw mode,
# the serial I/O choke point) under the robot link and the master arm.
add_library(tars_serial STATIC serial_port.c)
target_include_directories(tars_serial PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tars_serial PUBLIC tars_base)
