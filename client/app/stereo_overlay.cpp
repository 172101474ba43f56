#include "stereo_overlay.hpp"

#include "kin/arm_geometry.hpp"
#include "render/renderer.hpp"

#include <cmath>

namespace tars::client {

struct StereoOverlay::Impl {
    tars::kin::RobotModel robot;
    tars::render::CameraModel cam[2];
    tars::render::DrawStyle style;
    std::unique_ptr<tars::render::Renderer> renderer; // one for both eyes
    tars::render::Overlay overlay;                    // reused every frame
};

StereoOverlay::StereoOverlay(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
StereoOverlay::~StereoOverlay() = default;

std::unique_ptr<StereoOverlay> StereoOverlay::create(const tars::kin::RobotModel &robot,
                                                     const tars::render::CameraModel &left,
                                                     const tars::render::CameraModel &right,
                                                     const OverlayOptions &opt, std::string *err)
{
    auto impl = std::make_unique<Impl>(Impl{robot, {left, right}, {}, nullptr, {}});
    impl->style = tars::render::DrawStyle::phantom();
    impl->style.segments = opt.segments;
    impl->style.mode = opt.wireframe ? tars::render::DrawMode::Wire : tars::render::DrawMode::Solid;
    auto ctx = tars::render::make_osmesa_context(left.width, left.height, err);
    if (!ctx)
        return nullptr;
    impl->renderer = std::make_unique<tars::render::Renderer>(std::move(ctx));
    // Build both distortion maps now, so the first frame is not slow and a
    // bad calibration fails at start-up rather than mid-stream.
    for (const auto &c : impl->cam) {
        if (!impl->renderer->distortion_map(c, err)) {
            *err = c.info_path + ": " + *err;
            return nullptr;
        }
    }
    return std::unique_ptr<StereoOverlay>(new StereoOverlay(std::move(impl)));
}

bool StereoOverlay::compose(const tars::kin::JointVector &q, double gripper, cv::Mat &left_bgr,
                            cv::Mat &right_bgr, std::string *err)
{
    for (int i = 0; i < 6; i++) {
        if (!std::isfinite(q[i])) {
            *err = "joint " + std::to_string(i + 1) + " angle is not a finite number";
            return false;
        }
    }
    tars::SceneGeometry arm = tars::kin::arm_geometry(impl_->robot, q, gripper);
    cv::Mat *frames[2] = {&left_bgr, &right_bgr};
    static const char *eye[2] = {"left", "right"};
    for (int e = 0; e < 2; e++) {
        const auto &c = impl_->cam[e];
        if (frames[e]->cols != c.width || frames[e]->rows != c.height) {
            *err = std::string(eye[e]) + " image is " + std::to_string(frames[e]->cols) + "x" +
                   std::to_string(frames[e]->rows) + " but its calibration " + c.info_path +
                   " is " + std::to_string(c.width) + "x" + std::to_string(c.height);
            return false;
        }
        if (!impl_->renderer->draw(c, arm, impl_->style, &impl_->overlay, err) ||
            !tars::render::composite(*frames[e], impl_->overlay, err))
            return false;
    }
    return true;
}

} // namespace tars::client
