// Inverse kinematics. The closed form covers PUMA-type arms (IkStructure::
// kPumaType: shoulder with offset, elbow parallel to the shoulder pitch,
// spherical wrist); ik_numeric() covers any 6R chain and refines.
//
// All poses are T_base_tool (base and tool transforms applied). Nothing here
// returns NaN: singular cases take a defined value (documented below) and
// poses out of reach give IkStatus::kUnreachable.
#pragma once

#include "kin/robot_model.hpp"

#include <array>
#include <cstdint>
#include <optional>
#include <string>

namespace tars::kin
{

// Branch bits. Definitions (docs/kinematics.md):
//   arm left   positive q2 would move the wrist centre down (Lee's LEFT arm)
//   elbow down the elbow lies below the shoulder-to-wrist-centre line
//   wrist flip sin(theta5) < 0
// Solutions come ordered by branch number = arm*4 + elbow*2 + flip.
enum : uint8_t { kBranchArmLeft = 4, kBranchElbowDown = 2, kBranchWristFlip = 1 };

// "right/up/noflip" etc.
std::string branch_name(uint8_t branch);

struct IkSolution {
    JointVector q = JointVector::Zero();
    uint8_t branch = 0;
};

enum class IkStatus {
    kOk,            // at least one solution
    kUnreachable,   // no configuration reaches the pose (ignoring limits)
    kOutsideLimits, // reachable, but every branch violates a joint limit
    kNoClosedForm,  // the model is not PUMA-type; use ik_numeric()
    kInvalidInput,  // non-finite pose or reference
};
const char *ik_status_name(IkStatus s);

struct IkResult {
    IkStatus status = IkStatus::kUnreachable;
    int count = 0;
    std::array<IkSolution, 8> solutions{}; // [0, count) valid, ordered by branch
};

struct IkOptions {
    // Drop branches outside the joint limits and wrap each angle into its
    // limit range (the representative nearest q_ref); when false every angle
    // is only brought to the 2*pi representative nearest q_ref.
    bool apply_limits = true;
};

// All closed-form branches. q_ref resolves the free angles at singularities
// (theta1 on the shoulder axis, theta4 at theta5 = 0) and picks the 2*pi
// representative of every angle, for continuity (thesis §3.3.4).
IkResult ik_analytic(const RobotModel &m, const Eigen::Isometry3d &T_base_tool,
                     const JointVector &q_ref, const IkOptions &opt = {});

// Index into r.solutions of the solution nearest q (sum of squared joint
// differences), or -1 when r has none.
int nearest_solution(const IkResult &r, const JointVector &q);

struct NumericIkOptions {
    int max_iterations = 200;
    double tolerance = 1e-10; // on |position error| (m) + |rotation error| (rad)
    double max_step = 0.25;   // rad per iteration and joint: keeps DLS on one branch
    bool apply_limits = true; // project every iterate into the joint limits
};

struct NumericIkResult {
    JointVector q = JointVector::Zero();
    bool converged = false;
    int iterations = 0;
    double position_error = 0; // m
    double rotation_error = 0; // rad
};

// Damped least squares (Levenberg-Marquardt with adaptive damping) from q_seed.
NumericIkResult ik_numeric(const RobotModel &m, const Eigen::Isometry3d &T_base_tool,
                           const JointVector &q_seed, const NumericIkOptions &opt = {});

// The one configuration to move to: the closed-form branch nearest q_current
// for PUMA-type models, ik_numeric() seeded at q_current otherwise.
// Returns nullopt with *status set when there is none.
std::optional<JointVector> solve_ik(const RobotModel &m, const Eigen::Isometry3d &T_base_tool,
                                    const JointVector &q_current, IkStatus *status = nullptr);

} // namespace tars::kin
