// Moving the phantom (thesis §3.7, Table 3.1) with the operator's safety
// rules on top of kin/jog: a move that would leave a joint's limits, reach
// into a singularity or change the IK branch is REFUSED with a message that
// says which joint and by how much; nothing is ever clamped. The IK branch is
// kept through Cartesian moves and changed only on request (cycle_branch).
#pragma once

#include <cstdint>
#include <string>

#include "kin/jog.hpp"
#include "kin/robot_model.hpp"

namespace tars::op
{

struct JogOutcome {
    bool ok = false;
    tars::kin::JointVector q =
        tars::kin::JointVector::Zero(); // the new pose (the old one if refused)
    std::string message;                // why refused, or what changed (branch cycling)
};

struct SingularityGuard {
    // Refuse a Cartesian move whose target is this close to a singularity
    // and closer than the start (moving away from one is always allowed).
    double wrist = 0.02;    // |sin theta5|
    double elbow = 0.02;    // |sin psi|
    double shoulder = 0.01; // m
};

// The closed-form branch of q (ik.hpp's bits); false when the model has no
// closed form (numeric IK: no branches to keep).
bool branch_of(const tars::kin::RobotModel &m, const tars::kin::JointVector &q, uint8_t *branch);
// "right/up/noflip", or "numeric" for models without a closed form.
std::string branch_label(const tars::kin::RobotModel &m, const tars::kin::JointVector &q);

JogOutcome jog_joint(const tars::kin::RobotModel &m, const tars::kin::JointVector &q, int joint,
                     double delta_rad);
// dX (m) along, and rotation (rad) about, `axis` (0 x, 1 y, 2 z) of `frame`.
JogOutcome jog_cartesian(const tars::kin::RobotModel &m, const tars::kin::JointVector &q, int axis,
                         double dX_m, double rot_rad, tars::kin::JogFrame frame,
                         const SingularityGuard &guard = {});
// The same tool pose on the next valid branch (in branch order, wrapping).
JogOutcome cycle_branch(const tars::kin::RobotModel &m, const tars::kin::JointVector &q);

const char *frame_name(tars::kin::JogFrame f); // "BASE", "WRIST", "TOOL"

} // namespace tars::op
