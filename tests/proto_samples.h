/* The joint_state_t that test_proto (round trips) and test_proto_golden
 * (the checked-in vector, docs/protocol.md) both build, and its field-by-
 * field comparison. Header-only: each suite is one C file. */
#ifndef TARS_TEST_PROTO_SAMPLES_H
#define TARS_TEST_PROTO_SAMPLES_H

#include <check.h>

#include "tars_joint_state_t.h"

static double q6[6] = {0.1, -0.2, 0.3, -0.4, 0.5, -0.6};
static double qd6[6] = {1e-3, 2e-3, -3e-3, 4e-3, -5e-3, 6e-3};

static inline tars_joint_state_t make_joint_state(void)
{
    return (tars_joint_state_t){.utime = 1765670400000000LL,
                                .sample_us = 123456789,
                                .controller_us = 987654321,
                                .seq = 42,
                                .link_state = TARS_JOINT_STATE_T_LINK_OK,
                                .flags = TARS_JOINT_STATE_T_FLAG_ENABLED |
                                         TARS_JOINT_STATE_T_FLAG_MOVING,
                                .num_joints = 6,
                                .q = q6,
                                .qd = qd6,
                                .gripper = 0.75};
}

static inline void check_joint_state_eq(const tars_joint_state_t *a, const tars_joint_state_t *b)
{
    ck_assert_int_eq(a->utime, b->utime);
    ck_assert_int_eq(a->sample_us, b->sample_us);
    ck_assert_int_eq(a->controller_us, b->controller_us);
    ck_assert_int_eq(a->seq, b->seq);
    ck_assert_int_eq(a->link_state, b->link_state);
    ck_assert_int_eq(a->flags, b->flags);
    ck_assert_int_eq(a->num_joints, b->num_joints);
    for (int i = 0; i < a->num_joints; i++) {
        ck_assert_double_eq(a->q[i], b->q[i]);
        ck_assert_double_eq(a->qd[i], b->qd[i]);
    }
    ck_assert_double_eq(a->gripper, b->gripper);
}

#endif
