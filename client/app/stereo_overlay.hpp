// The AR step of the client: the arm at a joint state drawn into both images
// of a stereo pair, each eye with its own calibrated camera, together with
// the scene objects and (optionally) a fixed phantom arm. Roles and colours
// are in docs/rendering.md, "Layouts and HUD".
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>

#include "depth/occlusion.hpp"
#include "depth/stereo_depth.hpp"
#include "kin/collision.hpp"
#include "kin/robot_model.hpp"
#include "render/camera_model.hpp"
#include "render/renderer.hpp"
#include "scene/primitives.hpp"

namespace tars::client
{

struct OverlayOptions {
    int segments = 50; // cylinder segments (thesis: 8, 50, 100)
    bool wireframe = false;
    // A fixed phantom (rad, drawn exactly as given, never clamped into the
    // limits): the actual arm is then drawn in DrawStyle::actual() and the
    // phantom here in DrawStyle::phantom(). Unset: the phantom follows the
    // actual arm and is the only arm drawn (both would cover the same pixels).
    std::optional<tars::kin::JointVector> phantom;
    tars::SceneGeometry scene; // drawn with DrawStyle::scene(); may be empty
    // A plan (plan_ghost.hpp): its waypoints' arms in DrawStyle::ghost()
    // (always wireframe, whatever `wireframe` says) and the flange trail in
    // DrawStyle::trail(). Empty: nothing drawn.
    tars::SceneGeometry plan_ghosts, plan_trail;
    // Collision highlighting (kin/collision.hpp): phantom links closer than
    // the margin to a scene object or (self_collision) to a non-adjacent
    // link are drawn in limit_highlight_style(), like links out of limits.
    bool collisions = true;
    tars::kin::CollisionOptions collision;
    // Ghost links that collide (plan_ghost.hpp, highlight_ghost_collisions):
    // drawn as ghosts in the highlight colour.
    tars::SceneGeometry plan_ghosts_hot;
    // The trail of failing plan segments (plan_ghost.hpp, mark_plan_problems):
    // drawn like the trail, in the highlight colour.
    tars::SceneGeometry plan_trail_hot;
    std::string gl = "osmesa"; // GL backend: osmesa, egl or auto (render::make_gl_context)
    // The right eye rendered on a thread of its own (eye_worker.hpp), at the
    // same time as the left on the calling thread: the same pixels, about
    // half the time of a pair on 2 cores (docs/performance.md). false: both
    // on the calling thread, one after the other (one GL context less).
    bool parallel_eyes = true;
    // The eyes drawn: {left, right}. An eye not drawn keeps its video as
    // decoded (no render, no blend): the window's one-eye views show one
    // image, and the other eye's overlay would be half the client's render
    // time for nothing (docs/performance.md).
    std::array<bool, 2> eyes{true, true};
};

// Per joint: true when q_i is outside [min_i, max_i] or not finite.
std::array<bool, 6> joints_out_of_limits(const tars::kin::RobotModel &robot,
                                         const tars::kin::JointVector &q);

// The colour of phantom links whose joint is outside its limits: the
// phantom's alpha, red.
tars::render::DrawStyle limit_highlight_style();

// Moves the primitives of every link i with out[i-1] (mask id i) from *g into
// *hot; the gripper (id 7) rides on link 6 and goes with it. Scene ids (>= 8)
// stay. *hot is cleared first.
void split_violating_links(tars::SceneGeometry *g, const std::array<bool, 6> &out,
                           tars::SceneGeometry *hot);

// Appends g's primitives to *to.
void append_geometry(tars::SceneGeometry *to, const tars::SceneGeometry &g);

// Moves every primitive whose mask id i has hot[i] (i = 1..7) from *g to
// *hot (cleared first), keeping their order. Ids >= 8 stay.
void split_links(tars::SceneGeometry *g, const std::array<bool, 8> &hot_ids,
                 tars::SceneGeometry *hot);

class StereoOverlay
{
  public:
    // Null + *err when a camera cannot be set up (GL context, distortion map).
    static std::unique_ptr<StereoOverlay> create(const tars::kin::RobotModel &robot,
                                                 const tars::render::CameraModel &left,
                                                 const tars::render::CameraModel &right,
                                                 const OverlayOptions &opt, std::string *err);
    ~StereoOverlay();

    // Draws the arm at q (gripper 0..1; the actual state), the fixed phantom
    // if any (with the same gripper opening) and the scene over both BGR
    // frames in place, one Renderer::draw per eye. Phantom links whose joint
    // is outside its limits, or that collide (OverlayOptions::collisions),
    // are drawn in limit_highlight_style(). The frames must have their
    // camera's calibrated size. The right eye is drawn on its own thread
    // meanwhile (OverlayOptions::parallel_eyes), and each eye is blended as
    // soon as it is rendered. rendered_us (optional): the CLOCK_MONOTONIC µs
    // when both eyes were rendered (serial: before either is blended;
    // parallel: when the later eye was, before its own blend).
    bool compose(const tars::kin::JointVector &q, double gripper, cv::Mat &left_bgr,
                 cv::Mat &right_bgr, std::string *err, int64_t *rendered_us = nullptr);
    // The phantom's collision test of the last compose() (all false when
    // collisions are off).
    const tars::kin::CollisionResult &last_collision() const;

    // What the operator changes while the client runs (the window's phantom,
    // plan and registration nudges); each takes effect at the next compose().
    // A phantom of nullopt follows the actual arm; its gripper nullopt takes
    // the actual opening. Non-finite joints are refused (false + *err).
    bool set_phantom(const std::optional<tars::kin::JointVector> &q, std::optional<double> gripper,
                     std::string *err);
    void set_plan(tars::SceneGeometry ghosts, tars::SceneGeometry ghosts_hot,
                  tars::SceneGeometry trail, tars::SceneGeometry trail_hot = {});
    // Real objects hide the phantom (depth/occlusion.hpp): from the next
    // compose() on, each eye's phantom pixels are faded where `depth` (the
    // newest depth pair) is nearer. occ null: off. Both must outlive their
    // use (until the next call).
    void set_occlusion(tars::depth::Occlusion *occ, const tars::depth::DepthFrame *depth);
    // T_camera_base of each eye (the calibration times a registration offset).
    void set_camera_poses(const Eigen::Isometry3d &left_T_camera_base,
                          const Eigen::Isometry3d &right_T_camera_base);
    // OverlayOptions::eyes, from the next compose() on.
    void set_eyes(const std::array<bool, 2> &eyes);
    // compose() calls that blended the previous overlays again instead of
    // rendering: the same q and gripper as the call before, no setter called
    // in between, occlusion off (the arm at rest while the operator works
    // on the phantom).
    long reused() const;

  private:
    struct Impl;
    explicit StereoOverlay(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> impl_;
};

} // namespace tars::client
