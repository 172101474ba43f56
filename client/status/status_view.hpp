// tars-status's model and views: what the bus says about a TARS site,
// gathered from TARS_STATUS, TARS_JOINT_STATE, TARS_MASTER_ARM,
// TARS_PLAN_STATUS and the message rate of every channel, and shown as a
// terminal page or one JSON object. No LCM handle here: the tool feeds it
// messages, so tests can feed it too.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>

#include "tars/joint_state_t.hpp"
#include "tars/master_arm_t.hpp"
#include "tars/plan_status_t.hpp"
#include "tars/server_status_t.hpp"

namespace tars::status
{

struct ChannelCount {
    int64_t messages = 0, bytes = 0; // since start
    int64_t window_messages = 0, window_bytes = 0;
    double hz = 0, kbytes_per_s = 0; // over the last closed window
};

class StatusView
{
  public:
    // now_us: CLOCK_MONOTONIC of the caller.
    void on_message(const std::string &channel, int64_t size, int64_t now_us);
    void on_status(const server_status_t &m, int64_t now_us);
    void on_joints(const joint_state_t &m, int64_t now_us);
    void on_master(const master_arm_t &m, int64_t now_us);
    void on_plan_status(const plan_status_t &m, int64_t now_us);
    // Closes the rate window: hz and kB/s per channel over [last close, now].
    void close_window(int64_t now_us);

    bool have_status() const
    {
        return status_.has_value();
    }
    std::string text(int64_t now_us) const; // the page, lines of <= 100 columns
    std::string json(int64_t now_us) const; // one object, one line

  private:
    std::map<std::string, ChannelCount> channels_;
    int64_t window_start_us_ = -1;
    std::optional<server_status_t> status_;
    int64_t status_us_ = 0;
    std::optional<joint_state_t> joints_;
    int64_t joints_us_ = 0;
    std::optional<master_arm_t> master_;
    int64_t master_us_ = 0;
    std::optional<plan_status_t> plan_;
    int64_t plan_us_ = 0;
    // Plans refused, by reason code, as seen on TARS_PLAN_STATUS since start.
    std::map<int, int64_t> rejected_;
    std::map<int, std::string> reject_reason_;
    int64_t last_rejected_plan_ = -1;
};

const char *camera_state_name(int8_t s);
const char *link_name(int8_t link); // -1: "none"
const char *plan_state_name(int8_t s);
// TARS_STATUS's control lease in words: "free (...)", "held by 'op1@lab'
// for 3.2 s; its plan is active" or "...; lapses in 1.4 s".
std::string lease_text(const server_status_t &s);

} // namespace tars::status
