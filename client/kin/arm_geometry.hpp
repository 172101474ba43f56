// Body shapes around the kinematic skeleton, for the renderer's phantom and
// actual arms (thesis §3.4: cylinders between skeleton points).
#pragma once

#include "kin/robot_model.hpp"
#include "scene/primitives.hpp"

namespace tars::kin
{

// Body shapes in the base frame: per link i (id i = 1..6) a cylinder along
// each non-zero DH segment (d_i along z_{i-1}, then a_i along x_i) and a
// sphere (joint housing) at every frame origin 0..6, so every joint origin,
// including the wrist centre, lies strictly inside a solid. Generic chains
// (URDF): per link i a segment from joint i to joint i+1 (the last to the
// flange), first along joint i's axis then across, spheres at every joint
// and at frame 0 and the flange. Gripper boxes
// (id tars::kMaskGripper) at the flange: a palm and two fingers whose inner
// gap is closed_gap + gripper_open * stroke; gripper_open is clamped to
// [0, 1] (0 closed, 1 open) and a NaN counts as closed.
SceneGeometry arm_geometry(const RobotModel &m, const JointVector &q, double gripper_open);

// A ring around joint `joint`'s axis (1..6), centred on the joint, in the
// plane the joint turns in, with mask id `joint`: wider than every body
// housed there, so it shows even where the link the joint moves is hidden
// inside its neighbours (the PUMA's link 5 is only a sphere inside the
// housings of links 4 and 6). The overlay draws it red at a joint beyond its
// limits (docs/rendering.md, "Draw roles").
SceneGeometry joint_ring(const RobotModel &m, const JointVector &q, int joint);

} // namespace tars::kin
