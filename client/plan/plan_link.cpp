#include "plan_link.hpp"
#include "host_check.h"

#include <cstdio>

#include <cctype>
#include <cerrno>
#include <cstring>
#include <unistd.h>

#include "exec_codes.h"
#include "tars_command_t.h"
#include "tars_plan_t.h"
#include "tars_teleop_t.h"

namespace tars::plan
{
namespace
{

constexpr const char *kPlan = "TARS_PLAN";
constexpr const char *kCommand = "TARS_COMMAND";
constexpr const char *kTeleop = "TARS_TELEOP";
constexpr const char *kStatus = "TARS_PLAN_STATUS";

} // namespace

std::string default_sender(const char *role)
{
    char host[64] = "localhost";
    gethostname(host, sizeof host - 1);
    std::string s = std::string(role) + "@";
    for (const char *p = host; *p && s.size() < AUTH_SENDER_MAX; ++p)
        if (std::isalnum(static_cast<unsigned char>(*p)) || *p == '.' || *p == '-' || *p == '_')
            s += *p;
    return s;
}

bool sender_ok(const std::string &s)
{
    if (s.empty() || s.size() > AUTH_SENDER_MAX)
        return false;
    for (char ch : s)
        if (ch <= ' ' || ch > '~')
            return false;
    return true;
}

const char *plan_state_name(int8_t state)
{
    return exec_state_name(state);
}
const char *plan_reason_name(int16_t code)
{
    return exec_code_name(code);
}

bool plan_state_final(int8_t s)
{
    return s == TARS_PLAN_STATUS_T_COMPLETED || s == TARS_PLAN_STATUS_T_REJECTED ||
           s == TARS_PLAN_STATUS_T_ABORTED || s == TARS_PLAN_STATUS_T_STOPPED;
}

PlanLink::~PlanLink()
{
    tars_key_wipe(&key_);
    sub_.unsubscribe(); // before the LCM it lives on
    if (lcm_ && own_lcm_)
        lcm_destroy(lcm_);
}

bool PlanLink::load_key(const char *key_file, const std::string &sender, std::string *err)
{
    if (!key_file) {
        *err = "--key KEYFILE is required (make one with tars-keygen)";
        return false;
    }
    if (!sender_ok(sender)) {
        *err = "--sender '" + sender + "': want 1..63 printable characters, no spaces";
        return false;
    }
    char e[384];
    if (tars_key_load(key_file, &key_, e, sizeof e) < 0) {
        *err = e;
        return false;
    }
    sender_ = sender;
    return true;
}

bool PlanLink::open(const char *key_file, const std::string &sender, lcm_t *lcm, std::string *err)
{
    if (!load_key(key_file, sender, err))
        return false;
    lcm_ = lcm;
    sub_.subscribe(lcm_, kStatus, on_status, this);
    return true;
}

bool PlanLink::open_url(const char *key_file, const std::string &sender, const char *url,
                        std::string *err)
{
    // The key first: a usage error is reported before any socket is made.
    if (!load_key(key_file, sender, err))
        return false;
    char why[640];
    if (tars_lcm_route_check(url, why, sizeof why) < 0) { // names the missing route and its fix
        *err = why;
        return false;
    }
    lcm_ = lcm_create(url);
    if (!lcm_) {
        *err = std::string("LCM URL '") + (url ? url : "(default)") + "': cannot create";
        return false;
    }
    own_lcm_ = true;
    sub_.subscribe(lcm_, kStatus, on_status, this);
    return true;
}

int PlanLink::send_command(int8_t what, int64_t plan_id)
{
    std::lock_guard<std::mutex> lock(sign_mutex_);
    tars_command_t cmd{};
    cmd.sender = const_cast<char *>(sender_.c_str());
    cmd.command = what;
    cmd.plan_id = plan_id;
    auth_stamp(&clock_, &cmd.counter, &cmd.sign_utime);
    if (auth_sign_command(&key_, kCommand, &cmd) < 0)
        return -EINVAL;
    return tars_command_t_publish(lcm_, kCommand, &cmd) < 0 ? -EIO : 0;
}

int PlanLink::send_teleop(int64_t session_id, int64_t seq, bool deadman, const double q[6],
                          double gripper, int64_t sample_us)
{
    std::lock_guard<std::mutex> lock(sign_mutex_);
    tars_teleop_t msg{};
    msg.sender = const_cast<char *>(sender_.c_str());
    msg.session_id = session_id;
    msg.seq = seq;
    msg.sample_us = sample_us;
    msg.deadman = deadman;
    for (int j = 0; j < 6; j++)
        msg.q[j] = q[j];
    msg.gripper = gripper;
    auth_stamp(&clock_, &msg.counter, &msg.sign_utime);
    if (auth_sign_teleop(&key_, kTeleop, &msg) < 0)
        return -EINVAL;
    return tars_teleop_t_publish(lcm_, kTeleop, &msg) < 0 ? -EIO : 0;
}

int PlanLink::send_plan(const plan_t *p, uint8_t hash_out[32])
{
    plan_hash(p, hash_out);
    std::lock_guard<std::mutex> lock(sign_mutex_);
    std::vector<double *> rows(size_t(p->num_points));
    tars_plan_t msg{};
    plan_to_msg(p, rows.data(), &msg);
    msg.sender = const_cast<char *>(sender_.c_str());
    auth_stamp(&clock_, &msg.counter, &msg.sign_utime);
    if (auth_sign_plan(&key_, kPlan, &msg) < 0)
        return -EINVAL;
    plan_counter_ = msg.counter;
    last_seq_ = 0; // statuses of this request can only be newer than any before
    return tars_plan_t_publish(lcm_, kPlan, &msg) < 0 ? -EIO : 0;
}

void PlanLink::stop_burst(int n, int gap_us)
{
    for (int i = 0; i < n; ++i) {
        send_command(TARS_COMMAND_T_STOP, 0);
        if (i + 1 < n && gap_us > 0)
            usleep(static_cast<useconds_t>(gap_us));
    }
}

std::vector<PlanStatus> PlanLink::take_statuses()
{
    std::vector<PlanStatus> q;
    for (PlanStatus &st : queue_) {
        if (plan_counter_ == 0) { // no plan sent (tars-plan stop): every status
            q.push_back(std::move(st));
            continue;
        }
        if (st.request_sender != sender_ || st.request_counter != plan_counter_)
            continue; // not an answer to our plan
        if (st.seq <= last_seq_) {
            if (out_of_order_++ == 0)
                std::fprintf(stderr,
                             "tars-plan: ignoring a status out of order (seq %lld after "
                             "%lld)\n",
                             static_cast<long long>(st.seq), static_cast<long long>(last_seq_));
            continue;
        }
        last_seq_ = st.seq;
        q.push_back(std::move(st));
    }
    queue_.clear();
    return q;
}

void PlanLink::on_status(const lcm_recv_buf_t *, const char *, const tars_plan_status_t *m,
                         void *user)
{
    auto *l = static_cast<PlanLink *>(user);
    PlanStatus st;
    st.state = m->state;
    st.code = m->reason_code;
    st.waypoint = m->waypoint;
    st.progress = m->progress;
    st.plan_id = m->plan_id;
    std::memcpy(st.hash, m->plan_hash, 32);
    st.reason = m->reason ? m->reason : "";
    st.seq = m->seq;
    st.request_sender = m->request_sender ? m->request_sender : "";
    st.request_counter = m->request_counter;
    l->queue_.push_back(std::move(st));
    if (l->queue_.size() > 1000) // nobody is reading: keep the newest
        l->queue_.erase(l->queue_.begin(), l->queue_.begin() + 500);
}

} // namespace tars::plan
