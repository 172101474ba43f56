// Standard-DH form of a generic 6R chain, for arms loaded from URDF: when the
// chain is PUMA-type its DH form gets the closed-form inverse. Internal to
// client/kin (the URDF loader and the tests use it).
#pragma once

#include "kin/robot_model.hpp"

#include <optional>

namespace tars::kin
{

// The DH table of the chain's joint axes (common normals; the free choices
// documented in docs/kinematics.md), with base and tool transforms taking
// the rest, so that tool_pose() is unchanged. nullopt when the model is not
// a generic chain or the axes are too close to parallel for a well-conditioned
// table. Never fails silently: the caller verifies with dh_reproduces().
std::optional<RobotDescription> chain_dh_table(const RobotModel &chain);

// Largest difference |dp| + |dR|_F of tool_pose() between two models over
// q = 0 and `samples` random configurations within the limits (fixed seed).
double max_tool_pose_difference(const RobotModel &a, const RobotModel &b, int samples);

// The DH model of a generic chain when that model is PUMA-type and reproduces
// the chain's tool pose to 1e-12; nullopt otherwise (keep the chain).
std::optional<RobotModel> puma_dh_equivalent(const RobotModel &chain);

} // namespace tars::kin
