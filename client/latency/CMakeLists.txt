# tars-latency and the client's stage stamps: clock offset (NTP-style over
# LCM), stage statistics, plots, LCM log reading (docs/latency.md).
add_library(tars_latency STATIC clock_sync.cpp stage_stamps.cpp stage_stats.cpp stage_plot.cpp
            log_reader.cpp)
target_include_directories(tars_latency PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
                           ${CMAKE_SOURCE_DIR}/firmware_shims/v4l2emu)
target_link_libraries(tars_latency PUBLIC tars_proto_cpp opencv_core opencv_imgproc
                      opencv_imgcodecs)

add_executable(tars-latency tars_latency_main.cpp)
target_link_libraries(tars-latency PRIVATE tars_latency)
