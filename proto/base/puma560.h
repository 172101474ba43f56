/* The PUMA 560 of DESIGN.md, typed once. Every model of the arm in TARS is
 * built from this table: the server's safety model (proto/plan/robot_model.c),
 * the client's kinematics (client/kin/robot_model.cpp), the controller
 * emulator's servos (firmware_shims/puma_emu/servo.c) and the master arm's
 * default joint ranges (server/master/master_calib.c). The server's model
 * stays a second implementation of the kinematics on purpose; only the
 * numbers are shared. tests/test_robot_tables.cpp checks that the four agree.
 *
 * Standard DH (Corke's Robotics Toolbox): T_{i-1,i} = Rz(theta) Tz(d) Tx(a)
 * Rx(alpha), theta = q + offset; metres and degrees here, as DESIGN.md
 * states them (the models convert to radians). Speed and acceleration
 * limits: docs/safety.md. */
#ifndef TARS_PUMA560_H
#define TARS_PUMA560_H

#define TARS_PUMA560_JOINTS 6

typedef struct {
    double a, alpha_deg, d, offset_deg; /* DH: m, deg, m, deg */
    double min_deg, max_deg;            /* joint limits */
    double vel_max, acc_max;            /* rad/s, rad/s^2 */
} tars_puma560_joint_t;

/* Unimation's figures are of this order (shoulder ~1.5 rad/s, wrist ~3 rad/s). */
static inline const tars_puma560_joint_t *tars_puma560_joints(void)
{
    /* One row per joint: a, alpha, d, offset, min, max, vel_max, acc_max. */
    /* clang-format off */
    static const tars_puma560_joint_t j[TARS_PUMA560_JOINTS] = {
        {0.0,     90, 0.67183, 0, -160, 160, 1.5, 3.0},
        {0.4318,   0, 0.0,     0,  -45, 225, 1.5, 3.0},
        {0.0203, -90, 0.15005, 0, -225,  45, 1.5, 3.0},
        {0.0,     90, 0.4318,  0, -110, 170, 3.0, 6.0},
        {0.0,    -90, 0.0,     0, -100, 100, 3.0, 6.0},
        {0.0,      0, 0.0,     0, -266, 266, 3.0, 6.0},
    };
    /* clang-format on */
    return j;
}

#endif
