/* tars-server: the hardware daemon. Cameras -> stereo pairs -> TARS_STEREO,
 * robot controller -> TARS_JOINT_STATE, health -> TARS_STATUS.
 *
 * Threads (docs/architecture.md):
 *   main       signals (signalfd) + status timer; owns start-up and shutdown
 *   capture    inside stereo_capture: one poll loop over both cameras
 *   publisher  takes the latest pair, attaches the joint state at its capture
 *              time, publishes (blocks for ms on big frames; never stalls capture)
 *   robot      poll loop over the controller tty; history + TARS_JOINT_STATE;
 *              with --key also the executor's control tick (control.h)
 *   control    with --key: receives signed TARS_PLAN / TARS_COMMAND / TARS_TELEOP (control.h) */
#include <errno.h>
#include <getopt.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/eventfd.h>
#include <sys/signalfd.h>
#include <sys/timerfd.h>
#include <time.h>
#include <unistd.h>

#include <lcm/lcm.h>
#include <linux/videodev2.h>

#include "config.h"
#include "host_check.h"
#include "tars_time.h"
#include "exec_control.h"
#include "clock_pong.h"
#include "cmd_rx.h"
#include "lcm_buffers.h"
#include "master_pub.h"
#include "tars_joint_state_t.h"
#include "publish.h"
#include "rt_sched.h"
#include "sd_notify.h"
#include "capture/camera.h"
#include "capture/stereo_capture.h"
#include "robot/robot_link.h"
#include "robot/robot_history.h"

static const char *prog = "tars-server";

static void usage(FILE *out)
{
    fprintf(out,
            "usage: %s [--config FILE] [--left v4l2:/dev/videoN --right v4l2:/dev/videoM]\n"
            "       [--robot serial:/dev/ttyUSB0[?baud=115200]] [--lcm URL]\n"
            "       [--width W] [--height H] [--fps F] [--format YUYV|RGB24|GREY|MJPEG]\n"
            "       [--buffers N] [--pair-tolerance-us US] [--status-hz HZ]\n"
            "       [--encoding raw|jpeg] [--jpeg-quality Q]\n"
            "       [--key FILE]... [--following-error-rad R] [--reduced-speed]\n"
            "       [--command-rcvbuf BYTES] [--teleop-max-age-ms MS]\n"
            "       [--master usb:VID:PID|serial:/dev/ttyACM0] [--master-calib FILE]\n"
            "\n"
            "Captures a stereo camera pair and publishes it on TARS_STEREO, reads the robot\n"
            "controller and publishes TARS_JOINT_STATE, and reports health on TARS_STATUS.\n"
            "FILE holds 'key = value' lines with the flags' names (pair_tolerance_us,\n"
            "status_hz, jpeg_quality); flags given after --config override it.\n"
            "--encoding jpeg compresses raw camera formats with TurboJPEG (quality Q,\n"
            "default 85); camera MJPEG is always passed through. SIGINT/SIGTERM stop it.\n"
            "--key FILE (from tars-keygen, mode 0600; repeat for more keys) enables plan\n"
            "execution on --robot: signed TARS_PLAN / TARS_COMMAND in, TARS_PLAN_STATUS out\n"
            "(docs/safety.md). --following-error-rad R aborts a plan when a joint is\n"
            "more than R from its recent setpoints (default 0.05); --reduced-speed also\n"
            "limits the flange to 250 mm/s. TARS_COMMAND, TARS_TELEOP and TARS_PLAN are\n"
            "read off one socket of the server's own; --command-rcvbuf BYTES sizes its\n"
            "buffer (default 16 MiB):\n"
            "a datagram the kernel drops there aborts a running plan or teleoperation\n"
            "session (COMMANDS_LOST). Config keys: key,\n"
            "following_error_rad, reduced_speed (0/1), command_rcvbuf.\n"
            "Direct teleoperation (signed TARS_TELEOP targets, docs/safety.md) refuses a\n"
            "target signed more than MS ago (--teleop-max-age-ms, 1..5000, default 250;\n"
            "config key teleop_max_age_ms).\n"
            "--master SPEC reads the operator's master arm (a USB DAQ board, or its serial\n"
            "variant) and publishes TARS_MASTER_ARM; --master-calib FILE gives its\n"
            "counts->angles calibration (docs/master_arm.md). Config keys: master,\n"
            "master_calib.\n"
            "Example URL: udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304\n",
            prog);
}

typedef struct server {
    server_config_t cfg;
    lcm_t *lcm;
    camera_t *cam[2];
    stereo_capture_t *stereo;
    robot_link_t *robot;
    robot_history_t *history;
    control_t *control; /* NULL without --key: no plan execution */
    encoder_t *encoder; /* publisher thread only */
    int robot_stop_fd;  /* eventfd-like pipe: wakes the robot thread to exit */
    atomic_int stop;
    atomic_int robot_link;               /* robot thread's last link state, -1 = no robot */
    atomic_llong robot_reopens;          /* robot tty reopened after it went away */
    atomic_int robot_gone;               /* 0, or the tty is gone: errno of its last failure */
    atomic_bool robot_reopening;         /* ... and is being reopened */
    _Atomic(const char *) robot_gone_op; /* that failure's step (a static string) */
    master_pub_t *master;                /* master-arm thread, NULL = none */
    lcm_t *clock_lcm;                    /* the clock answers' own publishing handle */
    lcm_t *ctl_lcm;      /* the real-time threads' publishing handle (joint state, plan status) */
    clock_pong_t *clock; /* answers TARS_CLOCK_PING: wire_clock says where they are read */
    cmd_rx_t *clock_rx;  /* without control's inbound socket: one for the pings (main thread) */
    int clock_via_lcm;   /* neither socket (memq://): clock_lcm subscribes (main thread) */
    atomic_llong published;
    pthread_t publisher_thread, robot_thread;
    int publisher_started, robot_started;
    int64_t start_us;
} server_t;

static void *publisher_main(void *arg)
{
    server_t *s = arg;
    pthread_setname_np(pthread_self(), "tars-publish");
    while (!atomic_load(&s->stop)) {
        const stereo_pair_t *pair = NULL;
        int rc = stereo_capture_wait(s->stereo, 100, &pair);
        if (rc == -ETIMEDOUT)
            continue;
        if (rc < 0) {
            /* -ESHUTDOWN: capture ended (stop, or a camera error it reported). */
            stereo_stats_t st;
            stereo_capture_stats(s->stereo, &st);
            if (!atomic_load(&s->stop))
                fprintf(stderr, "%s: stereo capture stopped: %s\n", prog,
                        st.error ? st.error_msg : strerror(-rc));
            break;
        }
        rc = publish_stereo_pair(s->lcm, pair, s->history, s->encoder);
        stereo_capture_release(s->stereo, pair);
        if (rc < 0)
            fprintf(stderr, "%s: publish TARS_STEREO: %s\n", prog, strerror(-rc));
        else
            atomic_fetch_add(&s->published, 1);
    }
    return NULL;
}

static void *robot_main(void *arg)
{
    server_t *s = arg;
    pthread_setname_np(pthread_self(), "tars-robot");
    int rt = tars_thread_rt(TARS_RT_PRIO_ROBOT);
    if (rt < 0)
        fprintf(stderr,
                "%s: robot thread: normal priority (SCHED_FIFO %d: %s; give the service "
                "CAP_SYS_NICE or LimitRTPRIO=%d, docs/server.md)\n",
                prog, TARS_RT_PRIO_ROBOT, strerror(-rt), TARS_RT_PRIO_ROBOT);
    struct pollfd fds[2] = {{.fd = -1, .events = POLLIN},
                            {.fd = s->robot_stop_fd, .events = POLLIN}};
    robot_state_t states[32];
    int last_link = -1, ticked_link = -1;
    int64_t ticked_us = 0;
    control_pending_t pend = {0};
    /* The 10 ms poll timeout is also the executor's slowest tick: its
     * heartbeat and stale-state checks run even when no state arrives. */
    while (!atomic_load(&s->stop)) {
        /* -1 while the tty is gone (poll skips it); a new fd after a reopen.
         * Read under no lock: only this thread closes or reopens the tty. */
        fds[0].fd = robot_link_fd(s->robot);
        fds[0].revents = 0;
        int n = poll(fds, 2, 10);
        if (n < 0 && errno != EINTR) {
            fprintf(stderr, "%s: robot %s: poll: %s\n", prog, s->cfg.robot, strerror(errno));
            break;
        }
        if (fds[1].revents)
            break;
        int got = 0, rc = 0;
        /* The control lock covers every use of the link: the control thread
         * sends STOP on it directly (control.h). */
        control_lock(s->control);
        if (n > 0 && fds[0].revents)
            rc = robot_link_on_readable(s->robot, states, 32, &got);
        int64_t now = tars_mono_us();
        robot_link_tick(s->robot, now);
        int link = robot_link_state(s->robot);
        unsigned ev = robot_link_take_events(s->robot);
        robot_link_stats_t lst;
        robot_link_stats(s->robot, &lst);
        atomic_store(&s->robot_link, link);
        /* The executor ticks (and sends a setpoint) once per read that
         * completed a STATE frame, on a link change, or after 10 ms without
         * either: not on every wake. A tty that hands a frame over in
         * pieces (an emulated USART a byte at a time, a USB-serial
         * adapter's short reads) woke this loop several times per frame,
         * and a setpoint per wake came to 2-3x the controller's rate:
         * more than a 115200-baud link carries (docs/serial_protocol.md). */
        if (got > 0 || ev || link != ticked_link || now - ticked_us >= 10000) {
            control_robot_locked(s->control, states, got, link, now, &pend);
            ticked_link = link;
            ticked_us = now;
        }
        control_unlock(s->control);
        atomic_store(&s->robot_reopens, (long long)lst.reopens);
        atomic_store(&s->robot_gone_op, lst.last_error_op);
        atomic_store(&s->robot_reopening, lst.reopening);
        atomic_store(&s->robot_gone, lst.device_gone ? lst.last_error : 0);
        if (ev & ROBOT_LINK_EV_GONE)
            /* The link closed the tty and reopens it with backoff (robot_link.h). */
            fprintf(stderr, "%s: robot %s: read: %s; %s\n", prog, s->cfg.robot, strerror(-rc),
                    lst.reopening ? "reopening"
                                  : "not reopened (a /dev/pts number goes to the "
                                    "next pty; use a stable name)");
        if (ev & ROBOT_LINK_EV_REOPENED)
            fprintf(stderr, "%s: robot %s: reopened (reconnect %llu)\n", prog, s->cfg.robot,
                    (unsigned long long)lst.reopens);
        if (rc < 0 && rc != -EAGAIN && !(ev & ROBOT_LINK_EV_GONE))
            fprintf(stderr, "%s: robot %s: read: %s\n", prog, s->cfg.robot, strerror(-rc));
        for (int i = 0; i < got; i++) {
            robot_history_push(s->history, &states[i]);
            publish_joint_state(s->ctl_lcm, &states[i], link);
        }
        control_flush(s->control, &pend);
        if (link != last_link) {
            static const char *names[] = {"connecting", "ok", "fault"};
            fprintf(stderr, "%s: robot %s: link %s\n", prog, s->cfg.robot,
                    link >= 0 && link <= 2 ? names[link] : "?");
            last_link = link;
        }
    }
    return NULL;
}

static int parse_args(server_t *s, int argc, char **argv)
{
    /* --config, --help, and one flag per configuration key (config.c's table). */
    enum { OPT_CONFIG = 1000, OPT_HELP, OPT_KEY0 };
    struct option opts[64];
    size_t n = 0, nkeys = server_config_num_keys();
    if (nkeys + 3 > sizeof opts / sizeof opts[0])
        abort(); /* a programming error: grow opts */
    opts[n++] = (struct option){"config", required_argument, 0, OPT_CONFIG};
    opts[n++] = (struct option){"help", no_argument, 0, OPT_HELP};
    for (size_t i = 0; i < nkeys; i++) {
        const server_config_key_t *k = server_config_key_at(i);
        opts[n++] = (struct option){server_config_key_flag(k),
                                    server_config_key_has_arg(k) ? required_argument : no_argument,
                                    0, OPT_KEY0 + (int)i};
    }
    opts[n] = (struct option){0, 0, 0, 0};
    char err[512];
    int c;
    server_config_defaults(&s->cfg);
    argv[0] = (char *)prog; /* getopt's messages name the tool, not its path */
    while ((c = getopt_long(argc, argv, "h", opts, NULL)) != -1) {
        if (c == OPT_HELP || c == 'h') {
            usage(stdout);
            exit(0);
        }
        if (c == OPT_CONFIG) {
            if (server_config_load(&s->cfg, optarg, err, sizeof err)) {
                fprintf(stderr, "%s: %s\n", prog, err);
                return -EINVAL;
            }
            continue;
        }
        if (c < OPT_KEY0 || c >= OPT_KEY0 + (int)nkeys) {
            usage(stderr);
            return -EINVAL;
        }
        const server_config_key_t *k = server_config_key_at((size_t)(c - OPT_KEY0));
        if (server_config_set(&s->cfg, server_config_key_name(k),
                              server_config_key_has_arg(k) ? optarg : "1", err, sizeof err)) {
            fprintf(stderr, "%s: --%s\n", prog, err);
            return -EINVAL;
        }
    }
    if (optind < argc) {
        fprintf(stderr, "%s: unexpected argument '%s' (see --help)\n", prog, argv[optind]);
        return -EINVAL;
    }
    if (server_config_check(&s->cfg, err, sizeof err)) {
        fprintf(stderr, "%s: %s\n", prog, err);
        return -EINVAL;
    }
    return 0;
}

static int open_devices(server_t *s)
{
    char err[512];
    const char *url = s->cfg.lcm[0] ? s->cfg.lcm : NULL;
    /* Key files first, before any device is touched: a server that will
     * refuse to execute plans must say so at once, naming the file. */
    for (int i = 0; i < s->cfg.num_keys; i++) {
        auth_key_t key;
        int bad = tars_key_load(s->cfg.keys[i], &key, err, sizeof err);
        tars_key_wipe(&key);
        if (bad < 0) {
            fprintf(stderr, "%s: --key %s\n", prog, err);
            return -EACCES;
        }
    }
    int route = tars_lcm_route_check(url, err, sizeof err);
    if (route < 0) {
        fprintf(stderr, "%s: %s\n", prog, err);
        return route;
    }
    s->lcm = lcm_create(url);
    /* What the SCHED_FIFO robot and control threads publish (TARS_JOINT_STATE,
     * TARS_PLAN_STATUS) goes through a handle of its own. An LCM handle sends
     * under one lock, which the normal-priority stereo publisher holds for
     * all of a pair's fragments: sharing it, the robot thread waited 15-22 ms
     * on it (perf sched_switch, under load), long enough, with the tty's own
     * delays, to miss the controller's states for the 50 ms link limit. */
    s->ctl_lcm = s->lcm ? lcm_create(url) : NULL;
    if (!s->lcm || !s->ctl_lcm) {
        fprintf(stderr,
                "%s: LCM URL '%s': cannot create (check the scheme, address, port "
                "and options)\n",
                prog, url ? url : "(default)");
        return -EINVAL;
    }
    /* The clock answers get a publishing handle of their own: never
     * waiting on the lock of the handle TARS_STEREO goes out on. */
    s->clock_lcm = lcm_create(url);
    s->clock = s->clock_lcm ? clock_pong_create(s->clock_lcm, NULL) : NULL;
    if (!s->clock) {
        fprintf(stderr, "%s: LCM: cannot create the %s handle\n", prog, TARS_CHANNEL_CLOCK_PONG);
        return -EINVAL;
    }
    if (s->cfg.robot[0]) {
        s->robot = robot_link_create(s->cfg.robot, err, sizeof err);
        if (!s->robot) {
            fprintf(stderr, "%s: robot %s\n", prog, err);
            return -ENODEV;
        }
        atomic_store(&s->robot_link, TARS_JOINT_STATE_T_LINK_CONNECTING);
    }
    if (s->cfg.master[0]) {
        s->master = master_pub_start(s->lcm, s->cfg.master, s->cfg.master_calib, err, sizeof err);
        if (!s->master) {
            fprintf(stderr, "%s: %s\n", prog, err);
            return -ENODEV;
        }
    }
    if (s->robot && s->cfg.num_keys) {
        exec_config_t ec;
        exec_config_default(&ec);
        if (s->cfg.following_error_rad > 0)
            ec.following_error_rad = s->cfg.following_error_rad;
        ec.rules.reduced_speed = s->cfg.reduced_speed != 0;
        s->control = control_create(s->ctl_lcm, s->cfg.lcm, s->robot, &ec, err, sizeof err);
        if (!s->control) {
            fprintf(stderr, "%s: %s\n", prog, err);
            return -EINVAL;
        }
        for (int i = 0; i < s->cfg.num_keys; i++) {
            if (control_add_key(s->control, s->cfg.keys[i], err, sizeof err) < 0) {
                fprintf(stderr, "%s: %s\n", prog, err);
                return -EACCES;
            }
        }
        /* The config key was range-checked; this only fails out of memory. */
        if (control_set_teleop_max_age_ms(s->control, s->cfg.teleop_max_age_ms) < 0) {
            fprintf(stderr, "%s: teleop_max_age_ms %d: cannot set\n", prog,
                    s->cfg.teleop_max_age_ms);
            return -ENOMEM;
        }
        if (s->cfg.teleop_max_age_ms != 250)
            fprintf(stderr, "%s: teleop: targets up to %d ms old are taken (teleop_max_age_ms)\n",
                    prog, s->cfg.teleop_max_age_ms);
        int granted = control_set_command_rcvbuf(s->control, s->cfg.command_rcvbuf);
        if (granted > 0)
            fprintf(stderr,
                    "%s: " TARS_CHANNEL_COMMAND ", " TARS_CHANNEL_TELEOP ", " TARS_CHANNEL_PLAN
                    " and " TARS_CHANNEL_CLOCK_PING
                    " on one inbound socket, receive buffer %d bytes\n",
                    prog, granted);
        /* Every datagram on the group lands in it (video too), and one the
         * kernel drops aborts a running plan: say when it is small. */
        if (granted > 0 && granted < 4 * 1024 * 1024)
            fprintf(stderr,
                    "%s: warning: the inbound socket's receive buffer is only %d bytes; a stall of "
                    "the control thread under "
                    "video or a flood aborts plans and teleoperation sessions "
                    "(COMMANDS_LOST): as root, sysctl -w net.core.rmem_max=8388608\n",
                    prog, granted);
    }
    s->history = robot_history_create(256);
    if (!s->history)
        return -ENOMEM;
    if (s->cfg.left[0]) {
        camera_config_t cc;
        camera_config_default(&cc);
        cc.width = (uint32_t)s->cfg.width;
        cc.height = (uint32_t)s->cfg.height;
        cc.fps = (uint32_t)s->cfg.fps;
        cc.buffers = (uint32_t)s->cfg.buffers;
        if (s->cfg.fourcc)
            cc.fourcc[0] = s->cfg.fourcc, cc.fourcc[1] = 0;
        const char *names[2] = {"left", "right"};
        const char *specs[2] = {s->cfg.left, s->cfg.right};
        for (int i = 0; i < 2; i++) {
            s->cam[i] = camera_create(names[i], specs[i], &cc, err, sizeof err);
            if (!s->cam[i]) {
                fprintf(stderr, "%s: %s\n", prog, err);
                return -ENODEV;
            }
        }
        /* Said once, at start: the one place that knows the frame size. */
        camera_format_t fl, fr;
        camera_get_format(s->cam[0], &fl);
        camera_get_format(s->cam[1], &fr);
        char advice[400] = "";
        /* Compressed pairs are a fraction of the buffer size the driver
         * reports (an upper bound), so only raw pairs get this advice. */
        int compressed =
            s->cfg.jpeg || fl.fourcc == V4L2_PIX_FMT_MJPEG || fl.fourcc == V4L2_PIX_FMT_JPEG;
        if (!compressed)
            lcm_buffer_advice(s->cfg.lcm, fl.frame_bytes + fr.frame_bytes, -1, advice,
                              sizeof advice);
        if (advice[0])
            fprintf(stderr, "%s: warning: %s\n", prog, advice);
        s->encoder = encoder_create(s->cfg.jpeg ? ENCODING_JPEG : ENCODING_RAW, s->cfg.jpeg_quality,
                                    err, sizeof err);
        if (!s->encoder) {
            fprintf(stderr, "%s: %s\n", prog, err);
            return -EINVAL;
        }
        stereo_config_t sc;
        stereo_config_default(&sc);
        sc.tolerance_us = s->cfg.pair_tolerance_us;
        s->stereo = stereo_capture_create(s->cam[0], s->cam[1], &sc, err, sizeof err);
        if (!s->stereo) {
            fprintf(stderr, "%s: stereo capture: %s\n", prog, err);
            return -ENODEV;
        }
    }
    return 0;
}

static int start_threads(server_t *s)
{
    int rc;
    if (s->stereo) {
        if ((rc = pthread_create(&s->publisher_thread, NULL, publisher_main, s)))
            return -rc;
        s->publisher_started = 1;
    }
    if (s->robot) {
        if ((rc = pthread_create(&s->robot_thread, NULL, robot_main, s)))
            return -rc;
        s->robot_started = 1;
    }
    if (s->control && (rc = control_start(s->control)) < 0)
        return rc;
    return 0;
}

/* Where the clock pings are read: off control's inbound socket (its
 * receive thread answers them), else off a socket of the main thread's own
 * (no LCM handle: it would read every datagram on the group in a thread
 * of its own), else (memq://) through LCM. */
static int wire_clock(server_t *s)
{
    if (s->control && control_take_clock(s->control, s->clock))
        return 0;
    static const char *const ch[] = {TARS_CHANNEL_CLOCK_PING};
    char err[256];
    s->clock_rx = cmd_rx_open(s->cfg.lcm[0] ? s->cfg.lcm : NULL, ch, 1, err, sizeof err);
    if (s->clock_rx) {
        cmd_rx_set_rcvbuf(s->clock_rx, 2 * 1024 * 1024); /* a lost ping is only a ping */
        return 0;
    }
    if (err[0]) {
        fprintf(stderr, "%s: %s\n", prog, err);
        return -EINVAL;
    }
    if (clock_pong_subscribe(s->clock, s->clock_lcm) < 0) {
        fprintf(stderr, "%s: LCM: cannot subscribe to %s\n", prog, TARS_CHANNEL_CLOCK_PING);
        return -EINVAL;
    }
    s->clock_via_lcm = 1;
    return 0;
}

static void on_clock_bytes(int channel, const uint8_t *payload, size_t len, void *user)
{
    (void)channel;
    clock_pong_on_bytes(user, payload, len);
}

static void shutdown_server(server_t *s)
{
    atomic_store(&s->stop, 1);
    if (s->robot_stop_fd >= 0) {
        uint64_t one = 1;
        if (write(s->robot_stop_fd, &one, sizeof one) < 0) { /* thread also polls the flag */
        }
    }
    if (s->stereo)
        stereo_capture_stop(s->stereo);
    if (s->publisher_started)
        pthread_join(s->publisher_thread, NULL);
    if (s->robot_started)
        pthread_join(s->robot_thread, NULL);
    control_destroy(s->control); /* before the link: it may send a last STOP */
    stereo_capture_destroy(s->stereo);
    camera_destroy(s->cam[0]);
    camera_destroy(s->cam[1]);
    robot_link_destroy(s->robot);
    master_pub_destroy(s->master);
    robot_history_destroy(s->history);
    encoder_destroy(s->encoder);
    cmd_rx_close(s->clock_rx);
    clock_pong_destroy(s->clock);
    if (s->clock_lcm)
        lcm_destroy(s->clock_lcm);
    if (s->robot_stop_fd >= 0)
        close(s->robot_stop_fd);
    if (s->ctl_lcm)
        lcm_destroy(s->ctl_lcm);
    if (s->lcm)
        lcm_destroy(s->lcm);
}

/* A fault line while TARS_COMMAND's socket overflows (the kernel dropped
 * datagrams since the last status) or arrives faster than any client
 * sends (docs/safety.md "Floods"): the operator sees why a plan aborted. */
static void command_flood_fault(control_t *c, status_state_t *st, uint64_t *drops_before)
{
    control_cmd_stats_t cs;
    control_cmd_stats(c, &cs);
    st->control_fault[0] = '\0';
    if (cs.have_socket && (cs.kernel_drops > *drops_before || cs.rate > 10000))
        snprintf(st->control_fault, sizeof st->control_fault,
                 "TARS_COMMAND flooded: %llu datagrams/s, %llu dropped by the kernel since "
                 "start (a plan is aborted when any is dropped)",
                 (unsigned long long)cs.rate, (unsigned long long)cs.kernel_drops);
    *drops_before = cs.kernel_drops;
}

/* Main thread: wait for SIGINT/SIGTERM, publish TARS_STATUS on a timer. */
static int run(server_t *s, int sig_fd)
{
    int tfd = timerfd_create(CLOCK_MONOTONIC, TFD_CLOEXEC);
    if (tfd < 0)
        return -errno;
    long period_ns = (long)(1e9 / s->cfg.status_hz);
    struct itimerspec its = {.it_interval = {period_ns / 1000000000, period_ns % 1000000000},
                             .it_value = {period_ns / 1000000000, period_ns % 1000000000}};
    timerfd_settime(tfd, 0, &its, NULL);
    /* systemd's watchdog (WatchdogSec): WATCHDOG=1 at half its period from
     * this loop, so a main thread that hangs is restarted. */
    int64_t wd_us = sd_watchdog_usec() / 2;
    int wfd = wd_us > 0 ? timerfd_create(CLOCK_MONOTONIC, TFD_CLOEXEC) : -1;
    if (wfd >= 0) {
        struct itimerspec w = {.it_interval = {wd_us / 1000000, (wd_us % 1000000) * 1000},
                               .it_value = {wd_us / 1000000, (wd_us % 1000000) * 1000}};
        timerfd_settime(wfd, 0, &w, NULL);
    }
    /* Clock pings are answered here at once (microseconds each). */
    struct pollfd fds[4] = {{.fd = sig_fd, .events = POLLIN},
                            {.fd = tfd, .events = POLLIN},
                            {.fd = wfd, .events = POLLIN},
                            {.fd = s->clock_rx        ? cmd_rx_fd(s->clock_rx)
                                   : s->clock_via_lcm ? lcm_get_fileno(s->clock_lcm)
                                                      : -1,
                             .events = POLLIN}};
    sd_notify_send("READY=1");
    status_state_t st;
    status_state_init(&st);
    uint64_t cmd_drops = 0;
    for (;;) {
        if (poll(fds, 4, -1) < 0) {
            if (errno == EINTR)
                continue;
            break;
        }
        if (fds[0].revents) {
            struct signalfd_siginfo si;
            if (read(sig_fd, &si, sizeof si) == sizeof si)
                fprintf(stderr, "%s: %s, shutting down\n", prog, strsignal((int)si.ssi_signo));
            break;
        }
        if (fds[2].revents) {
            uint64_t ticks;
            if (read(wfd, &ticks, sizeof ticks) < 0) { /* spurious wake-up */
            }
            sd_notify_send("WATCHDOG=1");
        }
        if ((fds[3].revents & POLLIN) && s->clock_rx &&
            cmd_rx_drain(s->clock_rx, 256, on_clock_bytes, NULL, s->clock) < 0)
            fprintf(stderr, "%s: receiving clock pings failed\n", prog);
        if ((fds[3].revents & POLLIN) && s->clock_via_lcm && lcm_handle(s->clock_lcm) < 0)
            fprintf(stderr, "%s: LCM: receiving clock pings failed\n", prog);
        if (fds[1].revents) {
            uint64_t ticks;
            if (read(tfd, &ticks, sizeof ticks) < 0) { /* spurious wake-up */
            }
            robot_status_view_t rv = {.link = atomic_load(&s->robot_link),
                                      .reconnects = atomic_load(&s->robot_reopens),
                                      .gone_errno = atomic_load(&s->robot_gone),
                                      .gone_op = atomic_load(&s->robot_gone_op),
                                      .reopening = atomic_load(&s->robot_reopening),
                                      .spec = s->cfg.robot};
            uint64_t auth[AUTH_NUM_CODES];
            control_counts(s->control, auth);
            exec_lease_t lease;
            if (s->control)
                control_lease(s->control, &lease);
            command_flood_fault(s->control, &st, &cmd_drops);
            publish_status(s->lcm, &st, tars_mono_us() - s->start_us, s->cam, s->stereo,
                           s->robot ? &rv : NULL, s->master ? master_pub_link(s->master) : -1,
                           atomic_load(&s->published), s->control ? auth : NULL,
                           s->control ? &lease : NULL);
        }
    }
    sd_notify_send("STOPPING=1");
    close(tfd);
    if (wfd >= 0)
        close(wfd);
    return 0;
}

int main(int argc, char **argv)
{
    server_t s;
    memset(&s, 0, sizeof s);
    s.robot_stop_fd = -1;
    atomic_store(&s.robot_link, -1);
    s.start_us = tars_mono_us();
    if (parse_args(&s, argc, argv))
        return 2;

    /* Block the signals in every thread; the main thread reads them from a
     * signalfd, so no work runs in a handler. */
    sigset_t mask;
    sigemptyset(&mask);
    sigaddset(&mask, SIGINT);
    sigaddset(&mask, SIGTERM);
    sigaddset(&mask, SIGPIPE);
    pthread_sigmask(SIG_BLOCK, &mask, NULL);
    sigdelset(&mask, SIGPIPE);
    int sig_fd = signalfd(-1, &mask, SFD_CLOEXEC);
    s.robot_stop_fd = eventfd(0, EFD_CLOEXEC);
    if (sig_fd < 0 || s.robot_stop_fd < 0) {
        fprintf(stderr, "%s: signalfd/eventfd: %s\n", prog, strerror(errno));
        return 1;
    }

    int rc = open_devices(&s);
    if (rc == 0)
        rc = wire_clock(&s);
    if (rc == 0 && (rc = start_threads(&s)) < 0)
        fprintf(stderr, "%s: threads: %s\n", prog, strerror(-rc));
    if (rc == 0) {
        fprintf(stderr, "%s: running: cameras %s %s, robot %s, LCM %s, plan execution %s\n", prog,
                s.cfg.left[0] ? s.cfg.left : "-", s.cfg.right[0] ? s.cfg.right : "-",
                s.cfg.robot[0] ? s.cfg.robot : "-", s.cfg.lcm[0] ? s.cfg.lcm : "(default)",
                s.control ? "on" : "off (no --key)");
        if (s.master)
            fprintf(stderr, "%s: master arm %s\n", prog, s.cfg.master);
        rc = run(&s, sig_fd);
    }
    shutdown_server(&s);
    close(sig_fd);
    /* -EINVAL: the configuration (a URL, an option); -EACCES: a key file
     * (docs/server.md): both are the user's to fix, exit 2. */
    return rc == 0 ? 0 : rc == -EINVAL || rc == -EACCES ? 2 : 1;
}
