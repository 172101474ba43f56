// Closed-form inverse of PUMA-type 6R arms (standard DH):
//   alpha1, alpha3, alpha4, alpha5 = +-90 deg, alpha2 = 0, a4 = a5 = d5 = 0.
// Derivation (docs/kinematics.md has it in full):
//   wrist centre  w = o6 - R06 (d6 (0, sin alpha6, cos alpha6) + a6 x)  (= o4 = o5)
//   in frame 1, joints 2-3 form a planar 2R arm (a2, L = |(a3, d4)|) and the
//   wrist centre sits at height D = d2 + d3 out of that plane, so
//   -sin(t1) wx + cos(t1) wy = -s1 D         (s1 = sign of alpha1)
//   cos(t1) wx + sin(t1) wy = a1 + x1,  wz - d1 = s1 y1
//   x1 + i y1 = a2 e^{i t2} + L e^{i (t2 + t3 + beta)},  beta = atan2(-s3 d4, a3)
//   R36 = R03^T R06 = Rz(t4) Rx(alpha4) Rz(t5) Rx(alpha5) Rz(t6) Rx(alpha6).
// Every step is atan2 of finite numbers or sqrt/acos of clamped arguments,
// which is why no input produces a NaN.
#include "kin/forward.hpp"
#include "kin/ik.hpp"

#include <cmath>

namespace tars::kin
{
namespace
{

constexpr double kPi = 3.14159265358979323846;
// Tolerances, all in the units of the quantity compared:
//   kReachSlack  relative slack on |cos psi| <= 1 and r^2 >= D^2 before a pose
//                counts as unreachable; poses on the boundary (elbow
//                stretched, wrist centre on the offset cylinder) made by FK
//                land a few ulp outside it.
//   kAxisEps     wrist centre this close (m) to the shoulder axis (D = 0
//                arms) or sin(theta5) this small: the free angle is taken
//                from q_ref.
constexpr double kReachSlack = 1e-9;
constexpr double kAxisEps = 1e-9;

// R <- R * Rz(t) Rx(alpha), rotation part of the DH product.
inline void rot_dh(Eigen::Matrix3d &R, double t, double ca, double sa)
{
    const double ct = std::cos(t), st = std::sin(t);
    const Eigen::Vector3d cx = R.col(0) * ct + R.col(1) * st;
    const Eigen::Vector3d cy = R.col(1) * ct - R.col(0) * st;
    const Eigen::Vector3d cz = R.col(2);
    R.col(0) = cx;
    R.col(1) = cy * ca + cz * sa;
    R.col(2) = cz * ca - cy * sa;
}

inline double wrap_near(double a, double ref)
{
    return a + 2 * kPi * std::round((ref - a) / (2 * kPi));
}

} // namespace

std::string branch_name(uint8_t b)
{
    std::string s = (b & kBranchArmLeft) ? "left" : "right";
    s += (b & kBranchElbowDown) ? "/down" : "/up";
    s += (b & kBranchWristFlip) ? "/flip" : "/noflip";
    return s;
}

const char *ik_status_name(IkStatus s)
{
    switch (s) {
    case IkStatus::kOk:
        return "ok";
    case IkStatus::kUnreachable:
        return "unreachable";
    case IkStatus::kOutsideLimits:
        return "outside joint limits";
    case IkStatus::kNoClosedForm:
        return "no closed form for this arm";
    case IkStatus::kInvalidInput:
        return "invalid (non-finite) input";
    }
    return "?";
}

IkResult ik_analytic(const RobotModel &m, const Eigen::Isometry3d &T_base_tool,
                     const JointVector &q_ref, const IkOptions &opt)
{
    IkResult res;
    if (m.ik_structure() != IkStructure::kPumaType) {
        res.status = IkStatus::kNoClosedForm;
        return res;
    }
    if (!T_base_tool.matrix().allFinite() || !q_ref.allFinite()) {
        res.status = IkStatus::kInvalidInput;
        return res;
    }
    const DhRow &r1 = m.dh(0), &r2 = m.dh(1), &r3 = m.dh(2), &r4 = m.dh(3), &r6 = m.dh(5);
    const double s1 = m.sin_alpha(0), s3 = m.sin_alpha(2), s4 = m.sin_alpha(3), s5 = m.sin_alpha(4);
    const double ca6 = m.cos_alpha(5), sa6 = m.sin_alpha(5);

    // Flange pose in frame 0.
    Eigen::Isometry3d T06 = T_base_tool;
    if (!m.T_base_0().matrix().isIdentity(0.0))
        T06 = m.T_base_0().inverse(Eigen::Isometry) * T06;
    if (!m.T_flange_tool().matrix().isIdentity(0.0))
        T06 = T06 * m.T_flange_tool().inverse(Eigen::Isometry);
    const Eigen::Matrix3d R06 = T06.linear();
    const Eigen::Vector3d w =
        T06.translation() - R06 * Eigen::Vector3d(r6.a, r6.d * sa6, r6.d * ca6);

    // theta-space reference (theta = q + offset).
    JointVector th_ref;
    for (int i = 0; i < kJoints; ++i)
        th_ref[i] = q_ref[i] + m.dh(i).offset;

    const double D = r2.d + r3.d;
    const double a2 = r2.a;
    const double L = std::hypot(r3.a, r4.d);
    const double beta = std::atan2(-s3 * r4.d, r3.a);
    const double r_sq = w.x() * w.x() + w.y() * w.y();
    double k_sq = r_sq - D * D;
    if (k_sq < 0) {
        if (k_sq < -kReachSlack * std::max(1.0, D * D)) {
            res.status = IkStatus::kUnreachable;
            return res;
        }
        k_sq = 0; // wrist centre on the offset cylinder: both arm branches coincide
    }
    const double k_abs = std::sqrt(k_sq);
    // Shoulder axis singularity (only possible with D = 0): theta1 is free.
    const bool on_axis = std::sqrt(r_sq) < kAxisEps;
    const double phi = on_axis ? th_ref[0] : std::atan2(w.y(), w.x());
    const double y1 = s1 * (w.z() - r1.d);

    const Eigen::Matrix3d Rx6 =
        (Eigen::Matrix3d() << 1, 0, 0, 0, ca6, -sa6, 0, sa6, ca6).finished();
    // R06 Rx(alpha6)^T, shared by all branches.
    const Eigen::Matrix3d R06x = R06 * Rx6.transpose();

    bool any_reachable = false;
    for (int arm = 0; arm < 2; ++arm) {
        const double arm_sign = (arm == 0 ? 1.0 : -1.0);
        // Right arm (Lee): d(w_z)/d(theta2) = s1 * x1 > 0.
        const double k = arm_sign * s1 * k_abs;
        const double t1 = on_axis ? (arm == 0 ? phi : phi + kPi) : phi - std::atan2(-s1 * D, k);
        const double x1 = k - r1.a;
        const double rho_sq = x1 * x1 + y1 * y1;
        double cpsi = (rho_sq - a2 * a2 - L * L) / (2 * a2 * L);
        if (std::fabs(cpsi) > 1) {
            if (std::fabs(cpsi) > 1 + kReachSlack)
                continue;             // too far or too close
            cpsi = cpsi > 0 ? 1 : -1; // elbow stretched / folded
        }
        any_reachable = true;
        const double psi_abs = std::acos(cpsi);
        const double spsi_abs = std::sqrt(std::max(0.0, 1 - cpsi * cpsi));
        const double gamma = std::atan2(y1, x1);
        // R01 = Rz(t1) Rx(alpha1); alpha2 = 0 makes R03 = R01 Rz(t2 + t3) Rx(alpha3).
        Eigen::Matrix3d R01 = Eigen::Matrix3d::Identity();
        rot_dh(R01, t1, m.cos_alpha(0), s1);
        for (int elbow = 0; elbow < 2; ++elbow) {
            // Elbow up (above the shoulder-wrist line) <=> sin(psi) * arm_sign < 0.
            const double sel = (elbow == 0 ? -1.0 : 1.0) * arm_sign;
            const double psi = sel * psi_abs;
            const double t2 = gamma - std::atan2(L * sel * spsi_abs, a2 + L * cpsi);
            const double t3 = psi - beta;

            Eigen::Matrix3d R03 = R01;
            rot_dh(R03, t2 + t3, m.cos_alpha(2), s3);
            // M = Rz4 Rx4 Rz5 Rx5 Rz6 (alpha6 peeled off on the right).
            const Eigen::Matrix3d M = R03.transpose() * R06x;
            const double c5 = -s4 * s5 * M(2, 2);
            const double s5_abs = std::hypot(M(0, 2), M(1, 2));
            double t4, t5, t6;
            if (s5_abs < kAxisEps) {
                // theta5 = 0 or pi: only theta4 +- theta6 is defined; keep
                // theta4 where it was (continuity) and let theta6 absorb the rest.
                t4 = th_ref[3];
                t5 = std::atan2(s5_abs, c5);
                Eigen::Matrix3d R35 = Eigen::Matrix3d::Identity();
                rot_dh(R35, t4, 0.0, s4);
                rot_dh(R35, t5, 0.0, s5);
                const Eigen::Matrix3d R6 = R35.transpose() * M; // = Rz(t6)
                t6 = std::atan2(R6(1, 0), R6(0, 0));
            } else {
                // Third column of M: s5 (c4 S5, s4 S5, .); third row: s4 S5 (c6, -s6, .).
                t4 = std::atan2(s5 * M(1, 2), s5 * M(0, 2));
                t5 = std::atan2(s5_abs, c5);
                t6 = std::atan2(-s4 * M(2, 1), s4 * M(2, 0));
            }
            for (int flip = 0; flip < 2; ++flip) {
                // The flipped wrist reaches the same orientation:
                // Rz(t4 + pi) Rx4 Rz(-t5) Rx5 Rz(t6 + pi) = Rz(t4) Rx4 Rz(t5) Rx5 Rz(t6).
                const double th[6] = {
                    t1, t2, t3, flip ? t4 + kPi : t4, flip ? -t5 : t5, flip ? t6 + kPi : t6};
                IkSolution sol;
                sol.branch = static_cast<uint8_t>((arm ? kBranchArmLeft : 0) |
                                                  (elbow ? kBranchElbowDown : 0) |
                                                  (flip ? kBranchWristFlip : 0));
                bool ok = true;
                for (int i = 0; i < kJoints && ok; ++i) {
                    const double qi = th[i] - m.dh(i).offset;
                    if (opt.apply_limits) {
                        auto v = m.wrap_into_limits(i, qi, q_ref[i]);
                        if (!v)
                            ok = false;
                        else
                            sol.q[i] = *v;
                    } else {
                        sol.q[i] = wrap_near(qi, q_ref[i]);
                    }
                }
                if (ok)
                    res.solutions[static_cast<size_t>(res.count++)] = sol;
            }
        }
    }
    if (res.count > 0)
        res.status = IkStatus::kOk;
    else
        res.status = any_reachable ? IkStatus::kOutsideLimits : IkStatus::kUnreachable;
    return res;
}

int nearest_solution(const IkResult &r, const JointVector &q)
{
    int best = -1;
    double best_d = 0;
    for (int i = 0; i < r.count; ++i) {
        const double d = (r.solutions[static_cast<size_t>(i)].q - q).squaredNorm();
        if (best < 0 || d < best_d) {
            best = i;
            best_d = d;
        }
    }
    return best;
}

} // namespace tars::kin
