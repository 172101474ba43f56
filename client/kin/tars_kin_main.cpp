// tars-kin: forward and inverse kinematics from the command line, for tests
// and for users scripting their robot. Contract in docs/kinematics.md.
#include "kin/forward.hpp"
#include "kin/ik.hpp"
#include "kin/robot_model.hpp"
#include "joint_list.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <string>
#include <vector>

using namespace tars::kin;

namespace
{

constexpr double kPi = 3.14159265358979323846;

void usage(FILE *out)
{
    std::fprintf(
        out, "usage: tars-kin fk [--robot FILE] q1,q2,q3,q4,q5,q6\n"
             "       tars-kin fk [--robot FILE] --batch   < lines of 6 joint angles\n"
             "       tars-kin ik [--robot FILE] x y z r11 r12 r13 r21 r22 r23 r31 r32 r33\n"
             "       tars-kin ik [--robot FILE] --batch   < lines of 12 pose numbers\n"
             "\n"
             "Angles in radians (on the command line a value may say deg: 0,45deg,...),\n"
             "lengths in metres. A pose is the tool pose in the robot's\n"
             "base frame (= DH frame 0 unless the robot file sets base/tool transforms):\n"
             "position x y z, then the rotation matrix row-major.\n"
             "  fk --batch prints per input line: x y z r11 ... r33\n"
             "  ik --batch prints per input line: n, then n solutions of 6 angles: every\n"
             "             closed-form branch that reaches the pose within the joint limits,\n"
             "             angles wrapped into the limit range (n = 0: none).\n"
             "A malformed input line is an error naming its line number (exit 1); the lines\n"
             "before it have been answered in full. Without --robot: the PUMA 560 of DESIGN.md.\n"
             "Robot files: YAML DH tables, URDF (*.urdf, 6 revolute joints in the chain from\n"
             "the root to the only leaf) or a YAML file naming a URDF (urdf:, base_link:,\n"
             "tip_link:, acceleration limits, ...); see docs/kinematics.md. ik needs a\n"
             "PUMA-type arm (a URDF whose axes form one is recognised).\n");
}

// Parses exactly n whitespace-separated finite numbers; false + reason otherwise.
bool parse_numbers(const std::string &line, size_t n, std::vector<double> *out, std::string *why)
{
    out->clear();
    const char *p = line.c_str();
    for (;;) {
        while (*p == ' ' || *p == '\t' || *p == '\r')
            ++p;
        if (!*p)
            break;
        char *end = nullptr;
        errno = 0;
        double v = std::strtod(p, &end);
        if (end == p || (*end && *end != ' ' && *end != '\t' && *end != '\r')) {
            const char *tok_end = p;
            while (*tok_end && *tok_end != ' ' && *tok_end != '\t' && *tok_end != '\r')
                ++tok_end;
            *why = "not a number: '" + std::string(p, static_cast<size_t>(tok_end - p)) + "'";
            return false;
        }
        if (!std::isfinite(v)) {
            *why = "not a finite number: '" + std::string(p, static_cast<size_t>(end - p)) + "'";
            return false;
        }
        out->push_back(v);
        p = end;
    }
    if (out->size() != n) {
        *why = "expected " + std::to_string(n) + " numbers, got " + std::to_string(out->size());
        return false;
    }
    return true;
}

std::string format_pose(const Eigen::Isometry3d &T)
{
    char buf[512];
    const Eigen::Vector3d p = T.translation();
    const Eigen::Matrix3d R = T.linear();
    std::snprintf(buf, sizeof buf,
                  "%.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g", p.x(),
                  p.y(), p.z(), R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0),
                  R(2, 1), R(2, 2));
    return buf;
}

// Builds a pose from 12 numbers; the rotation must be orthonormal to 1e-6
// (inputs printed with fewer digits are accepted) and is re-orthonormalised.
bool pose_from(const std::vector<double> &v, Eigen::Isometry3d *T, std::string *why)
{
    Eigen::Matrix3d R;
    R << v[3], v[4], v[5], v[6], v[7], v[8], v[9], v[10], v[11];
    if ((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-6 || R.determinant() < 0) {
        *why = "r11..r33 is not a rotation matrix (orthonormal, det +1, to 1e-6)";
        return false;
    }
    T->setIdentity();
    T->linear() = Eigen::Quaterniond(R).normalized().toRotationMatrix();
    T->translation() = Eigen::Vector3d(v[0], v[1], v[2]);
    return true;
}

std::string format_ik(const IkResult &r)
{
    std::string s = std::to_string(r.count);
    char buf[64];
    for (int i = 0; i < r.count; ++i)
        for (int j = 0; j < kJoints; ++j) {
            std::snprintf(buf, sizeof buf, " %.17g", r.solutions[static_cast<size_t>(i)].q[j]);
            s += buf;
        }
    return s;
}

int run_batch(const RobotModel &m, bool fk)
{
    std::string line;
    std::vector<double> v;
    std::string why;
    long lineno = 0;
    const size_t n = fk ? 6 : 12;
    while (std::getline(std::cin, line)) {
        ++lineno;
        if (!parse_numbers(line, n, &v, &why)) {
            std::fflush(stdout);
            std::fprintf(stderr, "tars-kin: stdin:%ld: %s\n", lineno, why.c_str());
            return 1;
        }
        std::string out;
        if (fk) {
            JointVector q;
            for (int i = 0; i < 6; ++i)
                q[i] = v[static_cast<size_t>(i)];
            out = format_pose(tool_pose(m, q));
        } else {
            Eigen::Isometry3d T;
            if (!pose_from(v, &T, &why)) {
                std::fflush(stdout);
                std::fprintf(stderr, "tars-kin: stdin:%ld: %s\n", lineno, why.c_str());
                return 1;
            }
            out = format_ik(ik_analytic(m, T, JointVector::Zero()));
        }
        out += '\n';
        std::fwrite(out.data(), 1, out.size(), stdout);
    }
    if (std::cin.bad()) {
        std::fprintf(stderr, "tars-kin: stdin: read error\n");
        return 1;
    }
    return std::fflush(stdout) == 0 ? 0 : 1;
}

void print_pose_readable(const Eigen::Isometry3d &T)
{
    const Eigen::Vector3d p = T.translation();
    const Eigen::Matrix3d R = T.linear();
    // ZYX (yaw-pitch-roll) angles for humans; the matrix is the truth.
    const Eigen::Vector3d ypr = R.eulerAngles(2, 1, 0);
    std::printf("position (m):   x %.6f  y %.6f  z %.6f\n", p.x(), p.y(), p.z());
    std::printf("rotation:       [% .6f % .6f % .6f]\n", R(0, 0), R(0, 1), R(0, 2));
    std::printf("                [% .6f % .6f % .6f]\n", R(1, 0), R(1, 1), R(1, 2));
    std::printf("                [% .6f % .6f % .6f]\n", R(2, 0), R(2, 1), R(2, 2));
    std::printf("rpy (deg):      roll %.4f  pitch %.4f  yaw %.4f\n", ypr[2] * 180 / kPi,
                ypr[1] * 180 / kPi, ypr[0] * 180 / kPi);
}

} // namespace

int main(int argc, char **argv)
{
    if (argc < 2) {
        usage(stderr);
        return 2;
    }
    std::string cmd = argv[1];
    if (cmd == "--help" || cmd == "-h") {
        usage(stdout);
        return 0;
    }
    if (cmd != "fk" && cmd != "ik") {
        std::fprintf(stderr, "tars-kin: unknown command '%s' (try --help)\n", cmd.c_str());
        return 2;
    }
    std::string robot_path;
    bool batch = false;
    std::vector<std::string> args;
    for (int i = 2; i < argc; ++i) {
        std::string a = argv[i];
        if (a == "--help" || a == "-h") {
            usage(stdout);
            return 0;
        } else if (a == "--batch") {
            batch = true;
        } else if (a == "--robot") {
            if (i + 1 >= argc) {
                std::fprintf(stderr, "tars-kin: --robot needs a file\n");
                return 2;
            }
            robot_path = argv[++i];
        } else {
            args.push_back(a); // numbers may start with '-'
        }
    }
    std::optional<RobotModel> model;
    if (robot_path.empty()) {
        model = RobotModel::puma560();
    } else {
        std::string err;
        model = load_robot_file(robot_path, &err);
        if (!model) {
            std::fprintf(stderr, "tars-kin: robot %s\n", err.c_str());
            return 2; // a file the command line names: the user's to fix
        }
    }
    if (cmd == "ik" && model->ik_structure() != IkStructure::kPumaType) {
        std::fprintf(stderr, "tars-kin: robot %s: no closed-form inverse (not PUMA-type)\n",
                     model->name().c_str());
        return 1;
    }
    if (batch) {
        if (!args.empty()) {
            std::fprintf(stderr, "tars-kin: --batch reads stdin; unexpected argument '%s'\n",
                         args[0].c_str());
            return 2;
        }
        return run_batch(*model, cmd == "fk");
    }
    std::string line, why;
    for (const auto &a : args)
        line += a + " ";
    std::vector<double> v;
    if (cmd == "fk") {
        // One comma-separated joint list, like every tool (docs/conventions.md).
        char err[256];
        v.resize(6);
        if (args.size() != 1 ||
            tars_joint_list_parse(args[0].c_str(), v.data(), 6, err, sizeof err) < 0) {
            if (args.size() != 1)
                std::snprintf(err, sizeof err,
                              "want one joint list q1,...,q6 (rad), got %zu "
                              "arguments",
                              args.size());
            std::fprintf(stderr, "tars-kin: fk: %s\n", err);
            return 2;
        }
    } else if (!parse_numbers(line, 12, &v, &why)) {
        std::fprintf(stderr, "tars-kin: arguments: %s\n", why.c_str());
        return 2;
    }
    if (cmd == "fk") {
        JointVector q;
        for (int i = 0; i < 6; ++i)
            q[i] = v[static_cast<size_t>(i)];
        int bad = model->first_violated_joint(q);
        std::printf("robot %s, tool pose T_base_tool:\n", model->name().c_str());
        print_pose_readable(tool_pose(*model, q));
        if (bad >= 0)
            std::printf("warning: q%d outside its joint limits\n", bad + 1);
        return 0;
    }
    Eigen::Isometry3d T;
    if (!pose_from(v, &T, &why)) {
        std::fprintf(stderr, "tars-kin: arguments: %s\n", why.c_str());
        return 2;
    }
    const IkResult r = ik_analytic(*model, T, JointVector::Zero());
    std::printf("robot %s: %d solution(s) (%s)\n", model->name().c_str(), r.count,
                ik_status_name(r.status));
    for (int i = 0; i < r.count; ++i) {
        const IkSolution &s = r.solutions[static_cast<size_t>(i)];
        std::printf("  %-18s", branch_name(s.branch).c_str());
        for (int j = 0; j < 6; ++j)
            std::printf(" % .6f", s.q[j]);
        std::printf("\n");
    }
    return 0;
}
