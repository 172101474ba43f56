// Where the window (not fullscreen) puts its parts: the plan panel down the
// right, the messages along the bottom left, the video fitted into the rest,
// and the Depth panel's bottom-left corner just above the messages, so that
// collapsed or open (it grows upwards) it never covers them, whatever size
// the window is resized to. Pure: a window of ww x wh px under a HUD bar of
// bar px in, rectangles out (test_window_layout).
#pragma once

#include <vector>

namespace tars::ui
{

struct PanelRect {
    float x = 0, y = 0, w = 0, h = 0;
};

struct PanelLayout {
    PanelRect plan;                      // the Plan panel
    PanelRect messages;                  // the newest messages
    PanelRect video;                     // the area the video is fitted into (its aspect kept)
    float depth_x = 0, depth_bottom = 0; // the Depth panel's bottom-left corner
};

constexpr float kPlanPanelWidth = 430; // at most 45 % of the window's width
constexpr int kMessageLines = 4;

PanelLayout panel_layout(float ww, float wh, float bar);

// The HUD bar's items laid out left to right from x0, `gap` apart: an item
// starts a new row where new_row says so, or when it would pass `limit`
// (the STOP button's left edge); an item wider than the whole row gets one
// of its own. Returns each item's row (0-based).
std::vector<int> flow_rows(const std::vector<float> &widths, const std::vector<bool> &new_row,
                           float x0, float limit, float gap);

} // namespace tars::ui
