// The plan the operator authors: waypoints (q, t, gripper) in the order the
// arm will visit them, timed from a speed percentage of the joint limits, and
// their round trip through tars-plan's file format (docs/safety.md, "Plan
// files") and the shared C plan_t that validation and plan_sample take.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "kin/robot_model.hpp"
#include "plan.h" // C, the plan code both server and client use

namespace tars::op
{

struct Waypoint {
    tars::kin::JointVector q = tars::kin::JointVector::Zero();
    double t = 0;       // s from plan start
    double gripper = 0; // 0 closed .. 1 open
};

struct PlanDeleter {
    void operator()(plan_t *p) const
    {
        plan_destroy(p);
    }
};
using PlanPtr = std::unique_ptr<plan_t, PlanDeleter>;

// The time a move from a to b takes at `speed_pct` % of every joint's
// velocity and acceleration limit along the plan's interpolation (a cubic
// with zero end velocities peaks at 1.5x the mean velocity and 6 dq / T^2
// acceleration), rounded up to 10 ms, at least 0.1 s.
double segment_time(const tars::kin::RobotModel &robot, const tars::kin::JointVector &a,
                    const tars::kin::JointVector &b, double speed_pct);

struct PlanDoc {
    std::string robot = "puma560";
    int64_t plan_id = 0;
    std::vector<Waypoint> points;

    // A C plan_t of these points (6 joints), or null when empty.
    PlanPtr to_plan() const;
    // Replaces the points with those of p (6 joints).
    bool from_plan(const plan_t &p, std::string *err);
};

// Writes the plan in tars-plan's YAML (every number with 17 significant
// digits, so it loads back bit for bit). Written to PATH.tmp and renamed.
bool save_plan_doc(const PlanDoc &doc, const std::string &path, std::string *err);
// tars::plan::load_plan_file's strict parser; *doc untouched on error.
bool load_plan_doc(const std::string &path, PlanDoc *doc, std::string *err);

} // namespace tars::op
