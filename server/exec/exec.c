/* The executor: runs exactly the validated plan, and stops for every reason
 * docs/safety.md ("Execution") lists. Pure state machine; see exec.h. */
#include "exec.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tars_plan_status_t.h"
#include "wire.h"

/* Setpoints remembered for the following-error check. 256 at the 200 Hz
 * control rate is 1.3 s, far more than any following window. */
#define SP_RING 256

typedef struct {
    int64_t us;
    double q[PLAN_JOINTS];
} sp_entry_t;

struct exec {
    exec_config_t cfg;
    exec_state_t state;

    /* The accepted plan: our own copy, never the message. */
    plan_t *plan;
    uint8_t hash[32];
    int64_t plan_id;
    char plan_sender[64];

    /* Lease: held by `holder` while a plan is active, and until lease_until_us after. */
    char holder[64];
    int64_t lease_since_us; /* when `holder` took it */
    int64_t lease_until_us;
    int64_t last_heartbeat_us;

    /* Plan clock tau advances at rate s (time scaling) for pause/resume. */
    double tau, s;
    int64_t last_tick_us; /* < 0: no tick since acceptance */
    bool ramping;
    double ramp_from, ramp_to, ramp_len_s;
    int64_t ramp_start_us;
    bool settling;
    int64_t settle_start_us;
    int waypoint;

    sp_entry_t sp[SP_RING];
    int sp_count, sp_next;

    bool armed;    /* false after every STOP we asked for: the next plan re-enables */
    bool estop;    /* last seen controller e-stop flag */
    int last_link; /* ROBOT_LINK_*, -1 before the first report */
    int64_t last_status_us;
};

/* ------------------------------------------------------------ names */

/* ------------------------------------------------------------ life cycle */

void exec_config_default(exec_config_t *cfg)
{
    memset(cfg, 0, sizeof *cfg);
    plan_rules_default(&cfg->rules);
    robot_model_puma560(&cfg->model);
    cfg->heartbeat_timeout_us = 200000;
    cfg->state_timeout_us = 50000;
    cfg->lease_grace_us = 2000000;
    cfg->status_period_us = 100000;
    cfg->following_error_rad = 0.05;
    cfg->following_window_us = 100000;
    cfg->settle_tol_rad = 0.005;
    cfg->settle_timeout_us = 2000000;
    cfg->pause_ramp_s = 0;
}

/* The raised-cosine ramp s(u) = (1 - cos(pi u)) / 2 over T has |ds/dt| <=
 * pi / (2T). A joint moving at qd gets an extra acceleration qd * ds/dt on
 * top of the plan's own (scaled by s^2 <= 1). With T = pi * max(vel/acc),
 * that extra stays <= acc_max / 2 for every joint even at full speed. */
static double default_ramp_s(const robot_model_t *m)
{
    double r = 0;
    for (int j = 0; j < PLAN_JOINTS; j++)
        if (m->acc_max[j] > 0)
            r = fmax(r, m->vel_max[j] / m->acc_max[j]);
    return M_PI * r;
}

exec_t *exec_create(const exec_config_t *cfg)
{
    exec_config_t def;
    if (!cfg) {
        exec_config_default(&def);
        cfg = &def;
    }
    if (cfg->heartbeat_timeout_us <= 0 || cfg->state_timeout_us <= 0 ||
        cfg->status_period_us <= 0 || !(cfg->following_error_rad > 0) ||
        cfg->following_window_us < 0 || !(cfg->settle_tol_rad > 0) || cfg->pause_ramp_s < 0)
        return NULL;
    exec_t *x = calloc(1, sizeof *x);
    if (!x)
        return NULL;
    x->cfg = *cfg;
    if (x->cfg.pause_ramp_s == 0)
        x->cfg.pause_ramp_s = default_ramp_s(&x->cfg.model);
    x->state = EXEC_IDLE;
    x->last_link = -1;
    x->lease_until_us = INT64_MIN;
    return x;
}

void exec_destroy(exec_t *x)
{
    if (!x)
        return;
    plan_destroy(x->plan);
    free(x);
}

/* ------------------------------------------------------------ helpers */

static bool active(const exec_t *x)
{
    return x->state == EXEC_ACCEPTED || x->state == EXEC_EXECUTING || x->state == EXEC_PAUSED;
}

exec_state_t exec_state(const exec_t *x)
{
    return x->state;
}
double exec_plan_time(const exec_t *x)
{
    return x->tau;
}
double exec_time_scale(const exec_t *x)
{
    return x->s;
}

const char *exec_lease_holder(const exec_t *x, int64_t now_us)
{
    if (!x->holder[0])
        return NULL;
    if (active(x) || now_us < x->lease_until_us)
        return x->holder;
    return NULL;
}

void exec_lease(const exec_t *x, int64_t now_us, exec_lease_t *out)
{
    memset(out, 0, sizeof *out);
    const char *h = exec_lease_holder(x, now_us);
    if (!h)
        return;
    snprintf(out->holder, sizeof out->holder, "%s", h);
    out->age_us = now_us - x->lease_since_us;
    out->expires_in_us = active(x) ? -1 : x->lease_until_us - now_us;
}

static void out_clear(exec_out_t *out)
{
    memset(out, 0, sizeof *out);
}

static void copy_name(char dst[64], const char *src)
{
    snprintf(dst, 64, "%s", src ? src : "");
}

/* Status about the current (last) plan. */
static void status(exec_t *x, exec_out_t *out, int8_t state, int code, const char *reason,
                   int64_t now_us)
{
    exec_status_t *st = &out->st;
    out->status = true;
    memset(st, 0, sizeof *st);
    st->state = state;
    st->plan_id = x->plan_id;
    memcpy(st->plan_hash, x->hash, 32);
    st->reason_code = (int16_t)code;
    snprintf(st->reason, sizeof st->reason, "%s", reason ? reason : "");
    st->waypoint = x->waypoint;
    double d = x->plan ? plan_duration(x->plan) : 0;
    st->progress = d > 0 ? fmin(1.0, fmax(0.0, x->tau / d)) : 0;
    copy_name(st->sender, x->plan_sender);
    x->last_status_us = now_us;
}

/* Every protective or commanded stop goes through here: STOP first, no
 * setpoint in the same output, the controller must be re-armed by the next
 * accepted plan, and the lease runs out after the grace period. */
static void halt(exec_t *x, exec_out_t *out, exec_state_t to, int code, const char *reason,
                 int64_t now_us)
{
    out->stop = true;
    out->setpoint = false;
    x->armed = false;
    bool was_active = active(x);
    x->state = to;
    x->ramping = false;
    x->settling = false;
    if (was_active)
        x->lease_until_us = now_us + x->cfg.lease_grace_us;
    status(x, out, (int8_t)to, code, reason, now_us);
    snprintf(out->note, sizeof out->note, "exec: plan %lld %s (%s): %s", (long long)x->plan_id,
             exec_state_name(to), exec_code_name(code), reason);
}

static void reject(exec_out_t *out, const tars_plan_t *msg, const uint8_t hash[32], int code,
                   const char *reason)
{
    exec_status_t *st = &out->st;
    out->status = true;
    memset(st, 0, sizeof *st);
    st->state = EXEC_STATUS_REJECTED;
    st->plan_id = msg->plan_id;
    if (hash)
        memcpy(st->plan_hash, hash, 32);
    st->reason_code = (int16_t)code;
    snprintf(st->reason, sizeof st->reason, "%s", reason);
    copy_name(st->sender, msg->sender);
    snprintf(out->note, sizeof out->note, "exec: plan %lld from '%s' REJECTED (%s): %s",
             (long long)msg->plan_id, msg->sender ? msg->sender : "", exec_code_name(code), reason);
}

/* Why the robot cannot start a plan now, or NULL. */
static const char *not_ready(const exec_t *x, int64_t now_us, const robot_state_t *latest,
                             char *buf, size_t len)
{
    if (x->last_link != ROBOT_LINK_OK) {
        snprintf(buf, len, "controller link is %s",
                 x->last_link == ROBOT_LINK_FAULT ? "in FAULT" : "not connected yet");
        return buf;
    }
    if (!latest) {
        snprintf(buf, len, "no measured state from the controller yet");
        return buf;
    }
    if (now_us - latest->host_us > x->cfg.state_timeout_us) {
        snprintf(buf, len, "latest measured state is %lld ms old (limit %lld ms)",
                 (long long)((now_us - latest->host_us) / 1000),
                 (long long)(x->cfg.state_timeout_us / 1000));
        return buf;
    }
    if (latest->flags & WIRE_FLAG_ESTOP) {
        snprintf(buf, len, "emergency stop is active");
        return buf;
    }
    if (latest->flags & WIRE_FLAG_FAULT) {
        snprintf(buf, len, "controller reports FAULT");
        return buf;
    }
    return NULL;
}

/* ------------------------------------------------------------ plans */

void exec_on_plan(exec_t *x, const tars_plan_t *msg, int64_t now_us, const robot_state_t *latest,
                  exec_out_t *out)
{
    char why[320];
    out_clear(out);
    const char *sender = msg->sender ? msg->sender : "";
    plan_t *p = plan_from_msg(msg, why, sizeof why);
    if (!p) {
        reject(out, msg, NULL, EXEC_ERR_BAD_PLAN, why);
        return;
    }
    uint8_t h[32];
    plan_hash(p, h);
    const char *holder = exec_lease_holder(x, now_us);
    if (holder && strcmp(holder, sender) != 0) {
        snprintf(why, sizeof why, "'%s' holds the control lease; plans from '%s' are refused",
                 holder, sender);
        reject(out, msg, h, EXEC_ERR_LEASE_HELD, why);
        plan_destroy(p);
        return;
    }
    if (active(x)) {
        snprintf(why, sizeof why, "plan %lld is %s; stop it before sending another",
                 (long long)x->plan_id, exec_state_name(x->state));
        reject(out, msg, h, EXEC_ERR_BUSY, why);
        plan_destroy(p);
        return;
    }
    char buf[200];
    const char *nr = not_ready(x, now_us, latest, buf, sizeof buf);
    if (nr) {
        snprintf(why, sizeof why, "robot not ready: %s", nr);
        reject(out, msg, h, EXEC_ERR_ROBOT_NOT_READY, why);
        plan_destroy(p);
        return;
    }
    plan_verdict_t v;
    if (plan_validate(&x->cfg.rules, &x->cfg.model, p, latest->q, &v) != PLAN_OK) {
        reject(out, msg, h, v.code, v.reason);
        plan_destroy(p);
        return;
    }

    plan_destroy(x->plan);
    x->plan = p;
    memcpy(x->hash, h, 32);
    x->plan_id = p->plan_id;
    copy_name(x->plan_sender, sender);
    if (!holder) /* free (or lapsed): the lease is taken now; its holder keeps the age */
        x->lease_since_us = now_us;
    copy_name(x->holder, sender);
    x->last_heartbeat_us = now_us; /* the plan itself proves the holder is alive */
    x->tau = 0;
    x->s = 1;
    x->last_tick_us = -1;
    x->ramping = false;
    x->settling = false;
    x->waypoint = 0;
    x->sp_count = x->sp_next = 0;
    x->state = EXEC_ACCEPTED;
    /* After any STOP (ours, the operator's, or on reconnect) the controller
     * refuses setpoints until ENABLE; drives off after an e-stop likewise.
     * The new plan is the operator's explicit act that re-arms it. */
    if (!x->armed || !(latest->flags & WIRE_FLAG_ENABLED)) {
        out->enable = true;
        x->armed = true;
    }
    snprintf(why, sizeof why, "accepted from '%s': %d waypoints, %.3f s", sender, p->num_points,
             v.duration);
    status(x, out, EXEC_ACCEPTED, 0, why, now_us);
}

/* ------------------------------------------------------------ commands */

static void start_ramp(exec_t *x, double to, int64_t now_us)
{
    x->ramp_from = x->s;
    x->ramp_to = to;
    x->ramp_len_s = x->cfg.pause_ramp_s * fabs(to - x->s);
    x->ramp_start_us = now_us;
    x->ramping = x->ramp_len_s > 0;
    if (!x->ramping)
        x->s = to;
}

static bool refers_to_plan(const exec_t *x, const tars_command_t *cmd)
{
    return cmd->plan_id == 0 || cmd->plan_id == x->plan_id;
}

int exec_on_command(exec_t *x, const tars_command_t *cmd, int64_t now_us, exec_out_t *out)
{
    char why[320];
    out_clear(out);
    const char *sender = cmd->sender ? cmd->sender : "";
    if (cmd->command == TARS_COMMAND_T_STOP) {
        /* Stop always wins: any authenticated sender, any state. */
        snprintf(why, sizeof why, "STOP command from '%s'", sender);
        halt(x, out, EXEC_STOPPED, EXEC_ERR_STOP_COMMAND, why, now_us);
        return 0;
    }
    const char *holder = exec_lease_holder(x, now_us);
    if (holder && strcmp(holder, sender) != 0) {
        snprintf(out->note, sizeof out->note,
                 "exec: command %d from '%s' refused (LEASE_HELD): '%s' holds the lease",
                 cmd->command, sender, holder);
        return EXEC_ERR_LEASE_HELD;
    }
    switch (cmd->command) {
    case TARS_COMMAND_T_HEARTBEAT:
        if (active(x))
            x->last_heartbeat_us = now_us;
        return 0;
    case TARS_COMMAND_T_PAUSE:
        if (!active(x) || !refers_to_plan(x, cmd))
            break;
        if (x->state != EXEC_PAUSED) {
            start_ramp(x, 0.0, now_us);
            x->state = EXEC_PAUSED;
            snprintf(why, sizeof why, "PAUSE from '%s': slowing to rest in <= %.2f s", sender,
                     x->cfg.pause_ramp_s * x->s);
            status(x, out, EXEC_PAUSED, 0, why, now_us);
        }
        return 0;
    case TARS_COMMAND_T_RESUME:
        if (x->state != EXEC_PAUSED || !refers_to_plan(x, cmd))
            break;
        start_ramp(x, 1.0, now_us);
        x->state = x->last_tick_us < 0 ? EXEC_ACCEPTED : EXEC_EXECUTING;
        snprintf(why, sizeof why, "RESUME from '%s'", sender);
        status(x, out, (int8_t)x->state, 0, why, now_us);
        return 0;
    case TARS_COMMAND_T_ENABLE:
        if (!active(x)) {
            out->enable = true;
            x->armed = true;
        }
        return 0;
    case TARS_COMMAND_T_DISABLE:
        /* The controller's DISABLE is a controlled stop plus brakes; a STOP
         * first keeps "stop before anything else" uniform. */
        if (active(x)) {
            snprintf(why, sizeof why, "DISABLE command from '%s'", sender);
            halt(x, out, EXEC_STOPPED, EXEC_ERR_DISABLED, why, now_us);
        }
        out->stop = true;
        out->disable = true;
        x->armed = false;
        return 0;
    case TARS_COMMAND_T_HOME:
        snprintf(out->note, sizeof out->note,
                 "exec: HOME from '%s' refused (UNSUPPORTED): send a plan to the home pose",
                 sender);
        return EXEC_ERR_UNSUPPORTED;
    default:
        snprintf(out->note, sizeof out->note, "exec: unknown command %d from '%s' refused",
                 cmd->command, sender);
        return EXEC_ERR_UNSUPPORTED;
    }
    snprintf(out->note, sizeof out->note,
             "exec: command %d (plan %lld) from '%s' refused (NO_PLAN): state %s, plan %lld",
             cmd->command, (long long)cmd->plan_id, sender, exec_state_name(x->state),
             (long long)x->plan_id);
    return EXEC_ERR_NO_PLAN;
}

void exec_note_stop(exec_t *x)
{
    x->armed = false;
}

/* ------------------------------------------------------------ link */

void exec_on_link(exec_t *x, int link_state, int64_t now_us, exec_out_t *out)
{
    out_clear(out);
    if (link_state == x->last_link)
        return;
    int was = x->last_link;
    x->last_link = link_state;
    if (link_state == ROBOT_LINK_OK) {
        /* Stop on (re)connect: whatever the controller was doing before we
         * could see it, it must not carry on. Never resume a plan. */
        out->stop = true;
        x->armed = false;
        snprintf(out->note, sizeof out->note, "exec: controller link %s -> OK: STOP sent",
                 was == ROBOT_LINK_FAULT ? "FAULT" : "CONNECTING");
        return;
    }
    if (active(x)) {
        char why[160];
        snprintf(why, sizeof why, "controller link %s during motion",
                 link_state == ROBOT_LINK_FAULT ? "FAULT" : "lost");
        halt(x, out, EXEC_ABORTED, EXEC_ERR_LINK_FAULT, why, now_us);
    }
}

void exec_on_commands_lost(exec_t *x, const char *why, int64_t now_us, exec_out_t *out)
{
    out_clear(out);
    if (active(x))
        halt(x, out, EXEC_ABORTED, EXEC_ERR_COMMANDS_LOST, why, now_us);
}

/* ------------------------------------------------------------ tick */

static void remember_setpoint(exec_t *x, int64_t now_us, const double q[PLAN_JOINTS])
{
    sp_entry_t *e = &x->sp[x->sp_next];
    e->us = now_us;
    memcpy(e->q, q, sizeof e->q);
    x->sp_next = (x->sp_next + 1) % SP_RING;
    if (x->sp_count < SP_RING)
        x->sp_count++;
}

/* Distance of the measured joint from the range the setpoints covered over
 * the following window before the measurement (the controller lags its
 * setpoints by transport + servo delay; the window absorbs that lag, the
 * threshold is what is left for real deviation). Returns the worst joint. */
static int following_error(const exec_t *x, const robot_state_t *st, double *err)
{
    if (x->sp_count == 0)
        return -1;
    double lo[PLAN_JOINTS], hi[PLAN_JOINTS];
    for (int j = 0; j < PLAN_JOINTS; j++)
        lo[j] = INFINITY, hi[j] = -INFINITY;
    int64_t from = st->host_us - x->cfg.following_window_us;
    int used = 0;
    for (int i = 0; i < x->sp_count; i++) {
        const sp_entry_t *e = &x->sp[(x->sp_next - 1 - i + SP_RING) % SP_RING];
        /* Always include the newest entry older than the window: it was the
         * setpoint in force when the window began. */
        bool old = e->us < from;
        for (int j = 0; j < PLAN_JOINTS; j++) {
            lo[j] = fmin(lo[j], e->q[j]);
            hi[j] = fmax(hi[j], e->q[j]);
        }
        used++;
        if (old)
            break;
    }
    int worst = -1;
    *err = 0;
    for (int j = 0; j < PLAN_JOINTS && used; j++) {
        double d = fmax(0.0, fmax(lo[j] - st->q[j], st->q[j] - hi[j]));
        if (!isfinite(st->q[j]))
            d = INFINITY;
        if (d > *err) {
            *err = d;
            worst = j;
        }
    }
    return worst;
}

static void advance_clock(exec_t *x, int64_t now_us)
{
    if (x->last_tick_us < 0) {
        x->last_tick_us = now_us;
        return;
    }
    double dt = (double)(now_us - x->last_tick_us) * 1e-6;
    x->last_tick_us = now_us;
    if (dt <= 0)
        return;
    double s0 = x->s;
    if (x->ramping) {
        double u = (double)(now_us - x->ramp_start_us) * 1e-6 / x->ramp_len_s;
        if (u >= 1) {
            x->s = x->ramp_to;
            x->ramping = false;
        } else {
            x->s = x->ramp_from + (x->ramp_to - x->ramp_from) * 0.5 * (1 - cos(M_PI * u));
        }
    }
    /* Trapezoid: tau never advances faster than wall time (s <= 1), so no
     * setpoint step exceeds what the validated velocities allow in dt. */
    x->tau += 0.5 * (s0 + x->s) * dt;
    double d = plan_duration(x->plan);
    if (x->tau > d)
        x->tau = d;
}

/* Checks that apply in every state with a plan in motion; true if halted. */
static bool protective_checks(exec_t *x, int64_t now_us, const robot_state_t *latest,
                              exec_out_t *out)
{
    char why[320];
    if (x->last_link != ROBOT_LINK_OK) {
        halt(x, out, EXEC_ABORTED, EXEC_ERR_LINK_FAULT, "controller link not OK", now_us);
        return true;
    }
    if (!latest || now_us - latest->host_us > x->cfg.state_timeout_us) {
        snprintf(why, sizeof why, "no measured state for %lld ms (limit %lld ms)",
                 latest ? (long long)((now_us - latest->host_us) / 1000) : -1LL,
                 (long long)(x->cfg.state_timeout_us / 1000));
        halt(x, out, EXEC_ABORTED, EXEC_ERR_LINK_FAULT, why, now_us);
        return true;
    }
    if (latest->flags & WIRE_FLAG_FAULT) {
        halt(x, out, EXEC_ABORTED, EXEC_ERR_CONTROLLER_FAULT, "controller reports FAULT", now_us);
        return true;
    }
    int64_t since = now_us - x->last_heartbeat_us;
    if (since > x->cfg.heartbeat_timeout_us) {
        snprintf(why, sizeof why, "no HEARTBEAT from '%s' for %.1f ms (limit %.1f ms)", x->holder,
                 since / 1000.0, x->cfg.heartbeat_timeout_us / 1000.0);
        halt(x, out, EXEC_ABORTED, EXEC_ERR_HEARTBEAT_LOST, why, now_us);
        return true;
    }
    double err;
    int j = following_error(x, latest, &err);
    if (j >= 0 && err > x->cfg.following_error_rad) {
        snprintf(why, sizeof why,
                 "J%d measured %.4f rad is %.4f rad from the recent setpoints (limit %.4f)", j + 1,
                 latest->q[j], err, x->cfg.following_error_rad);
        halt(x, out, EXEC_ABORTED, EXEC_ERR_FOLLOWING, why, now_us);
        return true;
    }
    return false;
}

void exec_tick(exec_t *x, int64_t now_us, const robot_state_t *latest, exec_out_t *out)
{
    out_clear(out);
    /* E-stop is mirrored in every state, and only ever stops things. */
    bool estop = latest && (latest->flags & WIRE_FLAG_ESTOP);
    if (estop && !x->estop) {
        x->estop = true;
        halt(x, out, EXEC_ABORTED, EXEC_ERR_ESTOP, "emergency stop pressed", now_us);
        return;
    }
    if (!estop && x->estop && latest) {
        x->estop = false;
        status(x, out, (int8_t)x->state, EXEC_ERR_ESTOP,
               "emergency stop released; nothing restarts: send a new plan", now_us);
        snprintf(out->note, sizeof out->note, "exec: %s", out->st.reason);
        return;
    }
    if (!active(x))
        return;
    if (protective_checks(x, now_us, latest, out))
        return;

    bool changed = false;
    if (x->state == EXEC_ACCEPTED) {
        x->state = EXEC_EXECUTING;
        changed = true;
    }
    advance_clock(x, now_us);
    double q[PLAN_JOINTS];
    int k = plan_sample(x->plan, x->tau, q, NULL);
    if (k >= 0)
        x->waypoint = k;
    double d = plan_duration(x->plan);
    if (x->tau >= d) {
        /* End of the plan: hold the final setpoint until the arm is there. */
        if (!x->settling) {
            x->settling = true;
            x->settle_start_us = now_us;
        }
        double worst = 0;
        for (int j = 0; j < PLAN_JOINTS; j++)
            worst = fmax(worst, fabs(latest->q[j] - q[j]));
        if (worst <= x->cfg.settle_tol_rad) {
            x->state = EXEC_COMPLETED;
            x->lease_until_us = now_us + x->cfg.lease_grace_us;
            char why[160];
            snprintf(why, sizeof why, "completed: final error %.4f rad", worst);
            status(x, out, EXEC_COMPLETED, 0, why, now_us);
            return; /* no setpoint: the controller holds the last one */
        }
        if (now_us - x->settle_start_us > x->cfg.settle_timeout_us) {
            char why[200];
            snprintf(why, sizeof why,
                     "arm still %.4f rad from the final waypoint %.1f s after "
                     "the end (limit %.4f)",
                     worst, x->cfg.settle_timeout_us / 1e6, x->cfg.settle_tol_rad);
            halt(x, out, EXEC_ABORTED, EXEC_ERR_NOT_SETTLED, why, now_us);
            return;
        }
    }
    out->setpoint = true;
    memcpy(out->q, q, sizeof q);
    out->gripper = plan_sample_gripper(x->plan, x->tau);
    remember_setpoint(x, now_us, q);
    if (changed)
        status(x, out, (int8_t)x->state, 0, "executing", now_us);
    else if (now_us - x->last_status_us >= x->cfg.status_period_us)
        status(x, out, (int8_t)x->state, 0, x->state == EXEC_PAUSED ? "paused" : "executing",
               now_us);
}
