#include "script.hpp"

#include "yaml/yaml_budget.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>

namespace tars::op
{
namespace
{

// The longest script in the tree is 50 lines; this is far beyond any.
constexpr std::size_t kMaxScriptBytes = 1u << 20;

struct NamedAction {
    const char *name;
    Action action;
    bool needs_value;
};

constexpr NamedAction kActions[] = {
    {"stop", Action::kStop, false},
    {"send", Action::kRequestSend, false},
    {"confirm", Action::kConfirmSend, false},
    {"cancel", Action::kCancelSend, false},
    {"pause", Action::kPauseResume, false},
    {"insert", Action::kInsert, false},
    {"delete", Action::kDelete, false},
    {"save", Action::kSave, false},
    {"new", Action::kNewPlan, false},
    {"view", Action::kCycleView, false},
    {"frame", Action::kCycleFrame, false},
    {"branch", Action::kCycleBranch, false},
    {"preview", Action::kPreviewToggle, false},
    {"preview-stop", Action::kPreviewStop, false},
    {"loop", Action::kPreviewLoop, false},
    {"seek", Action::kPreviewSeek, true},
    {"preview-speed", Action::kPreviewSpeed, true},
    {"joint-step", Action::kSetJointStep, true},
    {"linear-step", Action::kSetLinearStep, true},
    {"angle-step", Action::kSetAngleStep, true},
    {"speed", Action::kSetSpeed, true},
    {"master-scale", Action::kSetMasterScale, true},
    {"save-registration", Action::kSaveRegistration, false},
};

bool number(const std::string &s, double *v)
{
    char *end;
    errno = 0;
    *v = std::strtod(s.c_str(), &end);
    return !s.empty() && !errno && *end == '\0' && std::isfinite(*v);
}

} // namespace

std::string script_action_names()
{
    std::string s;
    for (const auto &a : kActions)
        s += (s.empty() ? "" : ", ") + std::string(a.name) + (a.needs_value ? " V" : "");
    return s;
}

bool load_script(const std::string &path, std::vector<ScriptLine> *out, std::string *err)
{
    // Through tars_file.h like every loader: a FIFO or a tty named as the
    // script is refused at once instead of hanging the window before it opens.
    std::string text, why;
    if (yaml::read_bounded(path, kMaxScriptBytes, &text, &why) != 0) {
        *err = path + ": " + why;
        return false;
    }
    std::istringstream f(text);
    std::vector<ScriptLine> lines;
    std::string line;
    int no = 0;
    double last_t = 0;
    while (std::getline(f, line)) {
        no++;
        if (auto hash = line.find('#'); hash != std::string::npos)
            line.erase(hash);
        std::istringstream in(line);
        std::string ts, what;
        if (!(in >> ts))
            continue;
        const std::string at = path + ":" + std::to_string(no) + ": ";
        ScriptLine sl;
        if (!number(ts, &sl.t) || sl.t < 0) {
            *err = at + "'" + ts + "' is not a time in seconds";
            return false;
        }
        if (sl.t < last_t) {
            *err = at + "time " + ts + " is before the line above's";
            return false;
        }
        last_t = sl.t;
        if (!(in >> what)) {
            *err = at + "no event after the time";
            return false;
        }
        std::string arg;
        in >> arg;
        if (what == "key" || what == "down" || what == "up") {
            Key k;
            Mods m;
            if (!parse_key_chord(arg, &k, &m)) {
                *err = at + "'" + arg +
                       "' is not a key (F1..F7, F11, PageUp, PageDown, Left, "
                       "Right, Home, End, Up, Down, X, Y, Z, Insert, Delete, Escape, "
                       "Return, Space, B, L, N, O, P, R, S, V; shift+ / ctrl+)";
                return false;
            }
            long count = 1;
            std::string n;
            if (what == "key" && in >> n) {
                char *end;
                count = std::strtol(n.c_str(), &end, 10);
                if (*end || count < 1 || count > 1000) {
                    *err = at + "key " + arg + ": '" + n + "' is not a count 1..1000";
                    return false;
                }
            }
            for (long i = 0; i < count; i++) {
                sl.event = what == "up" ? Event::key_up(k, 0) : Event::key_down(k, m, 0);
                lines.push_back(sl);
                if (what == "key") {
                    sl.event = Event::key_up(k, 0);
                    lines.push_back(sl);
                }
            }
        } else if (what == "master") {
            if (arg == "off") {
                sl.master_off = true;
            } else {
                MasterSample ms;
                std::stringstream qs(arg);
                std::string cell;
                int n = 0;
                while (std::getline(qs, cell, ',')) {
                    double v;
                    if (n >= 6 || !number(cell, &v)) {
                        *err = at + "master: '" + arg + "' is not six comma-separated angles (rad)";
                        return false;
                    }
                    ms.q[n++] = v;
                }
                if (n != 6) {
                    *err =
                        at + "master: '" + arg + "' has " + std::to_string(n) + " angles, want six";
                    return false;
                }
                ms.link_ok = true;
                std::string flag;
                while (in >> flag) {
                    if (flag == "enable")
                        ms.enable = true;
                    else if (flag == "gripper")
                        ms.gripper = true;
                    else if (flag == "holding")
                        ms.holding = true;
                    else if (flag == "fault")
                        ms.link_ok = false;
                    else {
                        *err = at + "master: unknown flag '" + flag +
                               "' (enable, gripper, holding, fault)";
                        return false;
                    }
                }
                sl.master_set = true;
                sl.event.type = Event::Type::kMaster;
                sl.event.master = ms;
            }
            lines.push_back(sl);
        } else if (what == "action") {
            const NamedAction *a = nullptr;
            for (const auto &na : kActions)
                if (arg == na.name)
                    a = &na;
            if (!a) {
                *err = at + "'" + arg + "' is not an action (" + script_action_names() + ")";
                return false;
            }
            sl.event = Event::act(a->action, 0);
            if (a->needs_value) {
                std::string v;
                in >> v;
                if (!number(v, &sl.event.value)) {
                    *err = at + "action " + arg + " needs a number, got '" + v + "'";
                    return false;
                }
            }
            lines.push_back(sl);
        } else if (what == "open") {
            if (arg.empty()) {
                *err = at + "open needs a plan file";
                return false;
            }
            sl.event = Event::act(Action::kOpen, 0);
            sl.event.path = arg;
            lines.push_back(sl);
        } else if (what == "note") {
            std::string rest;
            std::getline(in, rest);
            sl.note = arg + rest;
            lines.push_back(sl);
        } else if (what == "wait") {
            if (arg == "send-gate")
                sl.wait = ScriptWait::kSendGate;
            else if (arg == "plan-done")
                sl.wait = ScriptWait::kPlanDone;
            else {
                *err = at + "wait: '" + arg + "' is not a condition (send-gate, plan-done)";
                return false;
            }
            std::string v;
            if (in >> v && (!number(v, &sl.wait_timeout_s) || sl.wait_timeout_s <= 0 ||
                            sl.wait_timeout_s > 3600)) {
                *err = at + "wait " + arg + ": '" + v + "' is not a timeout in seconds (0..3600)";
                return false;
            }
            lines.push_back(sl);
        } else if (what == "quit") {
            sl.quit = true;
            lines.push_back(sl);
        } else {
            *err = at + "'" + what +
                   "' is not an event (key, down, up, master, action, open, note, wait, "
                   "quit)";
            return false;
        }
    }
    *out = std::move(lines);
    return true;
}

void ScriptPlayer::poll(double t_s, int64_t now_us, std::vector<Event> *out,
                        const ScriptConditions &cond)
{
    while (next_ < lines_.size() && lines_[next_].t <= t_s - shift_s_ && !quit_) {
        ScriptLine &l = lines_[next_];
        if (l.wait != ScriptWait::kNone) {
            if (wait_since_ < 0)
                wait_since_ = t_s;
            const bool met = l.wait == ScriptWait::kSendGate ? cond.send_gate_open : cond.plan_done;
            const double waited = t_s - wait_since_;
            if (!met && waited < l.wait_timeout_s) {
                shift_s_ = t_s - l.t; // the script's clock stands at this line
                break;
            }
            char b[128];
            const char *what = l.wait == ScriptWait::kSendGate ? "send-gate" : "plan-done";
            if (met)
                std::snprintf(b, sizeof b, "waited %.1f s for %s", waited, what);
            else
                std::snprintf(b, sizeof b, "gave up waiting for %s after %.1f s", what, waited);
            wait_reports_.push_back(b);
            shift_s_ = t_s - l.t; // the lines after it start from now
            wait_since_ = -1;
            next_++;
            continue;
        }
        next_++;
        if (l.quit) {
            quit_ = true;
        } else if (!l.note.empty()) {
            notes_.push_back(l.note);
        } else if (l.master_off) {
            master_.reset();
        } else if (l.master_set) {
            master_ = l.event.master;
        } else {
            l.event.now_us = now_us;
            out->push_back(l.event);
        }
    }
    if (master_ && !quit_) {
        Event e;
        e.type = Event::Type::kMaster;
        e.now_us = now_us;
        e.master = *master_;
        out->push_back(e);
    }
}

} // namespace tars::op
