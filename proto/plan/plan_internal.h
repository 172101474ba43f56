/* Shared inside tars_plan: the interpolation's per-segment form, so the
 * validator reasons about exactly the cubic plan_sample evaluates. */
#ifndef TARS_PLAN_INTERNAL_H
#define TARS_PLAN_INTERNAL_H

#include "plan.h"

/* Segment k (t_k..t_k+1, length h) of joint j as a cubic Hermite in
 * s = (t - t_k)/h: end values p0, p1 and end slopes m0, m1 in rad per unit s
 * (rad/s times h). */
void plan_segment(const plan_t *p, int k, int j, double *p0, double *p1, double *m0, double *m1);

#endif
