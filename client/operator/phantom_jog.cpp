#include "phantom_jog.hpp"

#include <cmath>
#include <cstdio>

#include "kin/forward.hpp"
#include "kin/ik.hpp"
#include "kin/jacobian.hpp"

namespace tars::op
{
namespace
{

constexpr double kDeg = 180.0 / M_PI;

JogOutcome refused(const tars::kin::JointVector &q, std::string why)
{
    JogOutcome o;
    o.q = q;
    o.message = std::move(why);
    return o;
}

std::string limit_message(const tars::kin::RobotModel &m, const tars::kin::JointVector &target,
                          int j, const char *what)
{
    char b[200];
    std::snprintf(b, sizeof b,
                  "%s refused: J%d would be %.1f deg, outside its limits "
                  "[%.1f, %.1f] deg",
                  what, j + 1, target[j] * kDeg, m.limits(j).min * kDeg, m.limits(j).max * kDeg);
    return b;
}

} // namespace

const char *frame_name(tars::kin::JogFrame f)
{
    switch (f) {
    case tars::kin::JogFrame::kBase:
        return "BASE";
    case tars::kin::JogFrame::kWrist:
        return "WRIST";
    case tars::kin::JogFrame::kTool:
        return "TOOL";
    }
    return "?";
}

bool branch_of(const tars::kin::RobotModel &m, const tars::kin::JointVector &q, uint8_t *branch)
{
    if (m.ik_structure() != tars::kin::IkStructure::kPumaType)
        return false;
    tars::kin::IkOptions opt;
    opt.apply_limits = false;
    auto r = tars::kin::ik_analytic(m, tars::kin::tool_pose(m, q), q, opt);
    int k = tars::kin::nearest_solution(r, q);
    if (k < 0)
        return false;
    *branch = r.solutions[static_cast<size_t>(k)].branch;
    return true;
}

std::string branch_label(const tars::kin::RobotModel &m, const tars::kin::JointVector &q)
{
    uint8_t b = 0;
    return branch_of(m, q, &b) ? tars::kin::branch_name(b) : std::string("numeric");
}

JogOutcome jog_joint(const tars::kin::RobotModel &m, const tars::kin::JointVector &q, int joint,
                     double delta_rad)
{
    if (joint < 0 || joint > 5 || !std::isfinite(delta_rad))
        return refused(q, "invalid joint move");
    tars::kin::JointVector dq = tars::kin::JointVector::Zero();
    dq[joint] = delta_rad;
    auto r = tars::kin::move_joint_increment(m, q, dq);
    char what[64];
    std::snprintf(what, sizeof what, "J%d %+.2f deg", joint + 1, delta_rad * kDeg);
    if (r.status == tars::kin::MoveStatus::kJointLimit)
        return refused(q, limit_message(m, q + dq, r.joint, what));
    if (r.status != tars::kin::MoveStatus::kOk)
        return refused(q, std::string(what) + " refused: " + tars::kin::move_status_name(r.status));
    JogOutcome o;
    o.ok = true;
    o.q = r.q;
    return o;
}

JogOutcome jog_cartesian(const tars::kin::RobotModel &m, const tars::kin::JointVector &q, int axis,
                         double dX_m, double rot_rad, tars::kin::JogFrame frame,
                         const SingularityGuard &guard)
{
    if (axis < 0 || axis > 2)
        return refused(q, "invalid axis");
    static const char *axes = "XYZ";
    char what[96];
    if (dX_m != 0)
        std::snprintf(what, sizeof what, "%s %c %+.1f mm", frame_name(frame), axes[axis],
                      dX_m * 1000);
    else
        std::snprintf(what, sizeof what, "%s rotate %c %+.2f deg", frame_name(frame), axes[axis],
                      rot_rad * kDeg);
    Eigen::Vector3d dX = Eigen::Vector3d::Zero();
    dX[axis] = dX_m;
    Eigen::Matrix3d dM = Eigen::AngleAxisd(rot_rad, Eigen::Vector3d::Unit(axis)).toRotationMatrix();
    auto r = tars::kin::move_cartesian_increment(m, q, dX, dM, frame);
    using S = tars::kin::MoveStatus;
    switch (r.status) {
    case S::kOk:
        break;
    case S::kJointLimit:
        return refused(q,
                       std::string(what) + " refused: " +
                           (r.joint >= 0 ? "J" + std::to_string(r.joint + 1) +
                                               " would leave "
                                               "its limits"
                                         : std::string("every IK branch leaves the joint limits")));
    case S::kBranchJump: {
        char b[200];
        std::snprintf(b, sizeof b, "%s refused: singular (J%d would jump more than %.0f deg)", what,
                      r.joint + 1, tars::kin::JogOptions().max_joint_jump * kDeg);
        return refused(q, b);
    }
    default:
        return refused(q, std::string(what) + " refused: " + tars::kin::move_status_name(r.status));
    }
    uint8_t b0 = 0, b1 = 0;
    if (branch_of(m, q, &b0) && branch_of(m, r.q, &b1) && b0 != b1)
        return refused(q, std::string(what) + " refused: would cross a singularity (IK branch " +
                              tars::kin::branch_name(b0) + " -> " + tars::kin::branch_name(b1) +
                              ")");
    const auto s0 = tars::kin::singularity_measures(m, q);
    const auto s1 = tars::kin::singularity_measures(m, r.q);
    if (s1.analytic) {
        const char *which = nullptr;
        if (s1.wrist < guard.wrist && s1.wrist < s0.wrist)
            which = "wrist (J5 near 0)";
        else if (s1.elbow < guard.elbow && s1.elbow < s0.elbow)
            which = "elbow (arm stretched or folded)";
        else if (s1.shoulder < guard.shoulder && s1.shoulder < s0.shoulder)
            which = "shoulder (wrist centre over the base axis)";
        if (which)
            return refused(q, std::string(what) + " refused: singular " + which);
    }
    JogOutcome o;
    o.ok = true;
    o.q = r.q;
    return o;
}

JogOutcome cycle_branch(const tars::kin::RobotModel &m, const tars::kin::JointVector &q)
{
    uint8_t cur = 0;
    if (!branch_of(m, q, &cur))
        return refused(q, "this arm has no closed-form IK branches to cycle");
    auto r = tars::kin::ik_analytic(m, tars::kin::tool_pose(m, q), q);
    if (r.status != tars::kin::IkStatus::kOk || r.count == 0)
        return refused(q, "no IK branch of this pose lies within the joint limits");
    // The first valid branch after the current one, in branch order.
    int pick = -1;
    for (int k = 0; k < r.count; k++)
        if (r.solutions[static_cast<size_t>(k)].branch > cur) {
            pick = k;
            break;
        }
    if (pick < 0)
        pick = 0;
    const auto &s = r.solutions[static_cast<size_t>(pick)];
    if (s.branch == cur)
        return refused(q, "no other IK branch of this pose lies within the joint limits");
    JogOutcome o;
    o.ok = true;
    o.q = s.q;
    o.message =
        "IK branch " + tars::kin::branch_name(cur) + " -> " + tars::kin::branch_name(s.branch);
    return o;
}

} // namespace tars::op
