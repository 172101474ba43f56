// tars-status's model and views (status_view.hpp).
#include "status_view.hpp"

#include <cstdio>

namespace tars::status
{

namespace
{

// JSON string escaping for the few characters device names and reasons may hold.
std::string q(const std::string &s)
{
    std::string o = "\"";
    for (char c : s) {
        if (c == '"' || c == '\\') {
            o += '\\';
            o += c;
        } else if (static_cast<unsigned char>(c) < 0x20) {
            char b[8];
            std::snprintf(b, sizeof b, "\\u%04x", c);
            o += b;
        } else {
            o += c;
        }
    }
    return o + "\"";
}

// A number with `digits` decimals (JSON has no NaN: none reach here).
std::string num(double v, int digits = 2)
{
    char b[64];
    std::snprintf(b, sizeof b, "%.*f", digits, v);
    return b;
}

double age_s(int64_t now_us, int64_t then_us)
{
    return (now_us - then_us) / 1e6;
}

} // namespace

const char *camera_state_name(int8_t s)
{
    switch (s) {
    case camera_status_t::STATE_CLOSED:
        return "closed";
    case camera_status_t::STATE_STREAMING:
        return "streaming";
    case camera_status_t::STATE_STALLED:
        return "stalled";
    case camera_status_t::STATE_GONE:
        return "gone";
    default:
        return "?";
    }
}

const char *link_name(int8_t link)
{
    switch (link) {
    case joint_state_t::LINK_CONNECTING:
        return "connecting";
    case joint_state_t::LINK_OK:
        return "ok";
    case joint_state_t::LINK_FAULT:
        return "fault";
    case -1:
        return "none";
    default:
        return "?";
    }
}

const char *plan_state_name(int8_t s)
{
    static const char *const names[] = {"RECEIVED", "REJECTED",  "ACCEPTED", "EXECUTING",
                                        "PAUSED",   "COMPLETED", "ABORTED",  "STOPPED"};
    return s >= 0 && s < 8 ? names[s] : "?";
}

std::string lease_text(const server_status_t &s)
{
    if (s.lease_holder.empty())
        return "free (the next accepted plan takes it)";
    char b[256];
    if (s.lease_expires_us < 0)
        std::snprintf(b, sizeof b, "held by '%s' for %.1f s; its plan is active",
                      s.lease_holder.c_str(), s.lease_age_us / 1e6);
    else
        std::snprintf(b, sizeof b, "held by '%s' for %.1f s; lapses in %.1f s",
                      s.lease_holder.c_str(), s.lease_age_us / 1e6, s.lease_expires_us / 1e6);
    return b;
}

void StatusView::on_message(const std::string &channel, int64_t size, int64_t now_us)
{
    if (window_start_us_ < 0)
        window_start_us_ = now_us;
    ChannelCount &c = channels_[channel];
    c.messages++;
    c.bytes += size;
    c.window_messages++;
    c.window_bytes += size;
}

void StatusView::close_window(int64_t now_us)
{
    if (window_start_us_ < 0) {
        window_start_us_ = now_us;
        return;
    }
    double dt = (now_us - window_start_us_) / 1e6;
    if (dt <= 0)
        return;
    for (auto &kv : channels_) {
        ChannelCount &c = kv.second;
        c.hz = c.window_messages / dt;
        c.kbytes_per_s = c.window_bytes / dt / 1e3;
        c.window_messages = c.window_bytes = 0;
    }
    window_start_us_ = now_us;
}

void StatusView::on_status(const server_status_t &m, int64_t now_us)
{
    status_ = m;
    status_us_ = now_us;
}

void StatusView::on_joints(const joint_state_t &m, int64_t now_us)
{
    joints_ = m;
    joints_us_ = now_us;
}

void StatusView::on_master(const master_arm_t &m, int64_t now_us)
{
    master_ = m;
    master_us_ = now_us;
}

void StatusView::on_plan_status(const plan_status_t &m, int64_t now_us)
{
    plan_ = m;
    plan_us_ = now_us;
    // A refusal is repeated while it is the latest status: count each plan once.
    if (m.state == plan_status_t::REJECTED && m.plan_id != last_rejected_plan_) {
        rejected_[m.reason_code]++;
        reject_reason_[m.reason_code] = m.reason;
        last_rejected_plan_ = m.plan_id;
    }
}

std::string StatusView::text(int64_t now_us) const
{
    std::string o;
    char b[512];
    if (!status_) {
        o += "server   no TARS_STATUS yet (is tars-server running on this LCM URL?)\n";
    } else {
        const server_status_t &s = *status_;
        std::snprintf(b, sizeof b,
                      "server   up %.1f s, status %.1f s ago; pairs %lld, "
                      "published %lld, unpaired %lld, skew %d us (max %d)\n",
                      s.uptime_us / 1e6, age_s(now_us, status_us_), static_cast<long long>(s.pairs),
                      static_cast<long long>(s.published), static_cast<long long>(s.unpaired),
                      s.skew_us_last, s.skew_us_max);
        o += b;
        if (s.num_cameras == 0)
            o += "cameras  none\n";
        for (const camera_status_t &c : s.cameras) {
            std::snprintf(b, sizeof b,
                          "camera   %-6s %-22s %-9s %6.2f fps  frames %lld  "
                          "drops %lld  errors %lld\n",
                          c.name.c_str(), c.device.c_str(), camera_state_name(c.state), c.fps,
                          static_cast<long long>(c.frames), static_cast<long long>(c.sequence_gaps),
                          static_cast<long long>(c.error_frames));
            o += b;
        }
        std::snprintf(b, sizeof b, "robot    link %s", link_name(s.robot_link));
        o += b;
        if (joints_) {
            const joint_state_t &j = *joints_;
            std::snprintf(b, sizeof b, "; %s%s%s, state %.1f s ago",
                          j.flags & joint_state_t::FLAG_ENABLED ? "enabled" : "disabled",
                          j.flags & joint_state_t::FLAG_ESTOP ? ", E-STOP" : "",
                          j.flags & joint_state_t::FLAG_MOVING ? ", moving" : "",
                          age_s(now_us, joints_us_));
            o += b;
        } else {
            o += " (no TARS_JOINT_STATE seen: no robot configured, or not connected yet)";
        }
        o += "\n";
        std::snprintf(b, sizeof b, "master   link %s", link_name(s.master_link));
        o += b;
        if (master_) {
            std::snprintf(b, sizeof b, "; %s, dead-man %s", master_->holding ? "HOLDING" : "live",
                          master_->buttons & master_arm_t::BUTTON_ENABLE ? "held" : "released");
            o += b;
        } else {
            o += " (no TARS_MASTER_ARM seen: no master arm configured, or not open yet)";
        }
        o += "\n";
        for (const std::string &f : s.faults)
            o += "fault    " + f + "\n";
        std::snprintf(b, sizeof b, "auth     %lld accepted on TARS_PLAN/TARS_COMMAND",
                      static_cast<long long>(s.auth_accepted));
        o += b;
        for (size_t i = 0; i < s.reject_reason.size() && i < s.reject_count.size(); i++) {
            std::snprintf(b, sizeof b, "; %s %lld", s.reject_reason[i].c_str(),
                          static_cast<long long>(s.reject_count[i]));
            o += b;
        }
        std::snprintf(b, sizeof b, "; robot tty reopened %d times; kernel UDP drops %lld\n",
                      s.robot_reconnects, static_cast<long long>(s.rx_kernel_drops));
        o += b;
    }
    if (plan_) {
        std::snprintf(b, sizeof b, "executor plan %lld %s%s%s, waypoint %d, %.0f %%, %.1f s ago\n",
                      static_cast<long long>(plan_->plan_id), plan_state_name(plan_->state),
                      plan_->reason.empty() ? "" : ": ", plan_->reason.c_str(), plan_->waypoint,
                      plan_->progress * 100, age_s(now_us, plan_us_));
        o += b;
    } else {
        o += "executor no TARS_PLAN_STATUS seen (idle, or the server runs without --key)\n";
    }
    if (status_)
        o += "lease    " + lease_text(*status_) + "\n";
    int64_t total = 0;
    for (const auto &kv : rejected_)
        total += kv.second;
    std::snprintf(b, sizeof b, "rejected %lld plans seen refused", static_cast<long long>(total));
    o += b;
    for (const auto &kv : rejected_) {
        std::snprintf(b, sizeof b, "; code %d x%lld (%s)", kv.first,
                      static_cast<long long>(kv.second), reject_reason_.at(kv.first).c_str());
        o += b;
    }
    o += "\n\nchannel                     msg/s      kB/s    messages\n";
    for (const auto &kv : channels_) {
        std::snprintf(b, sizeof b, "%-24s %8.1f %9.1f %11lld\n", kv.first.c_str(), kv.second.hz,
                      kv.second.kbytes_per_s, static_cast<long long>(kv.second.messages));
        o += b;
    }
    return o;
}

std::string StatusView::json(int64_t now_us) const
{
    std::string o = "{";
    if (status_) {
        const server_status_t &s = *status_;
        o += "\"server\":{\"uptime_s\":" + num(s.uptime_us / 1e6, 3) +
             ",\"status_age_s\":" + num(age_s(now_us, status_us_), 3) +
             ",\"pairs\":" + std::to_string(s.pairs) +
             ",\"published\":" + std::to_string(s.published) +
             ",\"unpaired\":" + std::to_string(s.unpaired) +
             ",\"skew_us_last\":" + std::to_string(s.skew_us_last) +
             ",\"skew_us_max\":" + std::to_string(s.skew_us_max) + "},\"cameras\":[";
        for (size_t i = 0; i < s.cameras.size(); i++) {
            const camera_status_t &c = s.cameras[i];
            o += std::string(i ? "," : "") + "{\"name\":" + q(c.name) +
                 ",\"device\":" + q(c.device) + ",\"state\":" + q(camera_state_name(c.state)) +
                 ",\"fps\":" + num(c.fps) + ",\"frames\":" + std::to_string(c.frames) +
                 ",\"drops\":" + std::to_string(c.sequence_gaps) +
                 ",\"error_frames\":" + std::to_string(c.error_frames) + "}";
        }
        // The server says CONNECTING for a device it does not have, too:
        // "seen" tells whether the device's own channel was heard at all.
        o += "],\"robot\":{\"link\":" + q(link_name(s.robot_link)) +
             ",\"seen\":" + (joints_ ? "true" : "false");
        if (joints_)
            o += std::string(",\"enabled\":") +
                 (joints_->flags & joint_state_t::FLAG_ENABLED ? "true" : "false") +
                 ",\"estop\":" + (joints_->flags & joint_state_t::FLAG_ESTOP ? "true" : "false") +
                 ",\"moving\":" + (joints_->flags & joint_state_t::FLAG_MOVING ? "true" : "false");
        o += "},\"master\":{\"link\":" + q(link_name(s.master_link)) +
             ",\"seen\":" + (master_ ? "true" : "false");
        if (master_)
            o += std::string(",\"holding\":") + (master_->holding ? "true" : "false") +
                 ",\"deadman\":" +
                 (master_->buttons & master_arm_t::BUTTON_ENABLE ? "true" : "false");
        o += "},\"auth\":{\"accepted\":" + std::to_string(s.auth_accepted) + ",\"refused\":{";
        for (size_t i = 0; i < s.reject_reason.size() && i < s.reject_count.size(); i++)
            o += (i ? "," : "") + q(s.reject_reason[i]) + ":" + std::to_string(s.reject_count[i]);
        o += "}},\"robot_reconnects\":" + std::to_string(s.robot_reconnects) +
             ",\"rx_kernel_drops\":" + std::to_string(s.rx_kernel_drops) + ",\"faults\":[";
        for (size_t i = 0; i < s.faults.size(); i++)
            o += (i ? "," : "") + q(s.faults[i]);
        o += "],\"lease\":{\"holder\":" + (s.lease_holder.empty() ? "null" : q(s.lease_holder)) +
             ",\"age_s\":" + num(s.lease_age_us / 1e6, 3) + ",\"expires_in_s\":" +
             (s.lease_expires_us < 0 ? "null" : num(s.lease_expires_us / 1e6, 3)) + "},";
    } else {
        o += "\"server\":null,";
    }
    if (plan_)
        o += "\"executor\":{\"plan_id\":" + std::to_string(plan_->plan_id) +
             ",\"state\":" + q(plan_state_name(plan_->state)) +
             ",\"reason_code\":" + std::to_string(plan_->reason_code) +
             ",\"reason\":" + q(plan_->reason) +
             ",\"waypoint\":" + std::to_string(plan_->waypoint) +
             ",\"progress\":" + num(plan_->progress, 4) + "},";
    else
        o += "\"executor\":null,";
    o += "\"rejected\":{";
    bool first = true;
    for (const auto &kv : rejected_) {
        o += std::string(first ? "" : ",") + "\"" + std::to_string(kv.first) +
             "\":" + std::to_string(kv.second);
        first = false;
    }
    o += "},\"channels\":{";
    first = true;
    for (const auto &kv : channels_) {
        o += std::string(first ? "" : ",") + q(kv.first) + ":{\"hz\":" + num(kv.second.hz) +
             ",\"kbytes_per_s\":" + num(kv.second.kbytes_per_s, 1) +
             ",\"messages\":" + std::to_string(kv.second.messages) + "}";
        first = false;
    }
    return o + "}}";
}

} // namespace tars::status
