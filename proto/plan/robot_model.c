/* Standard-DH forward kinematics and the PUMA 560 limits; see robot_model.h. */
#include "robot_model.h"

#include "puma560.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define DEG (M_PI / 180.0)

void robot_model_puma560(robot_model_t *m)
{
    /* DESIGN.md's table, typed once in proto/base/puma560.h. */
    const tars_puma560_joint_t *t = tars_puma560_joints();
    memset(m, 0, sizeof *m);
    snprintf(m->name, sizeof m->name, "puma560");
    for (int j = 0; j < ROBOT_MODEL_JOINTS; j++) {
        m->dh[j] = (robot_dh_t){t[j].a, t[j].alpha_deg * DEG, t[j].d, t[j].offset_deg * DEG};
        m->q_min[j] = t[j].min_deg * DEG;
        m->q_max[j] = t[j].max_deg * DEG;
        m->vel_max[j] = t[j].vel_max;
        m->acc_max[j] = t[j].acc_max;
    }
}

/* Frames 0..6 as origins p[i] and z axes z[i] in base coordinates, and the
 * flange rotation. */
static void chain(const robot_model_t *m, const double q[ROBOT_MODEL_JOINTS], double p[7][3],
                  double z[7][3], double R[3][3])
{
    double T[3][4] = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}};
    for (int k = 0; k < 3; k++) {
        p[0][k] = T[k][3];
        z[0][k] = T[k][2];
    }
    for (int i = 0; i < ROBOT_MODEL_JOINTS; i++) {
        const robot_dh_t *r = &m->dh[i];
        double th = q[i] + r->offset;
        double ct = cos(th), st = sin(th), ca = cos(r->alpha), sa = sin(r->alpha);
        /* A = Rz(th) Tz(d) Tx(a) Rx(alpha) */
        const double A[3][4] = {
            {ct, -st * ca, st * sa, r->a * ct},
            {st, ct * ca, -ct * sa, r->a * st},
            {0, sa, ca, r->d},
        };
        double N[3][4];
        for (int row = 0; row < 3; row++) {
            for (int col = 0; col < 4; col++) {
                double s = col == 3 ? T[row][3] : 0.0;
                for (int k = 0; k < 3; k++)
                    s += T[row][k] * A[k][col];
                N[row][col] = s;
            }
        }
        memcpy(T, N, sizeof T);
        for (int k = 0; k < 3; k++) {
            p[i + 1][k] = T[k][3];
            z[i + 1][k] = T[k][2];
        }
    }
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++)
            R[r][c] = T[r][c];
}

void robot_fk(const robot_model_t *m, const double q[ROBOT_MODEL_JOINTS], double T_0_6[16])
{
    double p[7][3], z[7][3], R[3][3];
    chain(m, q, p, z, R);
    for (int r = 0; r < 3; r++) {
        for (int c = 0; c < 3; c++)
            T_0_6[4 * r + c] = R[r][c];
        T_0_6[4 * r + 3] = p[6][r];
    }
    T_0_6[12] = T_0_6[13] = T_0_6[14] = 0.0;
    T_0_6[15] = 1.0;
}

void robot_flange_velocity(const robot_model_t *m, const double q[ROBOT_MODEL_JOINTS],
                           const double qd[ROBOT_MODEL_JOINTS], double pos[3], double v[3])
{
    double p[7][3], z[7][3], R[3][3];
    chain(m, q, p, z, R);
    v[0] = v[1] = v[2] = 0.0;
    for (int i = 0; i < ROBOT_MODEL_JOINTS; i++) {
        /* revolute joint i+1 turns about z_i through p_i */
        double r[3] = {p[6][0] - p[i][0], p[6][1] - p[i][1], p[6][2] - p[i][2]};
        v[0] += (z[i][1] * r[2] - z[i][2] * r[1]) * qd[i];
        v[1] += (z[i][2] * r[0] - z[i][0] * r[2]) * qd[i];
        v[2] += (z[i][0] * r[1] - z[i][1] * r[0]) * qd[i];
    }
    for (int k = 0; k < 3; k++)
        pos[k] = p[6][k];
}
