/* Real-time priority for the threads with deadlines (docs/server.md
 * "Priorities"): the robot thread must read a controller state every 5 ms
 * (3 missed periods are a link FAULT that aborts a plan) and the control
 * thread must read commands faster than a flood arrives. On a loaded
 * machine, ordinary (CFS) threads can wait tens of ms for a CPU; SCHED_FIFO
 * threads preempt them. Needs CAP_SYS_NICE or an RLIMIT_RTPRIO (systemd:
 * LimitRTPRIO=); without it the thread stays as it was and the caller
 * says so once. */
#ifndef TARS_SERVER_RT_SCHED_H
#define TARS_SERVER_RT_SCHED_H

#define TARS_RT_PRIO_ROBOT 40   /* above the control thread: its deadline is 15 ms */
#define TARS_RT_PRIO_CONTROL 30 /* below it: under a flood it may read for a long time */

/* The calling thread to SCHED_FIFO at prio. 0 or -errno (-EPERM: not allowed). */
int tars_thread_rt(int prio);

#endif
