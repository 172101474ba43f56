/* The streaming executor of direct teleoperation; see stream.h and
 * docs/safety.md ("Direct teleoperation"). Pure state machine. */
#include "stream.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tars_plan_status_t.h"
#include "wire.h"

#define REFUSAL_CODES (EXEC_ERR_MAX + 1)
/* The longest step the smoother takes: a stalled robot thread (a late tick)
 * must not turn into one big setpoint jump (vel_max * the stall). */
#define DT_MAX_S 0.02
/* Setpoints remembered for the following-error check: 64 ticks at 200 Hz
 * are 320 ms, more than any following window. */
#define SP_RING 64

struct stream {
    stream_config_t cfg;
    double vmax[PLAN_JOINTS], amax[PLAN_JOINTS];
    exec_state_t state;
    int end_code; /* why the last session ended (an EXEC_ERR_*), for later refusals */

    int64_t session_id; /* current or last session; 0 before the first */
    int64_t last_seq;
    char holder[64];
    int64_t lease_since_us; /* when `holder` took the lease (a session started while free) */
    int64_t lease_until_us;
    int64_t last_heartbeat_us;

    /* The last good target and when it arrived; the rate limit's last
     * arrival (a target good or refused for its content) and its credit. */
    double r[PLAN_JOINTS];
    double gripper;
    int64_t target_us;
    int64_t rate_us;
    int64_t rate_credit_us;

    /* The smoothed setpoint: position and velocity per joint. */
    double p[PLAN_JOINTS], v[PLAN_JOINTS];
    int64_t last_tick_us; /* < 0: no tick in this session yet */

    /* Setpoints sent in this session, for the following-error check. */
    struct {
        int64_t us;
        double q[PLAN_JOINTS];
    } sp[SP_RING];
    int sp_next, sp_count;
    int64_t start_us; /* when the session started */
    bool confirmed;   /* the controller was seen ENABLED, not HOLDing */

    bool armed;           /* false after any STOP: the next session re-enables */
    bool released;        /* dead-man seen released since the last STOP ... */
    char released_by[64]; /* ... by this sender ("" and released: nothing stopped yet) */
    bool external_stop;   /* stream_note_stop during a session: end it next tick */
    bool estop;
    int last_link;
    int64_t last_status_us;
    int last_refusal_code;
    int64_t last_refusal_status_us;
    uint64_t refused[REFUSAL_CODES];
};

/* ------------------------------------------------------------ life cycle */

void stream_config_default(stream_config_t *cfg)
{
    memset(cfg, 0, sizeof *cfg);
    robot_model_puma560(&cfg->model);
    plan_rules_t r;
    plan_rules_default(&r);
    memcpy(cfg->workspace_min, r.workspace_min, sizeof cfg->workspace_min);
    memcpy(cfg->workspace_max, r.workspace_max, sizeof cfg->workspace_max);
    cfg->vel_scale = 1.0;
    cfg->acc_scale = 1.0;
    cfg->heartbeat_timeout_us = 200000;
    cfg->state_timeout_us = 50000;
    cfg->hold_after_us = 100000;
    cfg->stop_after_us = 1000000;
    cfg->min_interval_us = 2000;
    cfg->start_tolerance_rad = 0.05;
    cfg->jump_max_rad = 0.2;
    cfg->lease_grace_us = 2000000;
    cfg->status_period_us = 100000;
    cfg->max_age_us = 250000;
    cfg->start_speed_max = 0.02;
    cfg->following_error_rad = 0.05;
    cfg->following_window_us = 100000;
    cfg->enable_timeout_us = 200000;
}

stream_t *stream_create(const stream_config_t *cfg)
{
    stream_config_t def;
    if (!cfg) {
        stream_config_default(&def);
        cfg = &def;
    }
    if (!(cfg->vel_scale > 0 && cfg->vel_scale <= 1) ||
        !(cfg->acc_scale > 0 && cfg->acc_scale <= 1) || cfg->heartbeat_timeout_us <= 0 ||
        cfg->state_timeout_us <= 0 || cfg->hold_after_us <= 0 ||
        cfg->stop_after_us <= cfg->hold_after_us || cfg->min_interval_us < 0 ||
        !(cfg->start_tolerance_rad > 0) || !(cfg->jump_max_rad > 0) || cfg->status_period_us <= 0 ||
        cfg->max_age_us <= 0 || !(cfg->start_speed_max >= 0) || !(cfg->following_error_rad > 0) ||
        cfg->following_window_us < 0 || cfg->enable_timeout_us <= 0)
        return NULL;
    for (int j = 0; j < PLAN_JOINTS; j++)
        if (!(cfg->model.vel_max[j] > 0) || !(cfg->model.acc_max[j] > 0))
            return NULL;
    stream_t *s = calloc(1, sizeof *s);
    if (!s)
        return NULL;
    s->cfg = *cfg;
    for (int j = 0; j < PLAN_JOINTS; j++) {
        s->vmax[j] = cfg->model.vel_max[j] * cfg->vel_scale;
        s->amax[j] = cfg->model.acc_max[j] * cfg->acc_scale;
    }
    s->state = EXEC_IDLE;
    s->last_link = -1;
    s->lease_until_us = INT64_MIN;
    s->released = true; /* nothing was stopped yet */
    s->last_refusal_code = -1;
    return s;
}

void stream_destroy(stream_t *s)
{
    free(s);
}

/* ------------------------------------------------------------ views */

bool stream_active(const stream_t *s)
{
    return s->state == EXEC_ACCEPTED || s->state == EXEC_EXECUTING || s->state == EXEC_PAUSED;
}

exec_state_t stream_state(const stream_t *s)
{
    return s->state;
}

const char *stream_lease_holder(const stream_t *s, int64_t now_us)
{
    if (!s->holder[0])
        return NULL;
    if (stream_active(s) || now_us < s->lease_until_us)
        return s->holder;
    return NULL;
}

void stream_lease(const stream_t *s, int64_t now_us, exec_lease_t *out)
{
    memset(out, 0, sizeof *out);
    const char *h = stream_lease_holder(s, now_us);
    if (!h)
        return;
    snprintf(out->holder, sizeof out->holder, "%s", h);
    out->age_us = now_us - s->lease_since_us;
    out->expires_in_us = stream_active(s) ? -1 : s->lease_until_us - now_us;
}

void stream_setpoint(const stream_t *s, double q[PLAN_JOINTS], double qd[PLAN_JOINTS])
{
    if (q)
        memcpy(q, s->p, sizeof s->p);
    if (qd)
        memcpy(qd, s->v, sizeof s->v);
}

uint64_t stream_refused(const stream_t *s, int code)
{
    return code >= 0 && code < REFUSAL_CODES ? s->refused[code] : 0;
}

/* ------------------------------------------------------------ outputs */

static void out_clear(exec_out_t *out)
{
    memset(out, 0, sizeof *out);
}

static void status(stream_t *s, exec_out_t *out, int8_t state, int code, const char *reason,
                   int64_t now_us)
{
    exec_status_t *st = &out->st;
    out->status = true;
    memset(st, 0, sizeof *st);
    st->state = state;
    st->plan_id = s->session_id;
    st->reason_code = (int16_t)code;
    snprintf(st->reason, sizeof st->reason, "teleop: %.300s", reason ? reason : "");
    snprintf(st->sender, sizeof st->sender, "%s", s->holder);
    s->last_status_us = now_us;
}

/* Every stop of a session: STOP first, no setpoint, re-arm needed, the
 * dead-man must be seen released before the next session. */
static void halt(stream_t *s, exec_out_t *out, exec_state_t to, int code, const char *reason,
                 int64_t now_us)
{
    out->stop = true;
    out->setpoint = false;
    bool was_active = stream_active(s);
    s->armed = false;
    s->released = false;
    s->released_by[0] = '\0';
    s->external_stop = false;
    s->state = to;
    s->end_code = code;
    memset(s->v, 0, sizeof s->v);
    if (was_active)
        s->lease_until_us = now_us + s->cfg.lease_grace_us;
    status(s, out, (int8_t)to, code, reason, now_us);
    snprintf(out->note, sizeof out->note, "teleop: session %lld %s (%s): %s",
             (long long)s->session_id, exec_state_name(to), exec_code_name(code), reason);
}

/* A refused target: counted, and a note and a status when the reason
 * changes or at most every status period (a 100 Hz stream of refusals must
 * not become a 100 Hz status flood). The arm keeps its last good target. */
static int refuse(stream_t *s, exec_out_t *out, const tars_teleop_t *msg, int code,
                  const char *reason, int64_t now_us)
{
    if (code >= 0 && code < REFUSAL_CODES)
        s->refused[code]++;
    /* The log line goes with the status: a relay that bunches datagrams
     * (STREAM_RATE) must not crowd more important lines out of the
     * server's rate-limited log. */
    if (code != s->last_refusal_code ||
        now_us - s->last_refusal_status_us >= s->cfg.status_period_us) {
        snprintf(out->note, sizeof out->note, "teleop: target %lld/%lld from '%s' refused (%s): %s",
                 (long long)msg->session_id, (long long)msg->seq, msg->sender ? msg->sender : "",
                 exec_code_name(code), reason);
        int8_t st = stream_active(s) ? (int8_t)s->state : (int8_t)EXEC_STATUS_REJECTED;
        int64_t keep = s->session_id;
        if (!stream_active(s))
            s->session_id = msg->session_id;
        status(s, out, st, code, reason, now_us);
        if (!stream_active(s)) {
            snprintf(out->st.sender, sizeof out->st.sender, "%s", msg->sender ? msg->sender : "");
            s->session_id = keep;
        }
        s->last_refusal_code = code;
        s->last_refusal_status_us = now_us;
    }
    return code;
}

/* ------------------------------------------------------------ envelope */

static const char *not_ready(const stream_t *s, int64_t now_us, const robot_state_t *latest,
                             char *buf, size_t len)
{
    if (s->last_link != ROBOT_LINK_OK)
        snprintf(buf, len, "controller link is %s",
                 s->last_link == ROBOT_LINK_FAULT ? "in FAULT" : "not connected yet");
    else if (!latest)
        snprintf(buf, len, "no measured state from the controller yet");
    else if (now_us - latest->host_us > s->cfg.state_timeout_us)
        snprintf(buf, len, "latest measured state is %lld ms old (limit %lld ms)",
                 (long long)((now_us - latest->host_us) / 1000),
                 (long long)(s->cfg.state_timeout_us / 1000));
    else if (latest->flags & WIRE_FLAG_ESTOP)
        snprintf(buf, len, "emergency stop is active");
    else if (latest->flags & WIRE_FLAG_FAULT)
        snprintf(buf, len, "controller reports FAULT");
    else
        return NULL;
    return buf;
}

/* Joint limits, finiteness, gripper range and the flange box of one joint
 * vector. PLAN_OK or the code, with the reason in buf. */
static int envelope(const stream_t *s, const double q[PLAN_JOINTS], double gripper, char *buf,
                    size_t len)
{
    static const char axis[3] = {'x', 'y', 'z'};
    const robot_model_t *m = &s->cfg.model;
    for (int j = 0; j < PLAN_JOINTS; j++) {
        if (!isfinite(q[j])) {
            snprintf(buf, len, "J%d is not finite", j + 1);
            return PLAN_ERR_NOT_FINITE;
        }
        if (q[j] < m->q_min[j] || q[j] > m->q_max[j]) {
            snprintf(buf, len, "J%d %.6f rad outside [%.6f, %.6f]", j + 1, q[j], m->q_min[j],
                     m->q_max[j]);
            return PLAN_ERR_JOINT_LIMIT;
        }
    }
    if (!isfinite(gripper)) {
        snprintf(buf, len, "gripper is not finite");
        return PLAN_ERR_NOT_FINITE;
    }
    if (gripper < 0 || gripper > 1) {
        snprintf(buf, len, "gripper %.4f outside [0, 1]", gripper);
        return PLAN_ERR_GRIPPER;
    }
    double T[16];
    robot_fk(m, q, T);
    const double pos[3] = {T[3], T[7], T[11]};
    for (int a = 0; a < 3; a++)
        if (pos[a] < s->cfg.workspace_min[a] || pos[a] > s->cfg.workspace_max[a]) {
            snprintf(buf, len, "flange (%.4f, %.4f, %.4f) m, %c outside [%.4f, %.4f]", pos[0],
                     pos[1], pos[2], axis[a], s->cfg.workspace_min[a], s->cfg.workspace_max[a]);
            return PLAN_ERR_WORKSPACE;
        }
    return PLAN_OK;
}

/* Largest per-joint distance between a and b, and the joint. */
static double worst_distance(const double *a, const double *b, int *joint)
{
    double w = 0;
    *joint = 0;
    for (int j = 0; j < PLAN_JOINTS; j++)
        if (fabs(a[j] - b[j]) > w) {
            w = fabs(a[j] - b[j]);
            *joint = j;
        }
    return w;
}

/* ------------------------------------------------------------ targets */

/* The rate limit: a credit of time that grows with the time between
 * arrivals, up to STREAM_RATE_BURST targets' worth, and pays
 * min_interval_us per target. A sender may average one target per
 * min_interval_us (500 Hz); targets the server reads together because its
 * thread was descheduled (up to the burst) are not refused for that. */
static bool rate_take(stream_t *s, int64_t now_us)
{
    const int64_t interval = s->cfg.min_interval_us;
    if (interval <= 0)
        return true;
    int64_t credit = s->rate_credit_us + (now_us > s->rate_us ? now_us - s->rate_us : 0);
    if (credit > STREAM_RATE_BURST * interval)
        credit = STREAM_RATE_BURST * interval;
    s->rate_us = now_us;
    if (credit < interval) {
        s->rate_credit_us = credit;
        return false;
    }
    s->rate_credit_us = credit - interval;
    return true;
}

/* Refusal reason if the target is older than max_age_us (signed at
 * sign_utime, the sender's wall clock, against ours), else NULL. */
static const char *too_old(const stream_t *s, const tars_teleop_t *msg, int64_t wall_us, char *buf,
                           size_t len)
{
    int64_t age = wall_us - msg->sign_utime;
    if (age <= s->cfg.max_age_us)
        return NULL;
    snprintf(buf, len,
             "target is %.1f ms old (limit %.1f ms): the link is too slow or the clocks "
             "are not in step",
             age / 1000.0, s->cfg.max_age_us / 1000.0);
    return buf;
}

static void remember_setpoint(stream_t *s, int64_t us)
{
    s->sp[s->sp_next].us = us;
    memcpy(s->sp[s->sp_next].q, s->p, sizeof s->p);
    s->sp_next = (s->sp_next + 1) % SP_RING;
    if (s->sp_count < SP_RING)
        s->sp_count++;
}

static int start_session(stream_t *s, const tars_teleop_t *msg, int64_t now_us, int64_t wall_us,
                         const robot_state_t *latest, const char *sender, exec_out_t *out)
{
    char why[320], buf[240];
    if (!msg->deadman)
        return refuse(s, out, msg, EXEC_ERR_DEADMAN, "dead-man switch not held", now_us);
    if (!s->released)
        return refuse(s, out, msg, EXEC_ERR_DEADMAN,
                      "release the dead-man switch once after a STOP before a new session", now_us);
    /* Another station's released dead-man says nothing about this one's. */
    if (s->released_by[0] && strcmp(s->released_by, sender) != 0) {
        snprintf(why, sizeof why,
                 "release the dead-man switch once after a STOP before a new session (the last "
                 "release came from '%s')",
                 s->released_by);
        return refuse(s, out, msg, EXEC_ERR_DEADMAN, why, now_us);
    }
    if (s->session_id != 0 && msg->session_id <= s->session_id) {
        snprintf(why, sizeof why, "session %lld is not above the last session %lld",
                 (long long)msg->session_id, (long long)s->session_id);
        return refuse(s, out, msg, EXEC_ERR_STREAM_ORDER, why, now_us);
    }
    const char *nr = not_ready(s, now_us, latest, buf, sizeof buf);
    if (nr) {
        snprintf(why, sizeof why, "robot not ready: %s", nr);
        return refuse(s, out, msg, EXEC_ERR_ROBOT_NOT_READY, why, now_us);
    }
    /* Smoothing starts at rest: an arm still coasting (a STOP not yet
     * settled, a plan's last motion) would make the first setpoints a
     * velocity step. */
    for (int k = 0; k < PLAN_JOINTS; k++)
        if ((latest->flags & WIRE_FLAG_MOVING) ||
            !(fabs(latest->qd[k]) <= s->cfg.start_speed_max)) {
            snprintf(why, sizeof why,
                     "robot not ready: the arm is moving (J%d %.4f rad/s, limit %.4f%s): wait for "
                     "it to come to rest",
                     k + 1, latest->qd[k], s->cfg.start_speed_max,
                     (latest->flags & WIRE_FLAG_MOVING) ? ", controller MOVING" : "");
            return refuse(s, out, msg, EXEC_ERR_ROBOT_NOT_READY, why, now_us);
        }
    if (too_old(s, msg, wall_us, buf, sizeof buf))
        return refuse(s, out, msg, EXEC_ERR_STREAM_STALE, buf, now_us);
    int code = envelope(s, msg->q, msg->gripper, buf, sizeof buf);
    if (code != PLAN_OK)
        return refuse(s, out, msg, code, buf, now_us);
    int j;
    double d = worst_distance(msg->q, latest->q, &j);
    if (d > s->cfg.start_tolerance_rad) {
        snprintf(why, sizeof why,
                 "first target is %.4f rad from the arm at J%d (limit %.4f): align the master "
                 "arm first",
                 d, j + 1, s->cfg.start_tolerance_rad);
        return refuse(s, out, msg, EXEC_ERR_STREAM_JUMP, why, now_us);
    }
    s->session_id = msg->session_id;
    s->last_seq = msg->seq;
    if (!stream_lease_holder(s, now_us)) /* free (or lapsed): taken now */
        s->lease_since_us = now_us;
    snprintf(s->holder, sizeof s->holder, "%s", sender);
    s->last_heartbeat_us = now_us; /* the first target proves the holder is alive */
    memcpy(s->r, msg->q, sizeof s->r);
    s->gripper = msg->gripper;
    s->target_us = s->rate_us = now_us;
    s->rate_credit_us = (STREAM_RATE_BURST - 1) * s->cfg.min_interval_us; /* this one paid */
    /* Smoothing starts from the measured pose at rest: the first setpoint
     * is where the arm is, never where the old session left off. */
    memcpy(s->p, latest->q, sizeof s->p);
    memset(s->v, 0, sizeof s->v);
    s->sp_next = s->sp_count = 0;
    remember_setpoint(s, now_us);
    s->start_us = now_us;
    s->confirmed = false;
    s->last_tick_us = -1;
    s->external_stop = false;
    s->last_refusal_code = -1;
    s->state = EXEC_ACCEPTED;
    if (!s->armed || !(latest->flags & WIRE_FLAG_ENABLED)) {
        out->enable = true;
        s->armed = true;
    }
    snprintf(why, sizeof why, "session %lld accepted from '%s'", (long long)s->session_id, sender);
    status(s, out, EXEC_ACCEPTED, 0, why, now_us);
    return 0;
}

int stream_on_target(stream_t *s, const tars_teleop_t *msg, int64_t now_us, int64_t wall_us,
                     const robot_state_t *latest, const char *plan_holder, bool plan_active,
                     exec_out_t *out)
{
    char why[320], buf[240];
    out_clear(out);
    const char *sender = msg->sender ? msg->sender : "";
    const char *holder = stream_lease_holder(s, now_us);
    if (!holder)
        holder = plan_holder;
    if (holder && strcmp(holder, sender) != 0) {
        snprintf(why, sizeof why, "'%s' holds the control lease; targets from '%s' are refused",
                 holder, sender);
        return refuse(s, out, msg, EXEC_ERR_LEASE_HELD, why, now_us);
    }
    if (plan_active)
        return refuse(s, out, msg, EXEC_ERR_BUSY,
                      "a plan is active; stop it before direct teleoperation", now_us);
    if (!stream_active(s)) {
        /* A released dead-man outside a session is the operator's
         * acknowledgement after a STOP: it allows the next session. */
        if (!msg->deadman && msg->session_id > s->session_id) {
            s->released = true;
            snprintf(s->released_by, sizeof s->released_by, "%s", sender);
            return 0;
        }
        /* The repeats of the release that ended this session: nothing to
         * do (and no refusal to report). Not an acknowledgement of a later
         * STOP: they may have been signed before it. */
        if (!msg->deadman && msg->session_id == s->session_id && s->session_id != 0)
            return 0;
        if (msg->session_id == s->session_id && s->session_id != 0) {
            /* Saying why: the one status that ended it may have been lost
             * (a flood that dropped a STOP drops statuses too). */
            snprintf(why, sizeof why, "session %lld was %s (%s); start a new session",
                     (long long)s->session_id, exec_state_name(s->state),
                     exec_code_name(s->end_code));
            return refuse(s, out, msg, EXEC_ERR_STREAM_ORDER, why, now_us);
        }
        return start_session(s, msg, now_us, wall_us, latest, sender, out);
    }
    /* The holder's released dead-man stops the session first of all: the
     * in-session release may have been lost, and tars-teleop's later
     * releases carry new session ids (and any seq). */
    if (!msg->deadman && msg->session_id >= s->session_id) {
        halt(s, out, EXEC_STOPPED, EXEC_ERR_DEADMAN, "dead-man switch released", now_us);
        s->released = true; /* this message is the release */
        snprintf(s->released_by, sizeof s->released_by, "%s", sender);
        return 0;
    }
    /* A new session from the holder while this one is active: its release
     * was lost. End this one; the new one needs a release and a press. */
    if (msg->session_id > s->session_id) {
        snprintf(why, sizeof why,
                 "session %lld from '%s' while session %lld is active: its release was lost",
                 (long long)msg->session_id, sender, (long long)s->session_id);
        halt(s, out, EXEC_STOPPED, EXEC_ERR_DEADMAN, why, now_us);
        if (s->refused[EXEC_ERR_DEADMAN] < UINT64_MAX)
            s->refused[EXEC_ERR_DEADMAN]++;
        return EXEC_ERR_DEADMAN;
    }
    if (msg->session_id != s->session_id || msg->seq <= s->last_seq) {
        snprintf(why, sizeof why, "session %lld seq %lld: the stream is at session %lld seq %lld",
                 (long long)msg->session_id, (long long)msg->seq, (long long)s->session_id,
                 (long long)s->last_seq);
        return refuse(s, out, msg, EXEC_ERR_STREAM_ORDER, why, now_us);
    }
    /* A late target is refused like a missing one: hold, then STALE. */
    if (too_old(s, msg, wall_us, buf, sizeof buf))
        return refuse(s, out, msg, EXEC_ERR_STREAM_STALE, buf, now_us);
    const int64_t since_us = now_us - s->rate_us;
    if (!rate_take(s, now_us)) {
        snprintf(why, sizeof why,
                 "%.2f ms after the last target: over %.0f targets/s (at most %d back to back)",
                 since_us / 1000.0, 1e6 / (double)s->cfg.min_interval_us, STREAM_RATE_BURST);
        return refuse(s, out, msg, EXEC_ERR_STREAM_RATE, why, now_us);
    }
    int code = envelope(s, msg->q, msg->gripper, buf, sizeof buf);
    if (code != PLAN_OK)
        return refuse(s, out, msg, code, buf, now_us);
    /* After a hold the reference is where the arm was brought to rest. */
    const double *ref = s->state == EXEC_PAUSED ? s->p : s->r;
    int j;
    double d = worst_distance(msg->q, ref, &j);
    if (d > s->cfg.jump_max_rad) {
        snprintf(why, sizeof why, "J%d jumps %.4f rad from the %s (limit %.4f)", j + 1, d,
                 s->state == EXEC_PAUSED ? "held pose" : "last target", s->cfg.jump_max_rad);
        return refuse(s, out, msg, EXEC_ERR_STREAM_JUMP, why, now_us);
    }
    s->last_seq = msg->seq;
    memcpy(s->r, msg->q, sizeof s->r);
    s->gripper = msg->gripper;
    s->target_us = now_us;
    if (s->state == EXEC_PAUSED) {
        s->state = EXEC_EXECUTING;
        status(s, out, EXEC_EXECUTING, 0, "stream resumed", now_us);
    }
    return 0;
}

/* ------------------------------------------------------------ commands */

void stream_on_command(stream_t *s, const tars_command_t *cmd, int64_t now_us, exec_out_t *out)
{
    char why[160];
    out_clear(out);
    const char *sender = cmd->sender ? cmd->sender : "";
    if (cmd->command == TARS_COMMAND_T_STOP) {
        /* Stop always wins: any authenticated sender, in every state. */
        snprintf(why, sizeof why, "STOP command from '%s'", sender);
        if (stream_active(s)) {
            halt(s, out, EXEC_STOPPED, EXEC_ERR_STOP_COMMAND, why, now_us);
        } else {
            out->stop = true;
            s->armed = false;
            s->released = false;
            s->released_by[0] = '\0';
        }
        return;
    }
    if (!stream_active(s) || strcmp(sender, s->holder) != 0)
        return;
    if (cmd->command == TARS_COMMAND_T_HEARTBEAT) {
        s->last_heartbeat_us = now_us;
    } else if (cmd->command == TARS_COMMAND_T_DISABLE) {
        snprintf(why, sizeof why, "DISABLE command from '%s'", sender);
        halt(s, out, EXEC_STOPPED, EXEC_ERR_DISABLED, why, now_us);
        out->disable = true;
    }
}

bool stream_refuse_plan(stream_t *s, const tars_plan_t *msg, int64_t now_us, exec_out_t *out)
{
    char why[240];
    const char *sender = msg->sender ? msg->sender : "";
    const char *holder = stream_lease_holder(s, now_us);
    int code;
    if (stream_active(s)) {
        snprintf(why, sizeof why, "direct teleoperation by '%s' is active (session %lld)",
                 s->holder, (long long)s->session_id);
        code = EXEC_ERR_BUSY;
    } else if (holder && strcmp(holder, sender) != 0) {
        snprintf(why, sizeof why, "'%s' holds the control lease; plans from '%s' are refused",
                 holder, sender);
        code = EXEC_ERR_LEASE_HELD;
    } else {
        return false;
    }
    out_clear(out);
    exec_status_t *st = &out->st;
    out->status = true;
    st->state = EXEC_STATUS_REJECTED;
    st->plan_id = msg->plan_id;
    st->reason_code = (int16_t)code;
    snprintf(st->reason, sizeof st->reason, "%s", why);
    snprintf(st->sender, sizeof st->sender, "%s", sender);
    snprintf(out->note, sizeof out->note, "exec: plan %lld from '%s' REJECTED (%s): %s",
             (long long)msg->plan_id, sender, exec_code_name(code), why);
    return true;
}

void stream_note_stop(stream_t *s)
{
    s->armed = false;
    if (stream_active(s))
        s->external_stop = true;
}

void stream_on_link(stream_t *s, int link_state, int64_t now_us, exec_out_t *out)
{
    out_clear(out);
    if (link_state == s->last_link)
        return;
    s->last_link = link_state;
    if (link_state == ROBOT_LINK_OK) {
        s->armed = false; /* the plan executor's reconnect STOP is on its way */
        return;
    }
    if (stream_active(s))
        halt(s, out, EXEC_ABORTED, EXEC_ERR_LINK_FAULT,
             link_state == ROBOT_LINK_FAULT ? "controller link FAULT during teleoperation"
                                            : "controller link lost during teleoperation",
             now_us);
}

void stream_on_commands_lost(stream_t *s, const char *why, int64_t now_us, exec_out_t *out)
{
    out_clear(out);
    if (stream_active(s))
        halt(s, out, EXEC_ABORTED, EXEC_ERR_COMMANDS_LOST, why ? why : "datagrams lost", now_us);
}

/* ------------------------------------------------------------ tick */

/* One step of the per-joint second-order rate limiter: the velocity that
 * would still stop exactly at the target under full deceleration, capped at
 * vmax, approached with at most amax*dt change. |v| <= vmax and |dv/dt| <=
 * amax hold by construction; hold = true brakes to rest. A step that would
 * pass a joint limit is clamped to it only when that keeps |dv/dt| <= amax;
 * otherwise it returns the joint (the caller stops), else -1. */
static int smooth(stream_t *s, double dt, bool hold)
{
    for (int j = 0; j < PLAN_JOINTS; j++) {
        double a = s->amax[j], vm = s->vmax[j];
        double want = 0;
        if (!hold) {
            double e = s->r[j] - s->p[j];
            /* Braking from v over one more tick must not overshoot: the
             * stopping-distance law, discretised (v^2 <= 2 a (|e| - v dt)). */
            double ae = fabs(e);
            double vb = -a * dt + sqrt(a * a * dt * dt + 2 * a * ae);
            want = copysign(fmin(vm, fmin(vb, ae / dt)), e);
        }
        double dv = want - s->v[j];
        double lim = a * dt;
        if (dv > lim)
            dv = lim;
        if (dv < -lim)
            dv = -lim;
        double v = s->v[j] + dv;
        if (v > vm)
            v = vm;
        if (v < -vm)
            v = -vm;
        double q = s->p[j] + v * dt;
        /* A target at a joint limit must not be overshot past it. */
        if (q > s->cfg.model.q_max[j] || q < s->cfg.model.q_min[j]) {
            q = fmin(fmax(q, s->cfg.model.q_min[j]), s->cfg.model.q_max[j]);
            v = (q - s->p[j]) / dt;
            if (fabs(v - s->v[j]) > a * dt * (1 + 1e-9))
                return j;
        }
        s->v[j] = v;
        s->p[j] = q;
    }
    return -1;
}

/* Distance of the measured joints from the range the setpoints covered over
 * the following window before the measurement (the controller lags its
 * setpoints; the window absorbs the lag). Returns the worst joint, or -1. */
static int following_error(const stream_t *s, const robot_state_t *st, double *err)
{
    *err = 0;
    if (s->sp_count == 0)
        return -1;
    double lo[PLAN_JOINTS], hi[PLAN_JOINTS];
    for (int j = 0; j < PLAN_JOINTS; j++)
        lo[j] = INFINITY, hi[j] = -INFINITY;
    int64_t from = st->host_us - s->cfg.following_window_us;
    for (int i = 0; i < s->sp_count; i++) {
        const int k = (s->sp_next - 1 - i + SP_RING) % SP_RING;
        for (int j = 0; j < PLAN_JOINTS; j++) {
            lo[j] = fmin(lo[j], s->sp[k].q[j]);
            hi[j] = fmax(hi[j], s->sp[k].q[j]);
        }
        if (s->sp[k].us < from) /* the setpoint in force when the window began */
            break;
    }
    int worst = -1;
    for (int j = 0; j < PLAN_JOINTS; j++) {
        double d =
            isfinite(st->q[j]) ? fmax(0.0, fmax(lo[j] - st->q[j], st->q[j] - hi[j])) : INFINITY;
        if (d > *err) {
            *err = d;
            worst = j;
        }
    }
    return worst;
}

/* The controller executes our setpoints: after the session's ENABLE it must
 * be seen ENABLED and not HOLDing (in a state read after the start) within
 * enable_timeout_us, stay so, and follow. true if halted. */
static bool controller_checks(stream_t *s, int64_t now_us, const robot_state_t *latest,
                              exec_out_t *out)
{
    char why[320];
    bool enabled = latest->flags & WIRE_FLAG_ENABLED, hold = latest->flags & WIRE_FLAG_HOLD;
    if (!s->confirmed) {
        if (enabled && !hold && latest->host_us > s->start_us) {
            s->confirmed = true;
        } else if (now_us - s->start_us > s->cfg.enable_timeout_us) {
            snprintf(why, sizeof why,
                     "the controller is %s %.1f ms after the session's ENABLE (limit %.1f ms)",
                     !enabled ? "not ENABLED" : "still HOLDing", (now_us - s->start_us) / 1000.0,
                     s->cfg.enable_timeout_us / 1000.0);
            halt(s, out, EXEC_ABORTED, EXEC_ERR_ROBOT_NOT_READY, why, now_us);
            return true;
        }
        return false;
    }
    if (!enabled) {
        halt(s, out, EXEC_ABORTED, EXEC_ERR_DISABLED, "the controller's drives are not ENABLED",
             now_us);
        return true;
    }
    if (hold) {
        halt(s, out, EXEC_ABORTED, EXEC_ERR_CONTROLLER_FAULT,
             "the controller is HOLDing (STOP latched or its watchdog expired)", now_us);
        return true;
    }
    double err;
    int j = following_error(s, latest, &err);
    if (j >= 0 && err > s->cfg.following_error_rad) {
        snprintf(why, sizeof why,
                 "J%d measured %.4f rad is %.4f rad from the recent setpoints (limit %.4f)", j + 1,
                 latest->q[j], err, s->cfg.following_error_rad);
        halt(s, out, EXEC_ABORTED, EXEC_ERR_FOLLOWING, why, now_us);
        return true;
    }
    return false;
}

void stream_tick(stream_t *s, int64_t now_us, const robot_state_t *latest, exec_out_t *out)
{
    char why[320];
    out_clear(out);
    bool estop = latest && (latest->flags & WIRE_FLAG_ESTOP);
    if (estop && !s->estop) {
        s->estop = true;
        if (stream_active(s))
            halt(s, out, EXEC_ABORTED, EXEC_ERR_ESTOP, "emergency stop pressed", now_us);
        return;
    }
    if (!estop && latest)
        s->estop = false;
    if (!stream_active(s))
        return;
    if (s->external_stop) {
        halt(s, out, EXEC_STOPPED, EXEC_ERR_STOP_COMMAND, "the controller was sent a STOP", now_us);
        return;
    }
    if (s->last_link != ROBOT_LINK_OK) {
        halt(s, out, EXEC_ABORTED, EXEC_ERR_LINK_FAULT, "controller link not OK", now_us);
        return;
    }
    if (!latest || now_us - latest->host_us > s->cfg.state_timeout_us) {
        snprintf(why, sizeof why, "no measured state for %lld ms (limit %lld ms)",
                 latest ? (long long)((now_us - latest->host_us) / 1000) : -1LL,
                 (long long)(s->cfg.state_timeout_us / 1000));
        halt(s, out, EXEC_ABORTED, EXEC_ERR_LINK_FAULT, why, now_us);
        return;
    }
    if (latest->flags & WIRE_FLAG_FAULT) {
        halt(s, out, EXEC_ABORTED, EXEC_ERR_CONTROLLER_FAULT, "controller reports FAULT", now_us);
        return;
    }
    int64_t since_hb = now_us - s->last_heartbeat_us;
    if (since_hb > s->cfg.heartbeat_timeout_us) {
        snprintf(why, sizeof why, "no HEARTBEAT from '%s' for %.1f ms (limit %.1f ms)", s->holder,
                 since_hb / 1000.0, s->cfg.heartbeat_timeout_us / 1000.0);
        halt(s, out, EXEC_ABORTED, EXEC_ERR_HEARTBEAT_LOST, why, now_us);
        return;
    }
    int64_t since_target = now_us - s->target_us;
    if (since_target > s->cfg.stop_after_us) {
        snprintf(why, sizeof why, "no target for %.1f ms (limit %.1f ms)", since_target / 1000.0,
                 s->cfg.stop_after_us / 1000.0);
        halt(s, out, EXEC_ABORTED, EXEC_ERR_STREAM_STALE, why, now_us);
        return;
    }
    if (controller_checks(s, now_us, latest, out))
        return;
    if (!s->confirmed) {
        /* Not yet executing: no setpoint, and the smoother waits at the
         * measured pose. */
        s->last_tick_us = now_us;
        return;
    }
    bool changed = false;
    if (s->state == EXEC_ACCEPTED) {
        s->state = EXEC_EXECUTING;
        changed = true;
    }
    if (s->state == EXEC_EXECUTING && since_target > s->cfg.hold_after_us) {
        s->state = EXEC_PAUSED;
        snprintf(why, sizeof why, "stream stale (%.1f ms without a target): holding",
                 since_target / 1000.0);
        status(s, out, EXEC_PAUSED, EXEC_ERR_STREAM_STALE, why, now_us);
        changed = false;
    }
    double dt = s->last_tick_us < 0 ? 0 : (double)(now_us - s->last_tick_us) * 1e-6;
    dt = fmin(dt, DT_MAX_S);
    s->last_tick_us = now_us;
    if (dt > 0) {
        double p0[PLAN_JOINTS];
        memcpy(p0, s->p, sizeof p0);
        double v0[PLAN_JOINTS];
        memcpy(v0, s->v, sizeof v0);
        int lj = smooth(s, dt, s->state == EXEC_PAUSED);
        if (lj >= 0) {
            memcpy(s->p, p0, sizeof p0);
            memcpy(s->v, v0, sizeof v0);
            snprintf(why, sizeof why,
                     "J%d cannot stop at its joint limit within the acceleration limit", lj + 1);
            halt(s, out, EXEC_ABORTED, PLAN_ERR_JOINT_LIMIT, why, now_us);
            return;
        }
        /* The path between two good targets is the limiter's, not a
         * straight line: check every setpoint, and stop rather than leave
         * the envelope. */
        char buf[240];
        int code = envelope(s, s->p, s->gripper, buf, sizeof buf);
        if (code != PLAN_OK) {
            memcpy(s->p, p0, sizeof p0);
            memcpy(s->v, v0, sizeof v0);
            snprintf(why, sizeof why, "smoothed setpoint would leave the envelope: %s", buf);
            halt(s, out, EXEC_ABORTED, code, why, now_us);
            return;
        }
    }
    out->setpoint = true;
    memcpy(out->q, s->p, sizeof s->p);
    remember_setpoint(s, now_us);
    out->gripper = s->gripper;
    if (changed)
        status(s, out, (int8_t)s->state, 0, "streaming", now_us);
    else if (!out->status && now_us - s->last_status_us >= s->cfg.status_period_us)
        status(s, out, (int8_t)s->state, 0,
               s->state == EXEC_PAUSED ? "holding: stream stale" : "streaming", now_us);
}
