// The four places that build a PUMA 560 from DESIGN.md's table must agree:
// the server's safety model (proto/plan), the client's kinematics
// (client/kin), the controller emulator's servos (firmware_shims/puma_emu)
// and the master arm's default joint ranges (server/master). They all read
// proto/base/puma560.h; this suite fails as soon as one of them is given
// numbers of its own again, and checks the table against DESIGN.md's text.
#include "kin/forward.hpp"
#include "kin/robot_model.hpp"
#include "puma560.h"

#include <check.h>
#include <cmath>
#include <random>

#include "check_main.h"

extern "C" {
#include "master_calib.h"
#include "robot_model.h"
#include "servo.h"
}

namespace
{
constexpr double kDeg = M_PI / 180.0;

START_TEST(design_numbers)
{
    // DESIGN.md, "Defaults a user relies on", as printed there.
    const double a[6] = {0, 0.4318, 0.0203, 0, 0, 0};
    const double d[6] = {0.67183, 0, 0.15005, 0.4318, 0, 0};
    const double alpha[6] = {90, 0, -90, 90, -90, 0};
    const double lo[6] = {-160, -45, -225, -110, -100, -266};
    const double hi[6] = {160, 225, 45, 170, 100, 266};
    const tars_puma560_joint_t *t = tars_puma560_joints();
    for (int j = 0; j < 6; ++j) {
        ck_assert_double_eq(t[j].a, a[j]);
        ck_assert_double_eq(t[j].d, d[j]);
        ck_assert_double_eq(t[j].alpha_deg, alpha[j]);
        ck_assert_double_eq(t[j].offset_deg, 0);
        ck_assert_double_eq(t[j].min_deg, lo[j]);
        ck_assert_double_eq(t[j].max_deg, hi[j]);
        ck_assert(t[j].vel_max > 0 && t[j].acc_max > 0);
    }
}
END_TEST

START_TEST(four_models_agree)
{
    robot_model_t server;
    robot_model_puma560(&server);
    const tars::kin::RobotModel client = tars::kin::RobotModel::puma560();
    servo_limits_t emu;
    servo_puma560_limits(&emu);
    master_calib_t master;
    master_calib_default(&master);
    ck_assert_int_eq(master.num_joints, 6);
    for (int j = 0; j < 6; ++j) {
        // DH: the server's model against the client's.
        ck_assert_double_eq(server.dh[j].a, client.dh(j).a);
        ck_assert_double_eq(server.dh[j].d, client.dh(j).d);
        ck_assert_double_eq(server.dh[j].alpha, client.dh(j).alpha);
        ck_assert_double_eq(server.dh[j].offset, client.dh(j).offset);
        // Limits: all four.
        const double lo = server.q_min[j], hi = server.q_max[j];
        ck_assert_double_eq(client.limits(j).min, lo);
        ck_assert_double_eq(client.limits(j).max, hi);
        ck_assert_double_eq(emu.lo[j], lo);
        ck_assert_double_eq(emu.hi[j], hi);
        ck_assert_double_eq(master.joint[j].min_rad, lo);
        ck_assert_double_eq(master.joint[j].max_rad, hi);
        // Speed and acceleration: the three that move the arm.
        ck_assert_double_eq(client.limits(j).vel_max, server.vel_max[j]);
        ck_assert_double_eq(emu.vmax[j], server.vel_max[j]);
        ck_assert_double_eq(client.limits(j).acc_max, server.acc_max[j]);
        ck_assert_double_eq(emu.amax[j], server.acc_max[j]);
        ck_assert_double_eq_tol(lo, tars_puma560_joints()[j].min_deg * kDeg, 1e-15);
    }
}
END_TEST

// The two independent FK implementations, built from the one table, give
// the same flange pose everywhere in the joint space.
START_TEST(fk_agrees)
{
    robot_model_t server;
    robot_model_puma560(&server);
    const tars::kin::RobotModel client = tars::kin::RobotModel::puma560();
    std::mt19937 rng(7);
    for (int n = 0; n < 2000; ++n) {
        double q[6];
        tars::kin::JointVector qv;
        for (int j = 0; j < 6; ++j) {
            std::uniform_real_distribution<double> u(server.q_min[j], server.q_max[j]);
            q[j] = qv[j] = u(rng);
        }
        double T[16];
        robot_fk(&server, q, T);
        const Eigen::Isometry3d F = tars::kin::flange_pose_in_frame0(client, qv);
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 4; ++c)
                ck_assert_double_eq_tol(T[r * 4 + c], F.matrix()(r, c), 1e-12);
    }
}
END_TEST

} // namespace

int main()
{
    Suite *s = suite_create("robot_tables");
    TCase *tc = tcase_create("puma560");
    tcase_add_test(tc, design_numbers);
    tcase_add_test(tc, four_models_agree);
    tcase_add_test(tc, fk_agrees);
    suite_add_tcase(s, tc);
    return tars_check_run(s);
}
