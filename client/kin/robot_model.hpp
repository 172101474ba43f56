// Immutable description of a serial 6R arm, either in the standard (distal)
// Denavit-Hartenberg convention: T_{i-1,i} = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i),
// theta_i = q_i + offset_i, or as a generic chain (URDF): T_{i-1,i} =
// origin_i * Rot(axis_i, q_i). Conventions are written once in docs/kinematics.md.
//
// A RobotModel never changes after construction; everything that varies per
// call (joint vectors, IK workspace) lives in the caller. Models are cheap to
// copy and safe to share between threads.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <optional>
#include <string>

namespace tars::kin
{

using JointVector = Eigen::Matrix<double, 6, 1>;

constexpr int kJoints = 6;

// One row of the standard DH table (metres, radians).
struct DhRow {
    double a = 0.0;      // along x_i, from z_{i-1} to z_i
    double alpha = 0.0;  // about x_i, from z_{i-1} to z_i
    double d = 0.0;      // along z_{i-1}
    double offset = 0.0; // theta_i = q_i + offset
};

struct JointLimits {
    double min = 0.0;     // rad
    double max = 0.0;     // rad
    double vel_max = 0.0; // rad/s, > 0
    double acc_max = 0.0; // rad/s^2, > 0
};

// Parallel two-finger gripper drawn at the flange, along z_6 (approach axis).
// Palm: a box whose base face sits on the flange. Fingers: two boxes beyond
// the palm that slide apart along y_6 by `stroke` from closed to open.
struct GripperGeometry {
    Eigen::Vector3d palm_size{0.08, 0.10, 0.03}; // x, y, z edge lengths (m)
    double finger_length = 0.06;                 // along z_6
    double finger_width = 0.02;                  // along x_6
    double finger_thickness = 0.012;             // along y_6
    double closed_gap = 0.0;                     // inner gap when closed (m)
    double stroke = 0.07;                        // extra inner gap when open (m)
};

// One joint of a generic chain (URDF): the fixed transform from the previous
// joint's frame (or frame 0) to this joint's frame, and the rotation axis as
// a line in this joint's frame (through `point`, unit direction `axis`):
// frame i = frame i-1 * origin_i * Rot(point_i, axis_i, q_i). `point` is 0
// except where a fixed tail was folded in (the URDF loader does that for joint
// 6, so that frame 6 is the URDF tip link).
struct ChainJoint {
    Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();
    Eigen::Vector3d point = Eigen::Vector3d::Zero();
    Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
};

enum class ModelKind {
    kDh,    // `dh` holds the table; `chain` unused
    kChain, // `chain` holds the joints; `dh` unused (all zero)
};

// Plain data from which a model is built (a file loader fills one in).
struct RobotDescription {
    std::string name = "unnamed";
    ModelKind kind = ModelKind::kDh;
    std::array<DhRow, kJoints> dh{};
    std::array<ChainJoint, kJoints> chain{};
    // Where the model came from, per joint, for messages ("shoulder_pan_joint");
    // empty for DH tables, whose joints are named joints[i].
    std::array<std::string, kJoints> joint_names{};
    std::array<JointLimits, kJoints> limits{};
    Eigen::Isometry3d T_base_0 = Eigen::Isometry3d::Identity();      // base transform
    Eigen::Isometry3d T_flange_tool = Eigen::Isometry3d::Identity(); // tool transform
    bool has_base_transform = false; // set explicitly by the description
    bool has_tool_transform = false;
    std::array<double, kJoints> link_radius{0.05, 0.05, 0.05, 0.05, 0.05, 0.05}; // m
    GripperGeometry gripper{};
};

// Which closed-form inverse applies (see ik_analytic.hpp).
enum class IkStructure {
    kNumericOnly, // no closed form: use ik_numeric()
    kPumaType,    // alpha1,alpha3,alpha4,alpha5 = +-90deg, alpha2 = 0, spherical wrist
};

class RobotModel
{
  public:
    // The standard-DH PUMA 560 of DESIGN.md (Corke's Robotics Toolbox values).
    static RobotModel puma560();

    // Validates every field; on failure returns nullopt and a one-line reason
    // naming the field at fault in *err.
    static std::optional<RobotModel> create(const RobotDescription &desc, std::string *err);

    const RobotDescription &description() const
    {
        return desc_;
    }
    const std::string &name() const
    {
        return desc_.name;
    }
    ModelKind kind() const
    {
        return desc_.kind;
    }
    const DhRow &dh(int i) const
    {
        return desc_.dh[static_cast<size_t>(i)];
    }
    const ChainJoint &chain_joint(int i) const
    {
        return desc_.chain[static_cast<size_t>(i)];
    }
    const JointLimits &limits(int i) const
    {
        return desc_.limits[static_cast<size_t>(i)];
    }
    const Eigen::Isometry3d &T_base_0() const
    {
        return desc_.T_base_0;
    }
    const Eigen::Isometry3d &T_flange_tool() const
    {
        return desc_.T_flange_tool;
    }
    double link_radius(int i) const
    {
        return desc_.link_radius[static_cast<size_t>(i)];
    }
    const GripperGeometry &gripper() const
    {
        return desc_.gripper;
    }
    IkStructure ik_structure() const
    {
        return structure_;
    }
    // cos/sin of alpha_i, snapped to exact 0/+-1 for right angles so that the
    // forward model has exactly the structure the closed-form inverse assumes.
    double cos_alpha(int i) const
    {
        return cos_alpha_[static_cast<size_t>(i)];
    }
    double sin_alpha(int i) const
    {
        return sin_alpha_[static_cast<size_t>(i)];
    }

    // True when every q_i lies in [min_i, max_i] (and q is finite).
    bool within_limits(const JointVector &q) const;
    // Index of the first joint outside its limits, or -1.
    int first_violated_joint(const JointVector &q) const;
    // The representative of angle + 2*pi*k inside joint i's limits nearest to
    // `reference`; nullopt when no representative fits.
    std::optional<double> wrap_into_limits(int i, double angle, double reference) const;

  private:
    explicit RobotModel(const RobotDescription &desc);
    RobotDescription desc_;
    IkStructure structure_ = IkStructure::kNumericOnly;
    std::array<double, kJoints> cos_alpha_{};
    std::array<double, kJoints> sin_alpha_{};
};

// Reads a robot description file: a YAML DH table, a URDF (name ending in
// ".urdf"), or a YAML file that points at a URDF (`urdf: FILE`); formats in
// docs/kinematics.md. `err` receives e.g. "robot.yaml:12: joints[2].alpha: not a number".
std::optional<RobotModel> load_robot_file(const std::string &path, std::string *err);
// The same from text; `source` names it in error messages (and relative
// `urdf:` paths are resolved against its directory).
std::optional<RobotModel> load_robot_yaml(const std::string &text, const std::string &source,
                                          std::string *err);

// How to read a URDF: which links delimit the arm, and what URDF cannot say.
struct UrdfOptions {
    std::string base_link; // empty: the root link
    std::string tip_link;  // empty: the only leaf (error when the tree branches)
    // Acceleration limits are not in URDF: per joint, rad/s^2; 0 = default
    // (kDefaultAccFactor * vel_max, i.e. full speed within 0.5 s).
    std::array<double, kJoints> acc_max{};
    // Link radii for rendering; 0 = from the link's collision cylinder, else 0.05 m.
    std::array<double, kJoints> radius{};
    std::optional<GripperGeometry> gripper;
    // Optional extra transforms: a mounting transform before the base link and
    // a tool transform after the tip link.
    std::optional<Eigen::Isometry3d> base;
    std::optional<Eigen::Isometry3d> tool;
    std::string name; // empty: the URDF's robot name
};
constexpr double kDefaultAccFactor = 2.0; // acc_max = 2/s * vel_max when URDF gives none

// A URDF (text; `source` names it in errors). The serial chain from base_link
// to tip_link must hold exactly 6 revolute/continuous joints (fixed joints are
// folded into transforms). When the chain has a PUMA-type DH equivalent that
// reproduces its forward kinematics to 1e-12, the model is that DH table (and
// the closed-form inverse applies); otherwise a generic chain (numeric IK).
std::optional<RobotModel> load_robot_urdf(const std::string &text, const std::string &source,
                                          const UrdfOptions &opt, std::string *err);

} // namespace tars::kin
