/* A robot controller's measured state as the server holds it, and the
 * link states. Shared by the serial link (server/robot/), the executor
 * (server/exec/) and everything that only needs the state, so none of them
 * has to include the tty driver. Times are tars_time.h's clocks. */
#ifndef TARS_ROBOT_STATE_H
#define TARS_ROBOT_STATE_H

#include <stdint.h>

#define ROBOT_JOINTS 6

/* Link states: the values of tars_joint_state_t LINK_* (proto/joint_state_t.lcm). */
#define ROBOT_LINK_CONNECTING 0
#define ROBOT_LINK_OK 1
#define ROBOT_LINK_FAULT 2

/* One controller STATE, in SI units. flags are WIRE_FLAG_* of wire.h; the
 * low three bits equal tars_joint_state_t FLAG_*. */
typedef struct {
    double q[ROBOT_JOINTS];  /* rad */
    double qd[ROBOT_JOINTS]; /* rad/s */
    double gripper;          /* 0 closed .. 1 open */
    uint32_t flags;
    int64_t controller_us; /* controller clock, unwrapped from its 32-bit counter */
    uint32_t seq;          /* controller frame seq, unwrapped from 16 bits */
    uint16_t setpoint_seq; /* last of our SETPOINTs the controller applied */
    int64_t host_us;       /* CLOCK_MONOTONIC µs when the frame was read */
} robot_state_t;

#endif
