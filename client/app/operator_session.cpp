#include "operator_session.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>

#include "client_setup.hpp"
#include "plan_ghost.hpp"
#include "tars_command_t.h"
#include "tars_plan_status_t.h"
#include "tars_time.h"

namespace tars::client
{
namespace
{

tars::op::OperatorConfig op_config(const Options &o)
{
    tars::op::OperatorConfig c;
    c.plan_path = o.plan_file;
    if (o.phantom_given)
        c.phantom = o.overlay.phantom;
    return c;
}

std::string hex(const uint8_t h[32])
{
    static const char *d = "0123456789abcdef";
    std::string s;
    for (int i = 0; i < 32; i++) {
        s += d[h[i] >> 4];
        s += d[h[i] & 15];
    }
    return s;
}

bool write_pose(const std::string &path, const Eigen::Isometry3d &T, std::string *err)
{
    const std::string tmp = path + ".tmp";
    std::FILE *f = std::fopen(tmp.c_str(), "w");
    if (!f) {
        *err = tmp + ": cannot write";
        return false;
    }
    std::fprintf(f, "# T_camera_base, nudged in tars-client (registration keys)\n"
                    "T_camera_base: {rows: 4, cols: 4, data: [");
    const Eigen::Matrix4d M = T.matrix();
    for (int r = 0; r < 4; r++)
        for (int c = 0; c < 4; c++)
            std::fprintf(f, "%s%.17g", r || c ? ", " : "", M(r, c));
    std::fprintf(f, "]}\n");
    if (std::fclose(f) != 0 || std::rename(tmp.c_str(), path.c_str()) != 0) {
        *err = path + ": cannot write";
        return false;
    }
    return true;
}

} // namespace

OperatorSession::OperatorSession(const char *prog, const Options &o, const PipelineSetup &setup)
    : prog_(prog), opt_(o), setup_(setup), state_(setup.robot, op_config(o)),
      cc_(setup.robot, setup.overlay.collision)
{
}

OperatorSession::~OperatorSession()
{
    heartbeat_quit_ = true;
    if (heartbeat_.joinable())
        heartbeat_.join();
}

std::unique_ptr<OperatorSession> OperatorSession::create(const char *prog, const Options &o,
                                                         const PipelineSetup &setup, lcm::LCM &lcm,
                                                         std::string *err)
{
    std::unique_ptr<OperatorSession> s(new OperatorSession(prog, o, setup));
    s->follow_actual_ = o.headless && o.script_file.empty() && !o.phantom_given;
    if (!o.script_file.empty()) {
        std::vector<tars::op::ScriptLine> lines;
        if (!tars::op::load_script(o.script_file, &lines, err)) {
            *err = "--script " + *err;
            return nullptr;
        }
        s->script_.emplace(std::move(lines));
    }
    s->sender_ = o.sender.empty() ? tars::plan::default_sender("tars-client") : o.sender;
    if (!o.key_file.empty()) {
        if (!s->link_.open(o.key_file.c_str(), s->sender_, lcm.getUnderlyingLCM(), err)) {
            *err = "--key " + *err;
            return nullptr;
        }
        OperatorSession *raw = s.get();
        s->heartbeat_ = std::thread([raw] {
            int64_t next = tars_mono_us();
            while (!raw->heartbeat_quit_) {
                const int64_t id = raw->heartbeat_plan_;
                const int64_t now = tars_mono_us();
                if (id != 0 && now >= next) {
                    raw->link_.send_command(TARS_COMMAND_T_HEARTBEAT, id);
                    next = std::max(next + tars::plan::kHeartbeatUs, now);
                } else if (id == 0) {
                    next = now;
                }
                std::this_thread::sleep_for(std::chrono::milliseconds(5));
            }
        });
    }
    s->state_.handle(tars::op::Event::tick(tars_mono_us())); // the messages' clock
    s->state_.load_initial_plan();
    return s;
}

void OperatorSession::log(const std::string &line) const
{
    std::fprintf(stderr, "%s: %s\n", prog_, line.c_str());
}

std::string OperatorSession::plan_hash_hex() const
{
    tars::op::PlanPtr p = pending_ ? pending_->to_plan() : state_.plan().to_plan();
    if (!p)
        return "";
    uint8_t h[32];
    plan_hash(p.get(), h);
    return hex(h);
}

bool OperatorSession::before_pair(LcmInput &in, FramePipeline &p)
{
    const int64_t now = tars_mono_us();
    using tars::op::Event;
    if (in.have_joints && in.joints_rx_us != last_joints_rx_ && in.last_joints.num_joints == 6) {
        last_joints_rx_ = in.joints_rx_us;
        Event e;
        e.type = Event::Type::kMeasured;
        e.now_us = now;
        for (int i = 0; i < 6; i++)
            e.q[i] = in.last_joints.q[i];
        e.gripper = in.last_joints.gripper;
        state_.handle(e);
        if (script_ && script_t0_ == 0)
            script_t0_ = now;
    }
    if (in.have_master && in.master_rx_us != last_master_rx_ && in.last_master.num_joints == 6) {
        last_master_rx_ = in.master_rx_us;
        Event e;
        e.type = Event::Type::kMaster;
        e.now_us = in.master_rx_us;
        for (int i = 0; i < 6; i++)
            e.master.q[i] = in.last_master.q[i];
        e.master.enable = in.last_master.buttons & tars::master_arm_t::BUTTON_ENABLE;
        e.master.gripper = in.last_master.buttons & tars::master_arm_t::BUTTON_GRIPPER;
        e.master.link_ok = in.last_master.link_state == tars::master_arm_t::LINK_OK;
        e.master.holding = in.last_master.holding;
        state_.handle(e);
    }
    if (script_ && script_t0_ != 0) {
        std::vector<Event> due;
        tars::op::ScriptConditions cond;
        cond.send_gate_open = state_.send_gate_open();
        cond.plan_done = sent_ && !view_.plan_active;
        script_->poll((now - script_t0_) / 1e6, now, &due, cond);
        for (const Event &e : due)
            state_.handle(e);
        for (const std::string &n : script_->take_notes())
            log("note at " + std::to_string(now) + " us: " + n);
        for (const std::string &w : script_->take_wait_reports())
            log("script: " + w +
                (state_.send_gate_open() ? ""
                                         : " (send disabled: " + state_.send_gate_reason() + ")"));
    }
    state_.handle(Event::tick(now));
    if (in.latest)
        newest_capture_us_ = std::min(in.latest->left.capture_us, in.latest->right.capture_us);
    follow_status(now);
    // The check before the send gate: the gate must never open on the
    // previous plan's verdict (a just-opened invalid plan looked sendable
    // for one step).
    refresh_plan(p, now);
    update_view(in, now);
    if (state_.confirm_pending() && !pending_) {
        pending_ = state_.plan();
        pending_revision_ = state_.plan_revision();
        if (pending_->plan_id == 0) // one the operator can tell apart in logs and statuses
            pending_->plan_id = static_cast<int64_t>(std::time(nullptr));
    }
    run_commands(p, now);
    if (!state_.confirm_pending())
        pending_.reset();
    // The phantom the pipeline draws: the preview pose while previewing.
    std::string err;
    if (!follow_actual_)
        p.set_phantom(state_.display_q(), state_.display_gripper(), &err);
    for (; messages_logged_ < state_.messages().size(); messages_logged_++)
        log(state_.messages()[messages_logged_].text);
    // Keep the index valid when the message list drops its oldest entries.
    if (state_.messages().size() >= 50)
        messages_logged_ = state_.messages().size();
    return true;
}

void OperatorSession::refresh_plan(FramePipeline &p, int64_t now)
{
    const bool changed = state_.plan_revision() != checked_revision_;
    if (!changed && now - last_check_ < 250000)
        return;
    last_check_ = now;
    // While our plan runs the arm leaves the plan's start by design: the
    // start-state rule is the server's at acceptance, not during the run.
    // Nor once it has COMPLETED, unchanged: the arm is at its end then.
    std::optional<tars::kin::JointVector> measured;
    if (!view_.plan_active && !plan_has_run())
        measured = state_.measured_q();
    // Unknown obstacles seen by stereo (--obstacles): the client's own
    // warning, never the server's business. Until the map has its pairs
    // the plan cannot look clear: Send waits for it (update_view).
    tars::op::ObstacleTest seen;
    std::shared_ptr<const tars::depth::VoxelMap> vm = p.obstacles();
    obstacles_waiting_ = p.obstacles_on() && !vm;
    if (vm) {
        seen = [vm](const tars::SceneGeometry &arm) { return vm->collides(arm, kObstacleMargin); };
        if (!obstacles_said_) {
            obstacles_said_ = true;
            char b[160];
            std::snprintf(b, sizeof b,
                          "stereo obstacles in the plan check: %zu voxels of %.0f cm from %d "
                          "depth pairs",
                          vm->occupied(), vm->options().voxel * 100, vm->frames());
            log(b);
        }
    }
    check_ = tars::op::check_plan(state_.plan(), setup_.robot, cc_, setup_.overlay.scene, measured,
                                  seen);
    std::vector<bool> fails;
    for (const auto &sc : check_.segments)
        fails.push_back(!sc.ok);
    const bool start_wrong = check_.code == PLAN_ERR_START_STATE;
    report_check();
    if (!changed && fails == drawn_fails_ && start_wrong == drawn_start_wrong_)
        return;
    checked_revision_ = state_.plan_revision();
    drawn_fails_ = fails;
    drawn_start_wrong_ = start_wrong;
    PlanGhost ghost;
    std::string err;
    const plan_t *pc = state_.plan_c();
    if (pc && make_plan_ghost(pc, setup_.robot, {}, &ghost, &err)) {
        highlight_plan(nullptr, "", setup_, &ghost);
        mark_plan_problems(setup_.robot, fails, start_wrong, &ghost);
        p.set_plan(std::move(ghost.ghosts), std::move(ghost.ghosts_hot), std::move(ghost.trail),
                   std::move(ghost.trail_hot));
    } else {
        p.set_plan({}, {}, {});
    }
}

void OperatorSession::report_check()
{
    // Said when the verdict changes: a failing plan with its reason and
    // every failing segment, and once when it passes again.
    if (check_.summary == reported_summary_ || state_.plan().points.size() < 2)
        return;
    const bool was_bad = !reported_summary_.empty() && !reported_ok_;
    reported_summary_ = check_.summary;
    reported_ok_ = check_.ok;
    if (check_.ok) {
        if (was_bad && !plan_has_run()) // not news once the plan has run
            log("plan check passes again: " + check_.summary);
        return;
    }
    for (const std::string &line : tars::op::check_failure_lines(check_))
        log(line);
}

void OperatorSession::update_view(const LcmInput &in, int64_t now)
{
    SessionView &v = view_;
    v.video_age_ms = newest_capture_us_ ? (now - newest_capture_us_) / 1000.0 : NAN;
    const bool was_stale = v.video_stale;
    v.video_stale = !newest_capture_us_ || now - newest_capture_us_ > kStaleVideoUs;
    // Said on every change, and for the first pair too: video that is
    // stale from its first pair on must be said once.
    if (newest_capture_us_ && (v.video_stale != was_stale || !video_said_))
        log(v.video_stale ? "video stale: no fresh TARS_STEREO for 0.5 s (Send disabled)"
                          : "video fresh");
    video_said_ = video_said_ || newest_capture_us_ != 0;
    v.joints_stale = !in.have_joints || now - in.joints_rx_us > kStaleJointsUs;
    v.robot_link = in.have_joints ? in.last_joints.link_state : -1;
    v.estop = in.have_joints && (in.last_joints.flags & tars::joint_state_t::FLAG_ESTOP);
    v.enabled = in.have_joints && (in.last_joints.flags & tars::joint_state_t::FLAG_ENABLED);
    v.status_stale = !in.have_status || now - in.status_rx_us > 3000000;
    if (in.have_status) {
        v.cameras = in.last_status.num_cameras;
        v.cameras_streaming = 0;
        for (const auto &c : in.last_status.cameras)
            v.cameras_streaming += c.state == tars::camera_status_t::STATE_STREAMING;
    }
    // The lease as the server publishes it; unknown while TARS_STATUS is stale.
    if (in.have_status && !v.status_stale) {
        v.lease = lease_words(in.last_status, sender_, &v.lease_other);
        if (in.last_status.lease_holder != lease_logged_) {
            lease_logged_ = in.last_status.lease_holder;
            log("lease " + v.lease); // what the HUD shows, once per holder
        }
    } else {
        v.lease = in.have_status ? "unknown (TARS_STATUS stale)" : "unknown (no TARS_STATUS)";
        v.lease_other = false;
    }
    v.master_seen = in.have_master && now - in.master_rx_us < 1000000;
    v.master_link_ok = v.master_seen && in.last_master.link_state == tars::master_arm_t::LINK_OK;
    // The send gate: every reason Send must stay disabled, first one shown.
    std::string why;
    if (!link_.is_open())
        why = "no --key given (restart tars-client with --key FILE to send plans)";
    else if (v.video_stale)
        why = "video stale (no fresh TARS_STEREO)";
    else if (v.joints_stale)
        why = "joint state stale (no fresh TARS_JOINT_STATE)";
    else if (v.robot_link != tars::joint_state_t::LINK_OK)
        why = "robot link not OK";
    else if (v.estop)
        why = "emergency stop active";
    else if (v.plan_active)
        why = "a plan is running";
    else if (plan_has_run())
        why = "this plan has run (COMPLETED); Ctrl+N starts a new one at the arm's pose";
    else if (v.lease_other)
        why = "the control lease is held by '" + in.last_status.lease_holder +
              "' (the server would refuse our plan: LEASE_HELD)";
    else if (state_.plan().points.size() < 2)
        why = "the plan needs at least two waypoints (Insert)";
    else if (obstacles_waiting_)
        why = "stereo obstacle map not ready (--obstacles: the first depth pairs)";
    else if (!check_.ok)
        why = "plan invalid: " + check_.summary;
    state_.set_send_gate(why.empty(), why);
}

std::string lease_words(const tars::server_status_t &s, const std::string &me, bool *other)
{
    *other = !s.lease_holder.empty() && s.lease_holder != me;
    if (s.lease_holder.empty())
        return "free";
    char b[200];
    int n = std::snprintf(b, sizeof b,
                          *other ? "'%s' (another client), %.1f s" : "this client (%s), %.1f s",
                          s.lease_holder.c_str(), s.lease_age_us / 1e6);
    if (s.lease_expires_us >= 0 && n > 0 && static_cast<size_t>(n) < sizeof b)
        std::snprintf(b + n, sizeof b - n, ", lapses in %.1f s", s.lease_expires_us / 1e6);
    return b;
}

void OperatorSession::follow_status(int64_t now)
{
    if (!link_.is_open())
        return;
    for (const tars::plan::PlanStatus &st : link_.take_statuses()) {
        const bool ours = sent_ && std::memcmp(st.hash, sent_hash_, 32) == 0;
        const bool active = !tars::plan::plan_state_final(st.state);
        if (!ours)
            continue;
        last_status_us_ = now;
        char b[320];
        if (st.code)
            std::snprintf(b, sizeof b, "%s (%s): %s", tars::plan::plan_state_name(st.state),
                          tars::plan::plan_reason_name(st.code), st.reason.c_str());
        else if (st.state == TARS_PLAN_STATUS_T_EXECUTING || st.state == TARS_PLAN_STATUS_T_PAUSED)
            std::snprintf(b, sizeof b, "%s %3.0f%% (segment %d)",
                          tars::plan::plan_state_name(st.state), st.progress * 100, st.waypoint);
        else
            std::snprintf(b, sizeof b, "%s", tars::plan::plan_state_name(st.state));
        if (view_.plan_state != b && (st.state != TARS_PLAN_STATUS_T_EXECUTING ||
                                      view_.plan_state.rfind("EXECUTING", 0) != 0))
            log(std::string("plan ") + std::to_string(st.plan_id) + " " + b);
        view_.plan_state = b;
        view_.plan_progress = st.progress;
        view_.plan_active = active;
        if (st.state == TARS_PLAN_STATUS_T_COMPLETED)
            sent_completed_ = true;
        state_.set_plan_running(active && st.state != TARS_PLAN_STATUS_T_RECEIVED,
                                st.state == TARS_PLAN_STATUS_T_PAUSED);
    }
    // No status for 5 s while ours was active: the server went quiet.
    if (view_.plan_active && now - last_status_us_ > 5000000) {
        view_.plan_active = false;
        view_.plan_state = "no status from tars-server for 5 s";
        log("plan " + std::to_string(sent_plan_id_) + ": " + view_.plan_state + "; STOP sent");
        stops_pending_ = 3;
        state_.set_plan_running(false, false);
    }
    heartbeat_plan_ = view_.plan_active ? sent_plan_id_ : 0;
}

void OperatorSession::send_plan(int64_t now)
{
    tars::op::PlanDoc doc = pending_ ? *pending_ : state_.plan();
    if (doc.plan_id == 0)
        doc.plan_id = static_cast<int64_t>(std::time(nullptr));
    tars::op::PlanPtr p = doc.to_plan();
    if (!p || link_.send_plan(p.get(), sent_hash_) < 0) {
        log("send: sign/publish TARS_PLAN failed");
        return;
    }
    sent_ = true;
    sent_revision_ = pending_ ? pending_revision_ : state_.plan_revision();
    sent_completed_ = false;
    sent_plan_id_ = doc.plan_id;
    last_status_us_ = now;
    next_heartbeat_ = now;
    view_.plan_active = true;
    heartbeat_plan_ = sent_plan_id_; // beats start now, not at the next frame
    view_.plan_state = "SENT";
    log("plan " + std::to_string(doc.plan_id) + " sent as '" + link_.sender() +
        "': " + std::to_string(doc.points.size()) + " waypoints, hash " + hex(sent_hash_));
}

void OperatorSession::save_registration()
{
    if (opt_.calib_dir.empty()) {
        log("save registration: no --calib DIR to write into");
        return;
    }
    std::string err;
    const Eigen::Isometry3d &off = state_.registration();
    const char *names[2] = {"/left_pose.yaml", "/right_pose.yaml"};
    for (int e = 0; e < 2; e++) {
        if (!write_pose(opt_.calib_dir + names[e], setup_.cam[e].T_camera_base * off, &err)) {
            log("save registration: " + err);
            return;
        }
    }
    log("registration saved to " + opt_.calib_dir + "/left_pose.yaml and right_pose.yaml");
}

void OperatorSession::run_commands(FramePipeline &p, int64_t now)
{
    using tars::op::Command;
    for (Command c : state_.take_commands()) {
        switch (c) {
        case Command::kStop:
            if (!link_.is_open()) {
                log("STOP cannot be signed without --key: use the emergency stop");
                break;
            }
            stops_pending_ = 3; // one now, two more on the next steps (UDP may drop one)
            break;
        case Command::kSend:
            send_plan(now);
            break;
        case Command::kPause:
        case Command::kResume:
            if (link_.is_open())
                link_.send_command(c == Command::kPause ? TARS_COMMAND_T_PAUSE
                                                        : TARS_COMMAND_T_RESUME,
                                   sent_plan_id_);
            break;
        case Command::kRegistrationChanged:
            p.set_registration(state_.registration());
            break;
        case Command::kSaveRegistration:
            save_registration();
            break;
        case Command::kPlanChanged:
            break; // refresh_plan looks at the revision
        case Command::kCycleView:
        case Command::kFullscreen:
            pending_window_.push_back(c); // the window's business
            break;
        }
    }
    if (stops_pending_ > 0 && link_.is_open()) {
        if (link_.send_command(TARS_COMMAND_T_STOP, 0) == 0)
            stops_sent_++;
        if (--stops_pending_ == 2)
            log("STOP published on TARS_COMMAND");
    }
}

} // namespace tars::client
