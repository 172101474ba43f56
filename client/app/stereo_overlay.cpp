#include "stereo_overlay.hpp"

#include "tars_time.h"

#include "eye_worker.hpp"
#include "kin/arm_geometry.hpp"

#include <algorithm>
#include <cmath>
#include <future>
#include <vector>

namespace tars::client
{

std::array<bool, 6> joints_out_of_limits(const tars::kin::RobotModel &robot,
                                         const tars::kin::JointVector &q)
{
    std::array<bool, 6> out{};
    for (int i = 0; i < 6; i++) {
        const auto &l = robot.limits(i);
        // Written so that a NaN counts as outside.
        out[static_cast<size_t>(i)] = !(q[i] >= l.min && q[i] <= l.max);
    }
    return out;
}

tars::render::DrawStyle limit_highlight_style()
{
    tars::render::DrawStyle s = tars::render::DrawStyle::phantom();
    s.r = 255;
    s.g = 30;
    s.b = 30;
    return s;
}

void split_links(tars::SceneGeometry *g, const std::array<bool, 8> &hot_ids,
                 tars::SceneGeometry *hot)
{
    hot->cylinders.clear();
    hot->boxes.clear();
    hot->spheres.clear();
    auto is_hot = [&](uint8_t id) { return id >= 1 && id <= 7 && hot_ids[id]; };
    // Stable partition by hand: keeps the draw order, and no allocation once
    // the vectors have grown to the arm's size.
    auto move = [&](auto &from, auto &to) {
        size_t keep = 0;
        for (size_t k = 0; k < from.size(); k++) {
            if (is_hot(from[k].id))
                to.push_back(from[k]);
            else
                from[keep++] = from[k];
        }
        from.resize(keep);
    };
    move(g->cylinders, hot->cylinders);
    move(g->boxes, hot->boxes);
    move(g->spheres, hot->spheres);
}

void append_geometry(tars::SceneGeometry *to, const tars::SceneGeometry &g)
{
    to->cylinders.insert(to->cylinders.end(), g.cylinders.begin(), g.cylinders.end());
    to->boxes.insert(to->boxes.end(), g.boxes.begin(), g.boxes.end());
    to->spheres.insert(to->spheres.end(), g.spheres.begin(), g.spheres.end());
}

void split_violating_links(tars::SceneGeometry *g, const std::array<bool, 6> &out,
                           tars::SceneGeometry *hot)
{
    std::array<bool, 8> ids{};
    for (size_t i = 0; i < 6; i++)
        ids[i + 1] = out[i];
    ids[tars::kMaskGripper] = out[5]; // the gripper rides on link 6
    split_links(g, ids, hot);
}

struct StereoOverlay::Impl {
    explicit Impl(const tars::kin::RobotModel &r) : robot(r) {}
    tars::kin::RobotModel robot;
    tars::render::CameraModel cam[2];
    OverlayOptions opt;
    tars::render::DrawStyle actual_style, phantom_style, hot_style, scene_style, ghost_style,
        trail_style;
    std::unique_ptr<tars::render::Renderer> renderer; // one for both eyes
    tars::render::Overlay overlay[2];                 // per eye, reused every frame
    tars::SceneGeometry actual, phantom, hot;         // reused every frame
    std::vector<tars::render::DrawItem> items;
    std::unique_ptr<tars::kin::CollisionChecker> collide; // null: collisions off
    tars::kin::CollisionResult last_collision;
    tars::render::DrawStyle ghost_hot_style, trail_hot_style;
    std::optional<double> phantom_gripper; // nullopt: the actual opening
    tars::depth::Occlusion *occ = nullptr;
    const tars::depth::DepthFrame *depth = nullptr;
    tars::SceneGeometry phantom_all, arm_at_depth; // occlusion's inputs, reused
    // The right eye's own thread and renderer (OverlayOptions::parallel_eyes);
    // null: `renderer` draws both eyes on the calling thread.
    std::unique_ptr<EyeWorker> right;
    // The overlays of the last compose(), reusable while nothing they were
    // drawn from has changed: the same q and gripper, and no setter called
    // since (`drawn` false after any). Occlusion, which follows the video's
    // depth, is never reused.
    bool drawn = false;
    tars::kin::JointVector drawn_q = tars::kin::JointVector::Zero();
    double drawn_gripper = 0;
    long reused = 0;
};

StereoOverlay::StereoOverlay(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
StereoOverlay::~StereoOverlay() = default;

std::unique_ptr<StereoOverlay> StereoOverlay::create(const tars::kin::RobotModel &robot,
                                                     const tars::render::CameraModel &left,
                                                     const tars::render::CameraModel &right,
                                                     const OverlayOptions &opt, std::string *err)
{
    if (opt.phantom) {
        for (int i = 0; i < 6; i++) {
            if (!std::isfinite((*opt.phantom)[i])) {
                *err = "phantom joint " + std::to_string(i + 1) + " is not a finite number";
                return nullptr;
            }
        }
    }
    auto impl = std::make_unique<Impl>(robot);
    impl->cam[0] = left;
    impl->cam[1] = right;
    impl->opt = opt;
    auto styled = [&](tars::render::DrawStyle s) {
        s.segments = opt.segments;
        s.mode = opt.wireframe ? tars::render::DrawMode::Wire : tars::render::DrawMode::Solid;
        return s;
    };
    impl->actual_style = styled(tars::render::DrawStyle::actual());
    impl->phantom_style = styled(tars::render::DrawStyle::phantom());
    impl->hot_style = styled(limit_highlight_style());
    impl->scene_style = styled(tars::render::DrawStyle::scene());
    impl->ghost_style = tars::render::DrawStyle::ghost();
    impl->ghost_style.segments = std::min(opt.segments, 16); // faint wires: few suffice
    impl->trail_style = tars::render::DrawStyle::trail();
    impl->ghost_hot_style = impl->ghost_style;
    impl->ghost_hot_style.r = 255;
    impl->ghost_hot_style.g = 30;
    impl->ghost_hot_style.b = 30;
    impl->ghost_hot_style.alpha = 0.6; // a hit must stand out of the faint ghosts
    impl->trail_hot_style = impl->trail_style;
    impl->trail_hot_style.r = 255;
    impl->trail_hot_style.g = 30;
    impl->trail_hot_style.b = 30;
    if (opt.collisions)
        impl->collide = std::make_unique<tars::kin::CollisionChecker>(robot, opt.collision);
    auto ctx = tars::render::make_gl_context(opt.gl, left.width, left.height, err);
    if (!ctx)
        return nullptr;
    impl->renderer = std::make_unique<tars::render::Renderer>(std::move(ctx));
    // Build both distortion maps now, so the first frame is not slow and a
    // bad calibration fails at start-up rather than mid-stream (the right
    // eye's on its own thread, when it has one).
    if (opt.parallel_eyes) {
        impl->right = EyeWorker::start(opt.gl, right, err);
        if (!impl->right)
            return nullptr;
    }
    for (int e = 0; e < (impl->right ? 1 : 2); e++) {
        const auto &c = impl->cam[e];
        if (!impl->renderer->distortion_map(c, err)) {
            *err = c.info_path + ": " + *err;
            return nullptr;
        }
    }
    return std::unique_ptr<StereoOverlay>(new StereoOverlay(std::move(impl)));
}

namespace
{

// Blends each shown eye's overlay into its frame.
bool composite_shown(const std::array<bool, 2> &eyes, cv::Mat *const frames[2],
                     const tars::render::Overlay overlay[2], std::string *err)
{
    for (int e = 0; e < 2; e++)
        if (eyes[size_t(e)] && !tars::render::composite(*frames[e], overlay[e], err))
            return false;
    return true;
}

} // namespace

bool StereoOverlay::compose(const tars::kin::JointVector &q, double gripper, cv::Mat &left_bgr,
                            cv::Mat &right_bgr, std::string *err, int64_t *rendered_us)
{
    for (int i = 0; i < 6; i++) {
        if (!std::isfinite(q[i])) {
            *err = "joint " + std::to_string(i + 1) + " angle is not a finite number";
            return false;
        }
    }
    Impl &m = *impl_;
    cv::Mat *frames[2] = {&left_bgr, &right_bgr};
    static const char *eye[2] = {"left", "right"};
    for (int e = 0; e < 2; e++) {
        const auto &c = m.cam[e];
        if (frames[e]->cols != c.width || frames[e]->rows != c.height) {
            *err = std::string(eye[e]) + " image is " + std::to_string(frames[e]->cols) + "x" +
                   std::to_string(frames[e]->rows) + " but its calibration " + c.info_path +
                   " is " + std::to_string(c.width) + "x" + std::to_string(c.height);
            return false;
        }
    }
    const std::array<bool, 2> &draw = m.opt.eyes;
    if (m.drawn && !m.occ && q == m.drawn_q && gripper == m.drawn_gripper) {
        // The arm at rest and nothing else changed (the operator rehearsing
        // while the real arm holds still): the same overlay pixels, blended
        // into the new video. The collision result is the last one's too.
        m.reused++;
        if (rendered_us)
            *rendered_us = tars_mono_us();
        return composite_shown(draw, frames, m.overlay, err);
    }
    m.drawn = false;
    auto remember = [&](bool reusable) { // what the overlays were drawn from
        m.drawn = reusable;
        m.drawn_q = q;
        m.drawn_gripper = gripper;
    };
    // The phantom is the fixed one, or else the actual state itself. Either
    // way it is drawn where its joints say, in or out of the limits; links
    // out of them change colour instead.
    const tars::kin::JointVector &qp = m.opt.phantom ? *m.opt.phantom : q;
    m.phantom = tars::kin::arm_geometry(m.robot, qp, m.phantom_gripper.value_or(gripper));
    // Highlighted: links out of their limits, and links that collide.
    std::array<bool, 8> hot_ids{};
    const auto out = joints_out_of_limits(m.robot, qp);
    for (size_t i = 0; i < 6; i++)
        hot_ids[i + 1] = out[i];
    hot_ids[tars::kMaskGripper] = out[5];
    m.last_collision = tars::kin::CollisionResult();
    if (m.collide) {
        m.last_collision = m.collide->check(m.phantom, m.opt.scene);
        for (size_t i = 1; i < 8; i++)
            hot_ids[i] = hot_ids[i] || m.last_collision.hit[i];
    }
    split_links(&m.phantom, hot_ids, &m.hot);
    // A ring at every joint beyond its limits: the link it moves may be
    // hidden in its neighbours (J5), the ring is not.
    for (int i = 0; i < 6; i++)
        if (out[static_cast<size_t>(i)])
            append_geometry(&m.hot, tars::kin::joint_ring(m.robot, qp, i + 1));
    m.items.clear();
    if (m.opt.phantom) {
        m.actual = tars::kin::arm_geometry(m.robot, q, gripper);
        m.items.push_back({&m.actual, m.actual_style});
    }
    auto add = [&](const tars::SceneGeometry &g, const tars::render::DrawStyle &s) {
        if (!g.cylinders.empty() || !g.boxes.empty() || !g.spheres.empty())
            m.items.push_back({&g, s});
    };
    add(m.phantom, m.phantom_style);
    add(m.hot, m.hot_style);
    add(m.opt.scene, m.scene_style);
    add(m.opt.plan_ghosts, m.ghost_style);
    add(m.opt.plan_ghosts_hot, m.ghost_hot_style);
    add(m.opt.plan_trail, m.trail_style);
    add(m.opt.plan_trail_hot, m.trail_hot_style);

    if (m.right && !m.occ && draw[0] && draw[1]) {
        // Both eyes at once: the render is most of a pair's time, and the
        // two are independent (the same items, read only until wait()
        // returns). Not with occlusion, which needs both eyes' overlays
        // between the render and the blend. Each eye is blended on its thread as soon as it is
        // rendered; rendered_us is when the later of the two was.
        m.right->post(&m.cam[1], &m.items, &m.overlay[1], frames[1]);
        bool left_ok = m.renderer->draw(m.cam[0], m.items, &m.overlay[0], err);
        int64_t left_us = tars_mono_us();
        left_ok = left_ok && tars::render::composite(*frames[0], m.overlay[0], err);
        std::string right_err;
        int64_t right_us = 0;
        bool right_ok = m.right->wait(&right_err, &right_us);
        if (!left_ok)
            return false;
        if (!right_ok) {
            *err = right_err;
            return false;
        }
        if (rendered_us)
            *rendered_us = std::max(left_us, right_us);
        remember(true);
        return true;
    }
    for (int e = 0; e < 2; e++)
        if (draw[size_t(e)] && !m.renderer->draw(m.cam[e], m.items, &m.overlay[e], err))
            return false;
    if (m.occ) {
        // The whole phantom (its highlighted links too) against real depth;
        // the actual arm hides it by its model (the renderer's depth test).
        m.phantom_all = m.phantom;
        auto append = [](auto &to, const auto &from) {
            to.insert(to.end(), from.begin(), from.end());
        };
        append(m.phantom_all.cylinders, m.hot.cylinders);
        append(m.phantom_all.boxes, m.hot.boxes);
        append(m.phantom_all.spheres, m.hot.spheres);
        const tars::SceneGeometry *at_depth = nullptr;
        if (m.depth && m.depth->has_joints) {
            tars::kin::JointVector qd;
            for (int i = 0; i < 6; i++)
                qd[i] = m.depth->joints[i];
            if (m.opt.phantom && qd == q) {
                // The arm has not moved since the depth pair: the same
                // geometry, and Occlusion casts it once for both uses.
                at_depth = &m.actual;
            } else {
                m.arm_at_depth = tars::kin::arm_geometry(m.robot, qd, gripper);
                at_depth = &m.arm_at_depth;
            }
        }
        // The two eyes at once (Occlusion keeps its state per eye): the
        // ray casts are most of it, 11-17 ms an eye (docs/stereo.md).
        auto occlude = [&](int e) {
            m.occ->update(e, m.cam[e], m.phantom_all, m.opt.phantom ? &m.actual : nullptr,
                          m.depth ? &m.depth->z[e] : nullptr, at_depth, frames[e]);
            m.occ->apply(e, &m.overlay[e]);
        };
        if (draw[0] && draw[1]) {
            auto right = std::async(std::launch::async, occlude, 1);
            occlude(0);
            right.get();
        } else if (draw[0] || draw[1]) {
            occlude(draw[0] ? 0 : 1);
        }
    }
    // Both eyes rendered before either is blended, so the render and the
    // composite stages can be timed apart (docs/latency.md).
    if (rendered_us)
        *rendered_us = tars_mono_us();
    if (!composite_shown(draw, frames, m.overlay, err))
        return false;
    remember(!m.occ);
    return true;
}

long StereoOverlay::reused() const
{
    return impl_->reused;
}

const tars::kin::CollisionResult &StereoOverlay::last_collision() const
{
    return impl_->last_collision;
}

bool StereoOverlay::set_phantom(const std::optional<tars::kin::JointVector> &q,
                                std::optional<double> gripper, std::string *err)
{
    if (q && !q->allFinite()) {
        *err = "phantom joint angles are not finite numbers";
        return false;
    }
    if (gripper && !std::isfinite(*gripper)) {
        *err = "phantom gripper opening is not a finite number";
        return false;
    }
    const bool same_q =
        q.has_value() == impl_->opt.phantom.has_value() && (!q || *q == *impl_->opt.phantom);
    if (!same_q || gripper != impl_->phantom_gripper)
        impl_->drawn = false; // called every pair by the window: only a change redraws
    impl_->opt.phantom = q;
    impl_->phantom_gripper = gripper;
    return true;
}

void StereoOverlay::set_plan(tars::SceneGeometry ghosts, tars::SceneGeometry ghosts_hot,
                             tars::SceneGeometry trail, tars::SceneGeometry trail_hot)
{
    impl_->drawn = false;
    impl_->opt.plan_trail_hot = std::move(trail_hot);
    impl_->opt.plan_ghosts = std::move(ghosts);
    impl_->opt.plan_ghosts_hot = std::move(ghosts_hot);
    impl_->opt.plan_trail = std::move(trail);
}

void StereoOverlay::set_eyes(const std::array<bool, 2> &eyes)
{
    impl_->drawn = false;
    impl_->opt.eyes = eyes;
}

void StereoOverlay::set_occlusion(tars::depth::Occlusion *occ, const tars::depth::DepthFrame *depth)
{
    if (occ != impl_->occ)
        impl_->drawn = false;
    impl_->occ = occ;
    impl_->depth = depth;
}

void StereoOverlay::set_camera_poses(const Eigen::Isometry3d &left_T_camera_base,
                                     const Eigen::Isometry3d &right_T_camera_base)
{
    impl_->drawn = false;
    impl_->cam[0].T_camera_base = left_T_camera_base;
    impl_->cam[1].T_camera_base = right_T_camera_base;
}

} // namespace tars::client
