/* The server's serial link to a robot controller; see robot_link.h. */
#include "robot_link.h"
#include "host_check.h"
#include "tars_time.h"

#include "serial_port.h"
#include "wire.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

/* FAULT after 3 state periods, but never sooner than 50 ms: a host that is
 * not real-time stalls for tens of ms under load (seen on 2-core CI), and a
 * false FAULT aborts a plan. The controller's own watchdog (100 ms) still
 * holds the arm first when the host really goes quiet. */
#define TIMEOUT_FLOOR_US 50000
#define PERIOD_UNKNOWN_US 100000 /* until two STATEs taught us the real period */
#define CONNECT_TIMEOUT_US 1000000
#define READ_CHUNK 1024
/* Reopen after the tty went away (an unplugged USB-serial adapter): first
 * try 100 ms later (udev needs that long to recreate the node), then double
 * up to 2 s, as the cameras do (server/capture/stereo_capture.c). */
#define REOPEN_FIRST_US 100000
#define REOPEN_MAX_US 2000000

struct robot_link {
    char name[256]; /* the spec, for error text */
    serial_spec_t sp;
    int fd; /* -1 while the device is gone */
    int64_t reopen_at_us, backoff_us;
    wire_decoder_t dec;
    uint8_t dec_buf[WIRE_MAX_BODY];
    uint16_t tx_seq;
    bool need_delim;
    bool stop_due;   /* FAULT -> OK: a STOP must go out before anything else */
    bool commanded;  /* setpoints sent since our last STOP: host motion may be under way */
    unsigned events; /* ROBOT_LINK_EV_* not yet taken */

    int state; /* ROBOT_LINK_* */
    int64_t created_us, last_state_us;
    bool have_state;
    uint32_t last_ctrl_raw;
    uint16_t last_seq_raw;
    int64_t ctrl_us; /* unwrapped controller clock */
    uint32_t seq;    /* unwrapped frame seq */
    bool have_seq;
    int64_t period_us; /* EWMA of controller_us spacing, 0 = unknown */

    robot_link_stats_t st;
};

static int send_msg(robot_link_t *l, uint8_t type, wire_msg_t *m);
static int send_due_stop(robot_link_t *l);

/* A fresh session on a newly opened fd: resynchronise both directions. */
static void start_session(robot_link_t *l)
{
    wire_decoder_reset(&l->dec);
    /* Lead with a delimiter so a controller holding a partial frame from an
     * earlier session loses that, not our HELLO. A full output buffer here
     * is harmless: VERSION is informational. */
    l->need_delim = true;
    send_msg(l, WIRE_MSG_HELLO, &(wire_msg_t){0});
}

robot_link_t *robot_link_create(const char *spec, char *err, size_t errlen)
{
    const char *what;
    robot_link_t *l = calloc(1, sizeof(*l));
    if (!l) {
        snprintf(err, errlen, "%s: out of memory", spec ? spec : "(null)");
        return NULL;
    }
    if (serial_spec_parse(spec, &l->sp, err, errlen) < 0)
        goto fail;
    snprintf(l->name, sizeof(l->name), "%s", spec);
    l->fd = serial_open(&l->sp, &what);
    if (l->fd < 0) {
        char why[256];
        snprintf(err, errlen, "%s: %s: %s", spec, what,
                 tars_open_error(l->sp.path, -l->fd, "dialout", why, sizeof why));
        goto fail;
    }
    wire_decoder_init(&l->dec, l->dec_buf, sizeof(l->dec_buf));
    l->state = ROBOT_LINK_CONNECTING;
    l->created_us = tars_mono_us();
    start_session(l);
    return l;
fail:
    free(l);
    return NULL;
}

void robot_link_destroy(robot_link_t *l)
{
    if (!l)
        return;
    if (l->fd >= 0)
        close(l->fd);
    free(l);
}

int robot_link_fd(const robot_link_t *l)
{
    return l->fd;
}

const char *robot_link_name(const robot_link_t *l)
{
    return l->name;
}

/* ---- receive --------------------------------------------------------------- */

static void to_state(robot_link_t *l, const wire_msg_t *m, int64_t now, robot_state_t *s)
{
    const wire_state_t *w = &m->u.state;
    /* Unwrap through signed deltas: forward wraps add 2^32 (2^16 for seq),
     * and a controller that restarted shows up as a step back, as it should. */
    if (l->have_state)
        l->ctrl_us += (int32_t)(w->controller_us - l->last_ctrl_raw);
    else
        l->ctrl_us = w->controller_us;
    l->last_ctrl_raw = w->controller_us;
    for (int j = 0; j < ROBOT_JOINTS; j++) {
        s->q[j] = wire_urad_to_rad(w->q_urad[j]);
        s->qd[j] = wire_mrad_s_to_rad_s(w->qd_mrad_s[j]);
    }
    s->gripper = wire_gripper_from_u8(w->gripper);
    s->flags = w->flags;
    s->controller_us = l->ctrl_us;
    s->seq = l->seq;
    s->setpoint_seq = w->setpoint_seq;
    s->host_us = now;
}

static void learn_period(robot_link_t *l, int64_t prev_ctrl_us)
{
    int64_t d = l->ctrl_us - prev_ctrl_us;
    if (d <= 0 || d > 1000000)
        return; /* restart or a long gap: not a period sample */
    /* The controller's own clock, not our arrival times: reads come in
     * bursts when the host is busy, the controller's timestamps do not.
     * EWMA with weight 1/8: a lost frame nudges it, never doubles it. */
    l->period_us = l->period_us ? l->period_us + (d - l->period_us) / 8 : d;
}

static void track_seq(robot_link_t *l, uint16_t raw)
{
    if (l->have_seq) {
        int16_t d = (int16_t)(uint16_t)(raw - l->last_seq_raw);
        if (d > 1)
            l->st.seq_gaps += (uint64_t)(d - 1);
        l->seq += (uint32_t)(int32_t)d;
    } else {
        l->seq = raw;
        l->have_seq = true;
    }
    l->last_seq_raw = raw;
}

static void on_msg(robot_link_t *l, const wire_msg_t *m, int64_t now, robot_state_t *out, int max,
                   int *n)
{
    track_seq(l, m->seq);
    switch (m->type) {
    case WIRE_MSG_STATE: {
        robot_state_t s;
        int64_t prev = l->ctrl_us;
        bool had = l->have_state;
        to_state(l, m, now, &s);
        if (had)
            learn_period(l, prev);
        l->have_state = true;
        l->last_state_us = now;
        if (l->state == ROBOT_LINK_FAULT) {
            /* Back from a fault. The controller may be mid-way through
             * something the host no longer stands behind (its watchdog held
             * it, or not, if only our receive side was cut): stop it and
             * make the host re-enable on purpose. Only when we had been
             * commanding motion since our last STOP: otherwise there is
             * nothing of ours to stop, and a STOP would latch the
             * controller for no reason (a short stall of a loaded host
             * would then freeze motion nobody here asked for). */
            l->stop_due = l->commanded;
        }
        l->state = ROBOT_LINK_OK;
        l->st.states++;
        if (max <= 0) {
            l->st.states_overflowed++;
        } else if (*n < max) {
            out[(*n)++] = s;
        } else {
            /* Keep the newest: a consumer that fell behind wants the present. */
            memmove(out, out + 1, (size_t)(max - 1) * sizeof(*out));
            out[max - 1] = s;
            l->st.states_overflowed++;
        }
        break;
    }
    case WIRE_MSG_ACK:
        l->st.acks++;
        break;
    case WIRE_MSG_NAK:
        l->st.naks++;
        l->st.last_nak_seq = m->u.ack.acked_seq;
        l->st.last_nak_status = m->u.ack.status;
        break;
    case WIRE_MSG_VERSION:
        l->st.firmware = m->u.version.firmware;
        l->st.state_rate_hz = m->u.version.state_rate_hz;
        break;
    default:
        break; /* host->controller types echoed back: ignore */
    }
}

/* The tty failed (hangup: unplugged adapter, pty master gone). A tty that
 * hung up stays dead even if the device comes back, so close it and reopen
 * the path with backoff from robot_link_tick(). FAULT at once: there is no
 * point waiting for the state timeout on a line that does not exist. */
static void lose_device(robot_link_t *l, int rc, int64_t now)
{
    close(l->fd);
    l->fd = -1;
    l->st.device_gone = true;
    l->st.last_error = -rc;
    l->st.last_error_op = "read";
    l->st.unplugs++;
    l->events |= ROBOT_LINK_EV_GONE;
    l->backoff_us = REOPEN_FIRST_US;
    l->reopen_at_us = now + l->backoff_us;
    /* A pty's /dev/pts/N never comes back as the same device: the kernel
     * hands the number to the next pty opened on the machine (someone's
     * terminal), and we would write frames into it. Only a stable name
     * (/dev/ttyUSB0, a by-id or a --link symlink) is reopened. */
    l->st.reopening = strncmp(l->sp.path, "/dev/pts/", 9) != 0;
    if (!l->st.reopening)
        l->reopen_at_us = INT64_MAX;
    if (l->state != ROBOT_LINK_FAULT) {
        l->st.faults++;
        l->events |= ROBOT_LINK_EV_FAULT;
    }
    l->state = ROBOT_LINK_FAULT;
}

/* One reopen attempt of a gone device, when its backoff has passed. */
static void try_reopen(robot_link_t *l, int64_t now)
{
    const char *what;
    if (now < l->reopen_at_us)
        return;
    int fd = serial_open(&l->sp, &what);
    if (fd < 0) {
        l->st.reopen_failures++;
        l->st.last_error = -fd;
        l->st.last_error_op = what;
        l->backoff_us = l->backoff_us * 2 > REOPEN_MAX_US ? REOPEN_MAX_US : l->backoff_us * 2;
        l->reopen_at_us = now + l->backoff_us;
        return;
    }
    l->fd = fd;
    l->st.device_gone = false;
    l->st.reopening = false;
    l->st.reopens++;
    l->events |= ROBOT_LINK_EV_REOPENED;
    /* Still FAULT: only a STATE from the controller makes the link OK, and
     * that transition owes the controller a STOP when we had been
     * commanding motion (on_msg). A link that never had a state goes back
     * to CONNECTING with a fresh connect timeout. */
    if (!l->have_state) {
        l->state = ROBOT_LINK_CONNECTING;
        l->created_us = now;
    }
    start_session(l);
}

int robot_link_on_readable(robot_link_t *l, robot_state_t *out, int max, int *n_out)
{
    uint8_t buf[READ_CHUNK];
    int n = 0, rc = 0;
    *n_out = 0;
    while (l->fd >= 0) {
        size_t got, off = 0, used;
        rc = serial_io(l->fd, SERIAL_READ, buf, sizeof(buf), &got);
        if (rc == -EAGAIN) {
            rc = 0;
            break;
        }
        if (rc < 0) {
            lose_device(l, rc, tars_mono_us());
            break;
        }
        int64_t now = tars_mono_us();
        while (off < got) {
            wire_msg_t m;
            if (wire_decoder_feed(&l->dec, buf + off, got - off, &used, &m) == 1)
                on_msg(l, &m, now, out, max, &n);
            off += used;
        }
    }
    l->st.frames_ok = l->dec.stats.frames_ok;
    l->st.crc_errors = l->dec.stats.crc_errors;
    l->st.resyncs = l->dec.stats.resyncs;
    l->st.bytes_dropped = l->dec.stats.bytes_dropped;
    l->st.length_errors = l->dec.stats.length_errors;
    l->st.version_errors = l->dec.stats.version_errors;
    l->st.type_errors = l->dec.stats.type_errors;
    l->st.framing_errors = l->dec.stats.framing_errors;
    *n_out = n;
    if (l->stop_due)
        send_due_stop(l); /* -EAGAIN: retried by tick and ahead of any command */
    return rc;
}

/* ---- send ------------------------------------------------------------------ */

static int send_msg(robot_link_t *l, uint8_t type, wire_msg_t *m)
{
    uint8_t frame[WIRE_MAX_FRAME + 1];
    size_t n, off = 0, done;
    int rc;
    if (l->need_delim)
        frame[off++] = 0;
    m->type = type;
    m->seq = l->tx_seq;
    rc = wire_encode(m, frame + off, sizeof(frame) - off, &n);
    if (rc < 0)
        return rc;
    n += off;
    if (l->fd < 0)
        return -ENOLINK; /* the device is gone; nothing can reach the controller */
    rc = serial_io(l->fd, SERIAL_WRITE, frame, n, &done);
    if (rc == -EAGAIN)
        l->st.tx_full++;
    if (rc < 0)
        return rc;
    l->tx_seq++;
    /* A short write cut a frame: the controller drops it at our next
     * delimiter, which we send first so the next frame survives. */
    l->need_delim = done < n;
    if (done < n)
        l->st.tx_full++;
    return done < n ? -EAGAIN : 0;
}

static int send_due_stop(robot_link_t *l)
{
    int rc = send_msg(l, WIRE_MSG_STOP, &(wire_msg_t){0});
    if (rc == 0) {
        l->stop_due = false;
        l->commanded = false;
        l->st.reconnect_stops++;
        l->events |= ROBOT_LINK_EV_RECONNECT_STOP;
    }
    return rc;
}

/* Every command but STOP itself goes through here: the owed STOP first. */
static int send_cmd(robot_link_t *l, uint8_t type, wire_msg_t *m)
{
    if (l->stop_due) {
        int rc = send_due_stop(l);
        if (rc < 0)
            return rc;
    }
    return send_msg(l, type, m);
}

int robot_link_send_setpoint(robot_link_t *l, const double q[ROBOT_JOINTS], double gripper)
{
    wire_msg_t m = {0};
    if (l->state != ROBOT_LINK_OK) {
        /* A setpoint into a link we cannot hear is a command nobody will
         * confirm; the controller's watchdog holds the arm meanwhile. */
        l->st.setpoints_refused++;
        return -ENOLINK;
    }
    for (int j = 0; j < ROBOT_JOINTS; j++) {
        /* NaN/inf never reach the wire as a plausible angle: refuse here
         * rather than rely on the controller's limit check. */
        if (!(q[j] > -1e3 && q[j] < 1e3))
            return -EINVAL;
        m.u.setpoint.q_urad[j] = wire_rad_to_urad(q[j]);
    }
    m.u.setpoint.gripper = wire_gripper_to_u8(gripper);
    if (l->stop_due) {
        /* The reconnect STOP could not go out yet: a setpoint now would be
         * refused by the controller anyway, and must not overtake it. */
        int rc = send_due_stop(l);
        if (rc < 0) {
            l->st.setpoints_refused++;
            return rc == -EAGAIN ? -ENOLINK : rc;
        }
    }
    int rc = send_msg(l, WIRE_MSG_SETPOINT, &m);
    if (rc == 0) {
        l->st.setpoints_sent++;
        l->commanded = true;
    }
    return rc;
}

int robot_link_send_stop(robot_link_t *l)
{
    /* An explicit STOP also pays the owed one (same frame, same effect). */
    if (l->stop_due)
        return send_due_stop(l);
    int rc = send_msg(l, WIRE_MSG_STOP, &(wire_msg_t){0});
    if (rc == 0)
        l->commanded = false;
    return rc;
}

int robot_link_send_enable(robot_link_t *l, bool enable)
{
    return send_cmd(l, enable ? WIRE_MSG_ENABLE : WIRE_MSG_DISABLE, &(wire_msg_t){0});
}

uint16_t robot_link_next_seq(const robot_link_t *l)
{
    return l->tx_seq;
}

/* ---- link state machine ----------------------------------------------------- */

int64_t robot_link_timeout_us(const robot_link_t *l)
{
    int64_t p = l->period_us ? l->period_us : PERIOD_UNKNOWN_US;
    return 3 * p > TIMEOUT_FLOOR_US ? 3 * p : TIMEOUT_FLOOR_US;
}

int robot_link_tick(robot_link_t *l, int64_t now_us)
{
    int was = l->state;
    if (l->fd < 0)
        try_reopen(l, now_us);
    if (l->fd < 0)
        l->state = ROBOT_LINK_FAULT;
    else if (l->have_state)
        l->state =
            now_us - l->last_state_us > robot_link_timeout_us(l) ? ROBOT_LINK_FAULT : ROBOT_LINK_OK;
    else if (now_us - l->created_us > CONNECT_TIMEOUT_US)
        l->state = ROBOT_LINK_FAULT;
    if (l->state == ROBOT_LINK_FAULT && was != ROBOT_LINK_FAULT) {
        l->st.faults++;
        l->events |= ROBOT_LINK_EV_FAULT;
    }
    if (l->state == ROBOT_LINK_OK && l->stop_due)
        send_due_stop(l);
    return l->state;
}

unsigned robot_link_take_events(robot_link_t *l)
{
    unsigned ev = l->events;
    l->events = 0;
    return ev;
}

int robot_link_state(const robot_link_t *l)
{
    return l->state;
}

void robot_link_stats(const robot_link_t *l, robot_link_stats_t *out)
{
    *out = l->st;
}
