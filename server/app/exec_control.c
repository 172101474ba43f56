/* tars-server's control path: receive thread, authentication, executor glue
 * and the robot commands it produces. See control.h for the threads. */
#include "exec_control.h"
#include "tars_time.h"

#include <errno.h>
#include <poll.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "auth_log.h"
#include "cmd_rx.h"
#include "rt_sched.h"
#include "stream.h"
#include "tars_plan_status_t.h"

#define COALESCE_AT 64 /* datagrams in one drain: a flood (receive_main) */
/* The longest TARS_PLAN the inbound socket reassembles: AUTH_PLAN_MAX_POINTS
 * points of up to 16 joints (a time, the joints and the gripper, 8 bytes
 * each), with room for the signature and header. A longer one could only
 * be refused by the executor (no arm here has more joints). */
#define PLAN_MAX_JOINTS 16
#define PLAN_MAX_BYTES ((size_t)AUTH_PLAN_MAX_POINTS * 8u * (2u + PLAN_MAX_JOINTS) + 1024u)
#define NOTES_PER_SECOND 20 /* log lines of the executor; the rest are counted */

struct control {
    lcm_t *pub;
    lcm_t *rx;           /* only without an inbound socket (memq://): every channel through LCM */
    cmd_rx_t *cmd;       /* the inbound socket (udpm:// URLs): cmd_rx.h, rx_channels */
    clock_pong_t *clock; /* answers the TARS_CLOCK_PING the socket reads (control_take_clock) */
    uint64_t cmd_drops_seen; /* receive thread: kernel drops already acted on */
    int64_t rate_window_us;  /* receive thread: the arrival rate's window */
    uint64_t rate_window_n;
    _Atomic uint64_t cmd_rate; /* datagrams/s on the cmd socket, last full second */
    robot_link_t *link;
    auth_verifier_t *ver; /* receive thread only, once started */
    auth_log_t auth_log;  /* receive thread only */
    exec_t *x;
    stream_t *s;          /* direct teleoperation (stream.h): exclusive with plans */
    stream_config_t scfg; /* what s was made with */

    pthread_mutex_t mu; /* executor, link, latest, the fields below */
    robot_state_t latest;
    int have_latest;
    int stop_pending; /* a STOP the tty could not take yet: resend first */
    /* An ENABLE asked for while a STOP was outstanding (or refused by the
     * tty): sent right after that STOP, so a session or plan that counts
     * the controller as armed never streams setpoints to a stopped one. */
    int enable_pending;
    int64_t note_window_us;
    int note_lines;
    uint64_t notes_suppressed;
    int logged_state;
    int64_t logged_plan;
    char run_sender[AUTH_SENDER_MAX + 1]; /* the request of the accepted/running plan */
    int64_t run_counter;
    int64_t status_seq; /* last sequence number handed out (under mu) */

    /* Statuses leave in sequence order: the robot thread's tick must not
     * publish EXECUTING before the receive thread's ACCEPTED. */
    pthread_mutex_t pub_mu;
    pthread_cond_t pub_cv;
    int64_t published_seq;

    pthread_t thread;
    int started;
    atomic_int quit;
    /* The verifier's counts, copied after each datagram by the receive
     * thread (the verifier is that thread's) for TARS_STATUS. */
    _Atomic uint64_t counts[AUTH_NUM_CODES];
};

static void copy_counts(control_t *c)
{
    uint64_t n[AUTH_NUM_CODES];
    auth_verifier_counts(c->ver, n);
    for (int i = 0; i < AUTH_NUM_CODES; i++)
        atomic_store_explicit(&c->counts[i], n[i], memory_order_relaxed);
}

void control_counts(control_t *c, uint64_t out[AUTH_NUM_CODES])
{
    for (int i = 0; i < AUTH_NUM_CODES; i++)
        out[i] = c ? atomic_load_explicit(&c->counts[i], memory_order_relaxed) : 0;
    if (c && c->cmd) {
        /* what the inbound socket refused (oversize, fragments, unfinished
         * plans) never reached the verifier */
        cmd_rx_stats_t st;
        cmd_rx_stats(c->cmd, &st);
        out[AUTH_MALFORMED] += st.malformed + st.incomplete;
    }
}

void control_cmd_stats(control_t *c, control_cmd_stats_t *out)
{
    memset(out, 0, sizeof *out);
    if (!c || !c->cmd)
        return;
    cmd_rx_stats_t st;
    cmd_rx_stats(c->cmd, &st);
    out->have_socket = 1;
    out->datagrams = st.datagrams;
    out->kernel_drops = st.kernel_drops;
    out->rate = atomic_load(&c->cmd_rate);
    out->rcvbuf_bytes = st.rcvbuf_bytes;
}

/* ------------------------------------------------------------ outputs */

static void add_note(control_t *c, control_pending_t *p, const char *line, int64_t now_us)
{
    if (now_us - c->note_window_us >= 1000000) {
        c->note_window_us = now_us;
        c->note_lines = 0;
    }
    if (c->note_lines >= NOTES_PER_SECOND || p->n_notes >= 4) {
        c->notes_suppressed++;
        return;
    }
    c->note_lines++;
    char *dst = p->notes[p->n_notes++];
    if (c->notes_suppressed) {
        snprintf(dst, sizeof p->notes[0], "%s (%llu similar suppressed)", line,
                 (unsigned long long)c->notes_suppressed);
        c->notes_suppressed = 0;
    } else {
        snprintf(dst, sizeof p->notes[0], "%s", line);
    }
}

/* Lock held. The order is the executor's contract: STOP, DISABLE, ENABLE,
 * setpoint. A STOP the tty refuses (-EAGAIN: output buffer full) is retried
 * before anything else on every later call until it is on the wire. */
static void apply_out(control_t *c, const exec_out_t *o, control_pending_t *p, int64_t now_us,
                      bool from_stream)
{
    char line[384];
    if (o->stop) {
        c->stop_pending = 1;
        /* Whoever asked, both executors learn of it: the next plan or
         * session re-arms, and a running session never outlives it. */
        exec_note_stop(c->x);
        stream_note_stop(c->s);
        c->enable_pending = 0;
    }
    if (c->stop_pending) {
        int rc = robot_link_send_stop(c->link);
        if (rc == 0) {
            c->stop_pending = 0;
        } else {
            snprintf(line, sizeof line, "robot %s: send STOP: %s (retrying)",
                     robot_link_name(c->link), strerror(-rc));
            add_note(c, p, line, now_us);
        }
    }
    if (o->disable) {
        robot_link_send_enable(c->link, false);
        c->enable_pending = 0;
    }
    if (o->enable)
        c->enable_pending = 1;
    if (c->enable_pending && !c->stop_pending && robot_link_send_enable(c->link, true) == 0)
        c->enable_pending = 0;
    /* Setpoints only when no STOP is outstanding: a STOP that did not make
     * it out must not be overtaken by motion. -EAGAIN: the next supersedes. */
    if (o->setpoint && !c->stop_pending)
        robot_link_send_setpoint(c->link, o->q, o->gripper);
    if (o->status && p->n_status < 4) {
        /* A status answers the plan request being handled (its rejection or
         * acceptance), else the request of the plan that runs. */
        int i = p->n_status++;
        p->status[i] = o->st;
        p->seq[i] = ++c->status_seq;
        if (p->request && o->st.state == EXEC_ACCEPTED) {
            snprintf(c->run_sender, sizeof c->run_sender, "%s", p->request->sender);
            c->run_counter = p->request->counter;
        }
        snprintf(p->sender[i], sizeof p->sender[i], "%s",
                 p->request    ? p->request->sender
                 : from_stream ? o->st.sender
                               : c->run_sender);
        p->counter[i] = p->request ? p->request->counter : from_stream ? 0 : c->run_counter;
    }
    if (o->note[0]) {
        add_note(c, p, o->note, now_us);
    } else if (o->status && (o->st.state != c->logged_state || o->st.plan_id != c->logged_plan)) {
        snprintf(line, sizeof line, "exec: plan %lld %s: %s", (long long)o->st.plan_id,
                 exec_state_name(o->st.state), o->st.reason);
        add_note(c, p, line, now_us);
    }
    if (o->status) {
        c->logged_state = o->st.state;
        c->logged_plan = o->st.plan_id;
    }
}

static void apply_locked(control_t *c, const exec_out_t *o, control_pending_t *p, int64_t now_us)
{
    apply_out(c, o, p, now_us, false);
}

void control_flush(control_t *c, control_pending_t *p)
{
    if (!c)
        return;
    pthread_mutex_lock(&c->pub_mu);
    if (p->n_status) {
        /* Wait for the statuses numbered before ours (another thread took
         * them under mu and is publishing); bounded, in case one is lost. */
        struct timespec dl;
        clock_gettime(CLOCK_MONOTONIC, &dl);
        dl.tv_nsec += 100 * 1000 * 1000;
        if (dl.tv_nsec >= 1000000000) {
            dl.tv_sec++;
            dl.tv_nsec -= 1000000000;
        }
        while (c->published_seq < p->seq[0] - 1 &&
               pthread_cond_timedwait(&c->pub_cv, &c->pub_mu, &dl) == 0) {
        }
    }
    for (int i = 0; i < p->n_status; i++) {
        const exec_status_t *s = &p->status[i];
        tars_plan_status_t m;
        memset(&m, 0, sizeof m);
        m.utime = tars_wall_us();
        m.plan_id = s->plan_id;
        memcpy(m.plan_hash, s->plan_hash, 32);
        m.state = s->state;
        m.reason_code = s->reason_code;
        m.reason = (char *)s->reason;
        m.waypoint = s->waypoint;
        m.progress = s->progress;
        m.seq = p->seq[i];
        m.request_sender = p->sender[i];
        m.request_counter = p->counter[i];
        if (tars_plan_status_t_publish(c->pub, TARS_CHANNEL_PLAN_STATUS, &m) < 0)
            fprintf(stderr, "tars-server: publish " TARS_CHANNEL_PLAN_STATUS ": failed\n");
        if (p->seq[i] > c->published_seq)
            c->published_seq = p->seq[i];
    }
    pthread_cond_broadcast(&c->pub_cv);
    pthread_mutex_unlock(&c->pub_mu);
    for (int i = 0; i < p->n_notes; i++)
        fprintf(stderr, "tars-server: %s\n", p->notes[i]);
    p->n_status = p->n_notes = 0;
}

void control_lock(control_t *c)
{
    if (c)
        pthread_mutex_lock(&c->mu);
}

void control_unlock(control_t *c)
{
    if (c)
        pthread_mutex_unlock(&c->mu);
}

void control_robot_locked(control_t *c, const robot_state_t *states, int n, int link_state,
                          int64_t now_us, control_pending_t *pend)
{
    if (!c)
        return;
    if (n > 0) {
        c->latest = states[n - 1];
        c->have_latest = 1;
    }
    exec_out_t out;
    exec_on_link(c->x, link_state, now_us, &out);
    apply_locked(c, &out, pend, now_us);
    exec_tick(c->x, now_us, c->have_latest ? &c->latest : NULL, &out);
    apply_locked(c, &out, pend, now_us);
    stream_on_link(c->s, link_state, now_us, &out);
    apply_out(c, &out, pend, now_us, true);
    stream_tick(c->s, now_us, c->have_latest ? &c->latest : NULL, &out);
    apply_out(c, &out, pend, now_us, true);
}

/* ------------------------------------------------------------ receive thread */

static void log_auth(control_t *c, const auth_result_t *why)
{
    char line[640];
    if (auth_log_refused(&c->auth_log, why, tars_mono_us(), line, sizeof line))
        fprintf(stderr, "tars-server: %s\n", line);
}

/* Raw handlers: the bytes are verified before anything decodes them (the
 * generated typed subscribe would decode first, trusting sizes in them). */
static void handle_plan(control_t *c, const char *channel, const void *data, size_t len)
{
    tars_plan_t msg;
    auth_result_t why;
    auth_code_t code = auth_open_plan(c->ver, channel, data, len, &msg, &why);
    copy_counts(c);
    if (code != AUTH_OK) {
        log_auth(c, &why);
        return;
    }
    /* Authentic: say who signed it, so a lab can tell operators (key ids)
     * apart in the log. Plans are rare; this is no flood. */
    fprintf(stderr, "tars-server: plan %lld from '%s', signed with key id %d\n",
            (long long)msg.plan_id, msg.sender, msg.key_id);
    control_pending_t pend = {.request = &msg};
    exec_out_t out;
    pthread_mutex_lock(&c->mu);
    int64_t now = tars_mono_us();
    if (!stream_refuse_plan(c->s, &msg, now, &out))
        exec_on_plan(c->x, &msg, now, c->have_latest ? &c->latest : NULL, &out);
    apply_locked(c, &out, &pend, now);
    pthread_mutex_unlock(&c->mu);
    tars_plan_t_decode_cleanup(&msg);
    control_flush(c, &pend);
}

static void on_plan(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    handle_plan(user, channel, rbuf->data, rbuf->data_size);
}

static void handle_command(control_t *c, const char *channel, const void *data, size_t len)
{
    tars_command_t msg;
    auth_result_t why;
    auth_code_t code = auth_open_command(c->ver, channel, data, len, &msg, &why);
    if (code != AUTH_OK) {
        log_auth(c, &why);
        return;
    }
    control_pending_t pend = {0};
    exec_out_t out;
    pthread_mutex_lock(&c->mu);
    int64_t now = tars_mono_us();
    /* ENABLE re-arms the controller where it is: never in the middle of a
     * teleoperation session, nor from anyone but the stream's lease holder
     * (DISABLE, a stop with brakes, is let through from anyone). */
    const char *holder = stream_lease_holder(c->s, now);
    if (msg.command == TARS_COMMAND_T_ENABLE &&
        (stream_active(c->s) || (holder && strcmp(holder, msg.sender) != 0))) {
        char line[256];
        snprintf(line, sizeof line, "exec: ENABLE from '%s' refused (LEASE_HELD): %s", msg.sender,
                 stream_active(c->s) ? "a teleoperation session is active"
                                     : "another sender holds the teleoperation lease");
        add_note(c, &pend, line, now);
    } else {
        exec_on_command(c->x, &msg, now, &out);
        apply_locked(c, &out, &pend, now);
    }
    stream_on_command(c->s, &msg, now, &out);
    apply_out(c, &out, &pend, now, true);
    pthread_mutex_unlock(&c->mu);
    tars_command_t_decode_cleanup(&msg);
    control_flush(c, &pend);
}

static bool plan_active(const exec_t *x)
{
    exec_state_t s = exec_state(x);
    return s == EXEC_ACCEPTED || s == EXEC_EXECUTING || s == EXEC_PAUSED;
}

static void handle_teleop(control_t *c, const char *channel, const void *data, size_t len)
{
    tars_teleop_t msg;
    auth_result_t why;
    auth_code_t code = auth_open_teleop(c->ver, channel, data, len, &msg, &why);
    if (code != AUTH_OK) {
        log_auth(c, &why);
        return;
    }
    control_pending_t pend = {0};
    exec_out_t out;
    pthread_mutex_lock(&c->mu);
    int64_t now = tars_mono_us();
    stream_on_target(c->s, &msg, now, tars_wall_us(), c->have_latest ? &c->latest : NULL,
                     exec_lease_holder(c->x, now), plan_active(c->x), &out);
    apply_out(c, &out, &pend, now, true);
    pthread_mutex_unlock(&c->mu);
    tars_teleop_t_decode_cleanup(&msg);
    control_flush(c, &pend);
}

static void on_teleop(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    control_t *c = user;
    handle_teleop(c, channel, rbuf->data, rbuf->data_size);
    copy_counts(c);
}

void control_lease(control_t *c, exec_lease_t *out)
{
    pthread_mutex_lock(&c->mu);
    const int64_t now = tars_mono_us();
    /* One control lease, kept in two places: a plan's holder in the
     * executor, a teleoperation session's in the stream. Each refuses the
     * other's requests from anyone but its holder (the handlers above), so
     * both are held only by one sender, one in its grace after the other:
     * publish the active one, else the one that lapses last. */
    exec_lease_t plan, tele;
    exec_lease(c->x, now, &plan);
    stream_lease(c->s, now, &tele);
    const bool use_tele =
        tele.holder[0] && (!plan.holder[0] || tele.expires_in_us < 0 ||
                           (plan.expires_in_us >= 0 && tele.expires_in_us > plan.expires_in_us));
    *out = use_tele ? tele : plan;
    pthread_mutex_unlock(&c->mu);
}

static void on_command(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    control_t *c = user;
    handle_command(c, channel, rbuf->data, rbuf->data_size);
    copy_counts(c);
}

/* The inbound socket's channels, in cmd_rx_open's order: everything the
 * server takes in, so that each datagram on the group is read once. */
enum { RX_COMMAND, RX_TELEOP, RX_PLAN, RX_CLOCK_PING, RX_CHANNELS };
static const char *const rx_channels[RX_CHANNELS] = {TARS_CHANNEL_COMMAND, TARS_CHANNEL_TELEOP,
                                                     TARS_CHANNEL_PLAN, TARS_CHANNEL_CLOCK_PING};

static void on_rx_bytes(int channel, const uint8_t *payload, size_t len, void *user)
{
    control_t *c = user;
    switch (channel) {
    case RX_COMMAND:
        handle_command(c, TARS_CHANNEL_COMMAND, payload, len);
        break;
    case RX_TELEOP:
        handle_teleop(c, TARS_CHANNEL_TELEOP, payload, len);
        break;
    case RX_PLAN:
        handle_plan(c, TARS_CHANNEL_PLAN, payload, len);
        break;
    default:
        if (c->clock)
            clock_pong_on_bytes(c->clock, payload, len);
        break;
    }
}

static void check_commands_lost(control_t *c, int64_t now);

/* A kernel drop, seen before the next datagram is handed over: act on it
 * first, so nothing that arrived after a lost STOP moves the arm. */
static void on_rx_lost(uint64_t n, void *user)
{
    (void)n;
    check_commands_lost(user, tars_mono_us());
}

/* Datagrams the kernel dropped on the control socket may have held a STOP
 * (or a teleoperation session's release), so neither a running plan nor a
 * session may go on (fail safe, and say why). */
static void check_commands_lost(control_t *c, int64_t now)
{
    cmd_rx_stats_t st;
    cmd_rx_stats(c->cmd, &st);
    if (now - c->rate_window_us >= 1000000) {
        uint64_t n = st.datagrams + st.kernel_drops;
        if (c->rate_window_us)
            atomic_store(&c->cmd_rate, (uint64_t)((double)(n - c->rate_window_n) * 1e6 /
                                                  (double)(now - c->rate_window_us)));
        c->rate_window_us = now;
        c->rate_window_n = n;
    }
    if (st.kernel_drops == c->cmd_drops_seen)
        return;
    uint64_t lost = st.kernel_drops - c->cmd_drops_seen;
    c->cmd_drops_seen = st.kernel_drops;
    /* The rate the reason names: the last full second's, or this part of a
     * second's when it is higher (a flood that began within the second). */
    uint64_t rate = atomic_load(&c->cmd_rate);
    if (now - c->rate_window_us >= 20000) {
        uint64_t partial = (uint64_t)((double)(st.datagrams + st.kernel_drops - c->rate_window_n) *
                                      1e6 / (double)(now - c->rate_window_us));
        if (partial > rate)
            rate = partial;
    }
    char why[320];
    snprintf(why, sizeof why,
             "the kernel dropped %llu datagrams on the inbound socket (" TARS_CHANNEL_COMMAND
             ", " TARS_CHANNEL_TELEOP ", " TARS_CHANNEL_PLAN "; receive buffer %d bytes full; "
             "%llu datagrams/s arriving): a STOP may be among them",
             (unsigned long long)lost, st.rcvbuf_bytes, (unsigned long long)rate);
    control_pending_t pend = {0};
    exec_out_t out;
    pthread_mutex_lock(&c->mu);
    exec_on_commands_lost(c->x, why, now, &out);
    apply_locked(c, &out, &pend, now);
    stream_on_commands_lost(c->s, why, now, &out);
    apply_out(c, &out, &pend, now, true);
    pthread_mutex_unlock(&c->mu);
    control_flush(c, &pend);
}

/* Reads the inbound socket (everything in arrival order) or, without one,
 * LCM's queues, until told to quit. */
static void *receive_main(void *arg)
{
    control_t *c = arg;
    pthread_setname_np(pthread_self(), "tars-control");
    int64_t last_err = 0;
    int rt = tars_thread_rt(TARS_RT_PRIO_CONTROL);
    if (rt < 0)
        fprintf(stderr, "tars-server: control thread: normal priority (SCHED_FIFO %d: %s)\n",
                TARS_RT_PRIO_CONTROL, strerror(-rt));
    while (!atomic_load(&c->quit)) {
        char line[384];
        while (auth_log_flush(&c->auth_log, tars_mono_us(), line, sizeof line))
            fprintf(stderr, "tars-server: %s\n", line);
        if (c->cmd) {
            struct pollfd fd = {.fd = cmd_rx_fd(c->cmd), .events = POLLIN};
            (void)poll(&fd, 1, 100);
            int got = cmd_rx_drain(c->cmd, 4096, on_rx_bytes, on_rx_lost, c);
            if (got < 0 && tars_mono_us() - last_err > 1000000) {
                fprintf(stderr,
                        "tars-server: inbound socket (" TARS_CHANNEL_COMMAND
                        ", " TARS_CHANNEL_TELEOP ", " TARS_CHANNEL_PLAN "): %s\n",
                        strerror(-got));
                last_err = tars_mono_us();
            }
            if (got > 0)
                copy_counts(c);
            check_commands_lost(c, tars_mono_us());
            /* A full batch means a flood: let 1 ms of it gather in the
             * buffer rather than wake (and, at real-time priority, preempt
             * everyone) per datagram. A STOP waits at most that long. */
            if (got >= COALESCE_AT) {
                struct timespec ts = {0, 1000 * 1000};
                nanosleep(&ts, NULL);
            }
        } else if (lcm_handle_timeout(c->rx, 100) < 0) {
            int64_t now = tars_mono_us();
            if (now - last_err > 1000000) {
                fprintf(stderr, "tars-server: LCM receive (TARS_PLAN, TARS_COMMAND, "
                                "TARS_TELEOP): lcm_handle failed\n");
                last_err = now;
            }
            struct timespec ts = {0, 10 * 1000 * 1000};
            nanosleep(&ts, NULL);
        }
    }
    return NULL;
}

/* ------------------------------------------------------------ life cycle */

control_t *control_create(lcm_t *pub, const char *lcm_url, robot_link_t *link,
                          const exec_config_t *cfg, char *err, size_t errlen)
{
    control_t *c = calloc(1, sizeof *c);
    if (!c) {
        snprintf(err, errlen, "control: out of memory");
        return NULL;
    }
    c->pub = pub;
    c->link = link;
    c->logged_state = -100;
    pthread_mutex_init(&c->mu, NULL);
    pthread_mutex_init(&c->pub_mu, NULL);
    pthread_condattr_t ca;
    pthread_condattr_init(&ca);
    pthread_condattr_setclock(&ca, CLOCK_MONOTONIC);
    pthread_cond_init(&c->pub_cv, &ca);
    pthread_condattr_destroy(&ca);
    auth_log_init(&c->auth_log);
    /* Everything the server takes in off one socket when the URL has one
     * (cmd_rx.h): commands not behind frames, plans and garbage in LCM's
     * queue, and each datagram on the group read once, not once per LCM
     * handle. Otherwise (memq://) through an LCM handle. */
    c->cmd = cmd_rx_open(lcm_url, rx_channels, RX_CHANNELS, err, errlen);
    if (!c->cmd && err[0])
        goto fail;
    if (c->cmd && cmd_rx_allow_large(c->cmd, RX_PLAN, PLAN_MAX_BYTES) < 0) {
        snprintf(err, errlen, "control: no memory for the " TARS_CHANNEL_PLAN " buffers");
        goto fail;
    }
    if (!c->cmd && !(c->rx = lcm_create(lcm_url && lcm_url[0] ? lcm_url : NULL))) {
        snprintf(err, errlen, "LCM URL '%s': cannot create the receiving handle",
                 lcm_url && lcm_url[0] ? lcm_url : "(default)");
        goto fail;
    }
    c->ver = auth_verifier_create(NULL);
    c->x = exec_create(cfg);
    /* The stream obeys the server's own envelope: the same robot model,
     * workspace box and heartbeat timeout as plans. */
    exec_config_t ecfg;
    if (cfg)
        ecfg = *cfg;
    else
        exec_config_default(&ecfg);
    stream_config_t scfg;
    stream_config_default(&scfg);
    scfg.model = ecfg.model;
    memcpy(scfg.workspace_min, ecfg.rules.workspace_min, sizeof scfg.workspace_min);
    memcpy(scfg.workspace_max, ecfg.rules.workspace_max, sizeof scfg.workspace_max);
    scfg.heartbeat_timeout_us = ecfg.heartbeat_timeout_us;
    scfg.state_timeout_us = ecfg.state_timeout_us;
    scfg.lease_grace_us = ecfg.lease_grace_us;
    scfg.following_error_rad = ecfg.following_error_rad;
    scfg.following_window_us = ecfg.following_window_us;
    c->scfg = scfg;
    c->s = stream_create(&scfg);
    if (!c->ver || !c->x || !c->s) {
        snprintf(err, errlen,
                 "control: cannot create the verifier/executor (config out of "
                 "range or no memory)");
        goto fail;
    }
    if (auth_verifier_add_channel(c->ver, TARS_CHANNEL_PLAN, auth_fingerprint_plan()) < 0 ||
        auth_verifier_add_channel(c->ver, TARS_CHANNEL_COMMAND, auth_fingerprint_command()) < 0 ||
        auth_verifier_add_channel(c->ver, TARS_CHANNEL_TELEOP, auth_fingerprint_teleop()) < 0) {
        snprintf(err, errlen, "control: cannot register the signed channels");
        goto fail;
    }
    return c;
fail:
    control_destroy(c);
    return NULL;
}

int control_add_key(control_t *c, const char *path, char *err, size_t errlen)
{
    auth_key_t key;
    char why[384];
    int rc = tars_key_load(path, &key, why, sizeof why);
    if (rc < 0) {
        snprintf(err, errlen, "--key %s", why);
        return rc;
    }
    rc = auth_verifier_add_key(c->ver, &key);
    tars_key_wipe(&key);
    if (rc == -EEXIST)
        snprintf(err, errlen, "--key %s: key id %d given twice", path, key.id);
    else if (rc < 0)
        snprintf(err, errlen, "--key %s: %s", path, strerror(-rc));
    return rc;
}

int control_take_clock(control_t *c, clock_pong_t *p)
{
    if (!c->cmd)
        return 0;
    c->clock = p;
    return 1;
}

int control_set_command_rcvbuf(control_t *c, int bytes)
{
    return c->cmd ? cmd_rx_set_rcvbuf(c->cmd, bytes) : 0;
}

int control_set_teleop_max_age_ms(control_t *c, int ms)
{
    if (ms < 1 || ms > 5000)
        return -EINVAL;
    /* Before start nothing has used the stream: make it again. */
    stream_config_t scfg = c->scfg;
    scfg.max_age_us = (int64_t)ms * 1000;
    stream_t *s = stream_create(&scfg);
    if (!s)
        return -ENOMEM;
    stream_destroy(c->s);
    c->s = s;
    c->scfg = scfg;
    return 0;
}

int control_start(control_t *c)
{
    if (c->rx && (!lcm_subscribe(c->rx, TARS_CHANNEL_PLAN, on_plan, c) ||
                  !lcm_subscribe(c->rx, TARS_CHANNEL_COMMAND, on_command, c) ||
                  !lcm_subscribe(c->rx, TARS_CHANNEL_TELEOP, on_teleop, c)))
        return -ENOMEM;
    int rc = pthread_create(&c->thread, NULL, receive_main, c);
    if (rc)
        return -rc;
    c->started = 1;
    return 0;
}

void control_destroy(control_t *c)
{
    if (!c)
        return;
    atomic_store(&c->quit, 1);
    if (c->started)
        pthread_join(c->thread, NULL);
    if (c->x) {
        /* Shutting down mid-plan: stop the arm rather than leave it to the
         * controller's watchdog. */
        exec_state_t s = exec_state(c->x);
        if (s == EXEC_ACCEPTED || s == EXEC_EXECUTING || s == EXEC_PAUSED) {
            pthread_mutex_lock(&c->mu);
            robot_link_send_stop(c->link);
            pthread_mutex_unlock(&c->mu);
            fprintf(stderr, "tars-server: exec: shutting down during a plan: STOP sent\n");
        }
    }
    if (c->s && stream_active(c->s)) {
        pthread_mutex_lock(&c->mu);
        robot_link_send_stop(c->link);
        pthread_mutex_unlock(&c->mu);
        fprintf(stderr, "tars-server: teleop: shutting down during a session: STOP sent\n");
    }
    if (c->ver) {
        uint64_t n[AUTH_NUM_CODES];
        auth_verifier_counts(c->ver, n);
        uint64_t bad = 0;
        for (int i = 1; i < AUTH_NUM_CODES; i++)
            bad += n[i];
        if (bad) {
            char line[512];
            int off = snprintf(line, sizeof line, "auth: %llu accepted, %llu rejected:",
                               (unsigned long long)n[AUTH_OK], (unsigned long long)bad);
            for (int i = 1; i < AUTH_NUM_CODES && off < (int)sizeof line; i++)
                if (n[i])
                    off += snprintf(line + off, sizeof line - (size_t)off, " %s %llu",
                                    auth_code_name((auth_code_t)i), (unsigned long long)n[i]);
            fprintf(stderr, "tars-server: %s\n", line);
        }
    }
    exec_destroy(c->x);
    stream_destroy(c->s);
    auth_verifier_destroy(c->ver);
    if (c->rx)
        lcm_destroy(c->rx);
    cmd_rx_close(c->cmd);
    pthread_mutex_destroy(&c->mu);
    pthread_mutex_destroy(&c->pub_mu);
    pthread_cond_destroy(&c->pub_cv);
    free(c);
}
