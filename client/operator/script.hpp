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
//   9.0   quit                 the session ends (headless: exit 0)
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "input_event.hpp"

namespace tars::op
{

struct ScriptLine {
    double t = 0;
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
    void poll(double t_s, int64_t now_us, std::vector<Event> *out);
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

  private:
    std::vector<ScriptLine> lines_;
    size_t next_ = 0;
    bool quit_ = false;
    std::optional<MasterSample> master_;
    std::vector<std::string> notes_;
};

} // namespace tars::op
