// The signed side of a client: loads the shared key, stamps and signs plans
// and commands (auth_sign_*), publishes them on TARS_PLAN / TARS_COMMAND and
// collects TARS_PLAN_STATUS. tars-plan send/stop and the operator's window
// both use this one implementation; tars-teleop streams teleop_t through it (docs/safety.md,
// "Execution").
//
//   PlanLink l;
//   if (!l.open("key", tars::plan::default_sender("tars-client"), lcm, &err)) ...
//   uint8_t hash[32];
//   l.send_plan(plan, hash);                 // signed, published
//   l.send_command(TARS_COMMAND_T_HEARTBEAT, plan->plan_id);   // >= 10 Hz while it runs
//   for (const PlanStatus &s : l.take_statuses()) ...
#pragma once

#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

#include <lcm/lcm.h>

#include "auth.h"
#include "plan.h"
#include "checked_sub.hpp"
#include "tars_plan_status_t.h"

namespace tars::plan
{

constexpr int64_t kHeartbeatUs = 50000; // 20 Hz: 4 chances per the server's 200 ms timeout

struct PlanStatus {
    int8_t state = -1; // tars_plan_status_t constants
    int16_t code = 0;
    int32_t waypoint = 0;
    double progress = 0;
    int64_t plan_id = 0;
    uint8_t hash[32]{};
    std::string reason;
    int64_t seq = 0;            // the server's publication order
    std::string request_sender; // the TARS_PLAN this status answers
    int64_t request_counter = 0;
};

// "ROLE@HOST": printable, no spaces, <= 63 bytes, as the verifier requires.
std::string default_sender(const char *role);
// 1..63 printable characters, no spaces.
bool sender_ok(const std::string &s);
// "EXECUTING", ...; "UNKNOWN" for anything else.
const char *plan_state_name(int8_t state);
const char *plan_reason_name(int16_t code);
bool plan_state_final(int8_t state); // COMPLETED, REJECTED, ABORTED, STOPPED

class PlanLink
{
  public:
    PlanLink() = default;
    PlanLink(const PlanLink &) = delete;
    PlanLink &operator=(const PlanLink &) = delete;
    ~PlanLink();

    // Loads key_file and subscribes TARS_PLAN_STATUS on `lcm`, which stays
    // the caller's (not destroyed here). False + *err naming the file or field.
    bool open(const char *key_file, const std::string &sender, lcm_t *lcm, std::string *err);
    // The same on a handle of its own for URL (null: LCM's default).
    bool open_url(const char *key_file, const std::string &sender, const char *url,
                  std::string *err);

    // 0, or -EINVAL (signing) / -EIO (publishing). Thread-safe with
    // send_plan: one counter sequence for every thread (a heartbeat thread).
    int send_command(int8_t what, int64_t plan_id);
    // One target of a direct-teleoperation stream (teleop_t on TARS_TELEOP,
    // docs/protocol.md): the same key and counter sequence as the commands,
    // because the server's replay state is per sender. 0, -EINVAL, -EIO.
    int send_teleop(int64_t session_id, int64_t seq, bool deadman, const double q[6],
                    double gripper, int64_t sample_us);
    // Signs and publishes p; *hash_out is plan_hash(p), what statuses carry.
    int send_plan(const plan_t *p, uint8_t hash_out[32]);
    // n STOPs, each with a fresh counter (UDP may drop one), gap_us apart.
    void stop_burst(int n, int gap_us);

    // Statuses received since the last call, in order. Only those that
    // answer this link's last plan (its sender and counter: another
    // sender's rejection of the same plan file is not ours) and that come
    // in the server's publication order (a late one never undoes a newer).
    // Before this link sent a plan (tars-plan stop): every status.
    std::vector<PlanStatus> take_statuses();
    long statuses_out_of_order() const
    {
        return out_of_order_;
    }
    // TARS_PLAN_STATUS datagrams that did not decode (counted, never printed).
    uint64_t statuses_undecodable() const
    {
        return sub_.undecodable();
    }
    lcm_t *lcm() const
    {
        return lcm_;
    }
    const std::string &sender() const
    {
        return sender_;
    }
    bool is_open() const
    {
        return lcm_ != nullptr;
    }
    int32_t key_id() const
    {
        return key_.id;
    } // for messages: "the server does not know key id N"

  private:
    bool load_key(const char *key_file, const std::string &sender, std::string *err);
    static void on_status(const lcm_recv_buf_t *, const char *, const tars_plan_status_t *m,
                          void *user);
    auth_key_t key_{};
    auth_clock_t clock_{};
    lcm_t *lcm_ = nullptr;
    bool own_lcm_ = false;
    std::string sender_;
    std::vector<PlanStatus> queue_;
    int64_t plan_counter_ = 0; // counter of the last plan sent, 0: none yet
    int64_t last_seq_ = 0;     // of the last status of that plan taken
    long out_of_order_ = 0;
    std::mutex sign_mutex_; // stamping, signing and publishing
    CheckedSub<tars_plan_status_t, tars_plan_status_t_decode, tars_plan_status_t_decode_cleanup>
        sub_;
};

} // namespace tars::plan
