// The window's Dear ImGui panels. Immediate mode: each is drawn from the
// session's state every frame and owns none of it; what the operator does
// in them goes back to the state machine as events (operator/input_event.hpp).
#pragma once

#include <cstdint>
#include <string>

#include "operator_session.hpp"

namespace tars::ui
{

struct FrameInfo {
    const char *view = "";
    const char *renderer = "";
    double ui_fps = 0;
    int64_t pair_id = -1;
    bool fullscreen = false;
};

// The HUD bar along the top: data age (red when stale), camera and robot
// link, e-stop, lease, plan state, phantom frame/branch/steps, master arm;
// with the STOP button at its right end. Returns the bar's height (px).
float draw_hud_bar(tars::client::OperatorSession &s, const FrameInfo &f, int64_t now);
// Waypoints (time, segment duration, gripper), per-segment validation and
// the preview controls, in a column at the window's right (x0.. width).
void draw_plan_panel(tars::client::OperatorSession &s, float x0, float y0, float width,
                     float height, int64_t now);
// Send (with the reason it is disabled), the confirmation with the plan
// hash, progress and pause/resume of the running plan.
void draw_send_panel(tars::client::OperatorSession &s, int64_t now);
// The newest messages along the bottom of the video area.
void draw_messages(const tars::client::OperatorSession &s, float x0, float y0, float width,
                   int64_t now);
// The red STOP button (also inside the confirmation dialog, which blocks the rest).
bool stop_button(const char *id, float width, float height);

} // namespace tars::ui
