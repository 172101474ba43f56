// Check suite of the tars-kin command-line contract: runs the built binary
// (path from TARS_KIN_BIN) through the shell with files for stdin/stdout/stderr.
#include "kin/forward.hpp"
#include "kin/robot_model.hpp"

#include <check.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>

using namespace tars::kin;

namespace {

struct Run {
    int status = -1;
    std::string out, err;
};

std::string slurp(const std::string &path) {
    std::ifstream in(path);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

// Runs `tars-kin ARGS < input`; each forked test has its own pid, so the
// temporary names never collide.
Run run(const std::string &args, const std::string &input) {
    const std::string base = "/tmp/test_kin_cli." + std::to_string(getpid());
    std::ofstream(base + ".in") << input;
    const std::string cmd = std::string(TARS_KIN_BIN) + " " + args + " <" + base + ".in >" + base +
                            ".out 2>" + base + ".err";
    Run r;
    const int st = std::system(cmd.c_str());
    r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    r.out = slurp(base + ".out");
    r.err = slurp(base + ".err");
    for (const char *ext : {".in", ".out", ".err"}) std::remove((base + ext).c_str());
    return r;
}

std::vector<std::vector<double>> parse_lines(const std::string &text) {
    std::vector<std::vector<double>> rows;
    std::istringstream in(text);
    std::string line;
    while (std::getline(in, line)) {
        std::istringstream ls(line);
        std::vector<double> v;
        double x;
        while (ls >> x) v.push_back(x);
        rows.push_back(v);
    }
    return rows;
}

std::string fmt(const JointVector &q) {
    char buf[256];
    std::snprintf(buf, sizeof buf, "%.17g %.17g %.17g %.17g %.17g %.17g\n", q[0], q[1], q[2], q[3], q[4], q[5]);
    return buf;
}

} // namespace

START_TEST(test_cli_help) {
    Run r = run("--help", "");
    ck_assert_int_eq(r.status, 0);
    ck_assert(r.out.find("usage: tars-kin fk") != std::string::npos);
    r = run("fk --help", "");
    ck_assert_int_eq(r.status, 0);
    r = run("frobnicate", "");
    ck_assert_int_ne(r.status, 0);
    ck_assert(r.err.find("unknown command 'frobnicate'") != std::string::npos);
}
END_TEST

START_TEST(test_cli_fk_batch_matches_library) {
    const RobotModel m = RobotModel::puma560();
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> u(-2, 2);
    std::string in;
    std::vector<JointVector> qs;
    for (int n = 0; n < 200; ++n) {
        JointVector q;
        for (int i = 0; i < 6; ++i) q[i] = u(rng);
        qs.push_back(q);
        in += fmt(q);
    }
    Run r = run("fk --batch", in);
    ck_assert_msg(r.status == 0, "exit %d: %s", r.status, r.err.c_str());
    auto rows = parse_lines(r.out);
    ck_assert_int_eq(static_cast<int>(rows.size()), 200);
    for (size_t n = 0; n < rows.size(); ++n) {
        ck_assert_int_eq(static_cast<int>(rows[n].size()), 12);
        const Eigen::Isometry3d T = flange_pose_in_frame0(m, qs[n]);
        const Eigen::Matrix3d R = T.linear();
        for (int i = 0; i < 3; ++i) ck_assert(std::fabs(rows[n][i] - T.translation()[i]) < 1e-15);
        for (int i = 0; i < 9; ++i) ck_assert(std::fabs(rows[n][3 + i] - R(i / 3, i % 3)) < 1e-15);
    }
    // qz by hand: (a2 + a3, -d3, d1 + d4), identity rotation.
    r = run("fk --batch", "0 0 0 0 0 0\n");
    rows = parse_lines(r.out);
    ck_assert(std::fabs(rows[0][0] - 0.4521) < 1e-12 && std::fabs(rows[0][1] + 0.15005) < 1e-12 &&
              std::fabs(rows[0][2] - 1.10363) < 1e-12);
}
END_TEST

START_TEST(test_cli_ik_batch_round_trip) {
    const RobotModel m = RobotModel::puma560();
    std::mt19937_64 rng(12);
    std::string qin;
    for (int n = 0; n < 300; ++n) {
        JointVector q;
        for (int i = 0; i < 6; ++i) {
            std::uniform_real_distribution<double> u(m.limits(i).min, m.limits(i).max);
            q[i] = u(rng);
        }
        qin += fmt(q);
    }
    Run fk = run("fk --batch", qin);
    ck_assert_int_eq(fk.status, 0);
    Run ik = run("ik --batch", fk.out + "3 0 1 1 0 0 0 1 0 0 0 1\n");
    ck_assert_msg(ik.status == 0, "exit %d: %s", ik.status, ik.err.c_str());
    auto poses = parse_lines(fk.out);
    auto sols = parse_lines(ik.out);
    ck_assert_int_eq(static_cast<int>(sols.size()), 301);
    for (size_t n = 0; n < poses.size(); ++n) {
        const int count = static_cast<int>(sols[n][0]);
        ck_assert(count >= 1 && count <= 8);
        ck_assert_int_eq(static_cast<int>(sols[n].size()), 1 + 6 * count);
        for (int k = 0; k < count; ++k) {
            JointVector q;
            for (int i = 0; i < 6; ++i) q[i] = sols[n][static_cast<size_t>(1 + 6 * k + i)];
            ck_assert_msg(m.within_limits(q), "line %zu solution %d outside limits", n + 1, k);
            const Eigen::Isometry3d T = flange_pose_in_frame0(m, q);
            for (int i = 0; i < 3; ++i) ck_assert(std::fabs(poses[n][i] - T.translation()[i]) < 1e-9);
            for (int i = 0; i < 9; ++i) ck_assert(std::fabs(poses[n][3 + i] - T.linear()(i / 3, i % 3)) < 1e-9);
        }
    }
    // The unreachable pose (3 m away) answers "0".
    ck_assert_int_eq(static_cast<int>(sols[300].size()), 1);
    ck_assert(sols[300][0] == 0);
}
END_TEST

START_TEST(test_cli_malformed_lines) {
    // Line 3 has 5 numbers: lines 1-2 answered in full, error names line 3.
    Run r = run("fk --batch", "0 0 0 0 0 0\n0.1 0.2 0.3 0.4 0.5 0.6\n1 2 3 4 5\n0 0 0 0 0 0\n");
    ck_assert_int_ne(r.status, 0);
    ck_assert_msg(r.err.find("stdin:3: expected 6 numbers, got 5") != std::string::npos, "%s", r.err.c_str());
    auto rows = parse_lines(r.out);
    ck_assert_int_eq(static_cast<int>(rows.size()), 2);
    ck_assert(r.out.back() == '\n');
    r = run("fk --batch", "0 0 zero 0 0 0\n");
    ck_assert(r.err.find("stdin:1: not a number: 'zero'") != std::string::npos);
    ck_assert(r.out.empty());
    r = run("fk --batch", "0 0 0 0 0 nan\n");
    ck_assert(r.err.find("stdin:1: not a finite number") != std::string::npos);
    r = run("ik --batch", "0.4521 -0.15005 1.10363 1 0 0 0 1 0 0 0 1\n0.5 0 1 2 0 0 0 1 0 0 0 1\n");
    ck_assert_int_ne(r.status, 0);
    ck_assert(r.err.find("stdin:2: r11..r33 is not a rotation matrix") != std::string::npos);
    ck_assert_int_eq(static_cast<int>(parse_lines(r.out).size()), 1);
    r = run("fk --batch", "\n");
    ck_assert(r.err.find("stdin:1: expected 6 numbers, got 0") != std::string::npos);
}
END_TEST

START_TEST(test_cli_robot_files) {
    const std::string dir = TARS_KIN_ROBOT_DIR;
    Run r = run("fk --robot " + dir + "/bad/unknown_key.yaml 0,0,0,0,0,0", "");
    ck_assert_int_ne(r.status, 0);
    ck_assert_msg(r.err.find("unknown_key.yaml:7: joints[2].offest: unknown key") != std::string::npos, "%s",
                  r.err.c_str());
    // Base and tool transforms are applied when the file sets them.
    std::string err;
    const auto m = load_robot_file(dir + "/puma_mounted.yaml", &err);
    ck_assert(m.has_value());
    r = run("fk --batch --robot " + dir + "/puma_mounted.yaml", "0.1 0.2 -0.3 0.4 0.5 0.6\n");
    ck_assert_int_eq(r.status, 0);
    auto rows = parse_lines(r.out);
    JointVector q;
    q << 0.1, 0.2, -0.3, 0.4, 0.5, 0.6;
    const Eigen::Isometry3d T = tool_pose(*m, q);
    for (int i = 0; i < 3; ++i) ck_assert(std::fabs(rows[0][i] - T.translation()[i]) < 1e-15);
    r = run("ik --batch --robot " + dir + "/puma_mounted.yaml", r.out);
    rows = parse_lines(r.out);
    ck_assert(rows[0][0] >= 1);
    // Readable single-pose output, and an arm without closed form refuses ik.
    r = run("fk 0,0,0,0,0,0", "");
    ck_assert_int_eq(r.status, 0);
    ck_assert(r.out.find("x 0.452100  y -0.150050  z 1.103630") != std::string::npos);
    r = run("ik --batch --robot " + dir + "/offset_wrist_arm.yaml", "");
    ck_assert_int_ne(r.status, 0);
    ck_assert(r.err.find("no closed-form inverse") != std::string::npos);
    // Joint lists are one comma-separated argument in rad; deg by suffix.
    r = run("fk 1,2,3", "");
    ck_assert_int_eq(r.status, 2);
    ck_assert_msg(r.err.find("3 joint angles, want 6") != std::string::npos, "%s", r.err.c_str());
    r = run("fk 0 0 0 0 0 0", "");
    ck_assert_int_eq(r.status, 2);
    ck_assert_msg(r.err.find("got 6 arguments") != std::string::npos, "%s", r.err.c_str());
    Run rad = run("fk 0.3,1.5707963267948966,0,0,0,0", "");
    Run deg = run("fk 0.3rad,90deg,0,0,0,0", "");
    ck_assert_int_eq(deg.status, 0);
    ck_assert_str_eq(deg.out.c_str(), rad.out.c_str());
}
END_TEST

// URDF files work in both fk forms: the batch output is the library's tool
// pose, the hand-written PUMA URDF answers as the built-in PUMA, and a bad
// URDF is a one-line error naming the file and the joint.
START_TEST(test_cli_urdf) {
    const std::string dir = TARS_KIN_ROBOT_DIR;
    std::string err;
    const auto ur = load_robot_file(dir + "/ur5_like.urdf", &err);
    ck_assert_msg(ur.has_value(), "%s", err.c_str());
    std::mt19937_64 rng(13);
    std::uniform_real_distribution<double> u(-2, 2);
    std::string in;
    std::vector<JointVector> qs;
    for (int n = 0; n < 50; ++n) {
        JointVector q;
        for (int i = 0; i < 6; ++i) q[i] = u(rng);
        qs.push_back(q);
        in += fmt(q);
    }
    Run r = run("fk --batch --robot " + dir + "/ur5_like.urdf", in);
    ck_assert_msg(r.status == 0, "exit %d: %s", r.status, r.err.c_str());
    auto rows = parse_lines(r.out);
    ck_assert_int_eq(static_cast<int>(rows.size()), 50);
    for (size_t n = 0; n < rows.size(); ++n) {
        const Eigen::Isometry3d T = tool_pose(*ur, qs[n]);
        for (int i = 0; i < 3; ++i) ck_assert(std::fabs(rows[n][i] - T.translation()[i]) < 1e-15);
        for (int i = 0; i < 9; ++i) ck_assert(std::fabs(rows[n][3 + i] - T.linear()(i / 3, i % 3)) < 1e-15);
    }
    r = run("fk --robot " + dir + "/puma560.urdf 0,0,0,0,0,0", "");
    ck_assert_int_eq(r.status, 0);
    ck_assert(r.out.find("robot puma560_urdf") != std::string::npos);
    ck_assert(r.out.find("x 0.452100  y -0.150050  z 1.103630") != std::string::npos);
    // PUMA-type URDF: the closed form answers ik as for the built-in arm.
    r = run("ik --batch --robot " + dir + "/puma560.urdf", "0.4521 -0.15005 1.10363 1 0 0 0 1 0 0 0 1\n");
    ck_assert_int_eq(r.status, 0);
    rows = parse_lines(r.out);
    ck_assert(rows.size() == 1 && rows[0][0] >= 1);
    r = run("fk --robot " + dir + "/bad/prismatic.urdf 0,0,0,0,0,0", "");
    ck_assert_int_ne(r.status, 0);
    ck_assert_msg(r.err.find("prismatic.urdf:25: joint 'joint3' is prismatic: not supported") != std::string::npos,
                  "%s", r.err.c_str());
    ck_assert(r.err.find('\n') == r.err.size() - 1);
}
END_TEST

static Suite *cli_suite() {
    Suite *s = suite_create("kin_cli");
    TCase *tc = tcase_create("tars-kin");
    tcase_set_timeout(tc, 60);
    tcase_add_test(tc, test_cli_help);
    tcase_add_test(tc, test_cli_fk_batch_matches_library);
    tcase_add_test(tc, test_cli_ik_batch_round_trip);
    tcase_add_test(tc, test_cli_malformed_lines);
    tcase_add_test(tc, test_cli_robot_files);
    tcase_add_test(tc, test_cli_urdf);
    suite_add_tcase(s, tc);
    return s;
}

int main() {
    SRunner *sr = srunner_create(cli_suite());
    srunner_run_all(sr, CK_NORMAL);
    const int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed == 0 ? 0 : 1;
}
