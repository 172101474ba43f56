# The client's decoding of untrusted TARS_STEREO / TARS_JOINT_STATE bytes
# and JPEG images (client/app/frame_rx, frame_decode).
tars_check_test(test_frame_rx SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_frame_rx.cpp
                LIBS tars_client_app PkgConfig::TURBOJPEG)
