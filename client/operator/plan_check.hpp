// The plan checked as the server will check it, plus what only the client
// can see: the whole plan through the shared plan_validate (limits, velocity
// and acceleration, workspace box, start state), each segment on its own
// through the same rules, and the arm along each segment's plan_sample
// interpolation against the scene and itself (kin/collision). Send is
// allowed only when all of it passes.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "kin/collision.hpp"
#include "plan_doc.hpp"
#include "scene/primitives.hpp"

namespace tars::op
{

struct SegmentCheck {
    bool ok = true;
    std::string problem; // "VELOCITY: ...", "collision: link 3 with scene at t = 1.20 s"
};

struct PlanCheck {
    bool ok = false;     // the whole plan passes: Send may be enabled
    std::string summary; // one line: "ok: 4 waypoints, 6.20 s" or the first problem
    plan_code_t code = PLAN_OK;
    std::vector<SegmentCheck> segments; // [k]: waypoint k -> k+1
};

// q_measured: the arm's pose now (the server's start-state rule), or
// nullopt to check offline. Collision samples: every 50 ms of plan time.
PlanCheck check_plan(const PlanDoc &doc, const tars::kin::RobotModel &robot,
                     const tars::kin::CollisionChecker &cc, const tars::SceneGeometry &scene,
                     const std::optional<tars::kin::JointVector> &q_measured);

// What a failing check says, one line each: "plan check FAILS: <summary>",
// then "plan check: segment k (waypoint k -> k+1) drawn red: <problem>" per
// failing segment. Empty when the plan passes.
std::vector<std::string> check_failure_lines(const PlanCheck &c);

} // namespace tars::op
