// Check suite of URDF robot models (client/kin/urdf_file.cpp, chain_to_dh.cpp):
// FK against a direct evaluation of the URDF written here with urdfdom
// (independent of the loader), the hand-written PUMA 560 URDF against the
// built-in model and its closed-form IK, a UR5-like generic chain with
// numeric IK, Jacobians against finite differences, the YAML wrapper, body
// geometry, and one-line errors for bad files.
#include "kin/arm_geometry.hpp"
#include "kin/chain_to_dh.hpp"
#include "kin/forward.hpp"
#include "kin/ik.hpp"
#include "kin/jacobian.hpp"
#include "kin/robot_model.hpp"

// urdfdom before check.h: Check's fail() macro breaks TinyXML's headers.
#include <urdf_parser/urdf_parser.h>

#include <check.h>

#include <cmath>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

using namespace tars::kin;

namespace
{

const std::string kRobots = TARS_KIN_ROBOT_DIR; // tests/data/robots

std::string slurp(const std::string &path)
{
    std::ifstream in(path);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

RobotModel load(const std::string &file)
{
    std::string err;
    auto m = load_robot_file(kRobots + "/" + file, &err);
    ck_assert_msg(m.has_value(), "load %s: %s", file.c_str(), err.c_str());
    return *m;
}

JointVector random_q(const RobotModel &m, std::mt19937_64 &rng)
{
    JointVector q;
    for (int i = 0; i < kJoints; ++i)
        q[i] = std::uniform_real_distribution<double>(m.limits(i).min, m.limits(i).max)(rng);
    return q;
}

double pose_distance(const Eigen::Isometry3d &A, const Eigen::Isometry3d &B)
{
    return (A.translation() - B.translation()).norm() + (A.linear() - B.linear()).norm();
}

// The URDF chain evaluated directly: from `tip` up to `base` through
// urdfdom's joints, T = prod(origin_j * Rot(axis_j, q_j)) with fixed joints
// contributing their origin only. Moving joints take q in chain order.
struct DirectChain {
    std::vector<Eigen::Isometry3d> origin;
    std::vector<Eigen::Vector3d> axis;
    std::vector<bool> moving;

    DirectChain(const std::string &file, const std::string &base, const std::string &tip)
    {
        urdf::ModelInterfaceSharedPtr m = urdf::parseURDF(slurp(kRobots + "/" + file));
        ck_assert_msg(m != nullptr, "urdfdom cannot parse %s", file.c_str());
        std::vector<urdf::JointConstSharedPtr> rev;
        for (auto l = m->getLink(tip); l && l->name != base;
             l = m->getLink(l->parent_joint->parent_link_name))
            rev.push_back(l->parent_joint);
        for (auto it = rev.rbegin(); it != rev.rend(); ++it) {
            const urdf::Pose &p = (*it)->parent_to_joint_origin_transform;
            Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
            T.translation() << p.position.x, p.position.y, p.position.z;
            T.linear() = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z)
                             .toRotationMatrix();
            origin.push_back(T);
            axis.push_back(
                Eigen::Vector3d((*it)->axis.x, (*it)->axis.y, (*it)->axis.z).normalized());
            moving.push_back((*it)->type != urdf::Joint::FIXED);
        }
    }
    Eigen::Isometry3d eval(const JointVector &q) const
    {
        Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
        int k = 0;
        for (size_t j = 0; j < origin.size(); ++j) {
            T = T * origin[j];
            if (moving[j])
                T = T * Eigen::AngleAxisd(q[k++], axis[j]);
        }
        ck_assert_int_eq(k, kJoints);
        return T;
    }
};

// Central differences of tool_pose against jacobian_base.
void check_jacobian(const RobotModel &m, const char *what, unsigned seed)
{
    std::mt19937_64 rng(seed);
    const double h = 1e-6;
    for (int n = 0; n < 200; ++n) {
        const JointVector q = random_q(m, rng);
        const Jacobian J = jacobian_base(m, q);
        for (int i = 0; i < kJoints; ++i) {
            JointVector qp = q, qm = q;
            qp[i] += h;
            qm[i] -= h;
            const Eigen::Isometry3d Tp = tool_pose(m, qp), Tm = tool_pose(m, qm);
            const Eigen::Vector3d v = (Tp.translation() - Tm.translation()) / (2 * h);
            const Eigen::AngleAxisd aa(Tp.linear() * Tm.linear().transpose());
            const Eigen::Vector3d w = aa.axis() * aa.angle() / (2 * h);
            ck_assert_msg((J.block<3, 1>(0, i) - v).norm() < 1e-8, "%s: linear column %d", what, i);
            ck_assert_msg((J.block<3, 1>(3, i) - w).norm() < 1e-8, "%s: angular column %d", what,
                          i);
        }
    }
}

} // namespace

// The loaded model against the URDF evaluated directly, 10^4 random q per
// file: the contract is 1e-12, whether the model is a DH table (PUMA) or a
// generic chain (UR5-like), and through the wrapper's base and tool.
START_TEST(test_fk_matches_direct_chain)
{
    struct Case {
        const char *file, *urdf, *base, *tip;
    } cases[] = {{"puma560.urdf", "puma560.urdf", "base_link", "flange"},
                 {"ur5_like.urdf", "ur5_like.urdf", "world", "tool0"},
                 {"puma560_urdf.yaml", "puma560_camera.urdf", "base_link", "flange"}};
    for (const Case &c : cases) {
        const RobotModel m = load(c.file);
        const DirectChain direct(c.urdf, c.base, c.tip);
        std::mt19937_64 rng(41);
        double worst = 0;
        for (int n = 0; n < 10000; ++n) {
            const JointVector q = random_q(m, rng);
            Eigen::Isometry3d expect = direct.eval(q);
            if (std::string(c.file) == "puma560_urdf.yaml") {
                // The wrapper's mount (xyz 0.5 -0.2 0.8, yaw 30 deg) and tool (z 0.1).
                Eigen::Isometry3d mount = Eigen::Isometry3d::Identity();
                mount.translation() << 0.5, -0.2, 0.8;
                mount.linear() =
                    Eigen::AngleAxisd(30 * M_PI / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix();
                Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();
                tool.translation() << 0, 0, 0.1;
                expect = mount * expect * tool;
            }
            worst = std::max(worst, pose_distance(tool_pose(m, q), expect));
        }
        ck_assert_msg(worst < 1e-12, "%s: FK differs from the direct URDF chain by %g", c.file,
                      worst);
        // The slow reference product agrees with the fast path on every kind.
        const JointVector q = random_q(m, rng);
        ck_assert(pose_distance(flange_pose(m, q), flange_pose_reference(m, q)) < 1e-12);
    }
}
END_TEST

// The hand-written PUMA URDF is the built-in PUMA: its frames are DH frames
// 0 and 6 (see the fixture's comment), so flange poses agree with no extra
// transform, and it is recognised as PUMA-type (closed-form IK).
START_TEST(test_puma_urdf_is_builtin_puma)
{
    const RobotModel u = load("puma560.urdf");
    const RobotModel b = RobotModel::puma560();
    ck_assert(u.kind() == ModelKind::kDh);
    ck_assert(u.ik_structure() == IkStructure::kPumaType);
    ck_assert_str_eq(u.name().c_str(), "puma560_urdf");
    for (int i = 0; i < kJoints; ++i) {
        ck_assert_msg(std::fabs(u.dh(i).a - b.dh(i).a) < 1e-12 &&
                          std::fabs(u.dh(i).d - b.dh(i).d) < 1e-12,
                      "row %d: a %g d %g", i, u.dh(i).a, u.dh(i).d);
        ck_assert_msg(std::fabs(u.dh(i).alpha - b.dh(i).alpha) < 1e-12, "row %d alpha %g", i,
                      u.dh(i).alpha);
        ck_assert_msg(std::fabs(u.dh(i).offset) < 1e-12, "row %d offset %g", i, u.dh(i).offset);
        ck_assert(std::fabs(u.limits(i).min - b.limits(i).min) < 1e-12);
        ck_assert(std::fabs(u.limits(i).max - b.limits(i).max) < 1e-12);
        ck_assert(std::fabs(u.limits(i).vel_max - b.limits(i).vel_max) < 1e-12);
        // No acceleration in URDF: the documented default 2/s * vel_max,
        // which is also what the built-in table has.
        ck_assert(std::fabs(u.limits(i).acc_max - kDefaultAccFactor * u.limits(i).vel_max) < 1e-12);
        ck_assert(std::fabs(u.link_radius(i) - b.link_radius(i)) < 1e-15); // collision cylinders
    }
    ck_assert(pose_distance(u.T_base_0(), Eigen::Isometry3d::Identity()) < 1e-15);
    ck_assert(pose_distance(u.T_flange_tool(), Eigen::Isometry3d::Identity()) < 1e-15);
    std::mt19937_64 rng(42);
    for (int n = 0; n < 10000; ++n) {
        const JointVector q = random_q(b, rng);
        ck_assert(pose_distance(flange_pose(u, q), flange_pose(b, q)) < 1e-12);
    }
    // The closed form works on it: every branch of the built-in model's
    // answer, in the same order, and each reproduces the pose.
    for (int n = 0; n < 2000; ++n) {
        const JointVector q = random_q(b, rng);
        const Eigen::Isometry3d T = tool_pose(u, q);
        const IkResult ru = ik_analytic(u, T, q), rb = ik_analytic(b, T, q);
        ck_assert(ru.status == IkStatus::kOk);
        ck_assert_int_eq(ru.count, rb.count);
        for (int k = 0; k < ru.count; ++k) {
            const IkSolution &s = ru.solutions[static_cast<size_t>(k)];
            ck_assert(s.branch == rb.solutions[static_cast<size_t>(k)].branch);
            // Equal up to 2 pi: an angle within rounding of a joint limit may
            // be wrapped to the other representative by one model only.
            JointVector dq = s.q - rb.solutions[static_cast<size_t>(k)].q;
            for (int i = 0; i < kJoints; ++i)
                dq[i] = std::remainder(dq[i], 2 * M_PI);
            ck_assert_msg(dq.norm() < 1e-9, "n %d branch %d differs by %g", n, k, dq.norm());
            ck_assert(pose_distance(tool_pose(u, s.q), T) < 1e-9);
        }
        auto qs = solve_ik(u, T, q);
        ck_assert(qs.has_value() && (*qs - q).norm() < 1e-7);
    }
}
END_TEST

// PUMA-type detection does not depend on the URDF's frames lining up with DH
// frames: the built-in PUMA as a chain whose joint frames are turned and
// shifted arbitrarily (axis expressed accordingly) is still found PUMA-type
// and its DH form reproduces the chain.
START_TEST(test_puma_detected_in_arbitrary_frames)
{
    const RobotModel b = RobotModel::puma560();
    std::mt19937_64 rng(43);
    std::uniform_real_distribution<double> u(-1, 1);
    for (int trial = 0; trial < 20; ++trial) {
        RobotDescription d = b.description();
        d.kind = ModelKind::kChain;
        d.dh = {};
        // Joint i's frame = DH frame i-1 * S_i, with S_i a random rigid
        // transform that keeps the rotation axis: a turn about z and a shift
        // along z would be invisible, so use a general turn, and express the
        // axis line (z through 0) in the new frame.
        std::array<Eigen::Isometry3d, kJoints> S;
        for (auto &s : S) {
            s.setIdentity();
            s.linear() =
                Eigen::AngleAxisd(u(rng) * 3, Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized())
                    .toRotationMatrix();
            s.translation() << 0.1 * u(rng), 0.1 * u(rng), 0.1 * u(rng);
        }
        Eigen::Isometry3d prev_fixed = Eigen::Isometry3d::Identity(); // fixed part of DH row i-1
        Eigen::Isometry3d prev_S_inv = Eigen::Isometry3d::Identity();
        for (int i = 0; i < kJoints; ++i) {
            ChainJoint &cj = d.chain[static_cast<size_t>(i)];
            // frame_i = frame_{i-1} S_{i-1}^-1 * fixed_{i-1} * Rz(q) ... rewritten
            // as origin * Rot(line): origin = S_{i-1}^-1 fixed_{i-1} S_i, line = S_i^-1 (0, z).
            cj.origin = prev_S_inv * prev_fixed * S[static_cast<size_t>(i)];
            const Eigen::Isometry3d Si_inv = S[static_cast<size_t>(i)].inverse(Eigen::Isometry);
            cj.point = Si_inv * Eigen::Vector3d::Zero();
            cj.axis = Si_inv.linear() * Eigen::Vector3d::UnitZ();
            const DhRow &r = b.dh(i);
            prev_fixed = Eigen::Translation3d(0, 0, r.d) * Eigen::Translation3d(r.a, 0, 0) *
                         Eigen::AngleAxisd(r.alpha, Eigen::Vector3d::UnitX());
            prev_S_inv = Si_inv;
        }
        d.T_flange_tool = prev_S_inv * prev_fixed; // back to DH frame 6
        std::string err;
        auto chain = RobotModel::create(d, &err);
        ck_assert_msg(chain.has_value(), "%s", err.c_str());
        ck_assert(max_tool_pose_difference(*chain, b, 100) < 1e-12); // the fixture is right
        auto dh = puma_dh_equivalent(*chain);
        ck_assert_msg(dh.has_value(), "trial %d: not recognised as PUMA-type", trial);
        ck_assert(max_tool_pose_difference(*dh, *chain, 1000) < 1e-12);
        const JointVector q = random_q(b, rng);
        const IkResult r = ik_analytic(*dh, tool_pose(*chain, q), q);
        ck_assert(r.status == IkStatus::kOk && (r.solutions[0].q.size() == 6));
        ck_assert((r.solutions[static_cast<size_t>(nearest_solution(r, q))].q - q).norm() < 1e-7);
    }
}
END_TEST

START_TEST(test_ur5_like_generic_chain)
{
    const RobotModel m = load("ur5_like.urdf");
    ck_assert(m.kind() == ModelKind::kChain);
    ck_assert(m.ik_structure() == IkStructure::kNumericOnly);
    ck_assert_str_eq(m.description().joint_names[1].c_str(), "shoulder_lift_joint");
    // Continuous wrist_3: one turn each way; URDF velocity; default acceleration.
    ck_assert(std::fabs(m.limits(5).min + 2 * M_PI) < 1e-15 &&
              std::fabs(m.limits(5).max - 2 * M_PI) < 1e-15);
    ck_assert(std::fabs(m.limits(5).vel_max - 3.2) < 1e-15);
    ck_assert(std::fabs(m.limits(0).acc_max - kDefaultAccFactor * 3.15) < 1e-12);
    // Radii: collision cylinders of each joint's child link, else 0.05 m.
    const double radius[6] = {0.07, 0.06, 0.045, 0.05, 0.05, 0.05};
    for (int i = 0; i < kJoints; ++i)
        ck_assert(std::fabs(m.link_radius(i) - radius[i]) < 1e-15);
    // Frame 6 is the tip link tool0 (the fixed tail folded into joint 6).
    const DirectChain direct("ur5_like.urdf", "world", "tool0");
    JointVector q;
    q << 0.3, -1.1, 1.4, -0.6, 0.9, 2.0;
    ck_assert(pose_distance(link_frames(m, q)[6], direct.eval(q)) < 1e-12);
    // Its DH table exists too (any 6R chain has one) and reproduces it,
    // but is not PUMA-type, so the model stays a chain.
    auto dh = chain_dh_table(m);
    ck_assert(dh.has_value());
    std::string err;
    auto dm = RobotModel::create(*dh, &err);
    ck_assert(dm.has_value());
    ck_assert(dm->ik_structure() == IkStructure::kNumericOnly);
    ck_assert(max_tool_pose_difference(*dm, m, 1000) < 1e-12);
    ck_assert(!puma_dh_equivalent(m).has_value());

    // Numeric IK round trip from a seed 0.1 rad away (jogging's situation):
    // whatever converges reproduces the pose, and almost everything converges.
    std::mt19937_64 rng(44);
    std::uniform_real_distribution<double> du(-0.1, 0.1);
    int converged = 0;
    const int n = 500;
    for (int k = 0; k < n; ++k) {
        const JointVector qt = random_q(m, rng);
        JointVector seed = qt;
        for (int i = 0; i < kJoints; ++i)
            seed[i] += du(rng);
        const Eigen::Isometry3d T = tool_pose(m, qt);
        IkStatus st = IkStatus::kOk;
        auto qs = solve_ik(m, T, seed, &st);
        if (!qs)
            continue;
        ++converged;
        ck_assert(st == IkStatus::kOk);
        ck_assert(pose_distance(tool_pose(m, *qs), T) < 1e-9);
        ck_assert(m.within_limits(*qs));
    }
    ck_assert_msg(converged >= n * 95 / 100, "only %d of %d converged", converged, n);
    ck_assert(ik_analytic(m, tool_pose(m, q), q).status == IkStatus::kNoClosedForm);
}
END_TEST

START_TEST(test_urdf_jacobian_finite_differences)
{
    check_jacobian(load("ur5_like.urdf"), "ur5_like.urdf", 45);
    check_jacobian(load("puma560.urdf"), "puma560.urdf", 46);
    check_jacobian(load("puma560_urdf.yaml"), "puma560_urdf.yaml", 47);
}
END_TEST

START_TEST(test_urdf_wrapper)
{
    const RobotModel w = load("puma560_urdf.yaml");
    const RobotModel b = RobotModel::puma560();
    ck_assert_str_eq(w.name().c_str(), "puma_on_table");
    ck_assert(w.ik_structure() == IkStructure::kPumaType); // the camera branch is off the chain
    ck_assert(std::fabs(w.limits(0).acc_max - 170 * M_PI / 180) < 1e-12);
    ck_assert(std::fabs(w.limits(5).acc_max - 340 * M_PI / 180) < 1e-12);
    ck_assert(std::fabs(w.link_radius(0) - 0.11) < 1e-15);
    ck_assert(std::fabs(w.gripper().stroke - 0.05) < 1e-15 &&
              std::fabs(w.gripper().palm_size.z() - 0.02) < 1e-15);
    ck_assert(w.description().has_base_transform && w.description().has_tool_transform);
    // Mount and tool as in puma_mounted.yaml (the same numbers), so the two
    // files describe one arm.
    const RobotModel mounted = load("puma_mounted.yaml");
    std::mt19937_64 rng(48);
    for (int n = 0; n < 1000; ++n) {
        const JointVector q = random_q(b, rng);
        const Eigen::Isometry3d T = tool_pose(w, q);
        ck_assert(pose_distance(T, tool_pose(mounted, q)) < 1e-12);
        auto qs = solve_ik(w, T, q);
        ck_assert(qs.has_value() && pose_distance(tool_pose(w, *qs), T) < 1e-9);
    }
}
END_TEST

// Body shapes of a generic chain: every joint location inside a solid, the
// flange too, ids 1..6 and the gripper at the flange.
START_TEST(test_urdf_arm_geometry)
{
    const RobotModel m = load("ur5_like.urdf");
    std::mt19937_64 rng(49);
    for (int n = 0; n < 50; ++n) {
        const JointVector q = random_q(m, rng);
        const tars::SceneGeometry g = arm_geometry(m, q, 0.5);
        const auto f = link_frames(m, q);
        auto inside = [&](const Eigen::Vector3d &p) {
            for (const auto &s : g.spheres)
                if ((s.centre_base - p).norm() < s.radius)
                    return true;
            return false;
        };
        for (int i = 1; i <= kJoints; ++i) {
            const Eigen::Vector3d at = f[static_cast<size_t>(i)] * m.chain_joint(i - 1).point;
            ck_assert_msg(inside(at), "joint %d outside every body", i);
        }
        ck_assert(inside(f[6].translation()) && inside(f[0].translation()));
        ck_assert(!g.cylinders.empty());
        for (const auto &c : g.cylinders) {
            ck_assert(c.id >= 1 && c.id <= 6);
            ck_assert(c.p0_base.allFinite() && c.p1_base.allFinite() &&
                      (c.p0_base - c.p1_base).norm() > 1e-6);
        }
        ck_assert_int_eq(static_cast<int>(g.boxes.size()), 3);
        ck_assert((g.boxes[0].T_base_box.translation() - f[6].translation()).norm() < 0.1);
    }
}
END_TEST

START_TEST(test_urdf_errors)
{
    struct Case {
        const char *file;
        const char *expect; // substring of the one-line error
    } cases[] = {
        {"malformed.urdf", "malformed.urdf:9: XML:"},
        {"five_joints.urdf",
         "has 5 revolute joints (joint1, joint2, joint3, joint4, joint5), need exactly 6"},
        {"seven_joints.urdf", "has 7 revolute joints"},
        {"prismatic.urdf", "prismatic.urdf:25: joint 'joint3' is prismatic: not supported"},
        {"branching.urdf", "branching.urdf:7: link 'link3' branches (children camera, link4)"},
        {"missing_link.urdf", "child link [link4] of joint [joint4] not found"},
        {"no_limits.urdf", "Joint [joint5] is of type REVOLUTE but it does not specify limits"},
        {"zero_velocity.urdf", "zero_velocity.urdf:25: joint 'joint3': limit velocity must be > 0"},
        // found by fuzz_urdf: urdfdom leaked the reference cycle these build
        {"self_loop.urdf", "self_loop.urdf:44: joint 'joint5': parent and child are both link 'link5'"},
        {"loop.urdf", "loop.urdf:63: joint 'jb': the joints close a loop through link 'a'"},
        {"two_parents.urdf", "two_parents.urdf:60: joint 'again': link 'link3' already has a parent joint 'joint3'"},
        {"wrapper_no_tip.yaml", "wrapper_no_tip.yaml: "},
        {"wrapper_missing_urdf.yaml", "nowhere.urdf: cannot open"},
        {"does_not_exist.urdf", "does_not_exist.urdf: cannot open"},
    };
    for (const Case &c : cases) {
        std::string err;
        auto m = load_robot_file(kRobots + "/bad/" + c.file, &err);
        ck_assert_msg(!m.has_value(), "%s loaded", c.file);
        ck_assert_msg(err.find(c.expect) != std::string::npos, "%s: error '%s' lacks '%s'", c.file,
                      err.c_str(), c.expect);
        ck_assert_msg(err.find(c.file) != std::string::npos ||
                          std::string(c.file).find("wrapper") == 0,
                      "%s: error does not name the file: %s", c.file, err.c_str());
        ck_assert_msg(err.find('\n') == std::string::npos, "%s: error is not one line", c.file);
    }
    std::string err;
    // Issue 14: 20,000 unclosed tags took 17 s to be refused; now the shape
    // check refuses them before TinyXML parses anything.
    std::string deep = "<?xml version=\"1.0\"?>\n<robot name=\"deep\">\n";
    for (int i = 0; i < 20000; ++i)
        deep += "<link name=\"l\">";
    ck_assert(!load_robot_urdf(deep, "deep.urdf", {}, &err));
    ck_assert_msg(err.find("deep.urdf:3: XML: elements nested deeper than 64") != std::string::npos,
                  "%s", err.c_str());
    // a well-formed file nested 64 deep is still for urdfdom to judge
    std::string ok = "<robot name=\"x\">";
    for (int i = 0; i < 62; ++i)
        ok += "<a>";
    for (int i = 0; i < 62; ++i)
        ok += "</a>";
    ok += "</robot>";
    ck_assert(!load_robot_urdf(ok, "ok.urdf", {}, &err));
    ck_assert_msg(err.find("nested deeper") == std::string::npos, "%s", err.c_str());
    // fuzz_urdf (CI, session 10): a UTF-8 lead byte at the end made TinyXML
    // step over the terminating NUL and read past the text (ASan in make
    // fuzz). Such text is refused before TinyXML sees it, naming the byte;
    // well-formed UTF-8 (a comment in Greek and a 4-byte character) is not.
    struct Utf8Case {
        std::string text;
        const char *expect;
    } bad_utf8[] = {
        {"<robot name=\"r\">\n<link name=\"a\xF1", "r.urdf:2: not UTF-8 text (byte 0xF1 at offset 30)"},
        {"<robot name=\"\xC0\xAF\"/>", "not UTF-8 text (byte 0xC0 at offset 13)"},   /* overlong */
        {"<robot name=\"\xED\xA0\x80\"/>", "not UTF-8 text (byte 0xED at offset 13)"}, /* surrogate */
        {"<robot name=\"\xE2\x82\"/>", "not UTF-8 text (byte 0xE2 at offset 13)"},      /* cut short */
    };
    for (const Utf8Case &c : bad_utf8) {
        ck_assert(!load_robot_urdf(c.text, "r.urdf", {}, &err));
        ck_assert_msg(err.find(c.expect) != std::string::npos, "error '%s' lacks '%s'", err.c_str(),
                      c.expect);
    }
    const std::string greek = "<!-- \xCE\xB2\xCF\x81\xCE\xB1\xCF\x87\xCE\xAF\xCE\xBF\xCE\xBD "
                              "\xF0\x9F\xA6\xBE -->\n<robot name=\"x\"/>";
    ck_assert(!load_robot_urdf(greek, "g.urdf", {}, &err));
    ck_assert_msg(err.find("UTF-8") == std::string::npos, "%s", err.c_str());
    ck_assert(!load_robot_file(kRobots + "/bad/wrapper_no_tip.yaml", &err));
    ck_assert(err.find("tip_link 'hand': no such link") != std::string::npos);
    // Errors the loader finds after urdfdom accepted the file.
    UrdfOptions o;
    o.base_link = "link2";
    ck_assert(!load_robot_urdf(slurp(kRobots + "/puma560.urdf"), "p.urdf", o, &err));
    ck_assert(err.find("p.urdf: chain link2 -> flange has 4 revolute joints") != std::string::npos);
    ck_assert(!load_robot_urdf("<robot name='x'><link name='a'/></robot>", "one.urdf", {}, &err));
    ck_assert(err.find("one.urdf: chain a -> (itself) has 0 revolute joints") != std::string::npos);
    // A non-unit axis in a programmatic chain is refused, not rescaled.
    RobotDescription d = load("ur5_like.urdf").description();
    d.chain[2].axis *= 2;
    ck_assert(!RobotModel::create(d, &err));
    ck_assert(err.find("joints[2].axis") != std::string::npos);
}
END_TEST

static Suite *urdf_suite()
{
    Suite *s = suite_create("kin_urdf");
    TCase *fk = tcase_create("urdf");
    tcase_set_timeout(fk, 120);
    tcase_add_test(fk, test_fk_matches_direct_chain);
    tcase_add_test(fk, test_puma_urdf_is_builtin_puma);
    tcase_add_test(fk, test_puma_detected_in_arbitrary_frames);
    tcase_add_test(fk, test_ur5_like_generic_chain);
    tcase_add_test(fk, test_urdf_jacobian_finite_differences);
    tcase_add_test(fk, test_urdf_wrapper);
    tcase_add_test(fk, test_urdf_arm_geometry);
    tcase_add_test(fk, test_urdf_errors);
    suite_add_tcase(s, fk);
    return s;
}

int main()
{
    SRunner *sr = srunner_create(urdf_suite());
    srunner_run_all(sr, CK_NORMAL);
    const int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed == 0 ? 0 : 1;
}
