// Fixtures shared by the render suites (test_render, test_render_accuracy,
// test_render_backends): the calibrations in tests/data/cameras/ and an
// OSMesa renderer of the fixtures' size.
#pragma once

#include <memory>
#include <string>

#include "render/camera_model.hpp"
#include "render/renderer.hpp"

#include <check.h> // after the C++ headers: its macros clash with them

#ifndef TARS_TEST_DATA
#error "TARS_TEST_DATA must name tests/data"
#endif

namespace tars::render::test {

inline const std::string kCams = std::string(TARS_TEST_DATA) + "/cameras/";

// A fixture camera (ROS camera_info in tests/data/cameras/) at the shared pose.
inline CameraModel camera(const std::string &info)
{
    CameraModel cam;
    std::string err;
    ck_assert_msg(load_camera(kCams + info, kCams + "left_pose.yaml", &cam, &err), "%s",
                  err.c_str());
    return cam;
}

inline std::unique_ptr<Renderer> osmesa_renderer()
{
    std::string err;
    auto ctx = make_osmesa_context(640, 480, &err);
    ck_assert_msg(ctx != nullptr, "%s", err.c_str());
    return std::make_unique<Renderer>(std::move(ctx));
}

} // namespace tars::render::test
