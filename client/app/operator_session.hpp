// The operator's session, shared by the window and by --headless --script:
// the input state machine (operator/) fed with the measured joint state, the
// master arm and the --script events; its commands carried out (signed STOP,
// send, pause/resume through tools/PlanLink; heartbeats while our plan runs);
// the plan's ghosts, checks and the phantom handed to the frame pipeline; and
// what the HUD shows (data age, links, e-stop, lease, plan state).
#pragma once

#include <lcm/lcm-cpp.hpp>

#include <atomic>
#include <memory>
#include <thread>
#include <vector>
#include <optional>
#include <string>

#include "client_options.hpp"
#include "frame_pipeline.hpp"
#include "headless_loop.hpp"
#include "lcm_input.hpp"
#include "operator/operator_state.hpp"
#include "operator/plan_check.hpp"
#include "operator/script.hpp"
#include "plan_link.hpp"

namespace tars::client
{

// A plan's arm this near a stereo obstacle voxel is flagged (--obstacles).
constexpr double kObstacleMargin = 0.01;

// Older data than this is stale: the age turns red and Send is disabled.
constexpr int64_t kStaleVideoUs = 500000;
constexpr int64_t kStaleJointsUs = 250000;

struct SessionView {
    double video_age_ms = NAN; // now - the newest pair's older capture time
    bool video_stale = true;
    bool joints_stale = true;
    int8_t robot_link = -1; // joint_state_t::LINK_*, -1 unknown
    bool estop = false, enabled = false;
    int cameras_streaming = -1; // from TARS_STATUS; -1 unknown
    int cameras = 0;
    bool status_stale = true;
    bool master_seen = false, master_link_ok = false;
    std::string lease;        // who holds the control lease: TARS_STATUS's lease_holder
    bool lease_other = false; // held by another sender: our plans would be refused
    std::string plan_state;   // of our last sent plan: "EXECUTING 40% (segment 1)", ...
    double plan_progress = 0;
    bool plan_active = false; // ours: sent, not final
};

// The lease as the HUD shows it, from TARS_STATUS (me: our sender name):
// "free", "this client (me), 4.1 s" or "'op2@lab' (another client), 4.1 s,
// lapses in 1.2 s". *other: held by someone else.
std::string lease_words(const tars::server_status_t &s, const std::string &me, bool *other);

class OperatorSession : public LoopHook
{
  public:
    // Loads --script and --key (errors name the file). `lcm` must outlive it.
    ~OperatorSession() override;
    static std::unique_ptr<OperatorSession> create(const char *prog, const Options &o,
                                                   const PipelineSetup &setup, lcm::LCM &lcm,
                                                   std::string *err);

    // One step: new measured/master data and due script events into the
    // state machine, its commands carried out, the pipeline updated.
    bool before_pair(LcmInput &in, FramePipeline &p) override;
    bool done() const override
    {
        return script_ && script_->quit();
    }

    void push(const tars::op::Event &e)
    {
        state_.handle(e);
    }
    tars::op::OperatorState &state()
    {
        return state_;
    }
    const tars::op::OperatorState &state() const
    {
        return state_;
    }
    const tars::op::PlanCheck &check() const
    {
        return check_;
    }
    const SessionView &view() const
    {
        return view_;
    }
    bool have_key() const
    {
        return link_.is_open();
    }
    // SHA-256 (hex) of the plan as it would be sent now, "" if none.
    std::string plan_hash_hex() const;
    // Counts of commands actually published (tests read the log lines).
    long stops_sent() const
    {
        return stops_sent_;
    }
    // View and fullscreen commands, for the window (headless: ignored).
    std::vector<tars::op::Command> take_window_commands()
    {
        std::vector<tars::op::Command> c;
        c.swap(pending_window_);
        return c;
    }

  private:
    OperatorSession(const char *prog, const Options &o, const PipelineSetup &setup);
    void run_commands(FramePipeline &p, int64_t now);
    void refresh_plan(FramePipeline &p, int64_t now);
    bool plan_has_run() const
    {
        return sent_completed_ && sent_revision_ == state_.plan_revision();
    }
    void report_check();
    void update_view(const LcmInput &in, int64_t now);
    void follow_status(int64_t now);
    void send_plan(int64_t now);
    void save_registration();
    void log(const std::string &line) const;

    const char *prog_;
    Options opt_;
    PipelineSetup setup_;
    tars::op::OperatorState state_;
    tars::kin::CollisionChecker cc_;
    tars::op::PlanCheck check_;
    tars::plan::PlanLink link_;
    std::string sender_; // --sender, or tars-client@HOST: the name our plans carry
    std::optional<tars::op::ScriptPlayer> script_;
    int64_t script_t0_ = 0; // set at the first measured joint state
    int64_t last_joints_rx_ = 0, last_master_rx_ = 0, last_check_ = 0;
    int64_t newest_capture_us_ = 0;
    bool video_said_ = false; // the video's state has been logged once
    int checked_revision_ = -1;
    std::vector<bool> drawn_fails_; // the check's verdict the ghosts show
    bool drawn_start_wrong_ = false;
    bool obstacles_waiting_ = false; // --obstacles on, its map not ready: Send waits
    bool obstacles_said_ = false;
    std::string reported_summary_; // the verdict last printed
    bool reported_ok_ = false;
    size_t messages_logged_ = 0;
    bool follow_actual_ = false; // headless without --script/--phantom: as before
    // our plan on the server
    bool sent_ = false;
    uint8_t sent_hash_[32]{};
    // The plan's revision as confirmed and as sent, and whether the server
    // said it COMPLETED: the arm then stands at the plan's end by design, so
    // while unchanged it is shown as run, not as starting in the wrong place.
    int pending_revision_ = -1, sent_revision_ = -1;
    bool sent_completed_ = false;
    int64_t sent_plan_id_ = 0, last_status_us_ = 0, next_heartbeat_ = 0;
    int stops_pending_ = 0;
    long stops_sent_ = 0;
    SessionView view_;
    std::string lease_logged_ = "\x01"; // the holder last logged (never a sender name)
    std::vector<tars::op::Command> pending_window_;
    // The plan as the confirmation shows it (plan_id fixed, so the hash shown
    // is the hash sent).
    std::optional<tars::op::PlanDoc> pending_;
    // HEARTBEATs at 20 Hz from a thread of their own while our plan is
    // active: a slow frame (rendering, PNG files) must never starve the
    // server's 200 ms heartbeat watchdog. 0: none due.
    std::atomic<int64_t> heartbeat_plan_{0};
    std::atomic<bool> heartbeat_quit_{false};
    std::thread heartbeat_;
};

} // namespace tars::client
