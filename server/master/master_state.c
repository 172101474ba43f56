/* The master arm's link and dead-man state machine.
 *
 * CONNECTING (new session, no intact packet yet) -> OK (intact, plausible
 * packets) -> FAULT (timeout, unplug, CRC, out of range, jump, seq gap,
 * encoder flag) -> OK again on the next plausible packet. Output is live
 * only while `armed`: the enable (dead-man) bit must go from released to
 * pressed while the link is OK. Any fault and any release disarm. A switch
 * already held when the session starts does not arm, so a stuck or taped
 * switch never makes the arm live, and nothing re-arms by itself after a
 * fault: the operator must release and press again.
 *
 * Every decision is made on the sample that shows the problem, so the held
 * output appears within the same cycle. */
#include <math.h>
#include <string.h>

#include "master_internal.h"

void master_sm_init(master_sm_t *sm, const master_calib_t *cal)
{
    memset(sm, 0, sizeof(*sm));
    sm->cal = *cal;
    master_sm_new_session(sm);
}

void master_sm_new_session(master_sm_t *sm)
{
    sm->link = MASTER_LINK_CONNECTING;
    sm->armed = false;
    sm->enable_prev = true; /* see the header comment: held at start does not arm */
    sm->have_prev = false;
}

static void held_output(const master_sm_t *sm, int64_t now_us, master_sample_t *out)
{
    if (sm->have_held)
        *out = sm->held;
    else
        memset(out, 0, sizeof(*out));
    out->num_joints = MASTER_JOINTS;
    out->sample_us = now_us;
    /* The board's newest seq and clock, not the held pose's: a held
     * sample repeats them, and the stream never goes back. */
    out->seq = sm->seq;
    out->device_us = sm->device_us;
    out->link_state = sm->link;
    out->holding = true;
    out->latched = sm->latched;
}

void master_sm_on_fault(master_sm_t *sm, master_fault_t f, int64_t now_us, master_sample_t *out)
{
    sm->link = MASTER_LINK_FAULT;
    sm->armed = false;
    sm->latched = f;
    held_output(sm, now_us, out);
    out->fault = f;
    out->buttons = 0; /* unknown: nothing intact arrived */
}

void master_sm_on_packet(master_sm_t *sm, const master_packet_t *p, int64_t now_us,
                         master_sample_t *out)
{
    const master_calib_t *c = &sm->cal;
    double q[MASTER_JOINTS];
    master_fault_t f = MASTER_FAULT_NONE;
    bool values_ok = true; /* false: this packet's counts must not become the reference */

    for (int j = 0; j < MASTER_JOINTS; j++)
        q[j] = master_counts_to_rad(&c->joint[j], p->counts[j]);

    uint16_t dseq = (uint16_t)(p->seq - sm->prev_seq);
    if (p->flags & MASTER_PKT_FLAG_ENCODER_FAULT) {
        f = MASTER_FAULT_ENCODER;
        values_ok = false;
    }
    for (int j = 0; j < MASTER_JOINTS && f == MASTER_FAULT_NONE; j++)
        if (!master_angle_in_range(&c->joint[j], q[j])) {
            f = MASTER_FAULT_RANGE;
            values_ok = false;
        }
    if (sm->have_prev && f == MASTER_FAULT_NONE) {
        /* dseq == 0 is a repeated sample: a board that restarted or a
         * replayed buffer, either way not fresh data. */
        if (dseq == 0 || (int)dseq - 1 > c->max_seq_gap)
            f = MASTER_FAULT_SEQ_GAP;
        else
            for (int j = 0; j < MASTER_JOINTS; j++)
                if (fabs(q[j] - sm->prev_q[j]) > c->max_step_rad * dseq) {
                    f = MASTER_FAULT_JUMP;
                    break;
                }
    }

    /* Unwrap the board's seq and clock against the previous intact packet. */
    if (sm->have_prev) {
        sm->seq += dseq;
        sm->device_us += (uint32_t)(p->device_us - sm->prev_dev_us);
    } else {
        sm->seq = p->seq;
        sm->device_us = p->device_us;
    }
    sm->prev_seq = p->seq;
    sm->prev_dev_us = p->device_us;
    sm->have_prev = true;
    if (values_ok)
        memcpy(sm->prev_q, q, sizeof(q));

    bool enable = p->buttons & MASTER_BTN_ENABLE;
    if (f != MASTER_FAULT_NONE) {
        sm->link = MASTER_LINK_FAULT;
        sm->armed = false;
        sm->latched = f;
    } else {
        sm->link = MASTER_LINK_OK;
        if (!enable)
            sm->armed = false;
        else if (!sm->enable_prev)
            sm->armed = true;
    }
    sm->enable_prev = enable;

    master_sample_t now = {
        .sample_us = now_us,
        .device_us = sm->device_us,
        .seq = sm->seq,
        .link_state = sm->link,
        .buttons = p->buttons,
        .num_joints = MASTER_JOINTS,
        .fault = f,
    };
    memcpy(now.counts, p->counts, sizeof(now.counts));
    memcpy(now.q, q, sizeof(now.q));

    if (sm->armed) {
        sm->latched = MASTER_FAULT_NONE;
        sm->held = now;
        sm->have_held = true;
        *out = now;
        return;
    }
    if (!sm->have_held && f == MASTER_FAULT_NONE) {
        /* Nothing live yet: hold the first good pose rather than zeros. */
        sm->held = now;
        sm->have_held = true;
    }
    held_output(sm, now_us, out);
    out->buttons = p->buttons;
    out->fault = f;
}
