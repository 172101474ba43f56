/* tars-puma-emu: a PUMA 560 controller on a pseudo-terminal, speaking the
 * TARS serial wire protocol (docs/serial_protocol.md). The host opens the
 * printed /dev/pts/N exactly as it would open /dev/ttyUSB0.
 *
 * This file: main() and one poll loop over the signalfd, the pty master
 * (while a host holds the slave), the control socket, and an absolute
 * CLOCK_MONOTONIC deadline for the next STATE frame or delayed byte. Every
 * byte between the pty and the frame codec passes the injected line faults
 * (line_faults.h) in both directions; the controller itself is emu_ctrl.c. */
#include "emu.h"
#include "tars_time.h"
#include "pty.h"

#include <errno.h>
#include <poll.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <sys/signalfd.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

/* ---- the line: frames out ----------------------------------------------- */

/* Bytes that made it through the cable land in the pty. */
static void line_write(emu_t *e, const uint8_t *b, size_t n)
{
    uint8_t buf[LINE_CHUNK_MAX + 1];
    size_t off = 0;
    if (!e->connected || n == 0)
        return; /* nobody listening: stale frames would greet the next host */
    if (e->need_delim)
        buf[off++] = 0;
    memcpy(buf + off, b, n);
    n += off;
    ssize_t w;
    do
        w = write(e->master, buf, n);
    while (w < 0 && errno == EINTR);
    /* A host that stops reading fills the pty buffer: drop frames like a UART
     * with nobody listening would, and resynchronise the receiver with a
     * leading delimiter if only part of a frame got through. */
    if (w < 0) {
        e->n.tx_dropped++;
        e->need_delim = false;
    } else {
        e->need_delim = (size_t)w < n;
        if (e->need_delim)
            e->n.tx_dropped++;
    }
}

void emu_send(emu_t *e, wire_msg_t *m)
{
    uint8_t frame[WIRE_MAX_FRAME];
    size_t n;
    if (!e->connected)
        return;
    m->seq = e->tx_seq++;
    if (wire_encode(m, frame, sizeof(frame), &n) < 0)
        return;
    e->n.tx_frames++;
    if (e->cut) {
        e->n.tx_cut_bytes += n;
        return;
    }
    n = line_mangle(&e->tx, frame, n);
    if (e->tx_pieces > 1) {
        /* Pieces 0.3 ms apart; the delay line is a FIFO, so the bytes
         * keep their order whatever the frame rate. */
        size_t per = (n + (size_t)e->tx_pieces - 1) / (size_t)e->tx_pieces;
        for (size_t off = 0, k = 0; off < n; off += per, k++)
            line_push(&e->tx, e->now_us + e->tx.latency_us + (int64_t)k * 300, frame + off,
                      n - off < per ? n - off : per);
    } else if (e->tx.latency_us > 0) {
        line_push(&e->tx, e->now_us + e->tx.latency_us, frame, n);
    } else {
        line_write(e, frame, n);
    }
}

/* ---- the line: bytes in ---------------------------------------------------- */

static void decode(emu_t *e, const uint8_t *buf, size_t n)
{
    size_t off = 0, used;
    wire_msg_t m;
    while (off < n) {
        if (wire_decoder_feed(&e->dec, buf + off, n - off, &used, &m) == 1)
            emu_on_msg(e, &m);
        off += used;
    }
}

static void on_readable(emu_t *e)
{
    uint8_t buf[LINE_CHUNK_MAX];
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
        if (e->cut) {
            /* The host's bytes go into a cable that ends nowhere. Reading
             * them keeps the host's writes from blocking, as on a real
             * port, where a cut line does not push back either. */
            e->n.rx_cut_bytes += (uint64_t)n;
            continue;
        }
        size_t k = line_mangle(&e->rx, buf, (size_t)n);
        if (e->rx.latency_us > 0)
            line_push(&e->rx, e->now_us + e->rx.latency_us, buf, k);
        else
            decode(e, buf, k);
    }
}

/* Delivers delayed bytes whose time has come, both directions. */
static void deliver_due(emu_t *e)
{
    uint8_t buf[LINE_CHUNK_MAX];
    size_t k;
    while ((k = line_pop_due(&e->rx, e->now_us, buf, sizeof(buf))) > 0)
        decode(e, buf, k);
    while ((k = line_pop_due(&e->tx, e->now_us, buf, sizeof(buf))) > 0)
        line_write(e, buf, k);
}

/* ---- signals and the peer ----------------------------------------------------- */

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
        if (si.ssi_signo == SIGUSR1)
            emu_set_estop(e, !e->estop);
        else
            run = false;
    }
    return run;
}

static void check_peer(emu_t *e)
{
    if (e->connected || e->master < 0 || !pty_peer_present(e->master))
        return;
    /* A (re)opened slave: restore raw mode in case the last host changed it,
     * and start decoding from a clean frame boundary. Bytes still in the
     * delay lines belonged to the previous host. */
    pty_make_raw(e->master);
    wire_decoder_reset(&e->dec);
    line_flush(&e->tx);
    line_flush(&e->rx);
    emu_session_reset(e);
    e->need_delim = true;
    e->connected = true;
}

/* ---- main loop ------------------------------------------------------------------ */

static int64_t min64(int64_t a, int64_t b)
{
    return a < b ? a : b;
}

static int run(emu_t *e, int sfd)
{
    const int64_t period = 1000000 / e->rate_hz;
    int64_t next = tars_mono_us() + period;
    for (;;) {
        struct pollfd p[2 + 1 + CTL_MAX_CLIENTS];
        int np = 0, i_master = -1;
        p[np++] = (struct pollfd){.fd = sfd, .events = POLLIN};
        if (e->connected) {
            i_master = np;
            p[np++] = (struct pollfd){.fd = e->master, .events = POLLIN};
        }
        int i_ctl = np;
        np += ctl_pollfds(&e->ctl, p + np, 1 + CTL_MAX_CLIENTS);
        int64_t due = min64(next, min64(line_next_due(&e->tx), line_next_due(&e->rx)));
        int64_t wait = due - tars_mono_us();
        if (wait < 0)
            wait = 0;
        struct timespec to = {.tv_sec = wait / 1000000, .tv_nsec = (wait % 1000000) * 1000};
        int n = ppoll(p, (nfds_t)np, &to, NULL);
        if (n < 0 && errno != EINTR) {
            fprintf(stderr, PROG ": ppoll: %s\n", strerror(errno));
            return 1;
        }
        e->now_us = tars_mono_us();
        if (n > 0 && (p[0].revents & POLLIN) && !on_signals(e, sfd))
            return 0;
        if (n > 0 && i_master >= 0 && e->connected) {
            if (p[i_master].revents & POLLIN)
                on_readable(e);
            else if (p[i_master].revents & (POLLHUP | POLLERR))
                e->connected = false;
        }
        if (n > 0)
            ctl_service(&e->ctl, p + i_ctl, np - i_ctl, emu_control_cmd, e);
        deliver_due(e);
        if (e->now_us >= next) {
            check_peer(e);
            emu_simulate(e);
            if (e->truth) {
                struct tars_truth_sample t = {.t_us = e->now_us, .gripper = e->gripper};
                memcpy(t.q, e->servo.q, sizeof t.q);
                tars_truth_ring_write(e->truth, &t);
            }
            emu_send_state(e);
            next += period;
            /* After a stall (SIGSTOP, overload) skip the missed ticks instead
             * of bursting them: a late state is worth less than a fresh one. */
            if (next <= e->now_us)
                next = e->now_us + period;
        }
    }
}

static int make_link(const emu_t *e)
{
    struct stat st;
    /* Replace a stale symlink from a crashed run, never a real file. */
    if (lstat(e->link_path, &st) == 0 && S_ISLNK(st.st_mode))
        unlink(e->link_path);
    if (symlink(e->slave, e->link_path) < 0) {
        fprintf(stderr, PROG ": --link %s: symlink: %s\n", e->link_path, strerror(errno));
        return -1;
    }
    return 0;
}

static void remove_link(const emu_t *e)
{
    char target[sizeof(e->slave)];
    ssize_t n = readlink(e->link_path, target, sizeof(target) - 1);
    if (n >= 0 && (target[n] = '\0', strcmp(target, e->slave) == 0))
        unlink(e->link_path);
}

/* The USB-serial adapter pulled out and put back: the controller keeps
 * running (its watchdog holds the arm when setpoints stop), but the host's
 * tty hangs up and its device node disappears until the adapter is back,
 * then reappears under the same name (udev's /dev/serial/by-id link; here
 * the --link symlink) on a new tty. */
int emu_set_unplugged(emu_t *e, bool on, const char **what)
{
    if (on == e->unplugged)
        return 0;
    if (on) {
        if (e->link_path)
            remove_link(e);
        close(e->master);
        e->master = -1;
        e->connected = false;
        line_flush(&e->tx);
        line_flush(&e->rx);
        e->unplugged = true;
        emu_log_event(e, "unplug on");
        return 0;
    }
    int fd = pty_open(e->slave, sizeof(e->slave), what);
    if (fd < 0)
        return fd;
    e->master = fd;
    if (e->link_path && make_link(e) < 0) {
        *what = "symlink";
        return -EIO;
    }
    e->unplugged = false;
    printf("pty %s\n", e->slave);
    fflush(stdout);
    emu_log_event(e, "unplug off");
    return 0;
}

int main(int argc, char **argv)
{
    static emu_t e; /* large (delay queues are separate); static keeps it off the stack */
    const char *what = "";
    int rc = 1, sfd;
    ctl_init(&e.ctl);
    servo_puma560_limits(&e.lim);
    if (line_dir_init(&e.tx, 0) < 0 || line_dir_init(&e.rx, 0) < 0) {
        fprintf(stderr, PROG ": delay queues: %s\n", strerror(ENOMEM));
        return 1;
    }
    if (emu_parse_args(&e, argc, argv) < 0)
        return 2;
    /* Independent noise per direction, reproducible from --seed. */
    e.tx.rng = e.seed * 2 + 0x5DEECE66Dull;
    e.rx.rng = e.seed * 2 + 1 + 0xB5297A4Dull;
    servo_init(&e.servo, e.start);
    if (e.stuck_joint)
        e.servo.stuck[e.stuck_joint - 1] = true;
    wire_decoder_init(&e.dec, e.dec_buf, sizeof(e.dec_buf));
    e.t0_us = e.sim_us = e.now_us = tars_mono_us();
    if (e.truth_name) {
        char why[256];
        e.truth = tars_truth_ring_create(e.truth_name, why, sizeof why);
        if (!e.truth) {
            fprintf(stderr, PROG ": --truth: %s\n", why);
            return 1;
        }
    }

    if (e.log_path) {
        e.log = fopen(e.log_path, "w");
        if (!e.log) {
            fprintf(stderr, PROG ": --log %s: %s\n", e.log_path, strerror(errno));
            return 1;
        }
        fprintf(e.log, "# " PROG " ground truth, CLOCK_MONOTONIC us, angles in urad\n");
        fflush(e.log);
    }
    sfd = make_signalfd();
    if (sfd < 0) {
        fprintf(stderr, PROG ": signalfd: %s\n", strerror(errno));
        goto out_log;
    }
    if (e.ctl_path && (rc = ctl_open(&e.ctl, e.ctl_path, &what)) < 0) {
        fprintf(stderr, PROG ": --control %s: %s: %s\n", e.ctl_path, what, strerror(-rc));
        rc = 1;
        goto out_sfd;
    }
    rc = 1;
    e.master = pty_open(e.slave, sizeof(e.slave), &what);
    if (e.master < 0) {
        fprintf(stderr, PROG ": %s: %s\n", what, strerror(-e.master));
        goto out_ctl;
    }
    if (e.link_path && make_link(&e) < 0)
        goto out_master;
    printf("pty %s\n", e.slave);
    fflush(stdout);
    rc = run(&e, sfd);
    if (e.link_path && !e.unplugged)
        remove_link(&e);
out_master:
    if (e.master >= 0)
        close(e.master);
out_ctl:
    ctl_close(&e.ctl);
out_sfd:
    close(sfd);
out_log:
    if (e.log)
        fclose(e.log);
    line_dir_free(&e.tx);
    line_dir_free(&e.rx);
    tars_truth_ring_destroy(e.truth);
    return rc;
}
