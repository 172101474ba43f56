// The operator's keys, independent of SDL: the window translates SDL key
// codes into these (ui/sdl_keys.cpp) and --script files name them
// (key_from_name), so one state machine serves both. The map of what each
// key does is docs/operator.md, "Keys" (thesis Table 3.1 plus ours).
#pragma once

#include <cstdint>
#include <string>

namespace tars::op
{

enum class Key : uint8_t {
    kNone,
    kF1,
    kF2,
    kF3,
    kF4,
    kF5,
    kF6,
    kF7,
    kF11,
    kPageUp,
    kPageDown,
    kLeft,
    kRight,
    kHome,
    kEnd,
    kUp,
    kDown,
    kX,
    kY,
    kZ,
    kInsert,
    kDelete,
    kEscape,
    kReturn,
    kSpace,
    kB, // cycle the IK branch
    kL, // preview loop on/off
    kN, // (Ctrl) new plan from the measured pose
    kO, // (Ctrl) open a plan
    kP, // pause / resume the running plan
    kR, // cycle the Cartesian reference frame BASE -> WRIST -> TOOL
    kS, // (Ctrl) save the plan; (Ctrl+Shift) save the registration
    kV, // cycle the view
    kCount
};

struct Mods {
    bool shift = false;
    bool ctrl = false;
};

// "F1", "PageUp", "X", "Insert", "Escape", ... (case-insensitive); kNone if unknown.
Key key_from_name(const std::string &name);
const char *key_name(Key k);

// "shift+F1", "ctrl+s", "F3": the key and its modifiers. False if unknown.
bool parse_key_chord(const std::string &chord, Key *key, Mods *mods);

} // namespace tars::op
