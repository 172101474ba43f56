/* tars-puma-emu: a PUMA 560 controller on a pseudo-terminal, speaking the
 * TARS serial wire protocol (docs/serial_protocol.md). The host opens the
 * printed /dev/pts/N exactly as it would open /dev/ttyUSB0.
 *
 * One poll loop: signalfd, the pty master (while a host holds the slave)
 * and an absolute CLOCK_MONOTONIC deadline for the next STATE frame. */
#include "pty.h"
#include "servo.h"
#include "wire.h"

#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/signalfd.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#define PROG "tars-puma-emu"
#define DEG (M_PI / 180.0)
#define WATCHDOG_US 100000   /* setpoints older than this while moving: hold */
#define NAK_MIN_GAP_US 100000 /* at most 10 NAK/s: they share the STATE budget */
#define MAX_SIM_GAP_S 1.0    /* after SIGSTOP, do not simulate the lost time */
#define GRIPPER_RATE 1.0     /* full stroke per second */
#define FIRMWARE 0x0100

typedef enum { MOTION_HOLD, MOTION_DEMO } motion_t;

typedef struct {
    int master;
    char slave[64];
    bool connected;
    bool need_delim; /* a write was cut short: start the next with 0x00 */
    wire_decoder_t dec;
    uint8_t dec_buf[WIRE_MAX_BODY];
    uint16_t tx_seq;

    servo_limits_t lim;
    servo_t servo;
    double start[SERVO_JOINTS];
    double gripper, gripper_target;
    bool enabled, estop, stop_latched, hold;
    bool host_driving; /* a host setpoint arrived: demo motion yields for good */
    uint16_t setpoint_seq;
    int64_t last_setpoint_us, last_nak_us, t0_us, sim_us;
    motion_t motion;
    int rate_hz;
    uint32_t tx_dropped;
} emu_t;

static int64_t now_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

/* ---- output ------------------------------------------------------------ */

static void send_msg(emu_t *e, wire_msg_t *m)
{
    uint8_t frame[WIRE_MAX_FRAME + 1];
    size_t n, off = 0;
    if (!e->connected)
        return; /* nobody listening: stale frames would greet the next host */
    if (e->need_delim)
        frame[off++] = 0;
    m->seq = e->tx_seq++;
    if (wire_encode(m, frame + off, sizeof(frame) - off, &n) < 0)
        return;
    n += off;
    ssize_t w;
    do
        w = write(e->master, frame, n);
    while (w < 0 && errno == EINTR);
    /* A host that stops reading fills the pty buffer: drop frames like a UART
     * with nobody listening would, and resynchronise the receiver with a
     * leading delimiter if only part of a frame got through. */
    if (w < 0) {
        e->tx_dropped++;
        e->need_delim = false;
    } else {
        e->need_delim = (size_t)w < n;
        if (e->need_delim)
            e->tx_dropped++;
    }
}

static void send_reply(emu_t *e, uint8_t type, const wire_msg_t *req, uint8_t status)
{
    wire_msg_t m = {.type = type};
    m.u.ack.acked_seq = req->seq;
    m.u.ack.acked_type = req->type;
    m.u.ack.status = status;
    send_msg(e, &m);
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
    if (e->hold)
        f |= WIRE_FLAG_HOLD;
    return f;
}

static void send_state(emu_t *e, int64_t now)
{
    wire_msg_t m = {.type = WIRE_MSG_STATE};
    wire_state_t *s = &m.u.state;
    s->controller_us = (uint32_t)(now - e->t0_us); /* wraps by design */
    s->setpoint_seq = e->setpoint_seq;
    s->flags = flags_of(e);
    for (int j = 0; j < SERVO_JOINTS; j++) {
        s->q_urad[j] = wire_rad_to_urad(e->servo.q[j]);
        s->qd_mrad_s[j] = wire_rad_s_to_mrad_s(e->servo.qd[j]);
    }
    s->gripper = wire_gripper_to_u8(e->gripper);
    send_msg(e, &m);
}

/* ---- command handling --------------------------------------------------- */

static void halt(emu_t *e)
{
    servo_halt(&e->servo, &e->lim);
}

static void nak(emu_t *e, const wire_msg_t *req, uint8_t status, int64_t now)
{
    /* A host streaming setpoints into a disabled controller would otherwise
     * get a NAK per setpoint and crowd STATE frames off a 115200 line. */
    if (now - e->last_nak_us < NAK_MIN_GAP_US)
        return;
    e->last_nak_us = now;
    send_reply(e, WIRE_MSG_NAK, req, status);
}

static void on_setpoint(emu_t *e, const wire_msg_t *m, int64_t now)
{
    double q[SERVO_JOINTS];
    for (int j = 0; j < SERVO_JOINTS; j++)
        q[j] = wire_urad_to_rad(m->u.setpoint.q_urad[j]);
    uint8_t status = WIRE_STATUS_OK;
    if (e->estop)
        status = WIRE_STATUS_ESTOP;
    else if (!e->enabled)
        status = WIRE_STATUS_NOT_ENABLED;
    else if (e->stop_latched)
        status = WIRE_STATUS_STOPPED;
    else if (!servo_within_limits(&e->lim, q))
        status = WIRE_STATUS_LIMIT;
    if (status != WIRE_STATUS_OK) {
        nak(e, m, status, now);
        return;
    }
    servo_set_target(&e->servo, q);
    e->gripper_target = wire_gripper_from_u8(m->u.setpoint.gripper);
    e->setpoint_seq = m->seq;
    e->last_setpoint_us = now;
    e->host_driving = true;
    e->hold = false;
}

static void on_msg(emu_t *e, const wire_msg_t *m, int64_t now)
{
    switch (m->type) {
    case WIRE_MSG_SETPOINT:
        on_setpoint(e, m, now);
        break;
    case WIRE_MSG_ENABLE:
        if (e->estop) {
            send_reply(e, WIRE_MSG_NAK, m, WIRE_STATUS_ESTOP);
            break;
        }
        if (!e->enabled || e->stop_latched) {
            /* Re-arm at the current reference: an old target must never
             * become a motion the moment the drives come back. */
            servo_set_target(&e->servo, e->servo.ref);
        }
        e->enabled = true;
        e->stop_latched = false;
        e->hold = false;
        send_reply(e, WIRE_MSG_ACK, m, WIRE_STATUS_OK);
        break;
    case WIRE_MSG_DISABLE:
        e->enabled = false;
        halt(e);
        send_reply(e, WIRE_MSG_ACK, m, WIRE_STATUS_OK);
        break;
    case WIRE_MSG_STOP:
        halt(e);
        e->stop_latched = true;
        e->hold = true;
        send_reply(e, WIRE_MSG_ACK, m, WIRE_STATUS_OK);
        break;
    case WIRE_MSG_HELLO: {
        wire_msg_t v = {.type = WIRE_MSG_VERSION};
        v.u.version.firmware = FIRMWARE;
        v.u.version.num_joints = SERVO_JOINTS;
        v.u.version.state_rate_hz = (uint16_t)e->rate_hz;
        snprintf(v.u.version.model, sizeof(v.u.version.model), "PUMA560");
        send_msg(e, &v);
        break;
    }
    default:
        break; /* controller->host types arriving here: ignore */
    }
}

static void on_readable(emu_t *e, int64_t now)
{
    uint8_t buf[512];
    for (;;) {
        ssize_t n = read(e->master, buf, sizeof(buf));
        if (n < 0 && errno == EINTR)
            continue;
        if (n <= 0) {
            if (n == 0 || errno == EIO) {
                /* EIO: the last slave fd closed. Wait for the next open. */
                e->connected = false;
            }
            return;
        }
        size_t off = 0, used;
        wire_msg_t m;
        while (off < (size_t)n) {
            if (wire_decoder_feed(&e->dec, buf + off, (size_t)n - off, &used, &m) == 1)
                on_msg(e, &m, now);
            off += used;
        }
    }
}

/* ---- simulation ---------------------------------------------------------- */

static void demo_target(const emu_t *e, int64_t now, double q[SERVO_JOINTS])
{
    /* Slow sinusoids on joints 1, 2, 3 and 5 with periods that do not divide
     * each other, so the arm sweeps a visible, non-repeating-looking path.
     * Amplitudes are clamped to the joint limits around the start pose. */
    static const double amp_deg[SERVO_JOINTS] = {40, 15, 20, 0, 30, 0};
    static const double period_s[SERVO_JOINTS] = {12, 9, 7, 1, 5, 1};
    double t = (double)(now - e->t0_us) * 1e-6;
    for (int j = 0; j < SERVO_JOINTS; j++) {
        double v = e->start[j] + amp_deg[j] * DEG * sin(2 * M_PI * t / period_s[j]);
        q[j] = fmin(fmax(v, e->lim.lo[j]), e->lim.hi[j]);
    }
}

static void simulate(emu_t *e, int64_t now)
{
    double dt = (double)(now - e->sim_us) * 1e-6;
    e->sim_us = now;
    if (dt > MAX_SIM_GAP_S)
        dt = MAX_SIM_GAP_S;
    if (e->motion == MOTION_DEMO && !e->host_driving && e->enabled && !e->stop_latched) {
        double q[SERVO_JOINTS];
        demo_target(e, now, q);
        servo_set_target(&e->servo, q);
    }
    /* The controller's own watchdog: a host that stops streaming mid-move
     * (crash, cable, SIGSTOP) must not leave the arm running to a stale goal. */
    if (e->host_driving && !e->hold && now - e->last_setpoint_us > WATCHDOG_US &&
        servo_moving(&e->servo)) {
        halt(e);
        e->hold = true;
    }
    servo_step(&e->servo, &e->lim, dt);
    double dg = e->gripper_target - e->gripper, step = GRIPPER_RATE * dt;
    if (e->enabled)
        e->gripper += fmax(-step, fmin(step, dg));
}

/* ---- command line -------------------------------------------------------- */

static void usage(FILE *f)
{
    fprintf(f,
            "usage: " PROG " [options]\n"
            "Emulates a PUMA 560 controller on a pseudo-terminal and prints\n"
            "'pty /dev/pts/N' on stdout; the host opens that device.\n"
            "  --rate HZ          STATE frame rate (default 200, 1..2000)\n"
            "  --start q1,..,q6   start pose in degrees (default 0,45,-180,0,45,0:\n"
            "                     Corke's qn with joint 3 wrapped into its limits)\n"
            "  --motion hold|demo hold: keep still without setpoints (default);\n"
            "                     demo: sweep joints 1,2,3,5 until a host sends setpoints\n"
            "  --link PATH        also create a symlink PATH -> the pty (removed on exit)\n"
            "  --disabled         start with drives disabled (host must send ENABLE)\n"
            "  --help             this text\n"
            "Signals: SIGINT/SIGTERM quit; SIGUSR1 toggles the emergency stop.\n");
}

static int parse_start(const char *s, double q[SERVO_JOINTS])
{
    char *end;
    for (int j = 0; j < SERVO_JOINTS; j++) {
        errno = 0;
        q[j] = strtod(s, &end) * DEG;
        if (end == s || errno)
            return -EINVAL;
        s = end;
        if (j < SERVO_JOINTS - 1) {
            if (*s != ',')
                return -EINVAL;
            s++;
        }
    }
    return *s ? -EINVAL : 0;
}

static int parse_args(emu_t *e, int argc, char **argv, const char **link)
{
    static const struct option opts[] = {
        {"rate", required_argument, 0, 'r'},   {"start", required_argument, 0, 's'},
        {"motion", required_argument, 0, 'm'}, {"link", required_argument, 0, 'l'},
        {"disabled", no_argument, 0, 'd'},     {"help", no_argument, 0, 'h'},
        {0, 0, 0, 0}};
    static const double qn_deg[SERVO_JOINTS] = {0, 45, -180, 0, 45, 0};
    int c;
    char *end;
    for (int j = 0; j < SERVO_JOINTS; j++)
        e->start[j] = qn_deg[j] * DEG;
    e->rate_hz = 200;
    e->motion = MOTION_HOLD;
    e->enabled = true;
    while ((c = getopt_long(argc, argv, "h", opts, NULL)) != -1) {
        switch (c) {
        case 'r':
            e->rate_hz = (int)strtol(optarg, &end, 10);
            if (*end || e->rate_hz < 1 || e->rate_hz > 2000) {
                fprintf(stderr, PROG ": --rate %s: want an integer 1..2000\n", optarg);
                return -1;
            }
            break;
        case 's':
            if (parse_start(optarg, e->start) < 0) {
                fprintf(stderr, PROG ": --start %s: want six comma-separated degrees\n", optarg);
                return -1;
            }
            if (!servo_within_limits(&e->lim, e->start)) {
                fprintf(stderr, PROG ": --start %s: outside the PUMA 560 joint limits\n",
                        optarg);
                return -1;
            }
            break;
        case 'm':
            if (strcmp(optarg, "hold") == 0) {
                e->motion = MOTION_HOLD;
            } else if (strcmp(optarg, "demo") == 0) {
                e->motion = MOTION_DEMO;
            } else {
                fprintf(stderr, PROG ": --motion %s: want hold or demo\n", optarg);
                return -1;
            }
            break;
        case 'l':
            *link = optarg;
            break;
        case 'd':
            e->enabled = false;
            break;
        case 'h':
            usage(stdout);
            exit(0);
        default:
            fprintf(stderr, PROG ": bad option (try --help)\n");
            return -1;
        }
    }
    if (optind < argc) {
        fprintf(stderr, PROG ": unexpected argument '%s' (try --help)\n", argv[optind]);
        return -1;
    }
    return 0;
}

/* ---- main loop ------------------------------------------------------------ */

static int make_signalfd(void)
{
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGINT);
    sigaddset(&set, SIGTERM);
    sigaddset(&set, SIGUSR1);
    if (sigprocmask(SIG_BLOCK, &set, NULL) < 0)
        return -1;
    return signalfd(-1, &set, SFD_NONBLOCK | SFD_CLOEXEC);
}

/* Returns true to keep running. */
static bool on_signals(emu_t *e, int sfd)
{
    struct signalfd_siginfo si;
    bool run = true;
    while (read(sfd, &si, sizeof(si)) == (ssize_t)sizeof(si)) {
        if (si.ssi_signo == SIGUSR1) {
            e->estop = !e->estop;
            if (e->estop) {
                /* The hardware chain drops drive power; releasing the button
                 * leaves the drives off until the host enables them again. */
                e->enabled = false;
                halt(e);
            }
        } else {
            run = false;
        }
    }
    return run;
}

static void check_peer(emu_t *e)
{
    if (e->connected || !pty_peer_present(e->master))
        return;
    /* A (re)opened slave: restore raw mode in case the last host changed it,
     * and start decoding from a clean frame boundary. */
    pty_make_raw(e->master);
    wire_decoder_reset(&e->dec);
    e->need_delim = true;
    e->connected = true;
}

static int run(emu_t *e, int sfd)
{
    const int64_t period = 1000000 / e->rate_hz;
    int64_t next = now_us() + period;
    for (;;) {
        struct pollfd p[2] = {{.fd = sfd, .events = POLLIN},
                              {.fd = e->master, .events = POLLIN}};
        int64_t wait = next - now_us();
        if (wait < 0)
            wait = 0;
        struct timespec to = {.tv_sec = wait / 1000000, .tv_nsec = (wait % 1000000) * 1000};
        int n = ppoll(p, e->connected ? 2 : 1, &to, NULL);
        if (n < 0 && errno != EINTR) {
            fprintf(stderr, PROG ": ppoll: %s\n", strerror(errno));
            return 1;
        }
        int64_t now = now_us();
        if (n > 0 && (p[0].revents & POLLIN) && !on_signals(e, sfd))
            return 0;
        if (n > 0 && e->connected) {
            if (p[1].revents & POLLIN)
                on_readable(e, now);
            else if (p[1].revents & (POLLHUP | POLLERR))
                e->connected = false;
        }
        if (now >= next) {
            check_peer(e);
            simulate(e, now);
            send_state(e, now);
            next += period;
            /* After a stall (SIGSTOP, overload) skip the missed ticks instead
             * of bursting them: a late state is worth less than a fresh one. */
            if (next <= now)
                next = now + period;
        }
    }
}

int main(int argc, char **argv)
{
    emu_t e = {0};
    const char *link = NULL, *what = "";
    int rc = 1, sfd;
    servo_puma560_limits(&e.lim);
    if (parse_args(&e, argc, argv, &link) < 0)
        return 2;
    servo_init(&e.servo, e.start);
    wire_decoder_init(&e.dec, e.dec_buf, sizeof(e.dec_buf));
    e.t0_us = e.sim_us = now_us();

    sfd = make_signalfd();
    if (sfd < 0) {
        fprintf(stderr, PROG ": signalfd: %s\n", strerror(errno));
        return 1;
    }
    e.master = pty_open(e.slave, sizeof(e.slave), &what);
    if (e.master < 0) {
        fprintf(stderr, PROG ": %s: %s\n", what, strerror(-e.master));
        goto out_sfd;
    }
    if (link) {
        struct stat st;
        /* Replace a stale symlink from a crashed run, never a real file. */
        if (lstat(link, &st) == 0 && S_ISLNK(st.st_mode))
            unlink(link);
        if (symlink(e.slave, link) < 0) {
            fprintf(stderr, PROG ": --link %s: symlink: %s\n", link, strerror(errno));
            goto out_master;
        }
    }
    printf("pty %s\n", e.slave);
    fflush(stdout);
    rc = run(&e, sfd);
    if (link) {
        char target[sizeof(e.slave)];
        ssize_t n = readlink(link, target, sizeof(target) - 1);
        if (n >= 0 && (target[n] = '\0', strcmp(target, e.slave) == 0))
            unlink(link);
    }
out_master:
    close(e.master);
out_sfd:
    close(sfd);
    return rc;
}
