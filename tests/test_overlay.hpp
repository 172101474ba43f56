// Shared fixtures of test_overlay (one binary, one suite per source file).
#pragma once

#include "render/camera_model.hpp"

#include <string>

#include <check.h>

#ifndef TARS_TEST_DATA
#error "TARS_TEST_DATA must name tests/data"
#endif

namespace overlay_test {

inline const std::string kCams = std::string(TARS_TEST_DATA) + "/cameras/";

// The 640x480 plumb_bob fixture (k1 = -0.28) looking at the PUMA.
inline tars::render::CameraModel fixture_camera()
{
    tars::render::CameraModel cam;
    std::string err;
    ck_assert_msg(tars::render::load_camera(kCams + "left.yaml", kCams + "left_pose.yaml", &cam,
                                            &err),
                  "%s", err.c_str());
    return cam;
}

} // namespace overlay_test

Suite *overlay_cache_suite();
Suite *overlay_plan_suite();
Suite *overlay_collision_suite();
Suite *overlay_rectify_suite();
Suite *overlay_limits_suite();
Suite *overlay_reuse_suite();
