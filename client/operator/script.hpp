// --script FILE: the operator's input as timed lines, so a rehearsal is
// reproducible and tests drive the client headless or in the window alike.
// Times are seconds from the script's start (the first measured joint
// state: before it no phantom exists). Format (docs/operator.md, "Scripts"):
//
//   # t   event
//   0.5   key F1               press and release (chords: shift+F1, ctrl+s)
//   0.6   key F5 30            ... 30 times
//   1.0   down X               hold a key ...
//   1.1   key PageUp           ... (X held: translate +X)
//   1.2   up X                 ... and let it go
//   2.0   master 0,0.1,0,0,0,0 enable     the master arm's sample from now on:
//                                          q (rad), then flags enable, gripper,
//                                          holding, fault
//   3.0   master off           no more samples (the data goes stale)
//   3.5   action insert        a panel action (names: script_action_names())
//   4.0   open plans/pick.yaml load a plan (Ctrl+O with a path)
//   8.0   note pick: closing    a line for the log (and make demo's labels)
//   8.5   wait send-gate 30    hold the script until Send is enabled (at most
//                              30 s); the lines after it keep their spacing
//   8.6   wait plan-done 60    ... until our sent plan is final
//   9.0   quit                 the session ends (headless: exit 0)
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "input_event.hpp"

namespace tars::op
{

// What a `wait` line waits for.
enum class ScriptWait : uint8_t { kNone, kSendGate, kPlanDone };

// The session's state the waits read (the state machine's send gate; our
// plan sent and final).
struct ScriptConditions {
    bool send_gate_open = false;
    bool plan_done = false;
};

struct ScriptLine {
    double t = 0;
    ScriptWait wait = ScriptWait::kNone;
    double wait_timeout_s = 30;
    Event event; // key events come as down + up
    bool quit = false;
    bool master_set = false; // "master ...": start sending `master`
    bool master_off = false; // "master off"
    std::string note;        // "note ...": logged when due
};

// Parses PATH; false + *err naming PATH:LINE and the field at fault.
bool load_script(const std::string &path, std::vector<ScriptLine> *out, std::string *err);
// "insert", "delete", "save", "send", "confirm", "cancel", "stop", "pause",
// "preview", "preview-stop", "loop", "frame", "branch", "view", "new", ...
std::string script_action_names();

class ScriptPlayer
{
  public:
    explicit ScriptPlayer(std::vector<ScriptLine> lines) : lines_(std::move(lines)) {}
    // The events due by `t_s` (seconds since start) stamped with now_us, in
    // order; plus the current master-arm sample, as a device would send it.
    // A `wait` line holds every later line until `cond` meets it or its
    // timeout runs out; the held time is added to the later lines' times.
    void poll(double t_s, int64_t now_us, std::vector<Event> *out,
              const ScriptConditions &cond = {});
    bool finished() const
    {
        return quit_ || (next_ >= lines_.size() && !master_);
    }
    bool quit() const
    {
        return quit_;
    }
    size_t remaining() const
    {
        return lines_.size() - next_;
    }
    // The notes that came due since the last call.
    std::vector<std::string> take_notes()
    {
        std::vector<std::string> n;
        n.swap(notes_);
        return n;
    }
    // What the waits did ("waited 1.3 s for send-gate", "gave up ..."),
    // since the last call.
    std::vector<std::string> take_wait_reports()
    {
        std::vector<std::string> n;
        n.swap(wait_reports_);
        return n;
    }
    // Seconds the waits have held the script so far.
    double held_s() const
    {
        return shift_s_;
    }

  private:
    std::vector<ScriptLine> lines_;
    size_t next_ = 0;
    bool quit_ = false;
    std::optional<MasterSample> master_;
    std::vector<std::string> notes_, wait_reports_;
    double shift_s_ = 0;     // time held by waits, taken off t_s
    double wait_since_ = -1; // t_s when the current wait began
};

} // namespace tars::op
