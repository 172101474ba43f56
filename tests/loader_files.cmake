# Every client loader refuses a FIFO, a directory or a device named as its
# file (proto/base/tars_file.h); the server's config and the master arm's
# calibration have the same case in test_server_app and test_master_calib.
tars_check_test(test_loader_files SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/test_loader_files.cpp
                LIBS tars_kin tars_plan_file tars_render)
target_compile_definitions(test_loader_files PRIVATE
  TARS_LAB_CALIB="${CMAKE_SOURCE_DIR}/firmware_shims/lab")
