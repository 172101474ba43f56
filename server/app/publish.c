/* Building and publishing the server's LCM messages. */
#include "publish.h"
#include "tars_time.h"

#include <errno.h>
#include <linux/videodev2.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "auth.h"
#include "tars_joint_state_t.h"
#include "tars_master_arm_t.h"
#include "tars_server_status_t.h"
#include "tars_stereo_frame_t.h"

static int8_t lcm_format(uint32_t fourcc)
{
    switch (fourcc) {
    case V4L2_PIX_FMT_RGB24:
        return TARS_IMAGE_T_FORMAT_RGB24;
    case V4L2_PIX_FMT_YUYV:
        return TARS_IMAGE_T_FORMAT_YUYV;
    case V4L2_PIX_FMT_GREY:
        return TARS_IMAGE_T_FORMAT_GREY;
    case V4L2_PIX_FMT_MJPEG:
    case V4L2_PIX_FMT_JPEG:
        return TARS_IMAGE_T_FORMAT_JPEG;
    default:
        return 0;
    }
}

static void fill_image(tars_image_t *im, const stereo_image_t *src, const encoded_image_t out)
{
    im->capture_us = src->capture_us;
    im->dequeue_us = src->dequeue_us;
    im->sequence = (int32_t)src->sequence;
    im->width = (int16_t)src->width;
    im->height = (int16_t)src->height;
    im->format = out.jpeg ? TARS_IMAGE_T_FORMAT_JPEG : lcm_format(src->fourcc);
    im->stride = out.jpeg ? 0 : (int32_t)src->stride;
    im->size = (int32_t)out.size;
    im->data = (uint8_t *)out.data;
}

static void fill_joint_state(tars_joint_state_t *js, const robot_state_t *st, int link_state,
                             double *q, double *qd)
{
    js->utime = tars_wall_us();
    js->sample_us = st->host_us;
    js->controller_us = st->controller_us;
    js->seq = (int32_t)st->seq;
    js->link_state = (int8_t)link_state;
    js->flags = (int32_t)st->flags;
    js->num_joints = 6;
    memcpy(q, st->q, 6 * sizeof *q);
    memcpy(qd, st->qd, 6 * sizeof *qd);
    js->q = q;
    js->qd = qd;
    js->gripper = st->gripper;
}

int publish_stereo_pair(lcm_t *lcm, const stereo_pair_t *pair, const robot_history_t *history,
                        encoder_t *enc)
{
    tars_stereo_frame_t f;
    memset(&f, 0, sizeof f);
    double q[6], qd[6];
    f.pair_id = pair->pair_id;
    f.paired_us = pair->paired_us;
    f.skew_us = (int32_t)pair->skew_us;
    f.dropped_pairs = (int32_t)pair->dropped;
    const stereo_image_t *eye[2] = {&pair->left, &pair->right};
    encoder_input_t in[2];
    for (int i = 0; i < 2; i++)
        in[i] = (encoder_input_t){eye[i]->data,   eye[i]->size,   eye[i]->width,
                                  eye[i]->height, eye[i]->stride, eye[i]->fourcc};
    encoded_image_t out[2];
    int rc = encoder_encode_pair(enc, in, out);
    if (rc < 0)
        return rc;
    fill_image(&f.left, &pair->left, out[0]);
    fill_image(&f.right, &pair->right, out[1]);
    robot_state_t st;
    if (history && robot_history_sample(history, pair->left.capture_us, &st) == 0) {
        fill_joint_state(&f.joints, &st, TARS_JOINT_STATE_T_LINK_OK, q, qd);
    } else {
        /* No robot (or no state yet): say so with zero joints. */
        f.joints.link_state = TARS_JOINT_STATE_T_LINK_CONNECTING;
        f.joints.q = q;
        f.joints.qd = qd;
    }
    f.utime = tars_wall_us();
    f.publish_us = tars_mono_us();
    return tars_stereo_frame_t_publish(lcm, TARS_CHANNEL_STEREO, &f) == 0 ? 0 : -EIO;
}

int publish_joint_state(lcm_t *lcm, const robot_state_t *st, int link_state)
{
    tars_joint_state_t js;
    double q[6], qd[6];
    fill_joint_state(&js, st, link_state, q, qd);
    return tars_joint_state_t_publish(lcm, TARS_CHANNEL_JOINT_STATE, &js) == 0 ? 0 : -EIO;
}

void status_state_init(status_state_t *st)
{
    memset(st, 0, sizeof *st);
    st->last_us = tars_mono_us();
}

int publish_status(lcm_t *lcm, status_state_t *st, int64_t uptime_us, camera_t *const cams[2],
                   stereo_capture_t *stereo, const robot_status_view_t *robot, int master_link,
                   int64_t published, const uint64_t *auth_counts, const exec_lease_t *lease)
{
    tars_server_status_t s;
    tars_camera_status_t cs[2];
    char *faults[4];
    char fault_text[4][300];
    memset(&s, 0, sizeof s);
    memset(cs, 0, sizeof cs);
    int64_t now = tars_mono_us();
    double dt = (now - st->last_us) / 1e6;
    s.utime = tars_wall_us();
    s.uptime_us = uptime_us;
    s.faults = faults;
    /* Camera counters come from the capture thread's snapshot: camera_t
     * itself belongs to that thread (names and specs are immutable). */
    stereo_stats_t ss;
    if (stereo) {
        stereo_capture_stats(stereo, &ss);
        const camera_stats_t *cst[2] = {&ss.left, &ss.right};
        for (int i = 0; i < 2 && cams && cams[i]; i++) {
            cs[i].name = (char *)camera_name(cams[i]);
            cs[i].device = (char *)camera_spec(cams[i]);
            cs[i].state = (int8_t)cst[i]->state;
            cs[i].frames = cst[i]->frames;
            cs[i].error_frames = cst[i]->error_frames;
            cs[i].sequence_gaps = cst[i]->sequence_gaps;
            cs[i].fps = dt > 0 ? (float)((cst[i]->frames - st->last_frames[i]) / dt) : 0.0f;
            st->last_frames[i] = cst[i]->frames;
            s.num_cameras++;
        }
        s.pairs = ss.pairs;
        s.unpaired = ss.unpaired[0] + ss.unpaired[1];
        s.skew_us_last = (int32_t)ss.skew_us_last;
        s.skew_us_max = (int32_t)ss.skew_us_max;
    }
    s.cameras = cs;
    s.published = published;
    int robot_link = robot ? robot->link : -1;
    s.robot_link = robot_link >= 0 ? (int8_t)robot_link : TARS_JOINT_STATE_T_LINK_CONNECTING;
    s.robot_reconnects = robot ? (int32_t)robot->reconnects : 0;
    if (robot && robot->gone_errno && s.num_faults < 4) {
        snprintf(fault_text[s.num_faults], sizeof fault_text[0], "robot %s: tty gone, %s (%s: %s)",
                 robot->spec ? robot->spec : "?",
                 robot->reopening ? "reopening" : "not reopened (a pty number)",
                 robot->gone_op ? robot->gone_op : "?", strerror(robot->gone_errno));
        faults[s.num_faults] = fault_text[s.num_faults];
        s.num_faults++;
    } else if (robot_link == TARS_JOINT_STATE_T_LINK_FAULT && s.num_faults < 4) {
        snprintf(fault_text[s.num_faults], sizeof fault_text[0],
                 "robot link: no valid state from the controller");
        faults[s.num_faults] = fault_text[s.num_faults];
        s.num_faults++;
    }
    if (stereo && s.num_faults < 4) {
        if (ss.error) {
            snprintf(fault_text[s.num_faults], sizeof fault_text[0], "%s", ss.error_msg);
            faults[s.num_faults] = fault_text[s.num_faults];
            s.num_faults++;
        }
    }
    s.master_link = master_link >= 0 ? (int8_t)master_link : TARS_MASTER_ARM_T_LINK_CONNECTING;
    if (master_link == TARS_MASTER_ARM_T_LINK_FAULT && s.num_faults < 4) {
        snprintf(fault_text[s.num_faults], sizeof fault_text[0],
                 "master arm: holding (no valid sample from the DAQ board)");
        faults[s.num_faults] = fault_text[s.num_faults];
        s.num_faults++;
    }
    if (st->control_fault[0] && s.num_faults < 4) {
        snprintf(fault_text[s.num_faults], sizeof fault_text[0], "%s", st->control_fault);
        faults[s.num_faults] = fault_text[s.num_faults];
        s.num_faults++;
    }
    char *reasons[AUTH_NUM_CODES];
    int64_t counts[AUTH_NUM_CODES];
    s.reject_reason = reasons;
    s.reject_count = counts;
    if (auth_counts) {
        s.auth_accepted = (int64_t)auth_counts[AUTH_OK];
        for (int i = 1; i < AUTH_NUM_CODES; i++) {
            reasons[s.num_rejects] = (char *)auth_code_name((auth_code_t)i);
            counts[s.num_rejects++] = (int64_t)auth_counts[i];
        }
    }
    s.rx_kernel_drops = udp_drops_self();
    s.lease_holder = lease ? (char *)lease->holder : "";
    s.lease_age_us = lease ? lease->age_us : 0;
    s.lease_expires_us = lease ? lease->expires_in_us : 0;
    st->last_us = now;
    return tars_server_status_t_publish(lcm, TARS_CHANNEL_STATUS, &s) == 0 ? 0 : -EIO;
}
