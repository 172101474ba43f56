// Geometric Jacobian of a revolute chain: column i = [z_i x (p_tool - o_i); z_i]
// with z_i, o_i of DH frame i (joint i+1 turns about z_i).
#include "kin/jacobian.hpp"

#include "kin/forward.hpp"

#include <Eigen/SVD>
#include <cmath>

namespace tars::kin {

Jacobian jacobian_base(const RobotModel &m, const JointVector &q) {
    const auto f = link_frames(m, q);
    const Eigen::Vector3d p = (f[6] * m.T_flange_tool()).translation();
    Jacobian J;
    for (int i = 0; i < kJoints; ++i) {
        const Eigen::Isometry3d &F = f[static_cast<size_t>(i)];
        const Eigen::Vector3d z = F.linear().col(2);
        J.block<3, 1>(0, i) = z.cross(p - F.translation());
        J.block<3, 1>(3, i) = z;
    }
    return J;
}

Jacobian jacobian_tool(const RobotModel &m, const JointVector &q) {
    const Eigen::Matrix3d Rt = tool_pose(m, q).linear().transpose();
    Jacobian J = jacobian_base(m, q);
    J.topRows<3>() = Rt * J.topRows<3>();
    J.bottomRows<3>() = Rt * J.bottomRows<3>();
    return J;
}

double manipulability(const Jacobian &J) { return std::fabs(J.determinant()); }

SingularityMeasures singularity_measures(const RobotModel &m, const JointVector &q) {
    SingularityMeasures s;
    const Jacobian J = jacobian_base(m, q);
    const double L34 = std::hypot(m.dh(2).a, m.dh(3).d);
    double reach = std::fabs(m.dh(1).a) + L34;
    if (!(reach > 1e-6)) reach = 1.0; // degenerate tables: fall back to metres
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
