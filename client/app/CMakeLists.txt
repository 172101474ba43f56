add_library(tars_client_app STATIC frame_decode.cpp frame_rx.cpp lcm_url.cpp log_replay.cpp pair_log.cpp
            stereo_overlay.cpp eye_worker.cpp plan_ghost.cpp rectify.cpp latency_stats.cpp lcm_input.cpp
            frame_pipeline.cpp registration_worker.cpp png_sink.cpp client_options.cpp client_setup.cpp headless_loop.cpp
            operator_session.cpp)
target_include_directories(tars_client_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/client)
target_link_libraries(tars_client_app PUBLIC tars_depth tars_render tars_kin tars_proto_cpp tars_plan_file
                      tars_operator tars_plan_net tars_cli tars_host tars_latency tars_calib_live PkgConfig::TURBOJPEG
                      opencv_core opencv_imgproc opencv_imgcodecs opencv_calib3d Threads::Threads)

add_executable(tars-client main.cpp)
target_link_libraries(tars-client PRIVATE tars_client_app tars_ui tars_cli tars_host Threads::Threads)
