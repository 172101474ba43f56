/* Building and publishing the server's LCM messages (see proto/). */
#ifndef TARS_SERVER_PUBLISH_H
#define TARS_SERVER_PUBLISH_H

#include <lcm/lcm.h>
#include <stdbool.h>
#include <stdint.h>

#include "capture/camera.h"
#include "capture/stereo_capture.h"
#include "robot/robot_history.h"
#include "robot/robot_link.h"
#include "encode.h"
#include "exec.h"

#define TARS_CHANNEL_STEREO "TARS_STEREO"
#define TARS_CHANNEL_JOINT_STATE "TARS_JOINT_STATE"
#define TARS_CHANNEL_STATUS "TARS_STATUS"

/* TARS_STEREO: both images of the pair (encoded by enc), and the joint state
 * interpolated at the left image's capture time (none attached when the
 * history is empty). */
int publish_stereo_pair(lcm_t *lcm, const stereo_pair_t *pair, const robot_history_t *history,
                        encoder_t *enc);

/* TARS_JOINT_STATE for one state received from the controller. */
int publish_joint_state(lcm_t *lcm, const robot_state_t *st, int link_state);

/* What TARS_STATUS needs to remember between periods (fps over the period). */
typedef struct status_state {
    int64_t last_us;
    int64_t last_frames[2];
    /* Set by the caller before publish_status: one more fault line ("" =
     * none), e.g. the command channel's flood (main.c). */
    char control_fault[300];
} status_state_t;

void status_state_init(status_state_t *st);

/* The robot thread's last view of its link, for TARS_STATUS. */
typedef struct {
    int link;            /* joint_state_t.LINK_*, -1 = no robot */
    int64_t reconnects;  /* tty reopened after it went away */
    int gone_errno;      /* 0, or the tty is gone: errno of the last failure */
    bool reopening;      /* gone and being reopened with backoff */
    const char *gone_op; /* its step ("read", "open", ...), static string */
    const char *spec;    /* serial:PATH..., for the fault text */
} robot_status_view_t;

/* TARS_STATUS from the current counters. cams/stereo/robot may be NULL (no
 * robot); master_link is the master arm's link (master_arm_t.LINK_*), -1 =
 * none; lease NULL = no executor (published as free). */
int publish_status(lcm_t *lcm, status_state_t *st, int64_t uptime_us, camera_t *const cams[2],
                   stereo_capture_t *stereo, const robot_status_view_t *robot, int master_link,
                   int64_t published, const uint64_t *auth_counts, const exec_lease_t *lease);

/* Datagrams the kernel dropped on this process's UDP sockets (receive
 * buffer full), from /proc/net/udp and udp6; -1 if unreadable. */
int64_t udp_drops_self(void);

#endif
