// Body shapes of the arm. Joint housings are spheres rather than short
// cylinders because a sphere stays a valid "joint origin inside a solid"
// whatever the neighbouring axes do, which the overlay tests rely on.
#include "kin/arm_geometry.hpp"

#include "kin/forward.hpp"

#include <algorithm>
#include <cmath>

namespace tars::kin
{
namespace
{
// Segments shorter than this are not drawn: a zero-length cylinder has no
// defined axis and the renderer would divide by its length.
constexpr double kMinSegment = 1e-6;

// A segment drawn as up to two cylinders: first along `axis` (the joint the
// segment starts at), then the rest, like DH's d-then-a. A generic chain's
// offsets are arbitrary vectors; this keeps the bodies of parallel-axis arms
// (UR-type shoulder offsets) square to their joints instead of diagonal.
void add_segment(SceneGeometry &g, const Eigen::Vector3d &from, const Eigen::Vector3d &to,
                 const Eigen::Vector3d &axis, double r, uint8_t id)
{
    const Eigen::Vector3d knee = from + axis * axis.dot(to - from);
    if ((knee - from).norm() > kMinSegment)
        g.cylinders.push_back({from, knee, r, id});
    if ((to - knee).norm() > kMinSegment)
        g.cylinders.push_back({knee, to, r, id});
}

// Generic chain: joint i sits at frame i's (point_i); the body that joint i
// turns (id i) runs to joint i+1, the last one to the flange. The column from
// frame 0 to joint 1 is drawn with link 1, as the DH model draws d1.
void chain_bodies(SceneGeometry &g, const RobotModel &m, const std::array<Eigen::Isometry3d, 7> &f)
{
    std::array<Eigen::Vector3d, kJoints + 1> at; // joint locations, then the flange
    std::array<Eigen::Vector3d, kJoints> axis;
    for (int i = 0; i < kJoints; ++i) {
        const Eigen::Isometry3d &F = f[static_cast<size_t>(i + 1)];
        at[static_cast<size_t>(i)] = F * m.chain_joint(i).point;
        axis[static_cast<size_t>(i)] = F.linear() * m.chain_joint(i).axis;
    }
    at[kJoints] = f[6].translation();
    add_segment(g, f[0].translation(), at[0], axis[0], m.link_radius(0), 1);
    for (int i = 0; i < kJoints; ++i) {
        const auto k = static_cast<size_t>(i);
        add_segment(g, at[k], at[k + 1], axis[k], m.link_radius(i), static_cast<uint8_t>(i + 1));
    }
    g.spheres.push_back({f[0].translation(), m.link_radius(0), 1});
    for (int i = 0; i < kJoints; ++i)
        g.spheres.push_back(
            {at[static_cast<size_t>(i)], m.link_radius(i), static_cast<uint8_t>(i + 1)});
    g.spheres.push_back({at[kJoints], m.link_radius(kJoints - 1), kJoints});
}

} // namespace

SceneGeometry arm_geometry(const RobotModel &m, const JointVector &q, double gripper_open)
{
    SceneGeometry g;
    const auto f = link_frames(m, q);
    g.cylinders.reserve(14);
    g.spheres.reserve(8);
    g.boxes.reserve(3);

    if (m.kind() == ModelKind::kChain)
        chain_bodies(g, m, f);
    for (int i = 1; i <= kJoints && m.kind() == ModelKind::kDh; ++i) {
        const auto id = static_cast<uint8_t>(i);
        const double r = m.link_radius(i - 1);
        const Eigen::Isometry3d &prev = f[static_cast<size_t>(i - 1)];
        const Eigen::Isometry3d &cur = f[static_cast<size_t>(i)];
        const DhRow &row = m.dh(i - 1);
        // Standard DH: o_i = o_{i-1} + d_i z_{i-1} + a_i x_i.
        const Eigen::Vector3d o_prev = prev.translation();
        const Eigen::Vector3d knee = o_prev + prev.linear().col(2) * row.d;
        const Eigen::Vector3d o_cur = cur.translation();
        if ((knee - o_prev).norm() > kMinSegment)
            g.cylinders.push_back({o_prev, knee, r, id});
        if ((o_cur - knee).norm() > kMinSegment)
            g.cylinders.push_back({knee, o_cur, r, id});
    }
    // Frame 0's origin belongs to the column that joint 1 turns.
    if (m.kind() == ModelKind::kDh)
        g.spheres.push_back({f[0].translation(), m.link_radius(0), 1});
    for (int i = 1; i <= kJoints && m.kind() == ModelKind::kDh; ++i)
        g.spheres.push_back({f[static_cast<size_t>(i)].translation(), m.link_radius(i - 1),
                             static_cast<uint8_t>(i)});

    const GripperGeometry &gg = m.gripper();
    double open = std::isnan(gripper_open) ? 0.0 : std::clamp(gripper_open, 0.0, 1.0);
    const double gap = gg.closed_gap + open * gg.stroke;
    const Eigen::Isometry3d &T_base_6 = f[6];
    Eigen::Isometry3d T_6_palm = Eigen::Isometry3d::Identity();
    T_6_palm.translation() = Eigen::Vector3d(0, 0, gg.palm_size.z() / 2);
    g.boxes.push_back({T_base_6 * T_6_palm, gg.palm_size, kMaskGripper});
    const double finger_z = gg.palm_size.z() + gg.finger_length / 2;
    const double finger_y = gap / 2 + gg.finger_thickness / 2;
    const Eigen::Vector3d finger_size(gg.finger_width, gg.finger_thickness, gg.finger_length);
    for (double side : {-1.0, 1.0}) {
        Eigen::Isometry3d T_6_finger = Eigen::Isometry3d::Identity();
        T_6_finger.translation() = Eigen::Vector3d(0, side * finger_y, finger_z);
        g.boxes.push_back({T_base_6 * T_6_finger, finger_size, kMaskGripper});
    }
    return g;
}

SceneGeometry joint_ring(const RobotModel &m, const JointVector &q, int joint)
{
    SceneGeometry g;
    if (joint < 1 || joint > kJoints)
        return g;
    const auto f = link_frames(m, q);
    const auto j = static_cast<size_t>(joint);
    Eigen::Vector3d at, axis;
    if (m.kind() == ModelKind::kChain) {
        const Eigen::Isometry3d &F = f[j];
        at = F * m.chain_joint(joint - 1).point;
        axis = F.linear() * m.chain_joint(joint - 1).axis;
    } else { // standard DH: joint i turns about z_{i-1} at o_{i-1}
        at = f[j - 1].translation();
        axis = f[j - 1].linear().col(2);
    }
    if (!(axis.norm() > 1e-9))
        return g;
    axis.normalize();
    // Wider than the widest housing at the joint (spheres sharing its centre).
    double r_body = m.link_radius(joint - 1);
    for (const Sphere &s : arm_geometry(m, q, 0).spheres)
        if ((s.centre_base - at).norm() < 1e-3)
            r_body = std::max(r_body, s.radius);
    const double R = 1.7 * r_body, tube = 0.3 * r_body;
    const Eigen::Vector3d u = axis.unitOrthogonal(), v = axis.cross(u);
    constexpr int kSides = 24;
    const auto id = static_cast<uint8_t>(joint);
    Eigen::Vector3d prev = at + R * u;
    for (int k = 1; k <= kSides; ++k) {
        const double a = 2 * M_PI * k / kSides;
        const Eigen::Vector3d p = at + R * (std::cos(a) * u + std::sin(a) * v);
        g.cylinders.push_back({prev, p, tube, id});
        g.spheres.push_back({p, tube, id}); // closes the polygon's corners
        prev = p;
    }
    return g;
}

} // namespace tars::kin
