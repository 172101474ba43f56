/* tars-puma-emu command line. */
#include "emu.h"

#include <errno.h>
#include <getopt.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "joint_list.h"

#define DEG (M_PI / 180.0)

static void usage(FILE *f)
{
    fprintf(f,
            "usage: " PROG " [options]\n"
            "Emulates a PUMA 560 controller on a pseudo-terminal and prints\n"
            "'pty /dev/pts/N' on stdout; the host opens that device.\n"
            "  --rate HZ          STATE frame rate (default 200, 1..2000)\n"
            "  --start q1,..,q6   start pose in rad, or deg with a suffix (default\n"
            "                     0,45deg,-180deg,0,45deg,0: Corke's qn with joint 3\n"
            "                     wrapped into its limits)\n"
            "  --motion hold|demo hold: keep still without setpoints (default);\n"
            "                     demo: sweep joints 1,2,3,5 until a host sends setpoints\n"
            "  --link PATH        also create a symlink PATH -> the pty (removed on exit)\n"
            "  --disabled         start with drives disabled (host must send ENABLE)\n"
            "Fault injection (both directions of the line unless noted):\n"
            "  --ber P            flip each bit with probability P (e.g. 1e-4)\n"
            "  --drop-bytes P     lose each byte with probability P\n"
            "  --latency-ms L     deliver every byte L ms late (0..10000)\n"
            "  --tx-pieces N      write each frame to the host in N pieces 0.3 ms apart\n"
            "                     (1..8; default 1): a UART handing bytes over one at a\n"
            "                     time, a USB-serial adapter's short reads\n"
            "  --seed S           seed of the noise generators (default 1)\n"
            "  --stuck-joint J    joint J (1..6) does not follow: following error grows\n"
            "                     until the controller faults\n"
            "  --cut-after-ms T   cut the cable T ms after start (until 'cut off')\n"
            "Bench:\n"
            "  --control PATH     unix stream socket taking one command per line, one\n"
            "                     reply line each: estop on|off, cut on|off, stuck J,\n"
            "                     unplug on|off (close the pty / a new one behind --link),\n"
            "                     ber P, drop P, latency MS, stats, pose (the true\n"
            "                     joint angles, rad), help\n"
            "  --truth NAME       write the true pose at every servo step into the\n"
            "                     shared-memory ring NAME (/name), which the filmed\n"
            "                     cameras of tars-lab read (docs/lab_scene.md)\n"
            "  --log PATH         ground-truth log (CLOCK_MONOTONIC us): 'st T FLAGS MOVING\n"
            "                     q1..q6' at 50 Hz (urad), 'sp T SEQ q1..q6 GRIPPER' per\n"
            "                     applied setpoint, 'nak T SEQ TYPE STATUS' per refusal,\n"
            "                     'ev T TEXT' per event (estop, cut, watchdog, fault...)\n"
            "  -h, --help         this text\n"
            "Signals: SIGINT/SIGTERM quit; SIGUSR1 toggles the emergency stop.\n");
}

static int parse_double(const char *opt, const char *s, double lo, double hi, double *v)
{
    char *end;
    errno = 0;
    *v = strtod(s, &end);
    if (end == s || *end || errno || !(*v >= lo && *v <= hi)) {
        fprintf(stderr, PROG ": %s %s: want a number %g..%g\n", opt, s, lo, hi);
        return -1;
    }
    return 0;
}

static int parse_long(const char *opt, const char *s, long lo, long hi, long *v)
{
    char *end;
    errno = 0;
    *v = strtol(s, &end, 10);
    if (end == s || *end || errno || *v < lo || *v > hi) {
        fprintf(stderr, PROG ": %s %s: want an integer %ld..%ld\n", opt, s, lo, hi);
        return -1;
    }
    return 0;
}

int emu_parse_args(emu_t *e, int argc, char **argv)
{
    static const struct option opts[] = {
        {"rate", required_argument, 0, 'r'},       {"start", required_argument, 0, 's'},
        {"motion", required_argument, 0, 'm'},     {"link", required_argument, 0, 'l'},
        {"disabled", no_argument, 0, 'd'},         {"ber", required_argument, 0, 'b'},
        {"drop-bytes", required_argument, 0, 'D'}, {"latency-ms", required_argument, 0, 'L'},
        {"seed", required_argument, 0, 'S'},       {"stuck-joint", required_argument, 0, 'j'},
        {"cut-after-ms", required_argument, 0, 'c'}, {"control", required_argument, 0, 'C'},
        {"log", required_argument, 0, 'g'},        {"help", no_argument, 0, 'h'},
        {"truth", required_argument, 0, 'T'},       {"tx-pieces", required_argument, 0, 'P'},
        {0, 0, 0, 0}};
    static const double qn_deg[SERVO_JOINTS] = {0, 45, -180, 0, 45, 0};
    int c;
    long v;
    double p;
    for (int j = 0; j < SERVO_JOINTS; j++)
        e->start[j] = qn_deg[j] * DEG;
    e->rate_hz = 200;
    e->motion = MOTION_HOLD;
    e->enabled = true;
    e->seed = 1;
    e->cut_after_us = -1;
    e->tx_pieces = 1;
    argv[0] = (char *)PROG; /* getopt's messages name the tool, not its path */
    while ((c = getopt_long(argc, argv, "h", opts, NULL)) != -1) {
        switch (c) {
        case 'r':
            if (parse_long("--rate", optarg, 1, 2000, &v) < 0)
                return -1;
            e->rate_hz = (int)v;
            break;
        case 's': {
            char why[256];
            if (tars_joint_list_parse(optarg, e->start, SERVO_JOINTS, why, sizeof why) < 0) {
                fprintf(stderr, PROG ": --start %s\n", why);
                return -1;
            }
            if (!servo_within_limits(&e->lim, e->start)) {
                fprintf(stderr, PROG ": --start %s: outside the PUMA 560 joint limits\n",
                        optarg);
                return -1;
            }
            break;
        }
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
            e->link_path = optarg;
            break;
        case 'd':
            e->enabled = false;
            break;
        case 'b':
            if (parse_double("--ber", optarg, 0, 1, &p) < 0)
                return -1;
            e->tx.ber = e->rx.ber = p;
            break;
        case 'D':
            if (parse_double("--drop-bytes", optarg, 0, 1, &p) < 0)
                return -1;
            e->tx.drop = e->rx.drop = p;
            break;
        case 'L':
            if (parse_long("--latency-ms", optarg, 0, 10000, &v) < 0)
                return -1;
            e->tx.latency_us = e->rx.latency_us = v * 1000;
            break;
        case 'S':
            if (parse_long("--seed", optarg, 0, 0x7FFFFFFF, &v) < 0)
                return -1;
            e->seed = (uint64_t)v;
            break;
        case 'j':
            if (parse_long("--stuck-joint", optarg, 1, SERVO_JOINTS, &v) < 0)
                return -1;
            e->stuck_joint = (int)v;
            break;
        case 'c':
            if (parse_long("--cut-after-ms", optarg, 0, 86400000, &v) < 0)
                return -1;
            e->cut_after_us = v * 1000;
            break;
        case 'C':
            e->ctl_path = optarg;
            break;
        case 'g':
            e->log_path = optarg;
            break;
        case 'T':
            e->truth_name = optarg;
            break;
        case 'P':
            if (parse_long("--tx-pieces", optarg, 1, 8, &v) < 0)
                return -1;
            e->tx_pieces = (int)v;
            break;
        case 'h':
            usage(stdout);
            exit(0);
        default: /* getopt said which, naming the tool */
            fprintf(stderr, PROG ": see --help\n");
            return -1;
        }
    }
    if (optind < argc) {
        fprintf(stderr, PROG ": unexpected argument '%s' (try --help)\n", argv[optind]);
        return -1;
    }
    return 0;
}
