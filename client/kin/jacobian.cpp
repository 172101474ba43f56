// Geometric Jacobian of a revolute chain: column i = [z_i x (p_tool - o_i); z_i]
// with z_i, o_i of DH frame i (joint i+1 turns about z_i). For a generic chain
// joint i+1 turns about the line (point, axis)_{i+1} of frame i+1: a rotation
// leaves its own axis fixed, so that frame, taken after the rotation, carries it.
#include "kin/jacobian.hpp"

#include "kin/forward.hpp"

#include <Eigen/SVD>
#include <cmath>

namespace tars::kin
{

Jacobian jacobian_base(const RobotModel &m, const JointVector &q)
{
    const auto f = link_frames(m, q);
    const Eigen::Vector3d p = (f[6] * m.T_flange_tool()).translation();
    Jacobian J;
    const bool generic = m.kind() == ModelKind::kChain;
    for (int i = 0; i < kJoints; ++i) {
        const Eigen::Isometry3d &F = f[static_cast<size_t>(generic ? i + 1 : i)];
        const Eigen::Vector3d z = generic ? Eigen::Vector3d(F.linear() * m.chain_joint(i).axis)
                                          : Eigen::Vector3d(F.linear().col(2));
        const Eigen::Vector3d o =
            generic ? Eigen::Vector3d(F * m.chain_joint(i).point) : F.translation();
        J.block<3, 1>(0, i) = z.cross(p - o);
        J.block<3, 1>(3, i) = z;
    }
    return J;
}

Jacobian jacobian_tool(const RobotModel &m, const JointVector &q)
{
    const Eigen::Matrix3d Rt = tool_pose(m, q).linear().transpose();
    Jacobian J = jacobian_base(m, q);
    J.topRows<3>() = Rt * J.topRows<3>();
    J.bottomRows<3>() = Rt * J.bottomRows<3>();
    return J;
}

double manipulability(const Jacobian &J)
{
    return std::fabs(J.determinant());
}

SingularityMeasures singularity_measures(const RobotModel &m, const JointVector &q)
{
    SingularityMeasures s;
    const Jacobian J = jacobian_base(m, q);
    double reach = 0;
    if (m.kind() == ModelKind::kChain) {
        // Sum of the link lengths beyond the shoulder: the same scale as
        // |a2| + |(a3, d4)| for a DH arm, up to the wrist offsets.
        for (int i = 1; i < kJoints; ++i)
            reach += m.chain_joint(i).origin.translation().norm();
    } else {
        reach = std::fabs(m.dh(1).a) + std::hypot(m.dh(2).a, m.dh(3).d);
    }
    if (!(reach > 1e-6))
        reach = 1.0; // degenerate tables: fall back to metres
    Jacobian Jn = J;
    Jn.topRows<3>() /= reach;
    Eigen::JacobiSVD<Jacobian> svd(Jn);
    s.sigma_min = svd.singularValues()(5);
    s.manipulability = manipulability(J);
    if (m.ik_structure() == IkStructure::kPumaType) {
        s.analytic = true;
        s.wrist = std::fabs(std::sin(q[4] + m.dh(4).offset));
        // Wrist centre = origin of frame 4, in frame 0.
        const auto f = link_frames(m, q);
        const Eigen::Vector3d w = (m.T_base_0().inverse() * f[4]).translation();
        const double D = m.dh(1).d + m.dh(2).d;
        s.shoulder = std::fabs(std::hypot(w.x(), w.y()) - std::fabs(D));
        // psi = theta3 + beta, the angle between upper arm and forearm vector.
        const double beta = std::atan2(-m.sin_alpha(2) * m.dh(3).d, m.dh(2).a);
        s.elbow = std::fabs(std::sin(q[2] + m.dh(2).offset + beta));
    }
    return s;
}

} // namespace tars::kin
