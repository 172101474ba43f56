// Body shapes of the arm. Joint housings are spheres rather than short
// cylinders because a sphere stays a valid "joint origin inside a solid"
// whatever the neighbouring axes do, which the overlay tests rely on.
#include "kin/arm_geometry.hpp"

#include "kin/forward.hpp"

#include <algorithm>
#include <cmath>

namespace tars::kin {
namespace {
// Segments shorter than this are not drawn: a zero-length cylinder has no
// defined axis and the renderer would divide by its length.
constexpr double kMinSegment = 1e-6;
} // namespace

SceneGeometry arm_geometry(const RobotModel &m, const JointVector &q, double gripper_open) {
    SceneGeometry g;
    const auto f = link_frames(m, q);
    g.cylinders.reserve(12);
    g.spheres.reserve(7);
    g.boxes.reserve(3);

    for (int i = 1; i <= kJoints; ++i) {
        const auto id = static_cast<uint8_t>(i);
        const double r = m.link_radius(i - 1);
        const Eigen::Isometry3d &prev = f[static_cast<size_t>(i - 1)];
        const Eigen::Isometry3d &cur = f[static_cast<size_t>(i)];
        const DhRow &row = m.dh(i - 1);
        // Standard DH: o_i = o_{i-1} + d_i z_{i-1} + a_i x_i.
        const Eigen::Vector3d o_prev = prev.translation();
        const Eigen::Vector3d knee = o_prev + prev.linear().col(2) * row.d;
        const Eigen::Vector3d o_cur = cur.translation();
        if ((knee - o_prev).norm() > kMinSegment) g.cylinders.push_back({o_prev, knee, r, id});
        if ((o_cur - knee).norm() > kMinSegment) g.cylinders.push_back({knee, o_cur, r, id});
    }
    // Frame 0's origin belongs to the column that joint 1 turns.
    g.spheres.push_back({f[0].translation(), m.link_radius(0), 1});
    for (int i = 1; i <= kJoints; ++i)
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

} // namespace tars::kin
