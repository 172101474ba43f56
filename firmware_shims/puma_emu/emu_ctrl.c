/* The emulated controller: what it does with each command, the checks a
 * SETPOINT must pass before it can move the arm, the servo tick with its
 * watchdog and following-error fault, the e-stop input, the bench's control
 * socket commands and the ground-truth log. See emu.h for the file map. */
#include "emu.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#define DEG (M_PI / 180.0)
#define NAK_MIN_GAP_US 100000 /* at most 10 NAK/s: they share the STATE budget */
#define MAX_SIM_GAP_S 1.0     /* after SIGSTOP, do not simulate the lost time */
#define GRIPPER_RATE 1.0      /* full stroke per second */
#define FIRMWARE 0x0100
#define LOG_PERIOD_US 20000   /* ground-truth log: 50 Hz */
/* Setpoint plausibility (see on_setpoint): a joint may move at most
 * JUMP_FACTOR x what it can do at full speed in the time since the last
 * setpoint, that time counted as at least JUMP_MIN_DT_US (so host jitter and
 * bunched arrivals are not refused), plus a fixed margin for quantisation. */
#define JUMP_FACTOR 1.5
#define JUMP_MIN_DT_US 20000
#define JUMP_MARGIN_RAD 0.002
/* A position loop that trails its reference by more than this has lost the
 * joint (seized, stalled, encoder gone): drives off, FAULT latched. The
 * healthy lag at full wrist speed is 3 rad/s x 15 ms = 0.045 rad. */
#define FOLLOW_ERR_MAX_RAD 0.1

/* ---- log ------------------------------------------------------------------ */

void emu_log_event(emu_t *e, const char *fmt, ...)
{
    va_list ap;
    if (!e->log)
        return;
    fprintf(e->log, "ev %lld ", (long long)e->now_us);
    va_start(ap, fmt);
    vfprintf(e->log, fmt, ap);
    va_end(ap);
    fputc('\n', e->log);
    fflush(e->log);
}

static void log_state(emu_t *e, uint8_t flags)
{
    if (!e->log || e->now_us - e->last_log_us < LOG_PERIOD_US)
        return;
    e->last_log_us = e->now_us;
    fprintf(e->log, "st %lld %02x %d", (long long)e->now_us, flags,
            servo_moving(&e->servo) ? 1 : 0);
    for (int j = 0; j < SERVO_JOINTS; j++)
        fprintf(e->log, " %d", (int)wire_rad_to_urad(e->servo.q[j]));
    fputc('\n', e->log);
    /* Flushed at 50 Hz so a reader sees the arm stop while we still run,
     * and nothing but the last 20 ms is lost if we are killed. */
    fflush(e->log);
}

/* ---- output ----------------------------------------------------------------- */

static void send_reply(emu_t *e, uint8_t type, const wire_msg_t *req, uint8_t status)
{
    wire_msg_t m = {.type = type};
    m.u.ack.acked_seq = req->seq;
    m.u.ack.acked_type = req->type;
    m.u.ack.status = status;
    emu_send(e, &m);
}

static uint8_t flags_of(const emu_t *e)
{
    uint8_t f = 0;
    if (e->enabled)
        f |= WIRE_FLAG_ENABLED;
    if (e->estop)
        f |= WIRE_FLAG_ESTOP;
    if (servo_moving(&e->servo))
        f |= WIRE_FLAG_MOVING;
    if (e->fault)
        f |= WIRE_FLAG_FAULT;
    if (e->hold)
        f |= WIRE_FLAG_HOLD;
    return f;
}

void emu_send_state(emu_t *e)
{
    wire_msg_t m = {.type = WIRE_MSG_STATE};
    wire_state_t *s = &m.u.state;
    s->controller_us = (uint32_t)(e->now_us - e->t0_us); /* wraps by design */
    s->setpoint_seq = e->setpoint_seq;
    s->flags = flags_of(e);
    for (int j = 0; j < SERVO_JOINTS; j++) {
        s->q_urad[j] = wire_rad_to_urad(e->servo.q[j]);
        s->qd_mrad_s[j] = wire_rad_s_to_mrad_s(e->servo.qd[j]);
    }
    s->gripper = wire_gripper_to_u8(e->gripper);
    emu_send(e, &m);
    log_state(e, s->flags);
}

/* ---- commands ------------------------------------------------------------------ */

static void halt(emu_t *e)
{
    servo_halt(&e->servo, &e->lim);
    e->sp_streaming = false;
}

static void refuse(emu_t *e, const wire_msg_t *req, uint8_t status)
{
    e->n.refused[status & 7]++;
    if (e->log)
        fprintf(e->log, "nak %lld %u %02x %u\n", (long long)e->now_us, req->seq, req->type,
                status);
    /* A host streaming setpoints into a disabled controller would otherwise
     * get a NAK per setpoint and crowd STATE frames off a 115200 line. */
    if (e->now_us - e->last_nak_us < NAK_MIN_GAP_US)
        return;
    e->last_nak_us = e->now_us;
    e->n.naks_sent++;
    send_reply(e, WIRE_MSG_NAK, req, status);
}

/* The last line of defence against a corrupted SETPOINT that passed the
 * CRC (about 1 in 65536 of the corrupted ones, docs/serial_protocol.md):
 * such a frame has random bits flipped in an angle, and all but the lowest
 * ~13 bits of a µrad value are a jump no joint can make in one period. */
static bool plausible(const emu_t *e, const wire_msg_t *m, const double q[SERVO_JOINTS])
{
    bool streaming = e->sp_streaming && !e->hold &&
                     e->now_us - e->last_setpoint_us <= WATCHDOG_US;
    /* Within a stream, seqs only go forward (a stale or repeated frame is
     * not a fresh command). A new stream (new host, after HOLD) may start
     * anywhere, since the host's counter restarts with the host. */
    if (streaming && (int16_t)(uint16_t)(m->seq - e->setpoint_seq) <= 0)
        return false;
    const double *base = streaming ? e->servo.target : e->servo.ref;
    int64_t dt = streaming ? e->now_us - e->last_setpoint_us : WATCHDOG_US;
    if (dt < JUMP_MIN_DT_US)
        dt = JUMP_MIN_DT_US;
    for (int j = 0; j < SERVO_JOINTS; j++) {
        double reach = e->lim.vmax[j] * (double)dt * 1e-6 * JUMP_FACTOR + JUMP_MARGIN_RAD;
        if (!(fabs(q[j] - base[j]) <= reach))
            return false;
    }
    return true;
}

static void on_setpoint(emu_t *e, const wire_msg_t *m)
{
    double q[SERVO_JOINTS];
    for (int j = 0; j < SERVO_JOINTS; j++)
        q[j] = wire_urad_to_rad(m->u.setpoint.q_urad[j]);
    uint8_t status = WIRE_STATUS_OK;
    if (e->estop)
        status = WIRE_STATUS_ESTOP;
    else if (e->fault)
        status = WIRE_STATUS_FAULT;
    else if (!e->enabled)
        status = WIRE_STATUS_NOT_ENABLED;
    else if (e->stop_latched)
        status = WIRE_STATUS_STOPPED;
    else if (!servo_within_limits(&e->lim, q))
        status = WIRE_STATUS_LIMIT;
    else if (!plausible(e, m, q))
        status = WIRE_STATUS_JUMP;
    if (status != WIRE_STATUS_OK) {
        refuse(e, m, status);
        return;
    }
    servo_set_target(&e->servo, q);
    e->gripper_target = wire_gripper_from_u8(m->u.setpoint.gripper);
    e->setpoint_seq = m->seq;
    e->last_setpoint_us = e->now_us;
    e->sp_streaming = true;
    e->host_driving = true;
    e->hold = false;
    e->n.setpoints_applied++;
    if (e->log) {
        /* Every applied setpoint with its exact wire values: the tests
         * compare these with what the host sent to prove that no corrupted
         * command was ever acted on. */
        fprintf(e->log, "sp %lld %u", (long long)e->now_us, m->seq);
        for (int j = 0; j < SERVO_JOINTS; j++)
            fprintf(e->log, " %d", (int)m->u.setpoint.q_urad[j]);
        fprintf(e->log, " %u\n", m->u.setpoint.gripper);
    }
}

static void on_enable(emu_t *e, const wire_msg_t *m)
{
    if (e->estop) {
        send_reply(e, WIRE_MSG_NAK, m, WIRE_STATUS_ESTOP);
        return;
    }
    if (!e->enabled || e->stop_latched || e->fault) {
        /* Re-arm where the joints are: an old target (or a reference that
         * ran off while a joint was stuck) must never become a motion the
         * moment the drives come back. */
        servo_brake(&e->servo);
    }
    if (e->fault)
        emu_log_event(e, "fault cleared");
    e->enabled = true;
    e->fault = false;
    e->stop_latched = false;
    e->hold = false;
    e->sp_streaming = false;
    emu_log_event(e, "enable");
    send_reply(e, WIRE_MSG_ACK, m, WIRE_STATUS_OK);
}

void emu_on_msg(emu_t *e, const wire_msg_t *m)
{
    switch (m->type) {
    case WIRE_MSG_SETPOINT:
        on_setpoint(e, m);
        break;
    case WIRE_MSG_ENABLE:
        on_enable(e, m);
        break;
    case WIRE_MSG_DISABLE:
        e->enabled = false;
        halt(e);
        emu_log_event(e, "disable");
        send_reply(e, WIRE_MSG_ACK, m, WIRE_STATUS_OK);
        break;
    case WIRE_MSG_STOP:
        halt(e);
        e->stop_latched = true;
        e->hold = true;
        e->n.stops++;
        emu_log_event(e, "stop");
        send_reply(e, WIRE_MSG_ACK, m, WIRE_STATUS_OK);
        break;
    case WIRE_MSG_HELLO: {
        /* A host (re)starting: its seq counter restarted too. */
        e->sp_streaming = false;
        wire_msg_t v = {.type = WIRE_MSG_VERSION};
        v.u.version.firmware = FIRMWARE;
        v.u.version.num_joints = SERVO_JOINTS;
        v.u.version.state_rate_hz = (uint16_t)e->rate_hz;
        snprintf(v.u.version.model, sizeof(v.u.version.model), "PUMA560");
        emu_send(e, &v);
        break;
    }
    default:
        break; /* controller->host types arriving here: ignore */
    }
}

void emu_session_reset(emu_t *e)
{
    e->sp_streaming = false;
}

/* ---- simulation ------------------------------------------------------------------ */

static void demo_target(const emu_t *e, double q[SERVO_JOINTS])
{
    /* Slow sinusoids on joints 1, 2, 3 and 5 with periods that do not divide
     * each other, so the arm sweeps a visible, non-repeating-looking path.
     * Amplitudes are clamped to the joint limits around the start pose. */
    static const double amp_deg[SERVO_JOINTS] = {40, 15, 20, 0, 30, 0};
    static const double period_s[SERVO_JOINTS] = {12, 9, 7, 1, 5, 1};
    double t = (double)(e->now_us - e->t0_us) * 1e-6;
    for (int j = 0; j < SERVO_JOINTS; j++) {
        double v = e->start[j] + amp_deg[j] * DEG * sin(2 * M_PI * t / period_s[j]);
        q[j] = fmin(fmax(v, e->lim.lo[j]), e->lim.hi[j]);
    }
}

void emu_simulate(emu_t *e)
{
    double dt = (double)(e->now_us - e->sim_us) * 1e-6;
    e->sim_us = e->now_us;
    if (dt > MAX_SIM_GAP_S)
        dt = MAX_SIM_GAP_S;
    if (e->cut_after_us >= 0 && e->now_us - e->t0_us >= e->cut_after_us) {
        e->cut_after_us = -1;
        emu_set_cut(e, true);
    }
    if (e->motion == MOTION_DEMO && !e->host_driving && e->enabled && !e->stop_latched) {
        double q[SERVO_JOINTS];
        demo_target(e, q);
        servo_set_target(&e->servo, q);
    }
    /* The controller's own watchdog: a host that stops streaming mid-move
     * (crash, kill -9, cable, SIGSTOP) must not leave the arm running to a
     * stale goal. */
    if (e->host_driving && !e->hold && e->now_us - e->last_setpoint_us > WATCHDOG_US &&
        servo_moving(&e->servo)) {
        halt(e);
        e->hold = true;
        e->n.watchdog_holds++;
        emu_log_event(e, "watchdog hold");
    }
    servo_step(&e->servo, &e->lim, dt);
    int j;
    double ferr = servo_following_error(&e->servo, &j);
    if (e->enabled && !e->fault && ferr > FOLLOW_ERR_MAX_RAD) {
        e->fault = true;
        e->enabled = false;
        servo_brake(&e->servo);
        e->sp_streaming = false;
        e->n.faults++;
        emu_log_event(e, "fault following-error joint %d %.4f rad", j + 1, ferr);
    }
    double dg = e->gripper_target - e->gripper, step = GRIPPER_RATE * dt;
    if (e->enabled)
        e->gripper += fmax(-step, fmin(step, dg));
}

void emu_set_estop(emu_t *e, bool on)
{
    if (on == e->estop)
        return;
    e->estop = on;
    if (on) {
        /* The hardware chain drops drive power and the brakes bite: the arm
         * stops where it is. Releasing the button leaves the drives off
         * until the host enables them again. */
        e->enabled = false;
        servo_brake(&e->servo);
        e->sp_streaming = false;
        e->n.estops++;
    }
    emu_log_event(e, "estop %s", on ? "on" : "off");
}

void emu_set_cut(emu_t *e, bool on)
{
    if (on == e->cut)
        return;
    e->cut = on;
    /* Whatever was in flight on the cable is gone. */
    line_flush(&e->tx);
    line_flush(&e->rx);
    if (!on) {
        wire_decoder_reset(&e->dec);
        e->need_delim = true;
    }
    emu_log_event(e, "cut %s", on ? "on" : "off");
}

/* ---- control socket --------------------------------------------------------------- */

static int parse_prob(const char *s, double *p)
{
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (end == s || *end || errno || !(v >= 0.0 && v <= 1.0))
        return -EINVAL;
    *p = v;
    return 0;
}

static void stats_reply(const emu_t *e, char *reply, size_t cap)
{
    const wire_stats_t *d = &e->dec.stats;
    snprintf(reply, cap,
             "ok setpoints_applied=%llu refused_jump=%llu refused_limit=%llu "
             "refused_other=%llu naks_sent=%llu rx_frames=%u rx_crc_errors=%u rx_resyncs=%u "
             "rx_bits_flipped=%llu rx_bytes_dropped=%llu tx_frames=%llu tx_bits_flipped=%llu "
             "tx_bytes_dropped=%llu watchdog_holds=%llu stops=%llu estops=%llu faults=%llu "
             "estop=%d cut=%d unplugged=%d enabled=%d fault=%d",
             (unsigned long long)e->n.setpoints_applied,
             (unsigned long long)e->n.refused[WIRE_STATUS_JUMP],
             (unsigned long long)e->n.refused[WIRE_STATUS_LIMIT],
             (unsigned long long)(e->n.refused[1] + e->n.refused[2] + e->n.refused[4] +
                                  e->n.refused[5]),
             (unsigned long long)e->n.naks_sent, d->frames_ok, d->crc_errors, d->resyncs,
             (unsigned long long)e->rx.bits_flipped, (unsigned long long)e->rx.bytes_dropped,
             (unsigned long long)e->n.tx_frames, (unsigned long long)e->tx.bits_flipped,
             (unsigned long long)e->tx.bytes_dropped, (unsigned long long)e->n.watchdog_holds,
             (unsigned long long)e->n.stops, (unsigned long long)e->n.estops,
             (unsigned long long)e->n.faults, e->estop, e->cut, e->unplugged, e->enabled,
             e->fault);
}

void emu_control_cmd(void *arg, const char *line, char *reply, size_t cap)
{
    emu_t *e = arg;
    char cmd[32] = "", val[64] = "";
    int n = sscanf(line, "%31s %63s", cmd, val);
    bool on = strcmp(val, "on") == 0, off = strcmp(val, "off") == 0;
    double p;
    if (n < 1) {
        snprintf(reply, cap, "error: empty command (try help)");
    } else if (strcmp(cmd, "estop") == 0 && (on || off)) {
        emu_set_estop(e, on);
        snprintf(reply, cap, "ok estop %s", val);
    } else if (strcmp(cmd, "cut") == 0 && (on || off)) {
        emu_set_cut(e, on);
        snprintf(reply, cap, "ok cut %s", val);
    } else if (strcmp(cmd, "unplug") == 0 && (on || off)) {
        const char *what = "";
        int rc = emu_set_unplugged(e, on, &what);
        if (rc < 0)
            snprintf(reply, cap, "error: unplug %s: %s: %s", val, what, strerror(-rc));
        else
            snprintf(reply, cap, "ok unplug %s", val);
    } else if (strcmp(cmd, "stuck") == 0 && n == 2 && val[0] >= '0' && val[0] <= '6' && !val[1]) {
        int j = val[0] - '0';
        for (int k = 0; k < SERVO_JOINTS; k++)
            e->servo.stuck[k] = k == j - 1;
        emu_log_event(e, "stuck %d", j);
        snprintf(reply, cap, "ok stuck %d", j);
    } else if ((strcmp(cmd, "ber") == 0 || strcmp(cmd, "drop") == 0) && n == 2 &&
               parse_prob(val, &p) == 0) {
        bool ber = cmd[0] == 'b';
        if (ber)
            e->tx.ber = e->rx.ber = p;
        else
            e->tx.drop = e->rx.drop = p;
        emu_log_event(e, "%s %g", cmd, p);
        snprintf(reply, cap, "ok %s %g", cmd, p);
    } else if (strcmp(cmd, "latency") == 0 && n == 2 && atoi(val) >= 0 && atoi(val) <= 10000) {
        e->tx.latency_us = e->rx.latency_us = (int64_t)atoi(val) * 1000;
        emu_log_event(e, "latency %d ms", atoi(val));
        snprintf(reply, cap, "ok latency %d", atoi(val));
    } else if (strcmp(cmd, "stats") == 0 && n == 1) {
        stats_reply(e, reply, cap);
    } else if (strcmp(cmd, "pose") == 0 && n == 1) {
        /* the arm's true joint angles (the servo's), in rad: what a test
         * calls "nothing moved" without taking the server's word for it */
        const double *q = e->servo.q;
        snprintf(reply, cap, "ok q=%.9f,%.9f,%.9f,%.9f,%.9f,%.9f", q[0], q[1], q[2], q[3], q[4],
                 q[5]);
    } else if (strcmp(cmd, "help") == 0) {
        snprintf(reply, cap,
                 "ok commands: estop on|off, cut on|off, unplug on|off, stuck J (1-6, 0 none), ber P, "
                 "drop P, latency MS, stats, pose");
    } else {
        snprintf(reply, cap, "error: bad command '%.60s' (try help)", line);
    }
}
