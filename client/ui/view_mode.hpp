// The window's views (one key cycles them, V): one eye, or both packed in
// one of the stereo layouts of render/layout.hpp for a stereo display.
#pragma once

#include <array>

#include "render/layout.hpp"

namespace tars::ui
{

enum class View { kLeftEye, kRightEye, kSideBySide, kAboveBelow, kInterlaced, kAnaglyph };

View next_view(View v);
const char *view_name(View v);
// The pipeline's layout for the view (one eye: Separate).
tars::render::Layout view_layout(View v);
// The eyes the view shows, {left, right} (FramePipeline::set_eyes).
std::array<bool, 2> view_eyes(View v);
bool parse_view(const char *name, View *out);

} // namespace tars::ui
