// The operator's input handling as a pure state machine: events in
// (input_event.hpp), the phantom's joint vector, the plan being authored,
// the preview and commands out. No window, no LCM and no clock of its own:
// the window, the headless loop and the tests drive it alike.
//
//   OperatorState st(robot, config);
//   st.handle(Event::key_down(Key::kF1, {}, now));     // phantom J1 + 1 deg
//   for (Command c : st.take_commands()) ...           // kStop, kSend, ...
//
// Keys (docs/operator.md, "Keys"; thesis Table 3.1): F1-F6 +step on joint i,
// Shift for minus; F7 open / Shift+F7 close the gripper; hold X, Y or Z and
// press PageUp/PageDown (translate +/-) or Left/Right (rotate +/-) in the
// BASE/WRIST/TOOL frame (R cycles it); Home/End (camera position +/-) and
// Up/Down (camera aim +/-) with X/Y/Z nudge the registration; B cycles the
// IK branch; Insert/Delete waypoints; Ctrl+S save, Ctrl+O open, Ctrl+N new;
// Space preview play/pause, L loop; Ctrl+Return send; Return confirms;
// P pause/resume; V view; F11 fullscreen; Escape is STOP, always.
#pragma once

#include <Eigen/Geometry>

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "input_event.hpp"
#include "kin/jog.hpp"
#include "phantom_jog.hpp"
#include "plan_doc.hpp"

namespace tars::op
{

struct Steps {
    double joint_rad = M_PI / 180; // 1 deg
    double linear_m = 0.005;       // 5 mm
    double angle_rad = M_PI / 180; // 1 deg
    double speed_pct = 20;         // waypoint timing: % of the joint limits
    double reg_linear_m = 0.002;   // registration nudge
    double reg_angle_rad = 0.1 * M_PI / 180;
    double master_scale = 1.0; // phantom motion per master-arm motion
};

struct OperatorConfig {
    std::string plan_path;                         // --plan: loaded at start, Ctrl+S target
    std::optional<tars::kin::JointVector> phantom; // --phantom: the start pose
    int64_t master_stale_us = 200000;              // older master data = not engaged
};

enum class MessageLevel : uint8_t { kInfo, kWarning, kRefused, kError };
struct Message {
    MessageLevel level = MessageLevel::kInfo;
    std::string text;
    int64_t at_us = 0;
};

struct Preview {
    bool active = false; // the phantom shows the plan at `t`
    bool playing = false;
    bool loop = false;
    double speed = 1.0;
    double t = 0;
};

class OperatorState
{
  public:
    OperatorState(const tars::kin::RobotModel &robot, OperatorConfig cfg);

    void handle(const Event &e);
    std::vector<Command> take_commands();

    // What the shell reports back (the robot side).
    void set_send_gate(bool open, std::string reason); // reason shown when closed
    void set_plan_running(bool running, bool paused);

    // The phantom shown: the preview pose while previewing, else the
    // operator's phantom. Unset until a pose is known (--phantom or the
    // first measured joint state).
    std::optional<tars::kin::JointVector> display_q() const;
    double display_gripper() const;
    const std::optional<tars::kin::JointVector> &phantom_q() const
    {
        return phantom_;
    }
    double phantom_gripper() const
    {
        return gripper_;
    }
    tars::kin::JogFrame frame() const
    {
        return frame_;
    }
    std::string branch() const;
    const Steps &steps() const
    {
        return steps_;
    }
    const Eigen::Isometry3d &registration() const
    {
        return registration_;
    }

    const PlanDoc &plan() const
    {
        return plan_;
    }
    const plan_t *plan_c() const
    {
        return plan_c_.get();
    } // null when < 1 waypoint
    int plan_revision() const
    {
        return revision_;
    }
    int selected() const
    {
        return selected_;
    }
    bool plan_dirty() const
    {
        return dirty_;
    }
    const std::string &plan_path() const
    {
        return cfg_.plan_path;
    }
    const Preview &preview() const
    {
        return preview_;
    }

    bool master_engaged() const
    {
        return engaged_;
    }
    bool confirm_pending() const
    {
        return confirm_;
    }
    bool send_gate_open() const
    {
        return gate_open_;
    }
    const std::string &send_gate_reason() const
    {
        return gate_reason_;
    }
    const std::optional<tars::kin::JointVector> &measured_q() const
    {
        return measured_;
    }

    // The newest messages, oldest first (at most 50 kept).
    const std::vector<Message> &messages() const
    {
        return messages_;
    }
    const Message *last_message() const
    {
        return messages_.empty() ? nullptr : &messages_.back();
    }

    // Loads cfg.plan_path if it exists (a message either way). Call once.
    void load_initial_plan();

  private:
    void on_key(const Event &e);
    void on_action(const Event &e);
    void on_master(const Event &e);
    void on_tick(int64_t now);
    void say(MessageLevel l, std::string text);
    void apply(const JogOutcome &o);
    void chord(Key motion, int axis);
    void insert_waypoint();
    void delete_waypoint(int k);
    void plan_changed();
    void open_plan(const std::string &path);
    void save_plan();
    void new_plan();
    void stop();

    tars::kin::RobotModel robot_;
    OperatorConfig cfg_;
    Steps steps_;
    std::optional<tars::kin::JointVector> phantom_, measured_;
    double gripper_ = 0, measured_gripper_ = 0;
    tars::kin::JogFrame frame_ = tars::kin::JogFrame::kBase;
    Eigen::Isometry3d registration_ = Eigen::Isometry3d::Identity();
    std::array<bool, static_cast<size_t>(Key::kCount)> held_{};
    PlanDoc plan_;
    PlanPtr plan_c_;
    int revision_ = 0, selected_ = -1;
    bool dirty_ = false, plan_from_file_ = false;
    Preview preview_;
    int64_t now_ = 0, preview_last_us_ = 0;
    // master arm
    bool engaged_ = false, master_gripper_was_ = false, master_refusing_ = false;
    int64_t master_rx_ = 0;
    tars::kin::JointVector master_q0_, phantom_q0_;
    // robot side
    bool gate_open_ = false, confirm_ = false, running_ = false, paused_ = false;
    std::string gate_reason_ = "no data yet";
    std::vector<Command> out_;
    std::vector<Message> messages_;
};

} // namespace tars::op
