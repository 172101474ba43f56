// RobotModel: construction, validation and joint-limit helpers.
#include "kin/robot_model.hpp"

#include "puma560.h"

#include <cmath>
#include <cstdio>

namespace tars::kin
{
namespace
{

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
// DH values are typed by people; angles closer than this to +-90 deg or 0 are
// treated as exact when choosing the closed-form inverse.
constexpr double kStructureTol = 1e-9;

bool is_right_angle(double alpha)
{
    return std::fabs(std::fabs(alpha) - kPi / 2) < kStructureTol;
}
bool is_zero(double v)
{
    return std::fabs(v) < kStructureTol;
}

bool finite_iso(const Eigen::Isometry3d &T)
{
    if (!T.matrix().allFinite())
        return false;
    // An isometry must carry an orthonormal rotation with det +1; files hand
    // us rpy so this guards only programmatic descriptions.
    Eigen::Matrix3d R = T.linear();
    return (R.transpose() * R - Eigen::Matrix3d::Identity()).norm() < 1e-6 && R.determinant() > 0;
}

std::string joint_field(int i, const char *field)
{
    char buf[64];
    std::snprintf(buf, sizeof buf, "joints[%d].%s", i, field);
    return buf;
}

} // namespace

RobotModel::RobotModel(const RobotDescription &desc) : desc_(desc)
{
    const auto &t = desc_.dh;
    // A generic chain has no closed form here: a PUMA-type URDF arrives as a
    // DH table (the loader converts it), so only DH tables are classified.
    bool puma = desc_.kind == ModelKind::kDh && is_right_angle(t[0].alpha) && is_zero(t[1].alpha) &&
                is_right_angle(t[2].alpha) && is_right_angle(t[3].alpha) &&
                is_right_angle(t[4].alpha) && is_zero(t[3].a) && is_zero(t[4].a) &&
                is_zero(t[4].d) && !is_zero(t[1].a) && !is_zero(std::hypot(t[2].a, t[3].d));
    structure_ = puma ? IkStructure::kPumaType : IkStructure::kNumericOnly;
    for (size_t i = 0; i < 6; ++i) {
        double al = t[i].alpha;
        cos_alpha_[i] = std::cos(al);
        sin_alpha_[i] = std::sin(al);
        if (is_right_angle(al)) {
            cos_alpha_[i] = 0.0;
            sin_alpha_[i] = al > 0 ? 1.0 : -1.0;
        } else if (is_zero(al)) {
            cos_alpha_[i] = 1.0;
            sin_alpha_[i] = 0.0;
        }
    }
}

RobotModel RobotModel::puma560()
{
    RobotDescription d;
    d.name = "puma560";
    // DESIGN.md's table, typed once in proto/base/puma560.h.
    const tars_puma560_joint_t *t = tars_puma560_joints();
    for (size_t i = 0; i < 6; ++i) {
        d.dh[i] = {t[i].a, t[i].alpha_deg * kDeg, t[i].d, t[i].offset_deg * kDeg};
        d.limits[i] = {t[i].min_deg * kDeg, t[i].max_deg * kDeg, t[i].vel_max, t[i].acc_max};
    }
    d.link_radius = {0.10, 0.075, 0.06, 0.05, 0.045, 0.035};
    return RobotModel(d);
}

std::optional<RobotModel> RobotModel::create(const RobotDescription &desc, std::string *err)
{
    auto fail = [&](const std::string &msg) -> std::optional<RobotModel> {
        if (err)
            *err = msg;
        return std::nullopt;
    };
    for (int i = 0; i < kJoints; ++i) {
        const ChainJoint &c = desc.chain[static_cast<size_t>(i)];
        if (desc.kind == ModelKind::kChain) {
            if (!finite_iso(c.origin))
                return fail(joint_field(i, "origin") + ": not a finite rigid transform");
            // FK rotates by q about the axis as given: a non-unit axis would
            // scale the rotation angle (Rodrigues), so it is refused, not fixed.
            if (!c.axis.allFinite() || std::fabs(c.axis.norm() - 1.0) > 1e-12)
                return fail(joint_field(i, "axis") + ": need a finite unit vector");
            if (!c.point.allFinite())
                return fail(joint_field(i, "point") + ": not finite");
        }
        const DhRow &r = desc.dh[static_cast<size_t>(i)];
        if (!std::isfinite(r.a))
            return fail(joint_field(i, "a") + ": not finite");
        if (!std::isfinite(r.alpha))
            return fail(joint_field(i, "alpha") + ": not finite");
        if (!std::isfinite(r.d))
            return fail(joint_field(i, "d") + ": not finite");
        if (!std::isfinite(r.offset))
            return fail(joint_field(i, "offset") + ": not finite");
        const JointLimits &l = desc.limits[static_cast<size_t>(i)];
        if (!std::isfinite(l.min) || !std::isfinite(l.max) || !(l.min < l.max))
            return fail(joint_field(i, "min/max") + ": need finite min < max");
        if (!(l.vel_max > 0) || !std::isfinite(l.vel_max))
            return fail(joint_field(i, "vel_max") + ": must be finite and > 0");
        if (!(l.acc_max > 0) || !std::isfinite(l.acc_max))
            return fail(joint_field(i, "acc_max") + ": must be finite and > 0");
        double rad = desc.link_radius[static_cast<size_t>(i)];
        if (!(rad > 0) || !std::isfinite(rad))
            return fail(joint_field(i, "radius") + ": must be finite and > 0");
    }
    if (!finite_iso(desc.T_base_0))
        return fail("base: not a finite rigid transform");
    if (!finite_iso(desc.T_flange_tool))
        return fail("tool: not a finite rigid transform");
    const GripperGeometry &g = desc.gripper;
    if (!g.palm_size.allFinite() || (g.palm_size.array() <= 0).any())
        return fail("gripper.palm: sizes must be finite and > 0");
    if (!(g.finger_length > 0) || !(g.finger_width > 0) || !(g.finger_thickness > 0) ||
        !std::isfinite(g.finger_length + g.finger_width + g.finger_thickness))
        return fail("gripper.finger: sizes must be finite and > 0");
    if (!(g.closed_gap >= 0) || !(g.stroke >= 0) || !std::isfinite(g.closed_gap + g.stroke))
        return fail("gripper.closed_gap/stroke: must be finite and >= 0");
    return RobotModel(desc);
}

int RobotModel::first_violated_joint(const JointVector &q) const
{
    for (int i = 0; i < kJoints; ++i) {
        const JointLimits &l = limits(i);
        // Written so that NaN counts as a violation.
        if (!(q[i] >= l.min && q[i] <= l.max))
            return i;
    }
    return -1;
}

bool RobotModel::within_limits(const JointVector &q) const
{
    return first_violated_joint(q) < 0;
}

std::optional<double> RobotModel::wrap_into_limits(int i, double angle, double reference) const
{
    if (!std::isfinite(angle))
        return std::nullopt;
    const JointLimits &l = limits(i);
    const double two_pi = 2 * kPi;
    // A tiny slack keeps solutions that sit exactly on a limit (e.g. the
    // analytic inverse of a pose produced at q = limit) from being lost to
    // rounding; the result is clamped back onto the limit.
    const double slack = 1e-9;
    if (!std::isfinite(reference))
        reference = 0.5 * (l.min + l.max);
    // Candidates angle + 2*pi*k in [min, max]; pick the one nearest reference.
    double k_lo = std::ceil((l.min - slack - angle) / two_pi);
    double k_hi = std::floor((l.max + slack - angle) / two_pi);
    if (k_lo > k_hi)
        return std::nullopt;
    double k_ref = std::round((reference - angle) / two_pi);
    double k = std::min(std::max(k_ref, k_lo), k_hi);
    double v = angle + two_pi * k;
    return std::min(std::max(v, l.min), l.max);
}

} // namespace tars::kin
