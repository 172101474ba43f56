# The emulated master-arm DAQ board (docs/master_arm.md): a usbfs device
# served through umockdev to the real libusb, and a serial variant on a pty.
pkg_check_modules(UMOCKDEV IMPORTED_TARGET umockdev-1.0)
if(NOT UMOCKDEV_FOUND)
  message(WARNING "umockdev-1.0 not found (apt-get install libumockdev-dev umockdev): "
                  "the master-arm emulator and test_master are not built")
  return()
endif()
add_library(tars_master_emu STATIC emu_board.c emu_common.c emu_usb.c emu_serial.c)
target_include_directories(tars_master_emu PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tars_master_emu PUBLIC tars_master_proto tars_wire PkgConfig::UMOCKDEV
                      Threads::Threads m)

add_executable(tars-master-emu tars_master_emu.c)
target_link_libraries(tars-master-emu PRIVATE tars_master_emu)
