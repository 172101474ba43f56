/* tars-ctrl-host: the controller library (ctrl.c, as the Cortex-M reference
 * firmware runs it) on a host, on a pseudo-terminal, with an ideal servo
 * loop standing in for the amplifiers: every 1 ms each joint moves toward
 * its target at its top speed. Proves the firmware sources against the real
 * tars-server (tests/test_controller.c); docs/controller.md. */
#include <errno.h>
#include <fcntl.h>
#include <getopt.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/signalfd.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include "ctrl.h"
#include "joint_list.h"

static const char *prog = "tars-ctrl-host";

static void usage(FILE *f)
{
    fprintf(f, "usage: %s [--start q1,...,q6]\n"
               "Runs the controller library of the Cortex-M reference firmware on a\n"
               "pseudo-terminal and prints 'pty /dev/pts/N'; tars-server opens that device\n"
               "(--robot serial:/dev/pts/N). An ideal servo tracks the setpoints.\n"
               "  --start Q   start pose, rad (deg by suffix; default 0,45deg,-180deg,0,45deg,0)\n"
               "  -h, --help  this text\n"
               "SIGINT/SIGTERM quit.\n", prog);
}

static uint32_t now_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint32_t)((uint64_t)ts.tv_sec * 1000000u + (uint64_t)ts.tv_nsec / 1000u);
}

/* The UART transmit path: a non-blocking write; a full pty drops the frame
 * as a full UART ring would (the host resyncs on the next delimiter). */
static void tx(void *user, const uint8_t *frame, uint32_t len)
{
    int fd = *(int *)user;
    if (write(fd, frame, len) < 0) { /* dropped: counted by the host's decoder */ }
}

int main(int argc, char **argv)
{
    static const struct option opts[] = {{"start", required_argument, 0, 's'},
                                         {"help", no_argument, 0, 'h'}, {0, 0, 0, 0}};
    double start[CTRL_JOINTS] = {0, 0.785398163, -3.141592654, 0, 0.785398163, 0};
    int c;
    argv[0] = (char *)prog; /* getopt's messages name the tool, not its path */
    while ((c = getopt_long(argc, argv, "h", opts, NULL)) != -1) {
        char why[256];
        switch (c) {
        case 's':
            if (tars_joint_list_parse(optarg, start, CTRL_JOINTS, why, sizeof why) < 0) {
                fprintf(stderr, "%s: --start %s\n", prog, why);
                return 2;
            }
            break;
        case 'h': usage(stdout); return 0;
        default: usage(stderr); return 2;
        }
    }
    if (optind < argc) {
        fprintf(stderr, "%s: unexpected argument '%s' (see --help)\n", prog, argv[optind]);
        return 2;
    }
    int fd = posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0 || grantpt(fd) || unlockpt(fd)) {
        fprintf(stderr, "%s: posix_openpt: %s\n", prog, strerror(errno));
        return 1;
    }
    struct termios tio;
    if (tcgetattr(fd, &tio) == 0) {
        cfmakeraw(&tio);
        tcsetattr(fd, TCSANOW, &tio);
    }
    /* Keep the slave open ourselves so the master never sees EIO/hang-up
     * while no host has it open (a UART is always there too). */
    int keep = open(ptsname(fd), O_RDWR | O_NOCTTY | O_CLOEXEC);
    printf("pty %s\n", ptsname(fd));
    fflush(stdout);

    sigset_t mask;
    sigemptyset(&mask);
    sigaddset(&mask, SIGINT);
    sigaddset(&mask, SIGTERM);
    sigprocmask(SIG_BLOCK, &mask, NULL);
    int sfd = signalfd(-1, &mask, SFD_CLOEXEC);

    ctrl_config_t cfg;
    ctrl_config_puma560(&cfg);
    int32_t q[CTRL_JOINTS];
    int16_t qd[CTRL_JOINTS] = {0};
    for (int j = 0; j < CTRL_JOINTS; j++)
        q[j] = wire_rad_to_urad(start[j]);
    static ctrl_t ctl;
    ctrl_init(&ctl, &cfg, tx, &fd, q);
    uint32_t last = now_us();
    uint8_t gripper = 128;
    for (;;) {
        struct pollfd p[2] = {{.fd = fd, .events = POLLIN}, {.fd = sfd, .events = POLLIN}};
        if (poll(p, 2, 1) < 0 && errno != EINTR)
            break;
        if (p[1].revents)
            break;
        if (p[0].revents & POLLIN) {
            uint8_t buf[512];
            ssize_t n = read(fd, buf, sizeof buf);
            if (n > 0)
                ctrl_rx(&ctl, buf, (uint32_t)n, now_us());
        }
        uint32_t t = now_us();
        if (t - last < 1000)
            continue;
        /* The servo tick: what a board's SysTick does (cortex_m/main.c). */
        uint32_t dt = t - last;
        last = t;
        ctrl_servo_cmd_t cmd;
        ctrl_tick(&ctl, t, &cmd);
        bool moving = false;
        for (int j = 0; j < CTRL_JOINTS; j++) {
            int32_t goal = cmd.drives_on && !cmd.hold ? cmd.target_urad[j] : q[j];
            int64_t step = (int64_t)cfg.vmax_urad_s[j] * dt / 1000000;
            int64_t d = (int64_t)goal - q[j];
            if (d > step)
                d = step;
            if (d < -step)
                d = -step;
            q[j] += (int32_t)d;
            qd[j] = (int16_t)(d * 1000 / (int64_t)dt); /* µrad/µs = rad/s; x1000: mrad/s */
            moving = moving || q[j] != goal;
        }
        if (cmd.drives_on)
            gripper = cmd.gripper;
        ctrl_set_measured(&ctl, q, qd, gripper, moving);
    }
    const ctrl_counts_t *n = ctrl_counts(&ctl);
    fprintf(stderr, "%s: %u setpoints applied, %u refused, %u stops, %u watchdog holds, "
                    "%u frames sent, %u bad frames received\n", prog, n->setpoints, n->refused,
            n->stops, n->watchdog_holds, n->frames_sent, ctrl_wire_stats(&ctl)->resyncs);
    if (keep >= 0)
        close(keep);
    close(fd);
    return 0;
}
