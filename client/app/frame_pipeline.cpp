#include "frame_pipeline.hpp"
#include "tars_time.h"

#include <algorithm>
#include <cstdio>
#include <opencv2/imgproc.hpp>

#include "depth/pointer_tool.hpp"
#include "frame_decode.hpp"
#include "kin/arm_geometry.hpp"
#include "lcm_input.hpp"
#include "registration_hook.hpp"

namespace tars::client
{
namespace
{

tars::render::HudLink hud_link(int8_t link_state)
{
    switch (link_state) {
    case tars::joint_state_t::LINK_CONNECTING:
        return tars::render::HudLink::Connecting;
    case tars::joint_state_t::LINK_OK:
        return tars::render::HudLink::Ok;
    case tars::joint_state_t::LINK_FAULT:
        return tars::render::HudLink::Fault;
    default:
        return tars::render::HudLink::Unknown;
    }
}

std::string pair_name(const PairWork &w)
{
    return "pair " + std::to_string(static_cast<long long>(w.msg->pair_id));
}

} // namespace

std::unique_ptr<FramePipeline> FramePipeline::create(const PipelineSetup &setup, std::string *err)
{
    std::unique_ptr<FramePipeline> p(new FramePipeline());
    p->setup_ = setup;
    p->phantom_ = setup.overlay.phantom;
    for (int e = 0; e < 2; e++) {
        p->cam_[e] = setup.cam[e];
        // --rectify: the overlay is drawn for the undistorted cameras and
        // each frame is undistorted to match (rectify.hpp).
        if (setup.rectify) {
            if (!make_rectifier(setup.cam[e], &p->rect_[e], err))
                return nullptr;
            p->cam_[e] = p->rect_[e].rectified;
        }
    }
    p->overlay_ = StereoOverlay::create(setup.robot, p->cam_[0], p->cam_[1], setup.overlay, err);
    if (!p->overlay_)
        return nullptr;
    for (int e = 0; e < 2; e++)
        p->fitted_[e] = cv::Size(p->cam_[e].width, p->cam_[e].height);
    p->remake_monitor();
    if (p->depth_wanted() && !p->setup_depth(err))
        return nullptr;
    return p;
}

void FramePipeline::remake_monitor()
{
    monitor_.reset();
    if (!setup_.marker)
        return;
    tars::render::CameraModel c[2] = {cam_[0], cam_[1]};
    for (int e = 0; e < 2; e++)
        c[e].T_camera_base = cam_[e].T_camera_base * T_offset_;
    monitor_ = std::make_shared<const tars::calib::RegistrationMonitor>(setup_.robot, c[0], c[1],
                                                                        *setup_.marker);
    if (setup_.registration_async && !reg_worker_)
        reg_worker_ = std::make_unique<RegistrationWorker>(kRegistrationEveryUs);
}

bool FramePipeline::setup_depth(std::string *err)
{
    depth_.reset(); // joins the old thread before its rectification changes
    last_depth_.reset();
    obstacles_.clear(); // mapped with the old calibration
    tars::depth::StereoRectification r;
    if (!tars::depth::rectify_from_poses(cam_[0], cam_[1], setup_.depth.options.scale, &r, err)) {
        *err = "stereo depth: " + *err;
        return false;
    }
    if (!occ_.init(cam_[0], cam_[1], r.work, tars::depth::OcclusionOptions{}, err)) {
        *err = "stereo depth: " + *err;
        return false;
    }
    stereo_ = std::move(r);
    depth_ = std::make_unique<tars::depth::DepthWorker>(stereo_, setup_.depth.options);
    point_said_.assign(setup_.depth.points.size(), false);
    return true;
}

bool FramePipeline::set_occlusion(bool on, std::string *err)
{
    setup_.depth.occlusion = on;
    if (on)
        occ_.reset(); // a fresh start: no hidden state left from before
    if (depth_wanted() && !depth_)
        return setup_depth(err);
    if (!depth_wanted())
        depth_.reset();
    return true;
}

bool FramePipeline::set_depth_always(bool on, std::string *err)
{
    setup_.depth.always = on;
    return set_occlusion(setup_.depth.occlusion, err);
}

bool FramePipeline::set_obstacles(bool on, std::string *err)
{
    setup_.depth.obstacles = on;
    obstacles_.clear();
    return set_occlusion(setup_.depth.occlusion, err);
}

void FramePipeline::map_obstacles()
{
    const auto &d = last_depth_;
    if (!setup_.depth.obstacles || !d || d->index == obstacle_index_ || !d->has_joints)
        return; // without the arm's pose its own pixels could not be removed
    const int64_t now = tars_mono_us();
    if (now - obstacle_mapped_us_ < kObstacleEveryUs / 2)
        return;
    obstacle_mapped_us_ = now;
    obstacle_index_ = d->index;
    tars::kin::JointVector q;
    for (int i = 0; i < 6; i++)
        q[i] = d->joints[i];
    // The gripper wide open: its largest outline is removed, whatever it is.
    const tars::SceneGeometry arm = tars::kin::arm_geometry(setup_.robot, q, 1.0);
    obstacles_.add(stereo_, *d, &arm);
}

void FramePipeline::depth(PairWork &w)
{
    if (!depth_)
        return;
    double q[6];
    const bool have_q = w.js.has_value();
    for (int i = 0; have_q && i < 6; i++)
        q[i] = w.js->q[i];
    const long index = rendered_; // the index this pair will get
    // The obstacle map alone needs a pair every kObstacleEveryUs, not every
    // pair: the disparity thread then leaves the cores to the video.
    const bool every_pair =
        setup_.depth.occlusion || setup_.depth.always || !setup_.depth.points.empty();
    const int64_t now = tars_mono_us();
    if (every_pair || now - depth_submitted_us_ >= kObstacleEveryUs) {
        depth_submitted_us_ = now;
        depth_->submit(w.img[0], w.img[1], w.msg->left.capture_us, index, have_q ? q : nullptr);
    }
    // Never more than one pair behind: wait (bounded) for at least the
    // previous pair's depth. The first pair waits for its own. The
    // obstacle map and the window's pointer alone do not hold the video up
    // (they take the newest depth there is).
    if (setup_.depth.occlusion || !setup_.depth.points.empty()) {
        last_depth_ = depth_->wait_for(index == 0 ? 0 : index - 1, 500);
        if (last_depth_ && last_depth_->index < index)
            depth_behind_++;
    } else {
        last_depth_ = depth_->latest();
    }
    map_obstacles();
}

bool FramePipeline::point_click(int eye, cv::Point2d px, std::string *why)
{
    if (!depth_ || !last_depth_) {
        *why = "no depth yet (the depth thread starts with the first pair)";
        return false;
    }
    return pointer_.click(stereo_, *last_depth_, last_depth_->img[0], last_depth_->img[1], eye, px,
                          why);
}

void FramePipeline::points(PairWork &w)
{
    const auto &clicked = pointer_.points();
    for (size_t k = 0; k < clicked.size(); k++) {
        const auto &p = clicked[k];
        char label[64];
        std::snprintf(label, sizeof label, "%c %.3f %.3f %.3f", k ? 'B' : 'A', p.p_base.x(),
                      p.p_base.y(), p.p_base.z());
        for (int e = 0; e < 2; e++)
            tars::depth::draw_marker(w.img[e], p.px[e], label);
    }
    if (auto t = pointer_.tape())
        for (int e = 0; e < 2; e++) {
            cv::line(w.img[e], clicked[0].px[e], clicked[1].px[e], cv::Scalar(255, 255, 0), 1,
                     cv::LINE_AA);
            char label[32];
            std::snprintf(label, sizeof label, "%.3f m", *t);
            cv::putText(w.img[e], label, 0.5 * (clicked[0].px[e] + clicked[1].px[e]),
                        cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(255, 255, 0), 1, cv::LINE_AA);
        }
    if (!depth_ || !last_depth_ || setup_.depth.points.empty())
        return;
    std::vector<tars::depth::PointResult> got;
    for (size_t k = 0; k < setup_.depth.points.size(); k++) {
        const cv::Point2d px = setup_.depth.points[k];
        tars::depth::PointResult p;
        std::string why;
        const bool ok = tars::depth::point_at(stereo_, *last_depth_, last_depth_->img[0],
                                              last_depth_->img[1], 0, px, &p, &why);
        if (!ok) {
            if (!point_said_[k])
                std::fprintf(stderr, "tars-client: --point %.0f,%.0f: %s\n", px.x, px.y,
                             why.c_str());
            continue;
        }
        got.push_back(p);
        if (!point_said_[k]) {
            point_said_[k] = true;
            std::printf("tars-client: point %.0f,%.0f: %.4f %.4f %.4f (m, base frame), range %.3f "
                        "m, right image %.2f,%.2f\n",
                        px.x, px.y, p.p_base.x(), p.p_base.y(), p.p_base.z(), p.p_camera.norm(),
                        p.px[1].x, p.px[1].y);
            std::fflush(stdout);
        }
        char label[64];
        std::snprintf(label, sizeof label, "%.3f %.3f %.3f", p.p_base.x(), p.p_base.y(),
                      p.p_base.z());
        for (int e = 0; e < 2; e++)
            tars::depth::draw_marker(w.img[e], p.px[e], label);
    }
    if (got.size() == 2) {
        const double d = tars::depth::distance(got[0].p_base, got[1].p_base);
        if (!tape_said_) {
            tape_said_ = true;
            std::printf("tars-client: tape: %.4f m\n", d);
            std::fflush(stdout);
        }
        for (int e = 0; e < 2; e++) {
            cv::line(w.img[e], got[0].px[e], got[1].px[e], cv::Scalar(255, 255, 0), 1, cv::LINE_AA);
            char label[32];
            std::snprintf(label, sizeof label, "%.3f m", d);
            tars::depth::draw_marker(w.img[e], 0.5 * (got[0].px[e] + got[1].px[e]), label);
        }
    }
}

bool FramePipeline::fit_size(PairWork &w, std::string *err)
{
    if (w.img[0].size() == fitted_[0] && w.img[1].size() == fitted_[1])
        return true;
    tars::render::CameraModel scaled[2];
    std::string why[2];
    bool fit = !setup_.rectify; // the rectification maps are made for one size
    for (int e = 0; e < 2; e++)
        fit = fit_calibration(setup_.cam[e], w.img[e].size(), &scaled[e], &why[e]) !=
                  CalibFit::Mismatch &&
              fit;
    std::unique_ptr<StereoOverlay> re;
    std::string why_overlay;
    if (fit) {
        OverlayOptions opt = setup_.overlay;
        opt.phantom = phantom_;
        re = StereoOverlay::create(setup_.robot, scaled[0], scaled[1], opt, &why_overlay);
    }
    if (!re) {
        bad_size_++;
        *err = pair_name(w) + ": skipped: left " + why[0] + "; right " + why[1] +
               (setup_.rectify ? " (no scaling with --rectify)" : "") +
               (why_overlay.empty() ? "" : "; " + why_overlay);
        return false;
    }
    std::fprintf(stderr, "tars-client: left %s; right %s\n", why[0].c_str(), why[1].c_str());
    re->set_phantom(phantom_, phantom_gripper_, &why_overlay);
    re->set_plan(ghosts_, ghosts_hot_, trail_, trail_hot_);
    overlay_ = std::move(re);
    for (int e = 0; e < 2; e++) {
        cam_[e] = scaled[e];
        fitted_[e] = w.img[e].size();
    }
    overlay_->set_camera_poses(cam_[0].T_camera_base * T_offset_,
                               cam_[1].T_camera_base * T_offset_);
    if (depth_wanted() && !setup_depth(&why_overlay)) {
        std::fprintf(stderr, "tars-client: %s: depth off\n", why_overlay.c_str());
        setup_.depth.occlusion = false;
        setup_.depth.points.clear();
        setup_.depth.always = false;
    }
    remake_monitor();
    return true;
}

bool FramePipeline::decode(PairWork &w, bool keep_raw, std::string *err)
{
    if (!decode_image(w.msg->left, "left", &w.img[0], err) ||
        !decode_image(w.msg->right, "right", &w.img[1], err)) {
        *err = pair_name(w) + ": " + *err;
        return false;
    }
    if (keep_raw) {
        w.raw[0] = w.img[0].clone();
        w.raw[1] = w.img[1].clone();
    }
    return true;
}

bool FramePipeline::rectify(PairWork &w, std::string *err)
{
    if (!setup_.rectify)
        return true;
    for (int e = 0; e < 2; e++) {
        cv::Mat r;
        if (!rectify_frame(rect_[e], w.img[e], &r, err)) {
            *err = pair_name(w) + ": " + *err;
            return false;
        }
        w.img[e] = r;
    }
    return true;
}

bool FramePipeline::overlay(PairWork &w, std::string *err)
{
    if (w.js) {
        tars::kin::JointVector q;
        for (int i = 0; i < 6; i++)
            q[i] = w.js->q[i];
        // On the video as received (rectified if asked), before the overlay.
        if (monitor_ && reg_worker_) {
            reg_worker_->offer(monitor_, w.img[0], w.img[1], q);
            w.reg = reg_worker_->latest();
        } else if (monitor_) {
            w.reg = monitor_->measure(w.img[0], w.img[1], q);
        }
        int64_t rendered_us = 0;
        overlay_->set_occlusion(setup_.depth.occlusion && depth_ ? &occ_ : nullptr,
                                last_depth_.get());
        bool composed = overlay_->compose(q, w.js->gripper, w.img[0], w.img[1], err, &rendered_us);
        if (stamps_)
            stamps_->rendered(rendered_us);
        if (!composed) {
            *err = pair_name(w) + ": " + *err;
            return false;
        }
    } else {
        no_joints_++;
    }
    w.index = rendered_++;
    w.composited_us = tars_mono_us();
    // Same host only: capture_us is the server's CLOCK_MONOTONIC.
    latency_.add((w.composited_us - w.msg->left.capture_us) / 1000.0);
    // The older image's capture time: the age of the oldest data shown.
    int64_t capture_us = std::min(w.msg->left.capture_us, w.msg->right.capture_us);
    w.age_ms = (w.composited_us - capture_us) / 1000.0;
    // From a log, the age the data had when the logger received it.
    if (logged_us_)
        w.age_ms = ((logged_us_ - w.msg->utime) + (w.msg->publish_us - capture_us)) / 1000.0;
    if (stamps_) {
        stamps_->composited(w.composited_us, w.img[0]);
        if (!defer_publish_)
            stamps_->publish();
    }
    return true;
}

tars::render::HudState FramePipeline::hud_state(const PairWork &w) const
{
    tars::render::HudState s;
    s.pair_id = w.msg->pair_id;
    s.age_ms = w.age_ms;
    s.skipped_bad = skipped_bad_;
    s.bad_total = bad_frames_ + dropped_;
    s.joints_stale = w.js && w.js_newest;
    if (w.js) {
        tars::kin::JointVector q;
        for (int i = 0; i < 6; i++)
            q[i] = s.actual_q[static_cast<size_t>(i)] = w.js->q[i];
        s.have_joints = true;
        s.actual_out = joints_out_of_limits(setup_.robot, q);
        s.link = hud_link(w.js->link_state);
        s.enabled = w.js->flags & tars::joint_state_t::FLAG_ENABLED;
        s.estop = w.js->flags & tars::joint_state_t::FLAG_ESTOP;
    }
    if (phantom_) {
        s.phantom_fixed = true;
        for (int i = 0; i < 6; i++)
            s.phantom_q[static_cast<size_t>(i)] = (*phantom_)[i];
        s.phantom_out = joints_out_of_limits(setup_.robot, *phantom_);
    }
    registration_to_hud(w.reg, &s);
    return s;
}

bool FramePipeline::hud(PairWork &w, std::string *err)
{
    if (!setup_.hud)
        return true;
    tars::render::HudState s = hud_state(w);
    for (int e = 0; e < 2; e++) {
        if (!setup_.overlay.eyes[size_t(e)])
            continue;
        if (!tars::render::draw_hud(w.img[e], s, nullptr, err)) {
            *err = pair_name(w) + ": " + *err;
            return false;
        }
    }
    return true;
}

bool FramePipeline::layout(PairWork &w, std::string *err)
{
    w.packed.release();
    w.layout = setup_.layout;
    if (setup_.layout == tars::render::Layout::Separate)
        return true;
    if (!tars::render::combine_stereo(w.img[0], w.img[1], setup_.layout, &w.packed, err)) {
        *err = pair_name(w) + ": " + *err;
        return false;
    }
    return true;
}

PairOutcome FramePipeline::process(std::unique_ptr<tars::stereo_frame_t> f,
                                   const tars::joint_state_t *newest_joints, FrameSink &sink,
                                   std::string *err)
{
    PairWork w;
    w.msg = std::move(f);
    if (w.msg->joints.num_joints == 6)
        w.js = w.msg->joints;
    else if (newest_joints && newest_joints->num_joints == 6) {
        w.js = *newest_joints;
        w.js_newest = true;
    }
    if (stamps_)
        stamps_->begin(*w.msg, received_us_);
    if (!decode(w, sink.wants_raw(), err) || !fit_size(w, err)) {
        dropped_++;
        return PairOutcome::kDropped;
    }
    if (stamps_)
        stamps_->decoded();
    if (!rectify(w, err)) {
        dropped_++;
        return PairOutcome::kDropped;
    }
    depth(w);
    if (!overlay(w, err))
        return PairOutcome::kFatal;
    points(w);
    // HUD and layout only for pairs the sink shows: the rest are logged.
    const bool pixels = sink.wants_pixels(w.index);
    if (pixels && (!hud(w, err) || !layout(w, err)))
        return PairOutcome::kFatal;
    return sink.consume(w, pixels, err) ? PairOutcome::kConsumed : PairOutcome::kFatal;
}

bool FramePipeline::set_phantom(const std::optional<tars::kin::JointVector> &q,
                                std::optional<double> gripper, std::string *err)
{
    if (!overlay_->set_phantom(q, gripper, err))
        return false;
    phantom_ = q;
    phantom_gripper_ = gripper;
    return true;
}

void FramePipeline::set_plan(tars::SceneGeometry ghosts, tars::SceneGeometry ghosts_hot,
                             tars::SceneGeometry trail, tars::SceneGeometry trail_hot)
{
    ghosts_ = ghosts;
    ghosts_hot_ = ghosts_hot;
    trail_ = trail;
    trail_hot_ = trail_hot;
    overlay_->set_plan(std::move(ghosts), std::move(ghosts_hot), std::move(trail),
                       std::move(trail_hot));
}

void FramePipeline::set_registration(const Eigen::Isometry3d &T_offset)
{
    T_offset_ = T_offset;
    overlay_->set_camera_poses(cam_[0].T_camera_base * T_offset, cam_[1].T_camera_base * T_offset);
    remake_monitor();
}

} // namespace tars::client
