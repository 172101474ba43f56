#include "keys.hpp"

#include <algorithm>
#include <cctype>
#include <strings.h>

namespace tars::op
{
namespace
{

struct Named {
    Key key;
    const char *name;
};

constexpr Named kNames[] = {
    {Key::kF1, "F1"},         {Key::kF2, "F2"},
    {Key::kF3, "F3"},         {Key::kF4, "F4"},
    {Key::kF5, "F5"},         {Key::kF6, "F6"},
    {Key::kF7, "F7"},         {Key::kF11, "F11"},
    {Key::kPageUp, "PageUp"}, {Key::kPageDown, "PageDown"},
    {Key::kLeft, "Left"},     {Key::kRight, "Right"},
    {Key::kHome, "Home"},     {Key::kEnd, "End"},
    {Key::kUp, "Up"},         {Key::kDown, "Down"},
    {Key::kX, "X"},           {Key::kY, "Y"},
    {Key::kZ, "Z"},           {Key::kInsert, "Insert"},
    {Key::kDelete, "Delete"}, {Key::kEscape, "Escape"},
    {Key::kReturn, "Return"}, {Key::kSpace, "Space"},
    {Key::kB, "B"},           {Key::kL, "L"},
    {Key::kN, "N"},           {Key::kO, "O"},
    {Key::kP, "P"},           {Key::kR, "R"},
    {Key::kS, "S"},           {Key::kV, "V"},
};

} // namespace

Key key_from_name(const std::string &name)
{
    for (const Named &n : kNames)
        if (strcasecmp(n.name, name.c_str()) == 0)
            return n.key;
    return Key::kNone;
}

const char *key_name(Key k)
{
    for (const Named &n : kNames)
        if (n.key == k)
            return n.name;
    return "?";
}

bool parse_key_chord(const std::string &chord, Key *key, Mods *mods)
{
    Mods m;
    std::string rest = chord;
    for (;;) {
        size_t plus = rest.find('+');
        if (plus == std::string::npos || plus + 1 >= rest.size())
            break;
        std::string mod = rest.substr(0, plus);
        if (strcasecmp(mod.c_str(), "shift") == 0)
            m.shift = true;
        else if (strcasecmp(mod.c_str(), "ctrl") == 0)
            m.ctrl = true;
        else
            return false;
        rest = rest.substr(plus + 1);
    }
    Key k = key_from_name(rest);
    if (k == Key::kNone)
        return false;
    *key = k;
    *mods = m;
    return true;
}

} // namespace tars::op
