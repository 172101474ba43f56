// A plan drawn into the overlay: each waypoint as a ghost arm, and the
// flange's path along the EXACT interpolation the server executes
// (server/plan/plan.h, plan_sample) as a trail of thin cylinders. Roles and
// colours: docs/rendering.md ("Plan ghost and trail").
#pragma once

#include <string>
#include <vector>

#include "kin/collision.hpp"
#include "kin/robot_model.hpp"
#include "plan.h" // C, proto/plan (the server's own code)
#include "scene/primitives.hpp"

namespace tars::client
{

// Mask id of the trail's primitives (scene objects use 8..255 too; the
// client writes no mask, and the ghosts keep the link ids 1..7).
constexpr uint8_t kMaskTrail = 255;

struct PlanOverlayOptions {
    double trail_radius = 0.006; // m: thin, but ~3 px across at 2 m (f = 500 px)
    double max_step_s = 0.02;    // trail sample spacing in plan time
    int max_samples = 2000;      // cap on trail points for long plans
};

struct PlanGhost {
    std::vector<tars::kin::JointVector> waypoint_q; // one ghost per waypoint
    std::vector<double> waypoint_gripper;
    std::vector<double> trail_t;                                // plan time of each trail point
    std::vector<Eigen::Vector3d> trail_points;                  // flange origin (base frame)
    tars::SceneGeometry ghosts;                                 // all ghost arms, link ids 1..7
    tars::SceneGeometry ghosts_hot;                             // their colliding links (see below)
    std::vector<tars::kin::CollisionResult> waypoint_collision; // per waypoint, if tested
    tars::SceneGeometry trail;      // cylinders + a sphere per waypoint, kMaskTrail
    std::vector<int> trail_segment; // per trail cylinder: its segment k (waypoint k -> k+1)
    tars::SceneGeometry trail_hot;  // the trail of failing segments (mark_plan_problems)
};

// Builds the ghosts and trail of a validated-shape plan (6 joints, >= 1
// point, strictly increasing t). The plan's `robot` must name `robot`.
// False + *err (naming the plan's field) otherwise.
bool make_plan_ghost(const plan_t *p, const tars::kin::RobotModel &robot,
                     const PlanOverlayOptions &opt, PlanGhost *out, std::string *err);

// Tests every waypoint's arm against `scene` (and itself) and moves the
// colliding links of each ghost from ghosts to ghosts_hot; fills
// waypoint_collision. Returns the number of waypoints with a collision.
int highlight_ghost_collisions(const tars::kin::CollisionChecker &cc,
                               const tars::kin::RobotModel &robot, const tars::SceneGeometry &scene,
                               PlanGhost *g);

// The plan check's verdict drawn (docs/operator.md, "Authoring, preview and
// checks"): the trail of every segment k with segment_fails[k] moves to
// trail_hot (drawn red); on every ghost the links of joints beyond their
// limits, with a ring at each such joint (kin::joint_ring), move to
// ghosts_hot; with start_wrong (the plan does not start where the arm is)
// the whole first ghost does. Keeps highlight_ghost_collisions' red links.
// Call once, on a ghost fresh from make_plan_ghost.
void mark_plan_problems(const tars::kin::RobotModel &robot, const std::vector<bool> &segment_fails,
                        bool start_wrong, PlanGhost *g);

// Loads PATH with tars::plan::load_plan_file (errors name file:line and the
// field) and builds its ghost. Errors are prefixed with PATH.
bool load_plan_ghost(const std::string &path, const tars::kin::RobotModel &robot,
                     const PlanOverlayOptions &opt, PlanGhost *out, std::string *err);

} // namespace tars::client
