// Motion commands of the phantom arm (thesis §3.7): joint increments and
// absolute joint targets, Cartesian increments (dX, dM) in one of three
// reference frames, absolute pose targets, gripper open/close. Each command
// maps a current state to a new one or refuses with a reason; a refused
// command never changes the state (the caller keeps q_current).
#pragma once

#include "kin/ik.hpp"
#include "kin/robot_model.hpp"

namespace tars::kin
{

enum class JogFrame {
    kBase,  // dX along base axes; dM rotates the tool about base axes, through the tool point
    kWrist, // dX along flange axes; dM rotates about the flange axes through the
            // wrist centre, so a pure rotation moves only joints 4-6
    kTool,  // dX along tool axes; dM rotates about the tool axes through the tool point
};

enum class MoveStatus {
    kOk,
    kJointLimit,   // the target lies outside a joint's limits (see MoveResult::joint)
    kUnreachable,  // no configuration reaches the pose
    kBranchJump,   // reachable only by a jump larger than JogOptions::max_joint_jump
    kInvalidInput, // non-finite command
};
const char *move_status_name(MoveStatus s);

struct MoveResult {
    MoveStatus status = MoveStatus::kOk;
    JointVector q = JointVector::Zero(); // new configuration (q_current when refused)
    int joint = -1;                      // offending joint index for kJointLimit / kBranchJump
};

struct JogOptions {
    // A Cartesian increment is refused when the nearest IK solution moves a
    // joint more than this (rad): near a singularity a tiny dX demands a
    // large joint motion, and the operator must see that, not a spinning wrist.
    double max_joint_jump = 0.5;
};

MoveResult move_joint_increment(const RobotModel &m, const JointVector &q_current,
                                const JointVector &dq);
MoveResult move_joint_absolute(const RobotModel &m, const JointVector &q_current,
                               const JointVector &q_target);
// dM must be a rotation matrix (checked: orthonormal, det +1, to 1e-6).
MoveResult move_cartesian_increment(const RobotModel &m, const JointVector &q_current,
                                    const Eigen::Vector3d &dX, const Eigen::Matrix3d &dM,
                                    JogFrame frame, const JogOptions &opt = {});
// Absolute target T_base_tool: the IK branch nearest q_current, no jump limit.
MoveResult move_pose_absolute(const RobotModel &m, const JointVector &q_current,
                              const Eigen::Isometry3d &T_base_tool);

// Gripper opening in [0, 1] (0 closed): open/close commands and increments.
inline double gripper_open()
{
    return 1.0;
}
inline double gripper_close()
{
    return 0.0;
}
double gripper_increment(double opening, double delta);

} // namespace tars::kin
