// Robot description files: a standard-DH table in YAML, or a YAML wrapper
// around a URDF (format and examples in docs/kinematics.md; the URDF itself
// is read by urdf_file.cpp). Every field is checked, unknown keys are
// rejected (a typo like "offest" must not silently become 0), and yaml-cpp's
// exceptions are caught here so none escape the module.
#include "kin/robot_model.hpp"
#include "yaml/yaml_budget.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>

namespace tars::kin
{
namespace
{

// Physically plausible bounds of a robot description (issue 14: `a: 1e308`
// was accepted). Generous for any arm a lab has; a typo is refused.
constexpr double kMaxLinkM = 10.0;            // |a|, |d|
constexpr double kMaxRadiusM = 2.0;           // link radius
constexpr double kMaxVelRad = 100.0;          // rad/s
constexpr double kMaxAccRad = 10000.0;        // rad/s^2
constexpr std::size_t kMaxRobotValues = 4096; // a DH file has ~100, a URDF wrapper ~30
constexpr int kMaxRobotDepth = 16;

constexpr double kPi = 3.14159265358979323846;

// Carries the first error out of the nested readers.
struct ParseError {
    std::string msg;
};

class Reader
{
  public:
    Reader(std::string source, double angle_scale) : source_(std::move(source)), angle_(angle_scale)
    {
    }

    [[noreturn]] void fail(const YAML::Node &n, const std::string &field,
                           const std::string &why) const
    {
        std::ostringstream os;
        os << source_;
        if (n.IsDefined() && n.Mark().line >= 0)
            os << ":" << n.Mark().line + 1;
        os << ": " << field << ": " << why;
        throw ParseError{os.str()};
    }

    double number(const YAML::Node &n, const std::string &field) const
    {
        if (!n.IsDefined() || n.IsNull())
            fail(n, field, "missing");
        if (!n.IsScalar())
            fail(n, field, "not a number");
        double v = 0;
        // yaml-cpp accepts ".inf"/".nan" as doubles; those are not geometry.
        if (!YAML::convert<double>::decode(n, v))
            fail(n, field, "not a number: '" + n.Scalar() + "'");
        if (!std::isfinite(v))
            fail(n, field, "not finite");
        return v;
    }
    double number_or(const YAML::Node &map, const char *key, const std::string &field,
                     double dflt) const
    {
        YAML::Node n = map[key];
        return n.IsDefined() ? number(n, field) : dflt;
    }
    double angle(const YAML::Node &n, const std::string &field) const
    {
        return number(n, field) * angle_;
    }
    // A finite number must also be physically plausible: |v| <= limit (in
    // the file's unit; `unit` names it). `a: 1e308` is a typo, not an arm.
    double bounded(const YAML::Node &n, const std::string &field, double v, double limit,
                   const char *unit) const
    {
        if (!(std::fabs(v) <= limit)) {
            char buf[96];
            std::snprintf(buf, sizeof buf, "%g is beyond the plausible +-%g %s", v, limit, unit);
            fail(n, field, buf);
        }
        return v;
    }
    double angle_scale() const
    {
        return angle_;
    }

    Eigen::Vector3d vec3(const YAML::Node &n, const std::string &field) const
    {
        if (!n.IsSequence() || n.size() != 3)
            fail(n, field, "need a list of 3 numbers");
        Eigen::Vector3d v;
        for (size_t i = 0; i < 3; ++i)
            v[static_cast<int>(i)] = number(n[i], field + "[" + std::to_string(i) + "]");
        return v;
    }

    void only_keys(const YAML::Node &map, const std::string &field,
                   const std::set<std::string> &allowed) const
    {
        if (!map.IsMap())
            fail(map, field, "need a mapping");
        for (const auto &kv : map) {
            std::string k = kv.first.as<std::string>();
            if (!allowed.count(k))
                fail(kv.first, field.empty() ? k : field + "." + k, "unknown key");
        }
    }

    // {xyz: [x, y, z], rpy: [roll, pitch, yaw]} with R = Rz(yaw) Ry(pitch) Rx(roll),
    // the URDF convention, so transforms can be copied from a URDF by hand.
    Eigen::Isometry3d transform(const YAML::Node &n, const std::string &field) const
    {
        only_keys(n, field, {"xyz", "rpy"});
        Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
        if (n["xyz"])
            T.translation() = vec3(n["xyz"], field + ".xyz");
        if (n["rpy"]) {
            Eigen::Vector3d rpy = vec3(n["rpy"], field + ".rpy") * angle_;
            T.linear() = (Eigen::AngleAxisd(rpy[2], Eigen::Vector3d::UnitZ()) *
                          Eigen::AngleAxisd(rpy[1], Eigen::Vector3d::UnitY()) *
                          Eigen::AngleAxisd(rpy[0], Eigen::Vector3d::UnitX()))
                             .toRotationMatrix();
        }
        return T;
    }

  private:
    std::string source_;
    double angle_;
};

GripperGeometry parse_gripper(const Reader &rd, const YAML::Node &g)
{
    rd.only_keys(
        g, "gripper",
        {"palm", "finger_length", "finger_width", "finger_thickness", "closed_gap", "stroke"});
    GripperGeometry gg;
    if (g["palm"])
        gg.palm_size = rd.vec3(g["palm"], "gripper.palm");
    if ((gg.palm_size.array() <= 0).any())
        rd.fail(g["palm"], "gripper.palm", "sizes must be > 0");
    gg.finger_length = rd.number_or(g, "finger_length", "gripper.finger_length", gg.finger_length);
    gg.finger_width = rd.number_or(g, "finger_width", "gripper.finger_width", gg.finger_width);
    gg.finger_thickness =
        rd.number_or(g, "finger_thickness", "gripper.finger_thickness", gg.finger_thickness);
    gg.closed_gap = rd.number_or(g, "closed_gap", "gripper.closed_gap", gg.closed_gap);
    gg.stroke = rd.number_or(g, "stroke", "gripper.stroke", gg.stroke);
    return gg;
}

double angle_scale(const Reader &pre, const YAML::Node &root)
{
    if (YAML::Node u = root["angle_unit"]) {
        if (u.IsScalar() && u.Scalar() == "deg")
            return kPi / 180.0;
        if (!(u.IsScalar() && u.Scalar() == "rad"))
            pre.fail(u, "angle_unit", "need 'deg' or 'rad'");
    }
    return 1.0;
}

std::string scalar_string(const Reader &rd, const YAML::Node &n, const std::string &field)
{
    if (!n.IsScalar() || n.Scalar().empty())
        rd.fail(n, field, "need a non-empty string");
    return n.Scalar();
}

// A list of 6 numbers (`field`: acc_max, radius), each > 0, scaled.
std::array<double, kJoints> six(const Reader &rd, const YAML::Node &n, const std::string &field,
                                double scale)
{
    if (!n.IsSequence() || n.size() != kJoints)
        rd.fail(n, field, "need a list of 6 numbers");
    std::array<double, kJoints> v{};
    for (size_t i = 0; i < kJoints; ++i) {
        const std::string f = field + "[" + std::to_string(i) + "]";
        v[i] = rd.number(n[i], f) * scale;
        if (!(v[i] > 0))
            rd.fail(n[i], f, "must be > 0");
    }
    return v;
}

// `urdf: FILE` wrapper: what URDF cannot say (chain ends, acceleration,
// radii, gripper, mounting) next to a URDF that stays untouched.
struct UrdfWrapper {
    std::string path;
    UrdfOptions opt;
};

UrdfWrapper parse_wrapper(const YAML::Node &root, const std::string &source)
{
    Reader pre(source, 1.0);
    pre.only_keys(root, "",
                  {"name", "urdf", "base_link", "tip_link", "angle_unit", "acc_max", "radius",
                   "base", "tool", "gripper"});
    Reader rd(source, angle_scale(pre, root));
    UrdfWrapper w;
    w.path = scalar_string(rd, root["urdf"], "urdf");
    if (w.path[0] != '/') {
        const size_t slash = source.rfind('/');
        if (slash != std::string::npos)
            w.path = source.substr(0, slash + 1) + w.path;
    }
    if (YAML::Node n = root["name"])
        w.opt.name = scalar_string(rd, n, "name");
    if (YAML::Node n = root["base_link"])
        w.opt.base_link = scalar_string(rd, n, "base_link");
    if (YAML::Node n = root["tip_link"])
        w.opt.tip_link = scalar_string(rd, n, "tip_link");
    if (YAML::Node n = root["acc_max"])
        w.opt.acc_max = six(rd, n, "acc_max", rd.angle_scale());
    if (YAML::Node n = root["radius"])
        w.opt.radius = six(rd, n, "radius", 1.0);
    if (YAML::Node n = root["base"])
        w.opt.base = rd.transform(n, "base");
    if (YAML::Node n = root["tool"])
        w.opt.tool = rd.transform(n, "tool");
    if (YAML::Node n = root["gripper"])
        w.opt.gripper = parse_gripper(rd, n);
    return w;
}

bool ends_with(const std::string &s, const char *suffix)
{
    const size_t n = std::char_traits<char>::length(suffix);
    return s.size() >= n && s.compare(s.size() - n, n, suffix) == 0;
}

// At most yaml::kMaxFileBytes (a URDF is refused at 8 MiB by the URDF reader
// anyway), so a FIFO or a device named as a robot file cannot hang the load.
bool read_text(const std::string &path, std::string *text, std::string *err)
{
    std::string why;
    const int rc = yaml::read_bounded(path, yaml::kMaxFileBytes, text, &why);
    if (rc != 0 && err)
        *err = path + (rc > 0 ? ": cannot open" : ": " + why);
    return rc == 0;
}

RobotDescription parse(const YAML::Node &root, const std::string &source)
{
    Reader pre(source, 1.0);
    if (!root.IsDefined() || root.IsNull())
        pre.fail(root, "(document)", "empty robot file");
    pre.only_keys(root, "",
                  {"name", "convention", "angle_unit", "joints", "base", "tool", "gripper"});

    YAML::Node conv = root["convention"];
    if (!conv.IsDefined())
        pre.fail(root, "convention", "missing (only 'standard_dh' is supported)");
    if (!conv.IsScalar() || conv.Scalar() != "standard_dh")
        pre.fail(conv, "convention",
                 "unsupported '" + (conv.IsScalar() ? conv.Scalar() : std::string("?")) +
                     "' (only 'standard_dh')");
    const double scale = angle_scale(pre, root);
    Reader rd(source, scale);

    RobotDescription d;
    if (YAML::Node n = root["name"]) {
        if (!n.IsScalar())
            rd.fail(n, "name", "need a string");
        d.name = n.Scalar();
    }
    YAML::Node joints = root["joints"];
    if (!joints.IsDefined())
        rd.fail(root, "joints", "missing");
    if (!joints.IsSequence() || joints.size() != kJoints)
        rd.fail(joints, "joints", "need a list of exactly 6 joints");
    for (size_t i = 0; i < kJoints; ++i) {
        const YAML::Node j = joints[i];
        const std::string f = "joints[" + std::to_string(i) + "]";
        rd.only_keys(j, f,
                     {"a", "alpha", "d", "offset", "min", "max", "vel_max", "acc_max", "radius"});
        DhRow &row = d.dh[i];
        // Plausible bounds for a robot arm (docs/kinematics.md): links up to
        // 10 m, angles within two turns, speeds and radii of real machines.
        const double turns = 4 * kPi / rd.angle_scale(); // in the file's unit
        const char *au = rd.angle_scale() == 1.0 ? "rad" : "deg";
        row.a = rd.bounded(j["a"], f + ".a", rd.number(j["a"], f + ".a"), kMaxLinkM, "m");
        row.alpha = rd.angle(j["alpha"], f + ".alpha");
        rd.bounded(j["alpha"], f + ".alpha", row.alpha / rd.angle_scale(), turns, au);
        row.d = rd.bounded(j["d"], f + ".d", rd.number(j["d"], f + ".d"), kMaxLinkM, "m");
        row.offset = rd.number_or(j, "offset", f + ".offset", 0.0) * scale;
        rd.bounded(j["offset"], f + ".offset", row.offset / rd.angle_scale(), turns, au);
        JointLimits &l = d.limits[i];
        l.min = rd.angle(j["min"], f + ".min");
        l.max = rd.angle(j["max"], f + ".max");
        rd.bounded(j["min"], f + ".min", l.min / rd.angle_scale(), turns, au);
        rd.bounded(j["max"], f + ".max", l.max / rd.angle_scale(), turns, au);
        if (!(l.min < l.max))
            rd.fail(j["max"], f + ".max", "must be greater than min");
        l.vel_max = rd.angle(j["vel_max"], f + ".vel_max");
        l.acc_max = rd.angle(j["acc_max"], f + ".acc_max");
        if (!(l.vel_max > 0))
            rd.fail(j["vel_max"], f + ".vel_max", "must be > 0");
        if (!(l.acc_max > 0))
            rd.fail(j["acc_max"], f + ".acc_max", "must be > 0");
        rd.bounded(j["vel_max"], f + ".vel_max", l.vel_max, kMaxVelRad, "rad/s");
        rd.bounded(j["acc_max"], f + ".acc_max", l.acc_max, kMaxAccRad, "rad/s^2");
        d.link_radius[i] = rd.number_or(j, "radius", f + ".radius", 0.05);
        if (!(d.link_radius[i] > 0))
            rd.fail(j["radius"], f + ".radius", "must be > 0");
        rd.bounded(j["radius"], f + ".radius", d.link_radius[i], kMaxRadiusM, "m");
    }
    if (YAML::Node b = root["base"]) {
        d.T_base_0 = rd.transform(b, "base");
        d.has_base_transform = true;
    }
    if (YAML::Node t = root["tool"]) {
        d.T_flange_tool = rd.transform(t, "tool");
        d.has_tool_transform = true;
    }
    if (YAML::Node g = root["gripper"])
        d.gripper = parse_gripper(rd, g);
    return d;
}

} // namespace

std::optional<RobotModel> load_robot_yaml(const std::string &text, const std::string &source,
                                          std::string *err)
{
    try {
        // A robot file is ~40 values; the budget stops a huge one before
        // yaml-cpp builds it (yaml/yaml_budget.hpp).
        yaml::BudgetError be;
        if (!yaml::within_budget(text, kMaxRobotValues, kMaxRobotDepth, &be)) {
            if (err)
                *err = source + ":" + std::to_string(be.line) + ": " + be.what;
            return std::nullopt;
        }
        YAML::Node root = YAML::Load(text);
        if (root.IsMap() && root["urdf"]) {
            UrdfWrapper w = parse_wrapper(root, source);
            std::string xml;
            if (!read_text(w.path, &xml, err)) {
                if (err)
                    *err = source + ": urdf: " + *err;
                return std::nullopt;
            }
            auto m = load_robot_urdf(xml, w.path, w.opt, err);
            if (!m && err)
                *err = source + ": " + *err; // the wrapper chose base/tip
            return m;
        }
        RobotDescription d = parse(root, source);
        std::string why;
        auto m = RobotModel::create(d, &why);
        if (!m && err)
            *err = source + ": " + why;
        return m;
    } catch (const ParseError &e) {
        if (err)
            *err = e.msg;
    } catch (const YAML::Exception &e) {
        // Syntax errors carry their own mark; report it in file:line form.
        if (err)
            *err = source + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg;
    }
    return std::nullopt;
}

std::optional<RobotModel> load_robot_file(const std::string &path, std::string *err)
{
    std::string text;
    if (!read_text(path, &text, err))
        return std::nullopt;
    if (ends_with(path, ".urdf") || ends_with(path, ".URDF"))
        return load_robot_urdf(text, path, UrdfOptions{}, err);
    return load_robot_yaml(text, path, err);
}

} // namespace tars::kin
