/* The server's serial link to a robot controller; see robot_link.h. */
#include "robot_link.h"
#include "host_check.h"

#include "wire.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

/* FAULT after 3 state periods, but never sooner than 50 ms: a host that is
 * not real-time stalls for tens of ms under load (seen on 2-core CI), and a
 * false FAULT aborts a plan. The controller's own watchdog (100 ms) still
 * holds the arm first when the host really goes quiet. */
#define TIMEOUT_FLOOR_US 50000
#define PERIOD_UNKNOWN_US 100000  /* until two STATEs taught us the real period */
#define CONNECT_TIMEOUT_US 1000000
#define READ_CHUNK 1024

struct robot_link {
    char name[256]; /* the spec, for error text */
    int fd;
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
    int64_t ctrl_us;   /* unwrapped controller clock */
    uint32_t seq;      /* unwrapped frame seq */
    bool have_seq;
    int64_t period_us; /* EWMA of controller_us spacing, 0 = unknown */

    robot_link_stats_t st;
};

int64_t robot_now_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

/* ---- the one choke point for serial I/O --------------------------------- */

typedef enum { SERIAL_READ, SERIAL_WRITE } serial_op_t;

/* Moves up to len bytes; *done says how many. Returns 0 or -errno (-EAGAIN
 * when the non-blocking fd has nothing / no room; -EIO when a read returns
 * 0, which a tty only does on hangup: unplugged adapter, pty master gone).
 * Retries EINTR only. Never prints: the caller adds device and operation. */
static int serial_io(int fd, serial_op_t op, void *buf, size_t len, size_t *done)
{
    ssize_t n;
    *done = 0;
    do
        n = op == SERIAL_READ ? read(fd, buf, len) : write(fd, buf, len);
    while (n < 0 && errno == EINTR);
    if (n < 0)
        return -errno;
    if (n == 0 && op == SERIAL_READ && len > 0)
        return -EIO;
    *done = (size_t)n;
    return 0;
}

/* ---- spec parsing and open ------------------------------------------------ */

static speed_t baud_constant(long baud)
{
    static const struct {
        long rate;
        speed_t c;
    } rates[] = {{9600, B9600},     {19200, B19200},     {38400, B38400},
                 {57600, B57600},   {115200, B115200},   {230400, B230400},
                 {460800, B460800}, {921600, B921600},   {1000000, B1000000},
                 {2000000, B2000000}, {3000000, B3000000}, {4000000, B4000000}};
    for (size_t i = 0; i < sizeof(rates) / sizeof(rates[0]); i++)
        if (rates[i].rate == baud)
            return rates[i].c;
    return 0;
}

/* Splits "serial:PATH?baud=N" into path and speed. 0 or -EINVAL with err. */
static int parse_spec(const char *spec, char *path, size_t pathcap, speed_t *speed, char *err,
                      size_t errlen)
{
    const char *colon = strchr(spec, ':');
    if (!colon) {
        snprintf(err, errlen, "%s: missing scheme (want serial:PATH)", spec);
        return -EINVAL;
    }
    if ((size_t)(colon - spec) != 6 || strncmp(spec, "serial", 6) != 0) {
        snprintf(err, errlen, "%s: unknown scheme '%.*s' (want serial:PATH)", spec,
                 (int)(colon - spec), spec);
        return -EINVAL;
    }
    const char *p = colon + 1, *q = strchr(p, '?');
    size_t plen = q ? (size_t)(q - p) : strlen(p);
    if (plen == 0) {
        snprintf(err, errlen, "%s: missing device path", spec);
        return -EINVAL;
    }
    if (plen >= pathcap) {
        snprintf(err, errlen, "%s: device path too long", spec);
        return -EINVAL;
    }
    memcpy(path, p, plen);
    path[plen] = '\0';
    *speed = B115200;
    while (q && *q) {
        const char *opt = q + 1, *amp = strchr(opt, '&');
        size_t olen = amp ? (size_t)(amp - opt) : strlen(opt);
        if (olen > 5 && strncmp(opt, "baud=", 5) == 0) {
            char num[16], *end;
            size_t nlen = olen - 5 < sizeof(num) - 1 ? olen - 5 : sizeof(num) - 1;
            memcpy(num, opt + 5, nlen);
            num[nlen] = '\0';
            long baud = strtol(num, &end, 10);
            *speed = *end ? 0 : baud_constant(baud);
            if (!*speed) {
                snprintf(err, errlen, "%s: baud=%s: not a standard rate", spec, num);
                return -EINVAL;
            }
        } else {
            const char *eq = memchr(opt, '=', olen);
            snprintf(err, errlen, "%s: unknown option '%.*s' (want baud=N)", spec,
                     (int)(eq ? (size_t)(eq - opt) : olen), opt);
            return -EINVAL;
        }
        q = amp;
    }
    return 0;
}

static int set_raw(int fd, speed_t speed)
{
    struct termios t;
    if (tcgetattr(fd, &t) < 0)
        return -errno;
    /* Binary frames: no echo, no CR/LF translation, no signals from ^C bytes,
     * no software flow control eating 0x11/0x13. CLOCAL: a USB adapter or a
     * pty has no carrier line to wait for. */
    cfmakeraw(&t);
    t.c_cflag &= ~(CSTOPB | PARENB | CRTSCTS);
    t.c_cflag |= CS8 | CLOCAL | CREAD;
    t.c_cc[VMIN] = 1;
    t.c_cc[VTIME] = 0;
    if (cfsetispeed(&t, speed) < 0 || cfsetospeed(&t, speed) < 0)
        return -errno;
    if (tcsetattr(fd, TCSANOW, &t) < 0)
        return -errno;
    /* Drop whatever the line buffered before we came: a half frame from a
     * previous session would only cost one frame, but stale STATEs would
     * carry host receive times that lie. */
    tcflush(fd, TCIOFLUSH);
    return 0;
}

static int send_msg(robot_link_t *l, uint8_t type, wire_msg_t *m);
static int send_due_stop(robot_link_t *l);

robot_link_t *robot_link_create(const char *spec, char *err, size_t errlen)
{
    char path[200];
    speed_t speed;
    int rc;
    robot_link_t *l;
    if (!spec)
        spec = "(null)";
    if (parse_spec(spec, path, sizeof(path), &speed, err, errlen) < 0)
        return NULL;
    l = calloc(1, sizeof(*l));
    if (!l) {
        snprintf(err, errlen, "%s: out of memory", spec);
        return NULL;
    }
    snprintf(l->name, sizeof(l->name), "%s", spec);
    l->fd = open(path, O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (l->fd < 0) {
        char why[256];
        snprintf(err, errlen, "%s: open: %s", spec,
                 tars_open_error(path, errno, "dialout", why, sizeof why));
        goto fail;
    }
    if (!isatty(l->fd)) {
        snprintf(err, errlen, "%s: not a tty", spec);
        goto fail_fd;
    }
    rc = set_raw(l->fd, speed);
    if (rc < 0) {
        snprintf(err, errlen, "%s: tcsetattr: %s", spec, strerror(-rc));
        goto fail_fd;
    }
    wire_decoder_init(&l->dec, l->dec_buf, sizeof(l->dec_buf));
    l->state = ROBOT_LINK_CONNECTING;
    l->created_us = robot_now_us();
    /* Lead with a delimiter so a controller holding a partial frame from an
     * earlier session loses that, not our HELLO. A full output buffer here
     * is harmless: VERSION is informational. */
    l->need_delim = true;
    send_msg(l, WIRE_MSG_HELLO, &(wire_msg_t){0});
    return l;
fail_fd:
    close(l->fd);
fail:
    free(l);
    return NULL;
}

void robot_link_destroy(robot_link_t *l)
{
    if (!l)
        return;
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

static void on_msg(robot_link_t *l, const wire_msg_t *m, int64_t now, robot_state_t *out,
                   int max, int *n)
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

int robot_link_on_readable(robot_link_t *l, robot_state_t *out, int max, int *n_out)
{
    uint8_t buf[READ_CHUNK];
    int n = 0, rc;
    *n_out = 0;
    for (;;) {
        size_t got, off = 0, used;
        rc = serial_io(l->fd, SERIAL_READ, buf, sizeof(buf), &got);
        if (rc == -EAGAIN) {
            rc = 0;
            break;
        }
        if (rc < 0)
            break;
        int64_t now = robot_now_us();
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
    if (l->have_state)
        l->state = now_us - l->last_state_us > robot_link_timeout_us(l) ? ROBOT_LINK_FAULT
                                                                         : ROBOT_LINK_OK;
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
