# server/dist/70-tars.rules under udevadm test on umockdev-emulated devices.
tars_check_test(test_udev SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_udev.c)
target_compile_definitions(test_udev PRIVATE
  TARS_UDEV_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data/udev"
  TARS_RULES="${CMAKE_SOURCE_DIR}/server/dist/70-tars.rules")
