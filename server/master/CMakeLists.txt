# tars_master_proto: the DAQ board's packet codec, shared with the emulator
# and firmware (portable C11, no OS calls).
add_library(tars_master_proto STATIC master_packet.c)
target_include_directories(tars_master_proto PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tars_master_proto PUBLIC tars_wire)

# tars_master: the master arm over USB (libusb) or serial, calibration, and
# the fault / dead-man state machine (docs/master_arm.md).
add_library(tars_master STATIC master.c master_state.c master_calib.c master_usb.c master_serial.c)
target_include_directories(tars_master PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tars_master PUBLIC tars_master_proto tars_wire tars_serial tars_host PkgConfig::LIBUSB Threads::Threads m)
