// What goes into the operator's state machine (operator_state.hpp): keys,
// panel actions, master-arm samples, the measured joint state and clock
// ticks, all with the caller's monotonic time; and what comes out of it:
// commands for the parts that talk to the robot or the window.
#pragma once

#include <cstdint>
#include <string>

#include "keys.hpp"
#include "kin/robot_model.hpp"

namespace tars::op
{

enum class Action : uint8_t {
    kStop,        // always honoured, in every state, dialogs included
    kRequestSend, // opens the confirmation (if Send is enabled)
    kConfirmSend, // the confirmation's "Send": a Command::kSend
    kCancelSend,
    kPauseResume, // the running plan
    kInsert,      // append the phantom's pose as a waypoint
    kDelete,      // remove the selected waypoint
    kSelect,      // index = the waypoint
    kSetDuration, // index k >= 1: t_k - t_{k-1} = value (later waypoints shift)
    kSetGripper,  // index, value 0..1
    kSave,        // to the plan path
    kOpen,        // path = the plan file to load (empty: the plan path)
    kNewPlan,     // one waypoint: the measured pose
    kCycleView,
    kCycleFrame,
    kCycleBranch,
    kFullscreen,
    kPreviewToggle, // play / pause
    kPreviewStop,   // back to the phantom
    kPreviewSeek,   // value = plan time (s)
    kPreviewLoop,
    kPreviewSpeed,  // value = 0.1 .. 4
    kSetJointStep,  // value in deg
    kSetLinearStep, // value in mm
    kSetAngleStep,  // value in deg
    kSetSpeed,      // value in % of the joint limits, 1..100
    kSetMasterScale,
    kSaveRegistration,
};

struct MasterSample {
    tars::kin::JointVector q = tars::kin::JointVector::Zero();
    bool enable = false;  // the dead-man switch is held
    bool gripper = false; // the gripper button is down
    bool link_ok = false;
    bool holding = false; // the server holds the last good sample (fault)
};

struct Event {
    enum class Type : uint8_t { kKeyDown, kKeyUp, kAction, kMaster, kMeasured, kTick };
    Type type = Type::kTick;
    int64_t now_us = 0; // monotonic, for every event
    Key key = Key::kNone;
    Mods mods;
    bool repeat = false; // key auto-repeat
    Action action = Action::kStop;
    int index = -1;
    double value = 0;
    std::string path;
    MasterSample master;
    tars::kin::JointVector q = tars::kin::JointVector::Zero(); // kMeasured
    double gripper = 0;                                        // kMeasured

    static Event key_down(Key k, Mods m, int64_t now)
    {
        Event e;
        e.type = Type::kKeyDown;
        e.key = k;
        e.mods = m;
        e.now_us = now;
        return e;
    }
    static Event key_up(Key k, int64_t now)
    {
        Event e;
        e.type = Type::kKeyUp;
        e.key = k;
        e.now_us = now;
        return e;
    }
    static Event act(Action a, int64_t now, int index = -1, double value = 0)
    {
        Event e;
        e.type = Type::kAction;
        e.action = a;
        e.now_us = now;
        e.index = index;
        e.value = value;
        return e;
    }
    static Event tick(int64_t now)
    {
        Event e;
        e.now_us = now;
        return e;
    }
};

enum class Command : uint8_t {
    kStop, // publish a signed STOP now
    kSend, // sign and publish the plan (the gate was open)
    kPause,
    kResume,
    kCycleView,
    kFullscreen,
    kPlanChanged, // redraw ghosts, revalidate
    kRegistrationChanged,
    kSaveRegistration,
};

} // namespace tars::op
