# The AR overlay's last parts: per-link vertex reuse (renderer), collision
# geometry, plan ghost/trail and the rectified-video option (client/app).
tars_check_test(test_overlay
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_overlay.cpp
          ${CMAKE_CURRENT_LIST_DIR}/test_overlay_cache.cpp
          ${CMAKE_CURRENT_LIST_DIR}/test_overlay_plan.cpp
          ${CMAKE_CURRENT_LIST_DIR}/test_overlay_collision.cpp
          ${CMAKE_CURRENT_LIST_DIR}/test_overlay_rectify.cpp
          ${CMAKE_CURRENT_LIST_DIR}/test_overlay_limits.cpp
          ${CMAKE_CURRENT_LIST_DIR}/test_overlay_reuse.cpp
  LIBS tars_client_app tars_operator tars_plan_file tars_render tars_kin opencv_calib3d opencv_imgcodecs)
target_compile_definitions(test_overlay PRIVATE TARS_TEST_DATA="${CMAKE_CURRENT_LIST_DIR}/data")
