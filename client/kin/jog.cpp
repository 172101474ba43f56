// Motion commands (thesis §3.7.1 joint space, §3.7.2 Cartesian space).
#include "kin/jog.hpp"

#include "kin/forward.hpp"

#include <algorithm>
#include <cmath>

namespace tars::kin
{
namespace
{

MoveResult refuse(MoveStatus s, const JointVector &q, int joint = -1)
{
    MoveResult r;
    r.status = s;
    r.q = q;
    r.joint = joint;
    return r;
}

MoveStatus from_ik(IkStatus s)
{
    switch (s) {
    case IkStatus::kOutsideLimits:
        return MoveStatus::kJointLimit;
    case IkStatus::kInvalidInput:
        return MoveStatus::kInvalidInput;
    default:
        return MoveStatus::kUnreachable;
    }
}

bool is_rotation(const Eigen::Matrix3d &R)
{
    return R.allFinite() && (R.transpose() * R - Eigen::Matrix3d::Identity()).norm() < 1e-6 &&
           R.determinant() > 0;
}

} // namespace

const char *move_status_name(MoveStatus s)
{
    switch (s) {
    case MoveStatus::kOk:
        return "ok";
    case MoveStatus::kJointLimit:
        return "joint limit";
    case MoveStatus::kUnreachable:
        return "unreachable";
    case MoveStatus::kBranchJump:
        return "singular: joint jump too large";
    case MoveStatus::kInvalidInput:
        return "invalid input";
    }
    return "?";
}

MoveResult move_joint_absolute(const RobotModel &m, const JointVector &q_current,
                               const JointVector &q_target)
{
    if (!q_target.allFinite())
        return refuse(MoveStatus::kInvalidInput, q_current);
    const int bad = m.first_violated_joint(q_target);
    if (bad >= 0)
        return refuse(MoveStatus::kJointLimit, q_current, bad);
    MoveResult r;
    r.q = q_target;
    return r;
}

MoveResult move_joint_increment(const RobotModel &m, const JointVector &q_current,
                                const JointVector &dq)
{
    if (!dq.allFinite() || !q_current.allFinite())
        return refuse(MoveStatus::kInvalidInput, q_current);
    return move_joint_absolute(m, q_current, q_current + dq);
}

MoveResult move_pose_absolute(const RobotModel &m, const JointVector &q_current,
                              const Eigen::Isometry3d &T_base_tool)
{
    IkStatus st = IkStatus::kOk;
    auto q = solve_ik(m, T_base_tool, q_current, &st);
    if (!q)
        return refuse(from_ik(st), q_current);
    MoveResult r;
    r.q = *q;
    return r;
}

MoveResult move_cartesian_increment(const RobotModel &m, const JointVector &q_current,
                                    const Eigen::Vector3d &dX, const Eigen::Matrix3d &dM,
                                    JogFrame frame, const JogOptions &opt)
{
    if (!dX.allFinite() || !is_rotation(dM) || !q_current.allFinite())
        return refuse(MoveStatus::kInvalidInput, q_current);
    const Eigen::Isometry3d T_base_6 = flange_pose(m, q_current);
    const Eigen::Isometry3d T_base_tool = T_base_6 * m.T_flange_tool();
    const Eigen::Matrix3d R = T_base_tool.linear();
    Eigen::Isometry3d target = T_base_tool;
    switch (frame) {
    case JogFrame::kBase:
        target.translation() += dX;
        target.linear() = dM * R;
        break;
    case JogFrame::kTool:
        target.translation() += R * dX;
        target.linear() = R * dM;
        break;
    case JogFrame::kWrist: {
        // Rotate the flange about its own axes through the wrist centre
        // (= origin of frame 4 for PUMA-type arms, the flange otherwise).
        const auto f = link_frames(m, q_current);
        const Eigen::Vector3d c = m.ik_structure() == IkStructure::kPumaType
                                      ? f[4].translation()
                                      : T_base_6.translation();
        const Eigen::Matrix3d R6 = T_base_6.linear();
        const Eigen::Matrix3d dM_base = R6 * dM * R6.transpose();
        Eigen::Isometry3d T6_new;
        T6_new.setIdentity();
        T6_new.linear() = dM_base * R6;
        T6_new.translation() = c + dM_base * (T_base_6.translation() - c) + R6 * dX;
        target = T6_new * m.T_flange_tool();
        break;
    }
    }
    IkStatus st = IkStatus::kOk;
    auto q = solve_ik(m, target, q_current, &st);
    if (!q)
        return refuse(from_ik(st), q_current);
    const JointVector step = (*q - q_current).cwiseAbs();
    int worst = 0;
    step.maxCoeff(&worst);
    if (step[worst] > opt.max_joint_jump)
        return refuse(MoveStatus::kBranchJump, q_current, worst);
    MoveResult r;
    r.q = *q;
    return r;
}

double gripper_increment(double opening, double delta)
{
    if (!std::isfinite(opening))
        opening = 0.0;
    if (!std::isfinite(delta))
        delta = 0.0;
    return std::clamp(opening + delta, 0.0, 1.0);
}

} // namespace tars::kin
