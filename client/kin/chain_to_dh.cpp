// Standard-DH table of a generic revolute chain (Denavit & Hartenberg 1955):
// every serial revolute chain has one, because consecutive joint axes always
// have a common normal. The free choices are fixed here so that a URDF
// written from a DH table gives that table back:
//   frame 0   z0 = axis 1, origin = the chain base's origin projected onto
//             axis 1, x0 = the base x axis made perpendicular to z0 (base y
//             when x is along z0)
//   frame k   z_k = axis k+1; x_k along z_{k-1} x z_k (intersecting or skew
//             axes), or along the normal from o_{k-1} (parallel axes, d_k = 0),
//             signed to keep x_k within 90 deg of x_{k-1} (zero offsets where
//             the URDF's zero pose is the DH zero pose)
//   frame 6   the chain's tip frame when its x axis meets z5 at a right
//             angle (a DH row reaches it), else frame 5 turned by q6; the
//             tool transform takes what remains.
#include "kin/chain_to_dh.hpp"

#include "kin/forward.hpp"

#include <cmath>
#include <random>

namespace tars::kin
{
namespace
{

// Axes closer to parallel than this (|sin angle|) take the parallel branch;
// nearer-parallel skew axes have a common normal far away and an
// ill-conditioned table, which the caller's FK comparison refuses.
constexpr double kParallel = 1e-9;
constexpr double kGeomEps = 1e-12;
constexpr double kReproduce = 1e-12; // the contract: DH form == chain to 1e-12

double signed_angle(const Eigen::Vector3d &from, const Eigen::Vector3d &to,
                    const Eigen::Vector3d &about)
{
    return std::atan2(from.cross(to).dot(about), from.dot(to));
}

} // namespace

std::optional<RobotDescription> chain_dh_table(const RobotModel &chain)
{
    if (chain.kind() != ModelKind::kChain)
        return std::nullopt;
    // Joint axes as lines at q = 0, in the chain's frame 0 (before T_base_0).
    std::array<Eigen::Vector3d, kJoints> p, u;
    Eigen::Isometry3d F = Eigen::Isometry3d::Identity();
    for (int i = 0; i < kJoints; ++i) {
        const ChainJoint &cj = chain.chain_joint(i);
        F = F * cj.origin;
        p[static_cast<size_t>(i)] = F * cj.point;
        u[static_cast<size_t>(i)] = (F.linear() * cj.axis).normalized();
    }
    const Eigen::Isometry3d tip = F; // frame 6 at q = 0 (rotations are identity)

    RobotDescription d = chain.description();
    d.kind = ModelKind::kDh;
    d.chain = {};

    Eigen::Vector3d z_prev = u[0];
    Eigen::Vector3d o_prev = p[0] + z_prev * z_prev.dot(-p[0]);
    Eigen::Vector3d x_prev = Eigen::Vector3d::UnitX() - z_prev * z_prev.x();
    if (x_prev.norm() < 1e-6)
        x_prev = Eigen::Vector3d::UnitY() - z_prev * z_prev.y();
    x_prev.normalize();
    Eigen::Isometry3d T_c0_dh0 = Eigen::Isometry3d::Identity();
    T_c0_dh0.linear().col(0) = x_prev;
    T_c0_dh0.linear().col(1) = z_prev.cross(x_prev);
    T_c0_dh0.linear().col(2) = z_prev;
    T_c0_dh0.translation() = o_prev;

    for (int k = 1; k <= kJoints; ++k) {
        DhRow &row = d.dh[static_cast<size_t>(k - 1)];
        Eigen::Vector3d x, o, z;
        double dk = 0;
        if (k < kJoints) {
            z = u[static_cast<size_t>(k)];
            const Eigen::Vector3d &pk = p[static_cast<size_t>(k)];
            const Eigen::Vector3d c = z_prev.cross(z);
            if (c.norm() > kParallel) {
                // Closest points of the two lines (the common normal's feet).
                const Eigen::Vector3d w0 = o_prev - pk;
                const double b = z_prev.dot(z), dd = z_prev.dot(w0), e = z.dot(w0);
                const double den = 1 - b * b;
                dk = (b * e - dd) / den;
                o = pk + z * ((e - b * dd) / den);
                x = c.normalized();
            } else {
                o = pk + z * z.dot(o_prev - pk);
                const Eigen::Vector3d v = o - o_prev;
                x = v.norm() > kGeomEps ? Eigen::Vector3d(v.normalized()) : x_prev;
            }
        } else {
            // Frame 6: the tip itself when a DH row can reach it.
            const Eigen::Vector3d xt = tip.linear().col(0);
            const Eigen::Vector3d r = tip.translation() - o_prev;
            const Eigen::Vector3d r_perp = r - z_prev * z_prev.dot(r);
            if (std::fabs(xt.dot(z_prev)) < kGeomEps && r_perp.cross(xt).norm() < kGeomEps) {
                x = xt;
                z = tip.linear().col(2);
                dk = z_prev.dot(r);
                o = tip.translation();
            } else {
                x = x_prev;
                z = z_prev;
                o = o_prev;
            }
        }
        if (k < kJoints && x.dot(x_prev) < 0)
            x = -x;
        row.d = dk;
        row.a = (o - (o_prev + z_prev * dk)).dot(x);
        row.alpha = signed_angle(z_prev, z, x);
        row.offset = signed_angle(x_prev, x, z_prev);
        z_prev = z;
        o_prev = o;
        x_prev = x;
    }
    d.T_base_0 = chain.T_base_0() * T_c0_dh0;
    d.has_base_transform = !d.T_base_0.isApprox(Eigen::Isometry3d::Identity(), 0.0);
    // What frame 6 does not reach goes to the tool transform; computed from
    // the model as built (alpha snapped to right angles), so it is exact for
    // that model.
    std::string why;
    auto bare = RobotModel::create(d, &why);
    if (!bare)
        return std::nullopt;
    Eigen::Isometry3d rest =
        (T_c0_dh0 * flange_pose_in_frame0(*bare, JointVector::Zero())).inverse(Eigen::Isometry) *
        tip;
    if ((rest.matrix() - Eigen::Matrix4d::Identity()).cwiseAbs().maxCoeff() < 1e-14)
        rest.setIdentity();
    d.T_flange_tool = rest * chain.T_flange_tool();
    d.has_tool_transform = !d.T_flange_tool.isApprox(Eigen::Isometry3d::Identity(), 0.0);
    return d;
}

double max_tool_pose_difference(const RobotModel &a, const RobotModel &b, int samples)
{
    std::mt19937_64 rng(20240611);
    double worst = 0;
    for (int s = 0; s <= samples; ++s) {
        JointVector q = JointVector::Zero();
        if (s > 0)
            for (int i = 0; i < kJoints; ++i)
                q[i] =
                    std::uniform_real_distribution<double>(a.limits(i).min, a.limits(i).max)(rng);
        const Eigen::Isometry3d A = tool_pose(a, q), B = tool_pose(b, q);
        const double e =
            (A.translation() - B.translation()).norm() + (A.linear() - B.linear()).norm();
        if (!(e <= worst))
            worst = e; // NaN propagates as "worst"
    }
    return worst;
}

std::optional<RobotModel> puma_dh_equivalent(const RobotModel &chain)
{
    auto d = chain_dh_table(chain);
    if (!d)
        return std::nullopt;
    std::string why;
    auto m = RobotModel::create(*d, &why);
    if (!m || m->ik_structure() != IkStructure::kPumaType)
        return std::nullopt;
    if (!(max_tool_pose_difference(*m, chain, 256) <= kReproduce))
        return std::nullopt;
    return m;
}

} // namespace tars::kin
