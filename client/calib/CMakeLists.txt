# tars-calib: stereo calibration, robot-base registration, imports
# (docs/calibration.md). OpenCV calib3d + contrib aruco (libopencv-contrib-dev).
find_package(OpenCV 4 REQUIRED COMPONENTS aruco)

# Boards, detection, the ray-cast target renderer and the flange marker
# (also used by the filmed lab's gripper marker and the synthetic tests).
add_library(tars_calib_target STATIC board.cpp target_render.cpp flange_marker.cpp)
target_include_directories(tars_calib_target PUBLIC ${CMAKE_SOURCE_DIR}/client)
target_include_directories(tars_calib_target SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(tars_calib_target PUBLIC PkgConfig::EIGEN opencv_core opencv_imgproc
  opencv_calib3d opencv_aruco)

# The solves and files, no I/O beyond files: stereo, imports, registration.
add_library(tars_calib STATIC stereo_calib.cpp stereo_report.cpp calib_files.cpp calib_import.cpp
  register_solve.cpp register_plan.cpp)
target_link_libraries(tars_calib PUBLIC tars_calib_target tars_render tars_kin tars_plan
  opencv_imgcodecs Threads::Threads)

add_executable(tars-calib tars_calib_main.cpp cli_args.cpp cmd_stereo.cpp cmd_import.cpp
  cmd_register.cpp register_capture.cpp stereo_live.cpp)
target_link_libraries(tars-calib PRIVATE tars_calib tars_plan_net tars_client_app Threads::Threads)

# The live registration error (tars-client's HUD and pairs.csv).
add_library(tars_calib_live STATIC registration_error.cpp)
target_link_libraries(tars_calib_live PUBLIC tars_calib_target tars_render tars_kin)
