# tars_wire: the serial frame code shared by the server and controller
# firmware/emulators. Portable C11 without malloc or OS calls (see wire.h).
add_library(tars_wire STATIC wire_codec.c wire_decoder.c)
target_include_directories(tars_wire PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tars_wire PUBLIC tars_base)
