/* The server's own robot model: standard-DH kinematics and the limits the
 * safety envelope enforces. The server validates plans against THIS model,
 * never against anything a client says. Conventions as docs/kinematics.md
 * (standard DH, T_{i-1,i} = Rz(theta) Tz(d) Tx(a) Rx(alpha), theta = q +
 * offset; metres, radians); the client's tars::kin must agree and
 * tests/test_plan.c checks that it does, through `tars-kin fk --batch`.
 *
 *   robot_model_t m; robot_model_puma560(&m);
 *   double T_0_6[16]; robot_fk(&m, q, T_0_6);   // flange pose, row-major 4x4
 */
#ifndef TARS_ROBOT_MODEL_H
#define TARS_ROBOT_MODEL_H

#ifdef __cplusplus
extern "C" {
#endif

#define ROBOT_MODEL_JOINTS 6

typedef struct {
    double a, alpha, d, offset; /* m, rad, m, rad */
} robot_dh_t;

typedef struct {
    char name[32]; /* a plan must name this robot */
    robot_dh_t dh[ROBOT_MODEL_JOINTS];
    double q_min[ROBOT_MODEL_JOINTS];   /* rad */
    double q_max[ROBOT_MODEL_JOINTS];   /* rad */
    double vel_max[ROBOT_MODEL_JOINTS]; /* rad/s */
    double acc_max[ROBOT_MODEL_JOINTS]; /* rad/s^2 */
} robot_model_t;

/* DESIGN.md's PUMA 560; speed/acceleration limits in docs/safety.md. */
void robot_model_puma560(robot_model_t *m);

/* Flange pose T_0_6 (base = frame 0), row-major 4x4. */
void robot_fk(const robot_model_t *m, const double q[ROBOT_MODEL_JOINTS], double T_0_6[16]);

/* Flange position and its linear velocity v = J_v(q) qd (base coordinates,
 * geometric Jacobian: v = sum_i z_{i-1} x (p_6 - p_{i-1}) qd_i). */
void robot_flange_velocity(const robot_model_t *m, const double q[ROBOT_MODEL_JOINTS],
                           const double qd[ROBOT_MODEL_JOINTS], double p[3], double v[3]);

#ifdef __cplusplus
}
#endif

#endif
