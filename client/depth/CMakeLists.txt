# Stereo depth (docs/stereo.md): ray-cast model depth, rectification from
# the calibration, the disparity pipeline on its own thread, occlusion of
# the phantom by real depth, the 3D pointer and tape measure, the voxel
# obstacle map, and tars-point.
add_library(tars_depth STATIC raycast.cpp rectification.cpp stereo_depth.cpp depth_worker.cpp
            occlusion.cpp pointer.cpp pointer_tool.cpp voxel_map.cpp)
target_include_directories(tars_depth PUBLIC ${CMAKE_SOURCE_DIR}/client)
target_link_libraries(tars_depth PUBLIC tars_render tars_kin Threads::Threads opencv_core opencv_imgproc opencv_calib3d)

add_executable(tars-point tars_point_main.cpp)
target_link_libraries(tars-point PRIVATE tars_depth tars_client_app)
