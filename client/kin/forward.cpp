// Forward kinematics. The fast path multiplies 3x4 blocks by hand: the DH
// matrix has a fixed sparsity (last row 0 sa ca d) that Eigen's generic
// Isometry product cannot exploit, and the renderer calls this per frame for
// two arms, the IK per candidate branch.
#include "kin/forward.hpp"

#include <cmath>

namespace tars::kin
{
namespace
{

// Compose T <- T * DH(q) in place, using the structure of the DH matrix:
//   [ct  -st*ca   st*sa  a*ct]
//   [st   ct*ca  -ct*sa  a*st]
//   [0    sa      ca     d   ]
inline void compose_dh(Eigen::Matrix3d &R, Eigen::Vector3d &p, const RobotModel &m, int j, double q)
{
    const DhRow &row = m.dh(j);
    const double th = q + row.offset;
    const double ct = std::cos(th), st = std::sin(th);
    const double ca = m.cos_alpha(j), sa = m.sin_alpha(j);
    // Columns of the DH rotation, expressed in the parent frame.
    const Eigen::Vector3d cx = R.col(0) * ct + R.col(1) * st;  // x_i
    const Eigen::Vector3d cy0 = R.col(1) * ct - R.col(0) * st; // Rz(th) y
    const Eigen::Vector3d cz0 = R.col(2);
    p += cz0 * row.d + cx * row.a;
    R.col(0) = cx;
    R.col(1) = cy0 * ca + cz0 * sa;
    R.col(2) = cz0 * ca - cy0 * sa;
}

// Generic chain (URDF): T <- T * origin_j * Rot(axis_j, q), with the
// rotation by Rodrigues' formula applied to the columns:
//   M Rot = c M + s M [k]x + (1 - c) (M k) k^T,  M = R * R_origin.
inline void compose_chain(Eigen::Matrix3d &R, Eigen::Vector3d &p, const RobotModel &m, int j,
                          double q)
{
    const ChainJoint &cj = m.chain_joint(j);
    p += R * cj.origin.translation();
    const Eigen::Matrix3d M = R * cj.origin.linear();
    const Eigen::Vector3d &k = cj.axis;
    const double c = std::cos(q), s = std::sin(q);
    Eigen::Matrix3d K;
    K << 0, -k.z(), k.y(), k.z(), 0, -k.x(), -k.y(), k.x(), 0;
    R = c * M + s * (M * K) + (1 - c) * (M * k) * k.transpose();
    // Rotation about the line through `point`: x -> point + Rot (x - point).
    if (!cj.point.isZero(0.0))
        p += M * cj.point - R * cj.point;
}

inline void compose(Eigen::Matrix3d &R, Eigen::Vector3d &p, const RobotModel &m, int j, double q)
{
    if (m.kind() == ModelKind::kChain)
        compose_chain(R, p, m, j, q);
    else
        compose_dh(R, p, m, j, q);
}

inline void chain(const RobotModel &m, const JointVector &q, Eigen::Matrix3d &R, Eigen::Vector3d &p)
{
    if (m.kind() == ModelKind::kChain) {
        for (int j = 0; j < kJoints; ++j)
            compose_chain(R, p, m, j, q[j]);
    } else {
        for (int j = 0; j < kJoints; ++j)
            compose_dh(R, p, m, j, q[j]);
    }
}

} // namespace

Eigen::Isometry3d dh_transform(const RobotModel &m, int joint, double q)
{
    Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    compose(R, p, m, joint, q);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = R;
    T.translation() = p;
    return T;
}

std::array<Eigen::Isometry3d, 7> link_frames(const RobotModel &m, const JointVector &q)
{
    std::array<Eigen::Isometry3d, 7> f;
    f[0] = m.T_base_0();
    Eigen::Matrix3d R = f[0].linear();
    Eigen::Vector3d p = f[0].translation();
    for (int j = 0; j < kJoints; ++j) {
        compose(R, p, m, j, q[j]);
        Eigen::Isometry3d &T = f[static_cast<size_t>(j + 1)];
        T.setIdentity();
        T.linear() = R;
        T.translation() = p;
    }
    return f;
}

Eigen::Isometry3d flange_pose_in_frame0(const RobotModel &m, const JointVector &q)
{
    Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    chain(m, q, R, p);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = R;
    T.translation() = p;
    return T;
}

Eigen::Isometry3d flange_pose(const RobotModel &m, const JointVector &q)
{
    Eigen::Matrix3d R = m.T_base_0().linear();
    Eigen::Vector3d p = m.T_base_0().translation();
    chain(m, q, R, p);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = R;
    T.translation() = p;
    return T;
}

Eigen::Isometry3d tool_pose(const RobotModel &m, const JointVector &q)
{
    return flange_pose(m, q) * m.T_flange_tool();
}

Eigen::Isometry3d flange_pose_reference(const RobotModel &m, const JointVector &q)
{
    Eigen::Isometry3d T = m.T_base_0();
    if (m.kind() == ModelKind::kChain) {
        for (int j = 0; j < kJoints; ++j)
            T = T * m.chain_joint(j).origin * Eigen::Translation3d(m.chain_joint(j).point) *
                Eigen::AngleAxisd(q[j], m.chain_joint(j).axis) *
                Eigen::Translation3d(-m.chain_joint(j).point);
        return T;
    }
    for (int j = 0; j < kJoints; ++j) {
        const DhRow &r = m.dh(j);
        T = T * Eigen::AngleAxisd(q[j] + r.offset, Eigen::Vector3d::UnitZ()) *
            Eigen::Translation3d(0, 0, r.d) * Eigen::Translation3d(r.a, 0, 0) *
            Eigen::AngleAxisd(r.alpha, Eigen::Vector3d::UnitX());
    }
    return T;
}

} // namespace tars::kin
