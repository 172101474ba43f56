// Forward kinematics of the standard-DH chain or of a generic (URDF) chain.
// Frames are named in the Pinocchio/Sophus habit: T_a_b maps coordinates in
// frame b to frame a.
//   base   the robot's mounting frame (what the base transform is relative to)
//   0..6   standard DH frames; frame i moves with link i, 6 is the flange.
//          Generic chain: frame 0 = T_base_0, frame i = frame of joint i after
//          its rotation (its child link's frame with the fixed joints before
//          joint i+1 folded in), 6 is the flange
//   tool   the tool centre point, T_6_tool = the model's tool transform
#pragma once

#include "kin/robot_model.hpp"

#include <array>

namespace tars::kin
{

// T_{i-1,i}(q_i) for joint i = 0..5 (row index, zero-based); for a generic
// chain origin_i * Rot(axis_i, q_i).
Eigen::Isometry3d dh_transform(const RobotModel &m, int joint, double q);

// [0] = T_base_0 (base transform), [i] = T_base_i, frame i of the standard DH
// model after joint i, i = 1..6.
std::array<Eigen::Isometry3d, 7> link_frames(const RobotModel &m, const JointVector &q);

// T_base_6 (base transform applied, tool transform not).
Eigen::Isometry3d flange_pose(const RobotModel &m, const JointVector &q);

// T_base_tool = T_base_6 * T_6_tool.
Eigen::Isometry3d tool_pose(const RobotModel &m, const JointVector &q);

// T_0_6 without the base transform; what the analytic inverse works in.
Eigen::Isometry3d flange_pose_in_frame0(const RobotModel &m, const JointVector &q);

// The textbook product Rz(theta) Tz(d) Tx(a) Rx(alpha) per joint (generic
// chain: origin * AngleAxis(q, axis)), with Eigen's
// generic transform algebra and trig of alpha at every call. Slow; kept as the
// independent cross-check of the fast path and as the benchmark baseline.
Eigen::Isometry3d flange_pose_reference(const RobotModel &m, const JointVector &q);

} // namespace tars::kin
