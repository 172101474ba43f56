/* A short history of controller states, sampled at arbitrary host times.
 *
 * The robot thread pushes every STATE it receives; the capture thread asks
 * "what was the arm doing at this frame's capture timestamp?" so the actual
 * arm can be drawn at image time. Thread safety: one mutex guards the ring;
 * both push and sample hold it only for a copy and a binary search over at
 * most `capacity` entries (sub-microsecond), so neither thread can stall the
 * other noticeably, and there are no torn reads.
 */
#ifndef TARS_ROBOT_HISTORY_H
#define TARS_ROBOT_HISTORY_H

#include "robot_link.h"

typedef struct robot_history robot_history_t;

/* capacity: states kept (e.g. 256 = 1.3 s at 200 Hz). NULL on bad capacity
 * or out of memory; the ring never grows afterwards. */
robot_history_t *robot_history_create(int capacity);
void robot_history_destroy(robot_history_t *h);

/* Append a state. States must come in non-decreasing host_us; an older one
 * is rejected with -EINVAL (it would break the bracketing search). */
int robot_history_push(robot_history_t *h, const robot_state_t *s);

/* The state at host time t_us: q, qd and gripper interpolated linearly
 * between the two states bracketing t_us, host_us set to t_us, and the
 * discrete fields (flags, seq, ...) taken from the nearer one. Outside the
 * stored span it returns the nearest end state unchanged (so host_us tells
 * the caller how stale it is). -EAGAIN when empty. */
int robot_history_sample(const robot_history_t *h, int64_t t_us, robot_state_t *out);

int robot_history_count(const robot_history_t *h);

#endif
