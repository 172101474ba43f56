#include "view_mode.hpp"

#include <cstring>

namespace tars::ui
{

View next_view(View v)
{
    switch (v) {
    case View::kLeftEye:
        return View::kRightEye;
    case View::kRightEye:
        return View::kSideBySide;
    case View::kSideBySide:
        return View::kAboveBelow;
    case View::kAboveBelow:
        return View::kInterlaced;
    case View::kInterlaced:
        return View::kAnaglyph;
    case View::kAnaglyph:
        return View::kLeftEye;
    }
    return View::kLeftEye;
}

const char *view_name(View v)
{
    switch (v) {
    case View::kLeftEye:
        return "left eye";
    case View::kRightEye:
        return "right eye";
    case View::kSideBySide:
        return "side-by-side";
    case View::kAboveBelow:
        return "above-below";
    case View::kInterlaced:
        return "interlaced";
    case View::kAnaglyph:
        return "anaglyph";
    }
    return "?";
}

tars::render::Layout view_layout(View v)
{
    switch (v) {
    case View::kSideBySide:
        return tars::render::Layout::SideBySide;
    case View::kAboveBelow:
        return tars::render::Layout::AboveBelow;
    case View::kInterlaced:
        return tars::render::Layout::Interlaced;
    case View::kAnaglyph:
        return tars::render::Layout::Anaglyph;
    default:
        return tars::render::Layout::Separate;
    }
}

std::array<bool, 2> view_eyes(View v)
{
    if (v == View::kLeftEye)
        return {true, false};
    if (v == View::kRightEye)
        return {false, true};
    return {true, true};
}

bool parse_view(const char *name, View *out)
{
    for (View v : {View::kLeftEye, View::kRightEye, View::kSideBySide, View::kAboveBelow,
                   View::kInterlaced, View::kAnaglyph})
        if (std::strcmp(name, view_name(v)) == 0) {
            *out = v;
            return true;
        }
    return false;
}

} // namespace tars::ui
