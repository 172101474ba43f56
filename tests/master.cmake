# Check suites of the master arm (server/master) and its emulated DAQ board
# (firmware_shims/master_emu): test_master_calib needs no device;
# test_master runs the real libusb against the board emulated through
# umockdev (it re-executes itself under libumockdev-preload) and the serial
# variant over a pty.
tars_check_test(test_master_calib
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_master_calib.c
  LIBS tars_master m)
target_compile_definitions(test_master_calib PRIVATE
  TARS_MASTER_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data/master")

if(TARGET tars_master_emu)
  tars_check_test(test_master
    SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_master.c
    LIBS tars_master tars_master_emu m)
endif()
