// Forward kinematics. The fast path multiplies 3x4 blocks by hand: the DH
// matrix has a fixed sparsity (last row 0 sa ca d) that Eigen's generic
// Isometry product cannot exploit, and the renderer calls this per frame for
// two arms, the IK per candidate branch.
#include "kin/forward.hpp"

#include <cmath>

namespace tars::kin {
namespace {

// Compose T <- T * DH(q) in place, using the structure of the DH matrix:
//   [ct  -st*ca   st*sa  a*ct]
//   [st   ct*ca  -ct*sa  a*st]
//   [0    sa      ca     d   ]
inline void compose_dh(Eigen::Matrix3d &R, Eigen::Vector3d &p, const RobotModel &m, int j,
                       double q) {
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

inline void chain(const RobotModel &m, const JointVector &q, Eigen::Matrix3d &R,
                  Eigen::Vector3d &p) {
    for (int j = 0; j < kJoints; ++j) compose_dh(R, p, m, j, q[j]);
}

} // namespace

Eigen::Isometry3d dh_transform(const RobotModel &m, int joint, double q) {
    Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    compose_dh(R, p, m, joint, q);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = R;
    T.translation() = p;
    return T;
}

std::array<Eigen::Isometry3d, 7> link_frames(const RobotModel &m, const JointVector &q) {
    std::array<Eigen::Isometry3d, 7> f;
    f[0] = m.T_base_0();
    Eigen::Matrix3d R = f[0].linear();
    Eigen::Vector3d p = f[0].translation();
    for (int j = 0; j < kJoints; ++j) {
        compose_dh(R, p, m, j, q[j]);
        Eigen::Isometry3d &T = f[static_cast<size_t>(j + 1)];
        T.setIdentity();
        T.linear() = R;
        T.translation() = p;
    }
    return f;
}

Eigen::Isometry3d flange_pose_in_frame0(const RobotModel &m, const JointVector &q) {
    Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    chain(m, q, R, p);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = R;
    T.translation() = p;
    return T;
}

Eigen::Isometry3d flange_pose(const RobotModel &m, const JointVector &q) {
    Eigen::Matrix3d R = m.T_base_0().linear();
    Eigen::Vector3d p = m.T_base_0().translation();
    chain(m, q, R, p);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = R;
    T.translation() = p;
    return T;
}

Eigen::Isometry3d tool_pose(const RobotModel &m, const JointVector &q) {
    return flange_pose(m, q) * m.T_flange_tool();
}

Eigen::Isometry3d flange_pose_reference(const RobotModel &m, const JointVector &q) {
    Eigen::Isometry3d T = m.T_base_0();
    for (int j = 0; j < kJoints; ++j) {
        const DhRow &r = m.dh(j);
        T = T * Eigen::AngleAxisd(q[j] + r.offset, Eigen::Vector3d::UnitZ()) *
            Eigen::Translation3d(0, 0, r.d) * Eigen::Translation3d(r.a, 0, 0) *
            Eigen::AngleAxisd(r.alpha, Eigen::Vector3d::UnitX());
    }
    return T;
}

} // namespace tars::kin
