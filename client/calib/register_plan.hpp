// Arm poses for tars-calib register and the plan that visits them: each
// pose is reached with zero velocity and held for a dwell (two waypoints at
// the same q), inside the joint limits and the server's workspace box,
// checked with the server's own validator (plan_validate) before sending.
#pragma once

#include "calib/flange_marker.hpp"
#include "calib/register_solve.hpp"
#include "kin/robot_model.hpp"

#include "plan.h"

#include <Eigen/Geometry>

#include <memory>
#include <string>
#include <vector>

namespace tars::calib
{

struct PlanOptions {
    // The flange positions are spread around `centre` (base frame, m) by up
    // to `spread` per axis.
    Eigen::Vector3d centre{0.45, 0.0, 0.75};
    Eigen::Vector3d spread{0.2, 0.2, 0.15};
    double max_tilt_deg = 25; // of the marker's normal away from the camera
    double max_roll_deg = 60; // about the line of sight
    double dwell_s = 1.5;     // held at each pose for capture
    // Every joint's peak speed and acceleration, as a fraction of its limit
    // (register_plan.cpp's segment_time says why the survey is this slow).
    // 0.12: in the filmed lab at load 7, 25 % still saw FOLLOWING_ERROR
    // (a late state: J4 0.157 rad behind) on a loaded 2-core machine.
    double speed_fraction = 0.12;
    unsigned seed = 1;
};

struct PlanDeleter {
    void operator()(plan_t *p) const
    {
        plan_destroy(p);
    }
};
using PlanPtr = std::unique_ptr<plan_t, PlanDeleter>;

struct PlannedPoses {
    std::vector<kin::JointVector> q; // the stops, in order
    PlanPtr plan;                    // start -> stop 1 (dwell) -> ... -> start
    std::vector<double> dwell_start; // plan time of the arrival at each stop
};

// The flange orientation whose marker faces `toward` (a point in the base
// frame) from flange position p, tilted by `tilt` rad about `tilt_axis`
// (perpendicular to the line of sight) and rolled by `roll` rad about it.
Eigen::Isometry3d facing_pose(const FlangeMarker &m, const Eigen::Vector3d &p,
                              const Eigen::Vector3d &toward, double tilt,
                              const Eigen::Vector3d &tilt_axis, double roll);

// Survey: stops at `centre` with the marker turned to 8 azimuths (15 deg up),
// to find where the cameras are before their poses are known.
bool plan_survey(const kin::RobotModel &robot, const kin::JointVector &start, const FlangeMarker &m,
                 const PlanOptions &o, PlannedPoses *out, std::string *err);

// n stops whose marker is predicted to be fully in view of both cameras
// (estimated poses est[0], est[1]) and tilted/rolled for a well-conditioned
// hand-eye solve.
bool plan_registration(const kin::RobotModel &robot, const kin::JointVector &start,
                       const FlangeMarker &m, const RegCamera cams[2],
                       const Eigen::Isometry3d est_camera_base[2], int n, const PlanOptions &o,
                       PlannedPoses *out, std::string *err);

} // namespace tars::calib
