/* The controller's command rules, watchdog and STATE report (ctrl.h).
 * The rules are the emulator's (firmware_shims/puma_emu/emu_ctrl.c) in
 * integer µrad, so a board built on this file answers tars-server exactly
 * as the emulator the tests run against does (docs/serial_protocol.md). */
#include "ctrl.h"

#define NAK_MIN_GAP_US 100000u /* at most 10 NAK/s: they share the STATE budget */
#define JUMP_MIN_DT_US 20000u
#define JUMP_MARGIN_URAD 2000  /* quantisation and host jitter */

void ctrl_config_puma560(ctrl_config_t *cfg)
{
    static const int32_t lo_deg[CTRL_JOINTS] = {-160, -45, -225, -110, -100, -266};
    static const int32_t hi_deg[CTRL_JOINTS] = {160, 225, 45, 170, 100, 266};
    for (int j = 0; j < CTRL_JOINTS; j++) {
        /* 1 deg = 17453.29 µrad; integer maths keeps doubles off the MCU. */
        cfg->lo_urad[j] = (int32_t)((int64_t)lo_deg[j] * 17453293 / 1000);
        cfg->hi_urad[j] = (int32_t)((int64_t)hi_deg[j] * 17453293 / 1000);
        cfg->vmax_urad_s[j] = j < 3 ? 1500000 : 3000000; /* 1.5 and 3 rad/s */
    }
    cfg->watchdog_us = 100000;
    cfg->state_period_us = 5000;
    cfg->firmware = 0x0100;
    const char m[] = "PUMA560";
    for (unsigned i = 0; i < sizeof cfg->model; i++)
        cfg->model[i] = i < sizeof m ? m[i] : '\0';
}

static void send(ctrl_t *c, wire_msg_t *m)
{
    uint8_t frame[WIRE_MAX_FRAME];
    size_t len;
    m->seq = c->tx_seq++;
    if (wire_encode(m, frame, sizeof frame, &len) == 0) {
        c->tx(c->tx_user, frame, (uint32_t)len);
        c->n.frames_sent++;
    }
}

static void reply(ctrl_t *c, uint8_t type, const wire_msg_t *req, uint8_t status)
{
    wire_msg_t m = {.type = type};
    m.u.ack.acked_seq = req->seq;
    m.u.ack.acked_type = req->type;
    m.u.ack.status = status;
    send(c, &m);
}

static void refuse(ctrl_t *c, const wire_msg_t *req, uint8_t status)
{
    c->n.refused++;
    /* A host streaming into a disabled controller would otherwise get a
     * NAK per setpoint and crowd STATE off a 115200 line. */
    if (c->have_nak && c->now_us - c->last_nak_us < NAK_MIN_GAP_US)
        return;
    c->have_nak = true;
    c->last_nak_us = c->now_us;
    reply(c, WIRE_MSG_NAK, req, status);
}

static void hold_here(ctrl_t *c)
{
    for (int j = 0; j < CTRL_JOINTS; j++)
        c->target[j] = c->q[j];
    c->streaming = false;
}

static int32_t iabs(int32_t v) { return v < 0 ? -v : v; }

/* The last line of defence against a corrupted SETPOINT that passed the
 * CRC: a flipped high bit of an angle is a jump no joint can make. */
static bool plausible(const ctrl_t *c, const wire_msg_t *m)
{
    bool streaming = c->streaming && !c->hold && c->now_us - c->last_setpoint_us <= c->cfg.watchdog_us;
    if (streaming && (int16_t)(uint16_t)(m->seq - c->setpoint_seq) <= 0)
        return false;
    const int32_t *base = streaming ? c->target : c->q;
    uint32_t dt = streaming ? c->now_us - c->last_setpoint_us : c->cfg.watchdog_us;
    if (dt < JUMP_MIN_DT_US)
        dt = JUMP_MIN_DT_US;
    for (int j = 0; j < CTRL_JOINTS; j++) {
        /* 1.5 x what the joint can do in dt, plus a margin. */
        int64_t reach = (int64_t)c->cfg.vmax_urad_s[j] * dt / 1000000 * 3 / 2 + JUMP_MARGIN_URAD;
        if (iabs(m->u.setpoint.q_urad[j] - base[j]) > reach)
            return false;
    }
    return true;
}

static void on_setpoint(ctrl_t *c, const wire_msg_t *m)
{
    uint8_t status = WIRE_STATUS_OK;
    if (c->estop)
        status = WIRE_STATUS_ESTOP;
    else if (c->fault)
        status = WIRE_STATUS_FAULT;
    else if (!c->enabled)
        status = WIRE_STATUS_NOT_ENABLED;
    else if (c->stop_latched)
        status = WIRE_STATUS_STOPPED;
    for (int j = 0; status == WIRE_STATUS_OK && j < CTRL_JOINTS; j++)
        if (m->u.setpoint.q_urad[j] < c->cfg.lo_urad[j] || m->u.setpoint.q_urad[j] > c->cfg.hi_urad[j])
            status = WIRE_STATUS_LIMIT;
    if (status == WIRE_STATUS_OK && !plausible(c, m))
        status = WIRE_STATUS_JUMP;
    if (status != WIRE_STATUS_OK) {
        refuse(c, m, status);
        return;
    }
    for (int j = 0; j < CTRL_JOINTS; j++)
        c->target[j] = m->u.setpoint.q_urad[j];
    c->gripper_target = m->u.setpoint.gripper;
    c->setpoint_seq = m->seq;
    c->last_setpoint_us = c->now_us;
    c->streaming = true;
    c->hold = false;
    c->n.setpoints++;
}

static void on_msg(ctrl_t *c, const wire_msg_t *m)
{
    switch (m->type) {
    case WIRE_MSG_SETPOINT:
        on_setpoint(c, m);
        break;
    case WIRE_MSG_ENABLE:
        if (c->estop) {
            reply(c, WIRE_MSG_NAK, m, WIRE_STATUS_ESTOP);
            break;
        }
        /* Re-arm where the joints are: an old target must never become a
         * motion the moment the drives come back. */
        hold_here(c);
        c->enabled = true;
        c->fault = c->stop_latched = c->hold = false;
        reply(c, WIRE_MSG_ACK, m, WIRE_STATUS_OK);
        break;
    case WIRE_MSG_DISABLE:
        c->enabled = false;
        hold_here(c);
        reply(c, WIRE_MSG_ACK, m, WIRE_STATUS_OK);
        break;
    case WIRE_MSG_STOP:
        hold_here(c);
        c->stop_latched = c->hold = true;
        c->n.stops++;
        reply(c, WIRE_MSG_ACK, m, WIRE_STATUS_OK);
        break;
    case WIRE_MSG_HELLO: {
        c->streaming = false; /* a host (re)starting: its seq restarted too */
        wire_msg_t v = {.type = WIRE_MSG_VERSION};
        v.u.version.firmware = c->cfg.firmware;
        v.u.version.num_joints = CTRL_JOINTS;
        v.u.version.state_rate_hz = (uint16_t)(1000000u / c->cfg.state_period_us);
        for (unsigned i = 0; i < sizeof v.u.version.model; i++)
            v.u.version.model[i] = c->cfg.model[i];
        send(c, &v);
        break;
    }
    default:
        break; /* controller->host types arriving here: ignore */
    }
}

void ctrl_init(ctrl_t *c, const ctrl_config_t *cfg, ctrl_tx_fn tx, void *tx_user,
               const int32_t q_urad[CTRL_JOINTS])
{
    *c = (ctrl_t){.cfg = *cfg, .tx = tx, .tx_user = tx_user, .gripper_target = 128};
    wire_decoder_init(&c->dec, c->dec_buf, sizeof c->dec_buf);
    for (int j = 0; j < CTRL_JOINTS; j++)
        c->q[j] = c->target[j] = q_urad[j];
    c->enabled = true; /* as the emulator: drives on, host sends ENABLE anyway */
}

void ctrl_rx(ctrl_t *c, const uint8_t *data, uint32_t len, uint32_t now_us)
{
    c->now_us = now_us;
    while (len > 0) {
        size_t used = 0;
        wire_msg_t m;
        int got = wire_decoder_feed(&c->dec, data, len, &used, &m);
        data += used;
        len -= (uint32_t)used;
        if (got == 1)
            on_msg(c, &m);
        else
            break;
    }
}

void ctrl_set_measured(ctrl_t *c, const int32_t q_urad[CTRL_JOINTS],
                       const int16_t qd_mrad_s[CTRL_JOINTS], uint8_t gripper, bool moving)
{
    for (int j = 0; j < CTRL_JOINTS; j++) {
        c->q[j] = q_urad[j];
        c->qd[j] = qd_mrad_s[j];
    }
    c->gripper = gripper;
    c->moving = moving;
}

void ctrl_set_estop(ctrl_t *c, bool on)
{
    if (on && !c->estop) {
        c->enabled = false;
        hold_here(c);
    }
    c->estop = on;
}

void ctrl_set_fault(ctrl_t *c, bool on)
{
    if (on && !c->fault) {
        c->enabled = false;
        hold_here(c);
    }
    c->fault = c->fault || on; /* latched until ENABLE */
}

void ctrl_tick(ctrl_t *c, uint32_t now_us, ctrl_servo_cmd_t *out)
{
    c->now_us = now_us;
    /* The controller's own watchdog: a host that stops streaming mid-move
     * (crash, cable) must not leave the arm running to a stale goal. */
    if (c->streaming && !c->hold && now_us - c->last_setpoint_us > c->cfg.watchdog_us &&
        c->moving) {
        hold_here(c);
        c->hold = true;
        c->n.watchdog_holds++;
    }
    /* Wrap-safe: the board's µs clock wraps every 71.6 min. */
    if (!c->state_started || (int32_t)(now_us - c->next_state_us) >= 0) {
        c->state_started = true;
        c->next_state_us = now_us + c->cfg.state_period_us;
        wire_msg_t m = {.type = WIRE_MSG_STATE};
        wire_state_t *s = &m.u.state;
        s->controller_us = now_us;
        s->setpoint_seq = c->setpoint_seq;
        s->flags = (uint8_t)((c->enabled ? WIRE_FLAG_ENABLED : 0) |
                             (c->estop ? WIRE_FLAG_ESTOP : 0) |
                             (c->moving ? WIRE_FLAG_MOVING : 0) |
                             (c->fault ? WIRE_FLAG_FAULT : 0) |
                             (c->hold ? WIRE_FLAG_HOLD : 0));
        for (int j = 0; j < CTRL_JOINTS; j++) {
            s->q_urad[j] = c->q[j];
            s->qd_mrad_s[j] = c->qd[j];
        }
        s->gripper = c->gripper;
        send(c, &m);
    }
    out->drives_on = c->enabled && !c->estop && !c->fault;
    out->hold = c->hold || c->stop_latched;
    for (int j = 0; j < CTRL_JOINTS; j++)
        out->target_urad[j] = c->target[j];
    out->gripper = c->gripper_target;
}

const ctrl_counts_t *ctrl_counts(const ctrl_t *c) { return &c->n; }
const wire_stats_t *ctrl_wire_stats(const ctrl_t *c) { return &c->dec.stats; }
