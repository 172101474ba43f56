# tars_capture: V4L2 cameras (camera.c), the pure stereo matching decision
# (pairing.c) and the capture thread with its latest-pair hand-off
# (stereo_capture.c). See docs/capture.md.
add_library(tars_capture STATIC
  camera.c
  pairing.c
  stereo_capture.c)
target_include_directories(tars_capture PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tars_capture PUBLIC tars_base tars_host Threads::Threads)

# tars-capture-probe: capture from two cameras, print formats, pairing, timing.
add_executable(tars-capture-probe capture_probe.c)
target_link_libraries(tars-capture-probe PRIVATE tars_capture)
