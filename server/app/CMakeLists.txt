add_library(tars_server_app STATIC auth_log.c clock_pong.c cmd_rx.c config.c exec_control.c encode.c lcm_buffers.c lcm_frag.c master_pub.c publish.c rt_sched.c
            udp_drops.c)
target_include_directories(tars_server_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_SOURCE_DIR}/server)
target_link_libraries(tars_server_app PUBLIC tars_proto tars_capture tars_robot tars_auth tars_exec
                      tars_master
                      PkgConfig::TURBOJPEG)

add_executable(tars-server main.c sd_notify.c)
target_link_libraries(tars-server PRIVATE tars_server_app tars_host Threads::Threads)
