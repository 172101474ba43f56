#include "operator_state.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace tars::op
{
namespace
{

constexpr double kDeg = 180.0 / M_PI;

int axis_of(Key k)
{
    return k == Key::kX ? 0 : k == Key::kY ? 1 : k == Key::kZ ? 2 : -1;
}

bool is_motion(Key k)
{
    switch (k) {
    case Key::kPageUp:
    case Key::kPageDown:
    case Key::kLeft:
    case Key::kRight:
    case Key::kHome:
    case Key::kEnd:
    case Key::kUp:
    case Key::kDown:
        return true;
    default:
        return false;
    }
}

bool file_exists(const std::string &p)
{
    struct stat st;
    return stat(p.c_str(), &st) == 0;
}

} // namespace

OperatorState::OperatorState(const tars::kin::RobotModel &robot, OperatorConfig cfg)
    : robot_(robot), cfg_(std::move(cfg))
{
    plan_.robot = robot_.name();
    phantom_ = cfg_.phantom;
    master_q0_.setZero();
    phantom_q0_.setZero();
}

std::vector<Command> OperatorState::take_commands()
{
    std::vector<Command> c;
    c.swap(out_);
    return c;
}

void OperatorState::say(MessageLevel l, std::string text)
{
    messages_.push_back({l, std::move(text), now_});
    if (messages_.size() > 50)
        messages_.erase(messages_.begin());
}

void OperatorState::set_send_gate(bool open, std::string reason)
{
    gate_open_ = open;
    gate_reason_ = open ? std::string() : std::move(reason);
    if (!open && confirm_) {
        confirm_ = false; // what was confirmed is no longer true
        say(MessageLevel::kWarning, "send cancelled: " + gate_reason_);
    }
}

void OperatorState::set_plan_running(bool running, bool paused)
{
    running_ = running;
    paused_ = paused;
}

std::optional<tars::kin::JointVector> OperatorState::display_q() const
{
    if (preview_.active && plan_c_) {
        double q[PLAN_JOINTS];
        if (plan_sample(plan_c_.get(), preview_.t, q, nullptr) >= 0) {
            tars::kin::JointVector v;
            for (int i = 0; i < 6; i++)
                v[i] = q[i];
            return v;
        }
    }
    return phantom_;
}

double OperatorState::display_gripper() const
{
    if (preview_.active && plan_c_)
        return plan_sample_gripper(plan_c_.get(), preview_.t);
    return gripper_;
}

std::string OperatorState::branch() const
{
    return phantom_ ? branch_label(robot_, *phantom_) : std::string("-");
}

void OperatorState::handle(const Event &e)
{
    now_ = e.now_us;
    switch (e.type) {
    case Event::Type::kKeyDown:
        on_key(e);
        break;
    case Event::Type::kKeyUp:
        held_[static_cast<size_t>(e.key)] = false;
        break;
    case Event::Type::kAction:
        on_action(e);
        break;
    case Event::Type::kMaster:
        on_master(e);
        break;
    case Event::Type::kMeasured:
        measured_ = e.q;
        measured_gripper_ = e.gripper;
        if (!phantom_) {
            // The phantom starts where the real arm is, so nothing jumps.
            phantom_ = e.q;
            gripper_ = e.gripper;
        }
        if (plan_.points.empty() && !plan_from_file_)
            new_plan();
        break;
    case Event::Type::kTick:
        on_tick(e.now_us);
        break;
    }
}

void OperatorState::stop()
{
    out_.push_back(Command::kStop);
    confirm_ = false;
    preview_.playing = false;
    say(MessageLevel::kWarning, "STOP sent");
}

void OperatorState::on_key(const Event &e)
{
    const Key k = e.key;
    // STOP first, whatever else is going on (a dialog, a held chord).
    if (k == Key::kEscape) {
        stop();
        return;
    }
    const bool was_held = held_[static_cast<size_t>(k)];
    held_[static_cast<size_t>(k)] = true;
    if (confirm_) {
        // The confirmation is modal: Return sends, anything else but STOP cancels.
        on_action(Event::act(k == Key::kReturn ? Action::kConfirmSend : Action::kCancelSend, now_));
        return;
    }
    if (const int axis = axis_of(k); axis >= 0) {
        if (e.repeat)
            return;
        for (Key m : {Key::kPageUp, Key::kPageDown, Key::kLeft, Key::kRight, Key::kHome, Key::kEnd,
                      Key::kUp, Key::kDown})
            if (held_[static_cast<size_t>(m)])
                chord(m, axis);
        return;
    }
    if (is_motion(k)) {
        int axis = -1;
        for (Key a : {Key::kX, Key::kY, Key::kZ})
            if (held_[static_cast<size_t>(a)])
                axis = axis_of(a);
        if (axis >= 0)
            chord(k, axis);
        else if (!e.repeat && !was_held)
            say(MessageLevel::kInfo, std::string("hold X, Y or Z with ") + key_name(k));
        return;
    }
    if (e.repeat && k != Key::kF1 && k != Key::kF2 && k != Key::kF3 && k != Key::kF4 &&
        k != Key::kF5 && k != Key::kF6)
        return; // only jogging repeats; a held Insert must not add ten waypoints
    const double sign = e.mods.shift ? -1 : 1;
    switch (k) {
    case Key::kF1:
    case Key::kF2:
    case Key::kF3:
    case Key::kF4:
    case Key::kF5:
    case Key::kF6:
        if (!phantom_) {
            say(MessageLevel::kRefused, "no phantom yet: waiting for the measured joint state");
            return;
        }
        apply(jog_joint(robot_, *phantom_, static_cast<int>(k) - static_cast<int>(Key::kF1),
                        sign * steps_.joint_rad));
        break;
    case Key::kF7:
        gripper_ = e.mods.shift ? tars::kin::gripper_close() : tars::kin::gripper_open();
        preview_.active = false;
        say(MessageLevel::kInfo, e.mods.shift ? "gripper closed" : "gripper open");
        break;
    case Key::kF11:
        out_.push_back(Command::kFullscreen);
        break;
    case Key::kInsert:
        insert_waypoint();
        break;
    case Key::kDelete:
        delete_waypoint(selected_);
        break;
    case Key::kReturn:
        if (e.mods.ctrl)
            on_action(Event::act(Action::kRequestSend, now_));
        break;
    case Key::kSpace:
        on_action(Event::act(Action::kPreviewToggle, now_));
        break;
    case Key::kB:
        on_action(Event::act(Action::kCycleBranch, now_));
        break;
    case Key::kL:
        on_action(Event::act(Action::kPreviewLoop, now_));
        break;
    case Key::kN:
        if (e.mods.ctrl)
            new_plan();
        break;
    case Key::kO:
        if (e.mods.ctrl)
            open_plan(cfg_.plan_path);
        break;
    case Key::kP:
        on_action(Event::act(Action::kPauseResume, now_));
        break;
    case Key::kR:
        on_action(Event::act(Action::kCycleFrame, now_));
        break;
    case Key::kS:
        if (e.mods.ctrl && e.mods.shift)
            out_.push_back(Command::kSaveRegistration);
        else if (e.mods.ctrl)
            save_plan();
        break;
    case Key::kV:
        out_.push_back(Command::kCycleView);
        break;
    default:
        break;
    }
}

void OperatorState::chord(Key motion, int axis)
{
    static const char *axes = "XYZ";
    if (motion == Key::kHome || motion == Key::kEnd || motion == Key::kUp || motion == Key::kDown) {
        // Registration: the robot base's pose in the cameras, both eyes
        // alike. Home/End move the camera along the axis (thesis: "camera
        // position"), Up/Down turn it about the axis ("camera target").
        const double s = (motion == Key::kHome || motion == Key::kUp) ? 1 : -1;
        Eigen::Isometry3d d = Eigen::Isometry3d::Identity();
        char b[96];
        if (motion == Key::kHome || motion == Key::kEnd) {
            d.translation()[axis] = s * steps_.reg_linear_m;
            std::snprintf(b, sizeof b, "registration %c %+.1f mm", axes[axis],
                          s * steps_.reg_linear_m * 1000);
        } else {
            d.linear() = Eigen::AngleAxisd(s * steps_.reg_angle_rad, Eigen::Vector3d::Unit(axis))
                             .toRotationMatrix();
            std::snprintf(b, sizeof b, "registration rotate %c %+.2f deg", axes[axis],
                          s * steps_.reg_angle_rad * kDeg);
        }
        registration_ = registration_ * d;
        out_.push_back(Command::kRegistrationChanged);
        say(MessageLevel::kInfo, b);
        return;
    }
    if (!phantom_) {
        say(MessageLevel::kRefused, "no phantom yet: waiting for the measured joint state");
        return;
    }
    double dx = 0, rot = 0;
    switch (motion) {
    case Key::kPageUp:
        dx = steps_.linear_m;
        break;
    case Key::kPageDown:
        dx = -steps_.linear_m;
        break;
    case Key::kLeft:
        rot = steps_.angle_rad;
        break; // Table 3.1: left = +ve
    case Key::kRight:
        rot = -steps_.angle_rad;
        break;
    default:
        return;
    }
    apply(jog_cartesian(robot_, *phantom_, axis, dx, rot, frame_));
}

void OperatorState::apply(const JogOutcome &o)
{
    if (!o.ok) {
        say(MessageLevel::kRefused, o.message);
        return;
    }
    phantom_ = o.q;
    preview_.active = false; // the operator moved: show the phantom again
    if (!o.message.empty())
        say(MessageLevel::kInfo, o.message);
}

void OperatorState::plan_changed()
{
    plan_c_ = plan_.to_plan();
    revision_++;
    dirty_ = true;
    if (plan_.points.empty())
        selected_ = -1;
    else if (selected_ < 0 || selected_ >= static_cast<int>(plan_.points.size()))
        selected_ = static_cast<int>(plan_.points.size()) - 1;
    if (plan_c_ && preview_.t > plan_duration(plan_c_.get()))
        preview_.t = plan_duration(plan_c_.get());
    out_.push_back(Command::kPlanChanged);
}

void OperatorState::new_plan()
{
    if (!measured_) {
        say(MessageLevel::kRefused, "new plan: no measured joint state yet");
        return;
    }
    plan_.points.clear();
    plan_.plan_id = 0;
    plan_.points.push_back({*measured_, 0.0, measured_gripper_});
    selected_ = 0;
    plan_from_file_ = false;
    plan_changed();
    say(MessageLevel::kInfo, "new plan: waypoint 0 is the measured pose");
}

void OperatorState::insert_waypoint()
{
    if (!phantom_) {
        say(MessageLevel::kRefused, "insert: no phantom yet");
        return;
    }
    if (plan_.points.empty()) {
        if (!measured_) {
            say(MessageLevel::kRefused, "insert: the plan must start at the measured pose, and "
                                        "no joint state has arrived yet");
            return;
        }
        plan_.points.push_back({*measured_, 0.0, measured_gripper_});
    }
    const Waypoint &last = plan_.points.back();
    Waypoint w;
    w.q = *phantom_;
    w.gripper = gripper_;
    w.t = last.t + segment_time(robot_, last.q, w.q, steps_.speed_pct);
    plan_.points.push_back(w);
    selected_ = static_cast<int>(plan_.points.size()) - 1;
    plan_changed();
    char b[96];
    std::snprintf(b, sizeof b, "waypoint %d inserted at t = %.2f s", selected_, w.t);
    say(MessageLevel::kInfo, b);
}

void OperatorState::delete_waypoint(int k)
{
    const int n = static_cast<int>(plan_.points.size());
    if (k < 0 || k >= n) {
        say(MessageLevel::kRefused, "delete: no waypoint selected");
        return;
    }
    // Keep every other segment's duration; retime only the joined one.
    std::vector<double> dt(static_cast<size_t>(n), 0.0);
    for (int j = 1; j < n; j++)
        dt[static_cast<size_t>(j)] =
            plan_.points[static_cast<size_t>(j)].t - plan_.points[static_cast<size_t>(j - 1)].t;
    plan_.points.erase(plan_.points.begin() + k);
    dt.erase(dt.begin() + k);
    if (!plan_.points.empty()) {
        dt[0] = 0;
        if (k >= 1 && k < static_cast<int>(plan_.points.size()))
            dt[static_cast<size_t>(k)] =
                segment_time(robot_, plan_.points[static_cast<size_t>(k - 1)].q,
                             plan_.points[static_cast<size_t>(k)].q, steps_.speed_pct);
        double t = 0;
        for (size_t j = 0; j < plan_.points.size(); j++)
            plan_.points[j].t = t += dt[j];
    }
    selected_ = std::min(k, static_cast<int>(plan_.points.size()) - 1);
    plan_changed();
    say(MessageLevel::kInfo, "waypoint " + std::to_string(k) + " deleted");
}

void OperatorState::save_plan()
{
    if (cfg_.plan_path.empty()) {
        say(MessageLevel::kRefused, "save: no plan file (start tars-client with --plan FILE)");
        return;
    }
    if (plan_.points.empty()) {
        say(MessageLevel::kRefused, "save: the plan has no waypoints");
        return;
    }
    std::string err;
    if (!save_plan_doc(plan_, cfg_.plan_path, &err)) {
        say(MessageLevel::kError, "save: " + err);
        return;
    }
    dirty_ = false;
    say(MessageLevel::kInfo,
        "saved " + std::to_string(plan_.points.size()) + " waypoints to " + cfg_.plan_path);
}

void OperatorState::open_plan(const std::string &path)
{
    const std::string p = path.empty() ? cfg_.plan_path : path;
    if (p.empty()) {
        say(MessageLevel::kRefused, "open: no plan file named");
        return;
    }
    PlanDoc d;
    std::string err;
    if (!load_plan_doc(p, &d, &err)) {
        // The plan being edited stays as it was.
        say(MessageLevel::kError, "open: " + err + " (current plan kept)");
        return;
    }
    plan_ = std::move(d);
    plan_from_file_ = true;
    cfg_.plan_path = p;
    selected_ = static_cast<int>(plan_.points.size()) - 1;
    preview_ = Preview{};
    plan_changed();
    dirty_ = false;
    say(MessageLevel::kInfo,
        "opened " + p + ": " + std::to_string(plan_.points.size()) + " waypoints");
}

void OperatorState::load_initial_plan()
{
    if (!cfg_.plan_path.empty() && file_exists(cfg_.plan_path))
        open_plan(cfg_.plan_path);
    else if (!cfg_.plan_path.empty())
        say(MessageLevel::kInfo, cfg_.plan_path + " does not exist yet: Ctrl+S will create it");
}

void OperatorState::on_action(const Event &e)
{
    const int n = static_cast<int>(plan_.points.size());
    switch (e.action) {
    case Action::kStop:
        stop();
        break;
    case Action::kRequestSend:
        if (!gate_open_)
            say(MessageLevel::kRefused, "send disabled: " + gate_reason_);
        else
            confirm_ = true;
        break;
    case Action::kConfirmSend:
        if (confirm_ && gate_open_) {
            out_.push_back(Command::kSend);
            say(MessageLevel::kInfo, "plan sent");
        }
        confirm_ = false;
        break;
    case Action::kCancelSend:
        if (confirm_)
            say(MessageLevel::kInfo, "send cancelled");
        confirm_ = false;
        break;
    case Action::kPauseResume:
        if (paused_)
            out_.push_back(Command::kResume);
        else if (running_)
            out_.push_back(Command::kPause);
        else
            say(MessageLevel::kRefused, "pause: no plan is running");
        break;
    case Action::kInsert:
        insert_waypoint();
        break;
    case Action::kDelete:
        delete_waypoint(e.index >= 0 ? e.index : selected_);
        break;
    case Action::kSelect:
        if (e.index >= 0 && e.index < n)
            selected_ = e.index;
        break;
    case Action::kSetDuration:
        if (e.index >= 1 && e.index < n && std::isfinite(e.value) && e.value > 0) {
            const double shift = e.value - (plan_.points[static_cast<size_t>(e.index)].t -
                                            plan_.points[static_cast<size_t>(e.index - 1)].t);
            for (int j = e.index; j < n; j++)
                plan_.points[static_cast<size_t>(j)].t += shift;
            plan_changed();
        }
        break;
    case Action::kSetGripper:
        if (e.index >= 0 && e.index < n && e.value >= 0 && e.value <= 1) {
            plan_.points[static_cast<size_t>(e.index)].gripper = e.value;
            plan_changed();
        }
        break;
    case Action::kSave:
        save_plan();
        break;
    case Action::kOpen:
        open_plan(e.path);
        break;
    case Action::kNewPlan:
        new_plan();
        break;
    case Action::kCycleView:
        out_.push_back(Command::kCycleView);
        break;
    case Action::kCycleFrame:
        frame_ = frame_ == tars::kin::JogFrame::kBase    ? tars::kin::JogFrame::kWrist
                 : frame_ == tars::kin::JogFrame::kWrist ? tars::kin::JogFrame::kTool
                                                         : tars::kin::JogFrame::kBase;
        say(MessageLevel::kInfo, std::string("Cartesian frame ") + frame_name(frame_));
        break;
    case Action::kCycleBranch:
        if (phantom_)
            apply(cycle_branch(robot_, *phantom_));
        break;
    case Action::kFullscreen:
        out_.push_back(Command::kFullscreen);
        break;
    case Action::kPreviewToggle:
        if (!plan_c_ || n < 2) {
            say(MessageLevel::kRefused, "preview: the plan needs two waypoints");
            break;
        }
        if (!preview_.active || preview_.t >= plan_duration(plan_c_.get()))
            preview_.t =
                preview_.active && preview_.t < plan_duration(plan_c_.get()) ? preview_.t : 0;
        preview_.active = true;
        preview_.playing = !preview_.playing;
        preview_last_us_ = now_;
        break;
    case Action::kPreviewStop:
        preview_ = Preview{false, false, preview_.loop, preview_.speed, 0};
        break;
    case Action::kPreviewSeek:
        if (plan_c_ && std::isfinite(e.value)) {
            preview_.active = true;
            preview_.t = std::clamp(e.value, 0.0, plan_duration(plan_c_.get()));
        }
        break;
    case Action::kPreviewLoop:
        preview_.loop = !preview_.loop;
        break;
    case Action::kPreviewSpeed:
        if (std::isfinite(e.value))
            preview_.speed = std::clamp(e.value, 0.1, 4.0);
        break;
    case Action::kSetJointStep:
        if (e.value > 0 && e.value <= 30)
            steps_.joint_rad = e.value / kDeg;
        break;
    case Action::kSetLinearStep:
        if (e.value > 0 && e.value <= 100)
            steps_.linear_m = e.value / 1000;
        break;
    case Action::kSetAngleStep:
        if (e.value > 0 && e.value <= 30)
            steps_.angle_rad = e.value / kDeg;
        break;
    case Action::kSetSpeed:
        if (e.value >= 1 && e.value <= 100)
            steps_.speed_pct = e.value;
        break;
    case Action::kSetMasterScale:
        if (e.value > 0 && e.value <= 4)
            steps_.master_scale = e.value;
        break;
    case Action::kSaveRegistration:
        out_.push_back(Command::kSaveRegistration);
        break;
    }
}

void OperatorState::on_master(const Event &e)
{
    const MasterSample &m = e.master;
    master_rx_ = e.now_us;
    const bool want = m.enable && m.link_ok && !m.holding && m.q.allFinite();
    if (want && !engaged_) {
        if (!phantom_) {
            say(MessageLevel::kRefused, "master arm: no phantom yet");
            return;
        }
        // Captured now, so the phantom does not jump to the master's pose.
        engaged_ = true;
        master_q0_ = m.q;
        phantom_q0_ = *phantom_;
        master_gripper_was_ = m.gripper;
        master_refusing_ = false;
        preview_.active = false;
        say(MessageLevel::kInfo, "master arm engaged");
        return;
    }
    if (!want) {
        if (engaged_)
            say(MessageLevel::kInfo, m.holding || !m.link_ok
                                         ? "master arm link fault: phantom frozen"
                                         : "master arm released: phantom frozen");
        engaged_ = false;
        return;
    }
    const tars::kin::JointVector target = phantom_q0_ + steps_.master_scale * (m.q - master_q0_);
    auto r = tars::kin::move_joint_absolute(robot_, *phantom_, target);
    if (r.status == tars::kin::MoveStatus::kOk) {
        phantom_ = r.q;
        master_refusing_ = false;
    } else if (!master_refusing_) {
        // Said once per excursion, not at 100 Hz.
        master_refusing_ = true;
        char b[160];
        std::snprintf(b, sizeof b,
                      "master arm: J%d would be %.1f deg, outside its limits; "
                      "phantom held",
                      r.joint + 1, r.joint >= 0 ? target[r.joint] * kDeg : 0.0);
        say(MessageLevel::kRefused, b);
    }
    if (m.gripper && !master_gripper_was_)
        gripper_ = gripper_ > 0.5 ? tars::kin::gripper_close() : tars::kin::gripper_open();
    master_gripper_was_ = m.gripper;
}

void OperatorState::on_tick(int64_t now)
{
    static constexpr int64_t kNever = 0;
    if (engaged_ && master_rx_ != kNever && now - master_rx_ > cfg_.master_stale_us) {
        engaged_ = false;
        say(MessageLevel::kWarning, "master arm data stale: not engaged, phantom frozen");
    }
    if (preview_.playing && plan_c_) {
        const double dur = plan_duration(plan_c_.get());
        preview_.t += preview_.speed * (now - preview_last_us_) / 1e6;
        if (preview_.t >= dur) {
            if (preview_.loop) {
                preview_.t = dur > 0 ? std::fmod(preview_.t, dur) : 0;
            } else {
                preview_.t = dur;
                preview_.playing = false;
            }
        }
    }
    preview_last_us_ = now;
}

} // namespace tars::op
