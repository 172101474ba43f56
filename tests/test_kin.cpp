// Check suite of client/kin: forward kinematics against hand-derived DH
// products, frame identities, closed-form IK round trips over random poses
// and every branch, singular configurations, limits, Jacobian against finite
// differences, numeric IK, jog commands, robot files and body geometry.
#include "kin/arm_geometry.hpp"
#include "kin/forward.hpp"
#include "kin/ik.hpp"
#include "kin/jacobian.hpp"
#include "kin/jog.hpp"
#include "kin/robot_model.hpp"
#include "mem_limit.hpp"

#include <check.h>

#include <cmath>
#include <random>
#include <string>

using namespace tars::kin;

namespace {

constexpr double kPi = 3.14159265358979323846;
const std::string kRobots = TARS_KIN_ROBOT_DIR; // tests/data/robots

// PUMA 560 DH constants of DESIGN.md, typed again here on purpose.
constexpr double d1 = 0.67183, a2 = 0.4318, d3 = 0.15005, a3 = 0.0203, d4 = 0.4318;

JointVector jv(double a, double b, double c, double d, double e, double f) {
    JointVector q;
    q << a, b, c, d, e, f;
    return q;
}

double pose_distance(const Eigen::Isometry3d &A, const Eigen::Isometry3d &B) {
    return (A.translation() - B.translation()).norm() + (A.linear() - B.linear()).norm();
}

JointVector random_q(const RobotModel &m, std::mt19937_64 &rng) {
    JointVector q;
    for (int i = 0; i < kJoints; ++i) {
        std::uniform_real_distribution<double> u(m.limits(i).min, m.limits(i).max);
        q[i] = u(rng);
    }
    return q;
}

RobotModel load(const std::string &file) {
    std::string err;
    auto m = load_robot_file(kRobots + "/" + file, &err);
    ck_assert_msg(m.has_value(), "load %s: %s", file.c_str(), err.c_str());
    return *m;
}

Eigen::Matrix3d Ry(double t) { return Eigen::AngleAxisd(t, Eigen::Vector3d::UnitY()).toRotationMatrix(); }

void assert_pose(const Eigen::Isometry3d &T, const Eigen::Vector3d &p, const Eigen::Matrix3d &R,
                 const char *what) {
    ck_assert_msg((T.translation() - p).norm() < 1e-12, "%s: position off by %g m", what,
                  (T.translation() - p).norm());
    ck_assert_msg((T.linear() - R).norm() < 1e-12, "%s: rotation off by %g", what, (T.linear() - R).norm());
}

} // namespace

// Corke's named poses. Expected values by hand: with alpha = 90, 0, -90, 90,
// -90, 0 the rotation is Rz1 Rx(90) Rz2 Rz3 Rx(-90) Rz4 Rx(90) Rz5 Rx(-90) Rz6,
// and Rx(90) Rz(t) Rx(-90) = Ry(-t). At q1 = q4 = q6 = 0 this gives
// R = Ry(-(q2 + q3)) Ry(-q5). The position (d5 = d6 = 0, flange = wrist
// centre) is o4 = (a2 c2 + a3 c23 + d4 s23, -d3, d1 + a2 s2 + a3 s23 - d4 c23)
// in frame 0 (planar arm in the x-z plane, the offset d3 along -y).
START_TEST(test_fk_reference_poses) {
    const RobotModel m = RobotModel::puma560();
    // qz: all zero, forearm vertical.
    assert_pose(flange_pose(m, jv(0, 0, 0, 0, 0, 0)), {a2 + a3, -d3, d1 + d4}, Eigen::Matrix3d::Identity(), "qz");
    // qr: ready, arm straight up: q2 + q3 = 0, o4 = (a3, -d3, d1 + a2 + d4).
    assert_pose(flange_pose(m, jv(0, kPi / 2, -kPi / 2, 0, 0, 0)), {a3, -d3, d1 + a2 + d4},
                Eigen::Matrix3d::Identity(), "qr");
    // qs: stretch, arm horizontal: q2 + q3 = -90, o4 = (a2 + d4, -d3, d1 - a3), R = Ry(90).
    assert_pose(flange_pose(m, jv(0, 0, -kPi / 2, 0, 0, 0)), {a2 + d4, -d3, d1 - a3}, Ry(kPi / 2), "qs");
    // qn: nominal, q2 = 45, q3 = 180, q5 = 45: c23 = s23 = -sqrt(1/2),
    // R = Ry(-225) Ry(-45) = Ry(90).
    const double h = std::sqrt(0.5);
    assert_pose(flange_pose(m, jv(0, kPi / 4, kPi, 0, kPi / 4, 0)),
                {(a2 - a3 + d4) * h, -d3, d1 + (a2 - a3 - d4) * h}, Ry(kPi / 2), "qn");
}
END_TEST

START_TEST(test_fk_matches_reference_product) {
    std::mt19937_64 rng(1);
    for (const char *file : {"puma_mounted.yaml", "no_offset_arm.yaml", "offset_wrist_arm.yaml"}) {
        const RobotModel m = load(file);
        for (int n = 0; n < 2000; ++n) {
            const JointVector q = random_q(m, rng);
            ck_assert_msg(pose_distance(flange_pose(m, q), flange_pose_reference(m, q)) < 1e-12,
                          "%s: fast FK differs from the DH product", file);
        }
    }
}
END_TEST

START_TEST(test_frame_composition) {
    const RobotModel m = load("puma_mounted.yaml");
    std::mt19937_64 rng(2);
    for (int n = 0; n < 1000; ++n) {
        const JointVector q = random_q(m, rng);
        const auto f = link_frames(m, q);
        ck_assert(pose_distance(f[0], m.T_base_0()) < 1e-15);
        for (int i = 0; i < kJoints; ++i)
            ck_assert_msg(pose_distance(f[i] * dh_transform(m, i, q[i]), f[i + 1]) < 1e-12,
                          "T_base_%d * T_%d_%d != T_base_%d", i, i, i + 1, i + 1);
        ck_assert(pose_distance(f[6], flange_pose(m, q)) < 1e-12);
        ck_assert(pose_distance(f[6] * m.T_flange_tool(), tool_pose(m, q)) < 1e-12);
        ck_assert(pose_distance(m.T_base_0() * flange_pose_in_frame0(m, q), flange_pose(m, q)) < 1e-12);
        for (const auto &T : f) // every frame stays a rigid transform
            ck_assert((T.linear().transpose() * T.linear() - Eigen::Matrix3d::Identity()).norm() < 1e-12);
    }
}
END_TEST

// The central property: for 10^5 random configurations within the limits,
// every returned branch reproduces the pose, lies within the limits, and the
// original configuration is among them.
START_TEST(test_ik_round_trip_random) {
    const RobotModel m = RobotModel::puma560();
    std::mt19937_64 rng(3);
    int found_original = 0, total = 100000;
    for (int n = 0; n < total; ++n) {
        const JointVector q = random_q(m, rng);
        const Eigen::Isometry3d T = tool_pose(m, q);
        const IkResult r = ik_analytic(m, T, JointVector::Zero());
        ck_assert_msg(r.status == IkStatus::kOk && r.count >= 1, "sample %d: no solution", n);
        bool has_q = false;
        for (int i = 0; i < r.count; ++i) {
            const JointVector &s = r.solutions[i].q;
            ck_assert_msg(m.within_limits(s), "sample %d branch %s outside limits", n,
                          branch_name(r.solutions[i].branch).c_str());
            const double e = pose_distance(tool_pose(m, s), T);
            ck_assert_msg(e < 1e-9, "sample %d branch %s: pose error %g", n,
                          branch_name(r.solutions[i].branch).c_str(), e);
            for (int j = 0; j < i; ++j) ck_assert(r.solutions[j].branch != r.solutions[i].branch);
            // Joint 6 spans more than 2*pi: compare angles modulo 2*pi.
            bool same = true;
            for (int j = 0; j < kJoints; ++j)
                same = same && std::fabs(std::remainder(s[j] - q[j], 2 * kPi)) < 1e-6;
            has_q = has_q || same;
        }
        found_original += has_q;
    }
    // Only near-singular samples (theta5 ~ 0 picks theta4 from the
    // reference) may miss the original; they are rare.
    ck_assert_msg(found_original > total - 20, "original found in %d of %d", found_original, total);
}
END_TEST

// Without limit filtering every pose of a generic configuration has all 8
// branches, each reproducing the pose: checks every branch, not just those
// the limits keep.
START_TEST(test_ik_all_eight_branches) {
    for (const char *file : {"puma560.yaml", "puma_mounted.yaml", "no_offset_arm.yaml"}) {
        const RobotModel m = load(file);
        std::mt19937_64 rng(4);
        IkOptions opt;
        opt.apply_limits = false;
        for (int n = 0; n < 20000; ++n) {
            const JointVector q = random_q(m, rng);
            const Eigen::Isometry3d T = tool_pose(m, q);
            const IkResult r = ik_analytic(m, T, q, opt);
            ck_assert_msg(r.count == 8, "%s sample %d: %d branches", file, n, r.count);
            for (int i = 0; i < 8; ++i) {
                ck_assert_int_eq(r.solutions[i].branch, i);
                ck_assert_msg(pose_distance(tool_pose(m, r.solutions[i].q), T) < 1e-9,
                              "%s sample %d branch %s", file, n, branch_name(i).c_str());
            }
            // Continuity: the solution nearest the reference is the reference.
            const int k = nearest_solution(r, q);
            ck_assert_msg((r.solutions[k].q - q).cwiseAbs().maxCoeff() < 1e-6 ||
                              std::fabs(std::sin(q[4] + m.dh(4).offset)) < 1e-3,
                          "%s sample %d: nearest branch is not the seed", file, n);
        }
    }
}
END_TEST

START_TEST(test_ik_branch_labels) {
    const RobotModel m = RobotModel::puma560();
    // qn is the classic right-arm, elbow-up, no-flip posture.
    const JointVector qn = jv(0, kPi / 4, -kPi, 0, kPi / 4, 0);
    const IkResult r = ik_analytic(m, tool_pose(m, qn), JointVector::Zero());
    bool seen = false;
    for (int i = 0; i < r.count; ++i)
        if ((r.solutions[i].q - qn).cwiseAbs().maxCoeff() < 1e-9) {
            const std::string name = branch_name(r.solutions[i].branch);
            ck_assert_str_eq(name.c_str(), "right/up/noflip");
            seen = true;
        }
    ck_assert(seen);
    // Elbow up means the elbow (origin of frame 2) lies above the shoulder -
    // wrist line, for every solution.
    IkOptions opt;
    opt.apply_limits = false;
    const IkResult all = ik_analytic(m, tool_pose(m, jv(0.3, 0.5, -1.2, 0.4, 0.6, 0.2)), JointVector::Zero(), opt);
    ck_assert_int_eq(all.count, 8);
    for (int i = 0; i < 8; ++i) {
        const auto f = link_frames(m, all.solutions[i].q);
        const Eigen::Vector3d s = f[1].translation(), e = f[2].translation(), w = f[4].translation();
        // Height of the elbow above the shoulder-wrist line at the elbow's
        // position along it.
        const Eigen::Vector3d u = (w - s).normalized();
        const Eigen::Vector3d perp = (e - s) - u * u.dot(e - s);
        const bool up = perp.z() > 0;
        ck_assert_msg(up == !(all.solutions[i].branch & kBranchElbowDown), "branch %s: elbow height %g",
                      branch_name(all.solutions[i].branch).c_str(), perp.z());
        ck_assert(((all.solutions[i].branch & kBranchWristFlip) != 0) == (std::sin(all.solutions[i].q[4]) < 0));
    }
}
END_TEST

START_TEST(test_ik_wrist_singularity) {
    const RobotModel m = RobotModel::puma560();
    const JointVector q = jv(0.3, 0.2, -0.5, 0.7, 0.0, -0.4);
    const Eigen::Isometry3d T = tool_pose(m, q);
    const IkResult r = ik_analytic(m, T, q);
    ck_assert(r.status == IkStatus::kOk);
    for (int i = 0; i < r.count; ++i) {
        ck_assert(r.solutions[i].q.allFinite());
        ck_assert(pose_distance(tool_pose(m, r.solutions[i].q), T) < 1e-9);
    }
    // theta4 is kept from the reference, so the nearest solution is q itself.
    const int k = nearest_solution(r, q);
    ck_assert_msg((r.solutions[k].q - q).cwiseAbs().maxCoeff() < 1e-9, "wrist singular: jumped");
    const SingularityMeasures s = singularity_measures(m, q);
    ck_assert(s.analytic);
    ck_assert(s.wrist < 1e-12);
    ck_assert(s.sigma_min < 1e-9);
    ck_assert(manipulability(jacobian_base(m, q)) < 1e-9);
}
END_TEST

START_TEST(test_ik_elbow_stretched) {
    const RobotModel m = RobotModel::puma560();
    // psi = q3 + beta = 0 with beta = atan2(d4, a3): forearm in line with the upper arm.
    const double q3 = -std::atan2(d4, a3);
    const JointVector q = jv(0.2, 0.4, q3, 0.3, 0.5, 0.1);
    const Eigen::Isometry3d T = tool_pose(m, q);
    const IkResult r = ik_analytic(m, T, q);
    ck_assert(r.status == IkStatus::kOk && r.count >= 2);
    for (int i = 0; i < r.count; ++i) {
        ck_assert(r.solutions[i].q.allFinite());
        ck_assert(pose_distance(tool_pose(m, r.solutions[i].q), T) < 1e-7);
    }
    ck_assert(singularity_measures(m, q).elbow < 1e-12);
    // A hair further out is unreachable, explicitly.
    Eigen::Isometry3d far = T;
    const Eigen::Vector3d w = link_frames(m, q)[4].translation();
    const Eigen::Vector3d sh = link_frames(m, q)[1].translation();
    far.translation() += (w - sh).normalized() * 1e-4;
    ck_assert(ik_analytic(m, far, q).status == IkStatus::kUnreachable);
}
END_TEST

START_TEST(test_ik_shoulder_singularities) {
    // PUMA: wrist centre on the offset cylinder r = d3 (both arms coincide).
    const RobotModel m = RobotModel::puma560();
    const double phi = std::atan2(a3, d4);
    const JointVector q = jv(0.4, kPi / 2, phi - kPi / 2, 0.2, 0.7, 0.3);
    ck_assert(singularity_measures(m, q).shoulder < 1e-12);
    const IkResult r = ik_analytic(m, tool_pose(m, q), q);
    ck_assert(r.status == IkStatus::kOk);
    for (int i = 0; i < r.count; ++i)
        ck_assert(pose_distance(tool_pose(m, r.solutions[i].q), tool_pose(m, q)) < 1e-7);
    // Wrist centre inside the cylinder: unreachable, not NaN.
    Eigen::Isometry3d T = tool_pose(m, q);
    T.translation().head<2>() *= 0.5;
    ck_assert(ik_analytic(m, T, q).status == IkStatus::kUnreachable);

    // No-offset arm: wrist centre exactly on the shoulder axis, theta1 free ->
    // taken from the reference.
    const RobotModel n = load("no_offset_arm.yaml");
    // theta2 = q2 + pi/2 = pi/2 (upper arm up), theta3 = pi/2 (forearm up along z0).
    const JointVector qa = jv(0.9, 0.0, kPi / 2, 0.3, 0.8, -0.2);
    const auto f = link_frames(n, qa);
    ck_assert_msg(f[4].translation().head<2>().norm() < 1e-12, "fixture: wrist centre not on axis");
    const IkResult ra = ik_analytic(n, tool_pose(n, qa), qa);
    ck_assert(ra.status == IkStatus::kOk);
    for (int i = 0; i < ra.count; ++i)
        ck_assert(pose_distance(tool_pose(n, ra.solutions[i].q), tool_pose(n, qa)) < 1e-9);
    ck_assert((ra.solutions[nearest_solution(ra, qa)].q - qa).cwiseAbs().maxCoeff() < 1e-9);
}
END_TEST

START_TEST(test_ik_limits_and_unreachable) {
    const RobotModel m = RobotModel::puma560();
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(3, 0, 1);
    IkResult r = ik_analytic(m, T, JointVector::Zero());
    ck_assert(r.status == IkStatus::kUnreachable);
    ck_assert_int_eq(r.count, 0);
    ck_assert(!solve_ik(m, T, JointVector::Zero()).has_value());

    const RobotModel narrow = load("narrow_limits.yaml");
    const JointVector side = jv(kPi / 2, 0.5, -1.0, 0.2, 0.5, 0.1);
    r = ik_analytic(narrow, tool_pose(narrow, side), JointVector::Zero());
    ck_assert_msg(r.status == IkStatus::kOutsideLimits, "status %s", ik_status_name(r.status));
    IkStatus st = IkStatus::kOk;
    ck_assert(!solve_ik(narrow, tool_pose(narrow, side), JointVector::Zero(), &st));
    ck_assert(st == IkStatus::kOutsideLimits);

    // Wrapping into the limits: joint 6 spans +-266 deg, so +-pi representatives
    // both fit; the one nearest the reference is chosen.
    ck_assert(std::fabs(*m.wrap_into_limits(5, 3.0, 0.0) - 3.0) < 1e-15);
    ck_assert(std::fabs(*m.wrap_into_limits(5, 3.0, -3.0) - (3.0 - 2 * kPi)) < 1e-15);
    ck_assert(!m.wrap_into_limits(4, 2.5, 0.0).has_value()); // +-100 deg: 143 deg never fits
    ck_assert(!m.within_limits(jv(0, 0, 0, 0, NAN, 0)));
    ck_assert_int_eq(m.first_violated_joint(jv(0, -1.0, 0, 0, 0, 0)), 1);
}
END_TEST

// No input drives the inverse into NaN: random (also non-reachable and
// non-rotation-preserving-scale) poses and all singular structures.
START_TEST(test_ik_never_nan) {
    const RobotModel m = RobotModel::puma560();
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> u(-1.5, 1.5);
    for (int n = 0; n < 50000; ++n) {
        Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
        T.linear() = Eigen::Quaterniond::UnitRandom().toRotationMatrix();
        T.translation() = Eigen::Vector3d(u(rng), u(rng), u(rng));
        if (n % 7 == 0) T.translation().head<2>().setZero(); // on the base axis
        const IkResult r = ik_analytic(m, T, JointVector::Zero());
        for (int i = 0; i < r.count; ++i) {
            ck_assert(r.solutions[i].q.allFinite());
            ck_assert(pose_distance(tool_pose(m, r.solutions[i].q), T) < 1e-8);
        }
    }
    Eigen::Isometry3d bad = Eigen::Isometry3d::Identity();
    bad.translation().x() = NAN;
    ck_assert(ik_analytic(m, bad, JointVector::Zero()).status == IkStatus::kInvalidInput);
    ck_assert(!ik_numeric(m, bad, JointVector::Zero()).converged);
}
END_TEST

START_TEST(test_jacobian_finite_differences) {
    for (const char *file : {"puma_mounted.yaml", "offset_wrist_arm.yaml"}) {
        const RobotModel m = load(file);
        std::mt19937_64 rng(6);
        const double h = 1e-6;
        for (int n = 0; n < 200; ++n) {
            const JointVector q = random_q(m, rng);
            const Jacobian J = jacobian_base(m, q);
            const Jacobian Jt = jacobian_tool(m, q);
            const Eigen::Matrix3d R = tool_pose(m, q).linear();
            for (int i = 0; i < kJoints; ++i) {
                JointVector qp = q, qm = q;
                qp[i] += h;
                qm[i] -= h;
                const Eigen::Isometry3d Tp = tool_pose(m, qp), Tm = tool_pose(m, qm);
                const Eigen::Vector3d v = (Tp.translation() - Tm.translation()) / (2 * h);
                const Eigen::AngleAxisd aa(Tp.linear() * Tm.linear().transpose());
                const Eigen::Vector3d w = aa.axis() * aa.angle() / (2 * h);
                ck_assert_msg((J.block<3, 1>(0, i) - v).norm() < 1e-8, "%s: linear column %d", file, i);
                ck_assert_msg((J.block<3, 1>(3, i) - w).norm() < 1e-8, "%s: angular column %d", file, i);
                ck_assert((Jt.block<3, 1>(0, i) - R.transpose() * v).norm() < 1e-8);
            }
        }
    }
}
END_TEST

START_TEST(test_singularity_measures_generic) {
    const RobotModel m = RobotModel::puma560();
    const SingularityMeasures s = singularity_measures(m, jv(0.2, 0.5, -1.3, 0.4, 0.9, 0.1));
    ck_assert(s.analytic);
    ck_assert(s.sigma_min > 1e-3 && s.manipulability > 1e-4);
    ck_assert(s.wrist > 0.5 && s.shoulder > 0.05 && s.elbow > 0.1);
    const SingularityMeasures g = singularity_measures(load("offset_wrist_arm.yaml"), JointVector::Zero());
    ck_assert(!g.analytic);
    ck_assert(std::isfinite(g.sigma_min));
}
END_TEST

START_TEST(test_ik_numeric) {
    // Arm without closed form: from seeds 0.3 rad away, DLS converges to a
    // configuration reproducing the pose.
    const RobotModel m = load("offset_wrist_arm.yaml");
    ck_assert(m.ik_structure() == IkStructure::kNumericOnly);
    ck_assert(ik_analytic(m, Eigen::Isometry3d::Identity(), JointVector::Zero()).status == IkStatus::kNoClosedForm);
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(-0.3, 0.3);
    int ok = 0;
    for (int n = 0; n < 300; ++n) {
        JointVector q = random_q(m, rng) * 0.8;
        const Eigen::Isometry3d T = tool_pose(m, q);
        JointVector seed = q;
        for (int i = 0; i < 6; ++i) seed[i] += u(rng);
        const NumericIkResult r = ik_numeric(m, T, seed);
        ck_assert(r.q.allFinite());
        ck_assert(m.within_limits(r.q));
        if (r.converged) {
            ck_assert(pose_distance(tool_pose(m, r.q), T) < 1e-8);
            ++ok;
        }
    }
    ck_assert_msg(ok >= 295, "numeric IK converged %d/300", ok);
    // It also refines an analytic solution of the PUMA.
    const RobotModel p = RobotModel::puma560();
    const JointVector q = jv(0.1, 0.7, -0.9, 0.3, 0.8, -0.5);
    const NumericIkResult r = ik_numeric(p, tool_pose(p, q), q + JointVector::Constant(0.05));
    ck_assert(r.converged);
    ck_assert((r.q - q).cwiseAbs().maxCoeff() < 1e-8);
}
END_TEST

START_TEST(test_jog_joint) {
    const RobotModel m = RobotModel::puma560();
    const JointVector q = jv(0, 0.5, -1.0, 0, 0.5, 0);
    MoveResult r = move_joint_increment(m, q, jv(0.1, 0, 0, 0, 0, 0));
    ck_assert(r.status == MoveStatus::kOk);
    ck_assert(std::fabs(r.q[0] - 0.1) < 1e-15);
    r = move_joint_increment(m, q, jv(0, 0, 0, 0, 1.5, 0)); // q5 -> 114 deg > 100
    ck_assert(r.status == MoveStatus::kJointLimit);
    ck_assert_int_eq(r.joint, 4);
    ck_assert(r.q == q);
    ck_assert(move_joint_increment(m, q, jv(0, NAN, 0, 0, 0, 0)).status == MoveStatus::kInvalidInput);
    ck_assert(move_joint_absolute(m, q, jv(0, 0, 0, 0, 0, 4.7)).status == MoveStatus::kJointLimit);
}
END_TEST

START_TEST(test_jog_cartesian) {
    for (const char *file : {"puma_mounted.yaml", "offset_wrist_arm.yaml"}) {
        const RobotModel m = load(file);
        const JointVector q = jv(0.2, 0.6, -1.1, 0.3, 0.7, 0.1);
        const Eigen::Isometry3d T = tool_pose(m, q);
        const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
        const Eigen::Matrix3d dM = Eigen::AngleAxisd(0.05, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
        const Eigen::Vector3d dX(0.01, -0.02, 0.005);

        MoveResult r = move_cartesian_increment(m, q, dX, I, JogFrame::kBase);
        ck_assert_msg(r.status == MoveStatus::kOk, "%s: base jog %s", file, move_status_name(r.status));
        Eigen::Isometry3d Tn = tool_pose(m, r.q);
        ck_assert((Tn.translation() - (T.translation() + dX)).norm() < 1e-8);
        ck_assert((Tn.linear() - T.linear()).norm() < 1e-8);

        r = move_cartesian_increment(m, q, Eigen::Vector3d::Zero(), dM, JogFrame::kBase);
        Tn = tool_pose(m, r.q);
        ck_assert(r.status == MoveStatus::kOk);
        ck_assert((Tn.translation() - T.translation()).norm() < 1e-8);
        ck_assert((Tn.linear() - dM * T.linear()).norm() < 1e-8);

        r = move_cartesian_increment(m, q, dX, dM, JogFrame::kTool);
        Tn = tool_pose(m, r.q);
        ck_assert(r.status == MoveStatus::kOk);
        ck_assert((Tn.translation() - (T.translation() + T.linear() * dX)).norm() < 1e-8);
        ck_assert((Tn.linear() - T.linear() * dM).norm() < 1e-8);

        // Wrist frame: a pure rotation leaves the wrist centre and (for
        // PUMA-type arms) joints 1-3 where they were.
        r = move_cartesian_increment(m, q, Eigen::Vector3d::Zero(), dM, JogFrame::kWrist);
        ck_assert(r.status == MoveStatus::kOk);
        const Eigen::Isometry3d F = flange_pose(m, q), Fn = flange_pose(m, r.q);
        ck_assert((Fn.linear() - F.linear() * dM).norm() < 1e-8);
        if (m.ik_structure() == IkStructure::kPumaType)
            ck_assert((r.q.head<3>() - q.head<3>()).cwiseAbs().maxCoeff() < 1e-9);
    }
    const RobotModel m = RobotModel::puma560();
    // Absolute target far away: refused, unchanged.
    Eigen::Isometry3d far = Eigen::Isometry3d::Identity();
    far.translation() = Eigen::Vector3d(2, 2, 2);
    const JointVector q = jv(0.2, 0.6, -1.1, 0.3, 0.7, 0.1);
    MoveResult r = move_pose_absolute(m, q, far);
    ck_assert(r.status == MoveStatus::kUnreachable && r.q == q);
    // Non-rotation dM is refused.
    r = move_cartesian_increment(m, q, Eigen::Vector3d::Zero(), 2 * Eigen::Matrix3d::Identity(), JogFrame::kBase);
    ck_assert(r.status == MoveStatus::kInvalidInput);
    // Through the wrist singularity, a tool rotation about z5 at theta5 ~ 0
    // needs a large theta4/theta6 swing: refused as a jump.
    const JointVector qs = jv(0.2, 0.6, -1.1, 0.3, 1e-4, 0.1);
    const Eigen::Matrix3d rot_x = Eigen::AngleAxisd(0.01, Eigen::Vector3d::UnitX()).toRotationMatrix();
    r = move_cartesian_increment(m, qs, Eigen::Vector3d::Zero(), rot_x, JogFrame::kTool);
    ck_assert_msg(r.status == MoveStatus::kBranchJump, "status %s", move_status_name(r.status));
    ck_assert(r.q == qs);
    ck_assert(gripper_increment(0.9, 0.5) == 1.0 && gripper_increment(0.1, -0.5) == 0.0);
    ck_assert(gripper_increment(NAN, 0.25) == 0.25);
}
END_TEST

START_TEST(test_robot_file_puma_matches_builtin) {
    const RobotModel f = load("puma560.yaml");
    const RobotModel b = RobotModel::puma560();
    ck_assert(f.ik_structure() == IkStructure::kPumaType);
    for (int i = 0; i < kJoints; ++i) {
        ck_assert(std::fabs(f.dh(i).a - b.dh(i).a) < 1e-15 && std::fabs(f.dh(i).d - b.dh(i).d) < 1e-15);
        ck_assert(std::fabs(f.dh(i).alpha - b.dh(i).alpha) < 1e-15);
        ck_assert(std::fabs(f.limits(i).min - b.limits(i).min) < 1e-12);
        ck_assert(std::fabs(f.limits(i).max - b.limits(i).max) < 1e-12);
        ck_assert(std::fabs(f.limits(i).vel_max - b.limits(i).vel_max) < 1e-12);
        ck_assert(std::fabs(f.link_radius(i) - b.link_radius(i)) < 1e-15);
    }
    ck_assert(!f.description().has_base_transform && !f.description().has_tool_transform);
    const RobotModel mt = load("puma_mounted.yaml");
    ck_assert(mt.description().has_base_transform && mt.description().has_tool_transform);
    ck_assert((mt.T_base_0().translation() - Eigen::Vector3d(0.5, -0.2, 0.8)).norm() < 1e-15);
    ck_assert(std::fabs(mt.T_flange_tool().translation().z() - 0.1) < 1e-15);
    ck_assert(std::fabs(mt.gripper().stroke - 0.05) < 1e-15);
}
END_TEST

START_TEST(test_robot_file_errors) {
    struct Case {
        const char *file;
        const char *expect; // substring of the one-line error
    } cases[] = {
        {"five_joints.yaml", "joints: need a list of exactly 6 joints"},
        {"seven_joints.yaml", "joints: need a list of exactly 6 joints"},
        {"unknown_key.yaml", "unknown_key.yaml:7: joints[2].offest: unknown key"},
        {"not_a_number.yaml", "joints[2].alpha: not a number"},
        {"min_above_max.yaml", "joints[3].max: must be greater than min"},
        {"missing_d.yaml", "joints[4].d: missing"},
        {"wrong_convention.yaml", "convention: unsupported 'modified_dh'"},
        {"syntax_error.yaml", "syntax_error.yaml:"},
        {"infinite.yaml", "joints[4].d: not finite"},
        // finite but implausible (issue 14: a: 1e308 was accepted)
        {"huge_link.yaml", "joints[1].a: 1e+308 is beyond the plausible +-10 m"},
        {"huge_limit.yaml", "joints[3].max: 1e+09 is beyond the plausible +-720 deg"},
        {"huge_speed.yaml", "joints[0].vel_max:"},
        {"short_base.yaml", "base.xyz: need a list of 3 numbers"},
        {"does_not_exist.yaml", "does_not_exist.yaml: cannot open"},
    };
    for (const Case &c : cases) {
        std::string err;
        auto m = load_robot_file(kRobots + "/bad/" + c.file, &err);
        ck_assert_msg(!m.has_value(), "%s loaded", c.file);
        ck_assert_msg(err.find(c.expect) != std::string::npos, "%s: error '%s' lacks '%s'", c.file,
                      err.c_str(), c.expect);
        ck_assert_msg(err.find('\n') == std::string::npos, "%s: error is not one line", c.file);
    }
    std::string err;
    ck_assert(!load_robot_yaml("", "empty.yaml", &err));
    ck_assert(err.find("empty.yaml") != std::string::npos);
    RobotDescription d = RobotModel::puma560().description();
    d.limits[2].vel_max = 0;
    ck_assert(!RobotModel::create(d, &err));
    ck_assert(err.find("joints[2].vel_max") != std::string::npos);
}
END_TEST

// Found while fuzzing the loaders (issue 14): yaml-cpp builds every value of
// a file before the loader looks at it (~500 bytes and ~10 us each), so a
// robot file of 10^6 values took minutes and half a gigabyte to refuse. Now
// they are counted first and refused at 4096, within a 64 MB allowance.
START_TEST(test_huge_robot_file_refused_before_it_is_built) {
    limit_address_space(64ul << 20);
    std::string text = "name: big\nconvention: standard_dh\njoints: [0";
    for (int k = 1; k < 1000000; ++k) text += ", 0";
    text += "]\n";
    std::string err;
    ck_assert(!load_robot_yaml(text, "big.yaml", &err));
    ck_assert_msg(err == "big.yaml:3: more than 4096 values", "%s", err.c_str());
    ck_assert(!load_robot_yaml("joints: " + std::string(100, '['), "deep.yaml", &err));
    ck_assert_msg(err == "deep.yaml:1: nested deeper than 16 levels", "%s", err.c_str());
    // the DH files of the tree are far inside the budget
    ck_assert_msg(load_robot_file(kRobots + "/narrow_limits.yaml", &err).has_value(), "%s",
                  err.c_str());
}
END_TEST

START_TEST(test_arm_geometry) {
    for (const char *file : {"puma560.yaml", "puma_mounted.yaml", "no_offset_arm.yaml"}) {
        const RobotModel m = load(file);
        std::mt19937_64 rng(8);
        for (int n = 0; n < 200; ++n) {
            const JointVector q = random_q(m, rng);
            const tars::SceneGeometry g = arm_geometry(m, q, 0.5);
            const auto f = link_frames(m, q);
            // Every joint origin strictly inside a solid, by at least 1 cm.
            for (const auto &F : f) {
                const Eigen::Vector3d o = F.translation();
                bool inside = false;
                for (const auto &s : g.spheres) inside |= (o - s.centre_base).norm() < s.radius - 0.01;
                ck_assert_msg(inside, "%s: a joint origin is outside every solid", file);
            }
            bool ids[8] = {};
            for (const auto &c : g.cylinders) {
                ck_assert(c.id >= 1 && c.id <= 6 && c.radius > 0);
                ck_assert((c.p1_base - c.p0_base).norm() > 1e-6);
                ids[c.id] = true;
            }
            for (const auto &b : g.boxes) ck_assert_int_eq(b.id, tars::kMaskGripper);
            ck_assert_int_eq(static_cast<int>(g.boxes.size()), 3);
            ck_assert(ids[1] && ids[2] && ids[4]);
        }
    }
    // Opening the gripper widens the gap between the fingers by the stroke.
    const RobotModel m = RobotModel::puma560();
    const auto closed = arm_geometry(m, JointVector::Zero(), 0.0);
    const auto open = arm_geometry(m, JointVector::Zero(), 1.0);
    const auto gap = [](const tars::SceneGeometry &g) {
        return (g.boxes[1].T_base_box.translation() - g.boxes[2].T_base_box.translation()).norm();
    };
    ck_assert(std::fabs(gap(open) - gap(closed) - m.gripper().stroke) < 1e-12);
    ck_assert(std::fabs(gap(arm_geometry(m, JointVector::Zero(), NAN)) - gap(closed)) < 1e-15);
    ck_assert(std::fabs(gap(arm_geometry(m, JointVector::Zero(), 7.0)) - gap(open)) < 1e-15);
}
END_TEST

static Suite *kin_suite() {
    Suite *s = suite_create("kin");
    TCase *fk = tcase_create("forward");
    tcase_add_test(fk, test_fk_reference_poses);
    tcase_add_test(fk, test_fk_matches_reference_product);
    tcase_add_test(fk, test_frame_composition);
    suite_add_tcase(s, fk);
    TCase *ik = tcase_create("inverse");
    tcase_set_timeout(ik, 120);
    tcase_add_test(ik, test_ik_round_trip_random);
    tcase_add_test(ik, test_ik_all_eight_branches);
    tcase_add_test(ik, test_ik_branch_labels);
    tcase_add_test(ik, test_ik_wrist_singularity);
    tcase_add_test(ik, test_ik_elbow_stretched);
    tcase_add_test(ik, test_ik_shoulder_singularities);
    tcase_add_test(ik, test_ik_limits_and_unreachable);
    tcase_add_test(ik, test_ik_never_nan);
    tcase_add_test(ik, test_ik_numeric);
    suite_add_tcase(s, ik);
    TCase *jac = tcase_create("jacobian");
    tcase_set_timeout(jac, 60);
    tcase_add_test(jac, test_jacobian_finite_differences);
    tcase_add_test(jac, test_singularity_measures_generic);
    suite_add_tcase(s, jac);
    TCase *jog = tcase_create("jog");
    tcase_add_test(jog, test_jog_joint);
    tcase_add_test(jog, test_jog_cartesian);
    suite_add_tcase(s, jog);
    TCase *file = tcase_create("robot_file");
    tcase_add_test(file, test_robot_file_puma_matches_builtin);
    tcase_add_test(file, test_robot_file_errors);
    tcase_add_test(file, test_huge_robot_file_refused_before_it_is_built);
    tcase_add_test(file, test_arm_geometry);
    suite_add_tcase(s, file);
    return s;
}

int main() {
    SRunner *sr = srunner_create(kin_suite());
    srunner_run_all(sr, CK_NORMAL);
    const int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed == 0 ? 0 : 1;
}
