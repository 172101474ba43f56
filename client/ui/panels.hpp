// The window's Dear ImGui panels. Immediate mode: each is drawn from the
// session's state every frame and owns none of it; what the operator does
// in them goes back to the state machine as events (operator/input_event.hpp).
#pragma once

#include <cmath>
#include <cstdint>
#include <string>

#include "operator_session.hpp"

namespace tars::ui
{

// A number a panel shows, changed at most every period_us: a figure that
// changes every frame cannot be read, and it would make the panels differ
// every frame (frame_cache.hpp redraws them only when they change). A
// change of its alarm state (stale data) shows at once.
class HeldNumber
{
  public:
    explicit HeldNumber(int64_t period_us) : period_us_(period_us) {}
    double update(double v, bool alarm, int64_t now_us)
    {
        if (!started_ || alarm != alarm_ || now_us - at_us_ >= period_us_ ||
            std::isfinite(v) != std::isfinite(shown_)) {
            started_ = true;
            shown_ = v;
            alarm_ = alarm;
            at_us_ = now_us;
        }
        return shown_;
    }

  private:
    int64_t period_us_;
    bool started_ = false, alarm_ = false;
    double shown_ = 0;
    int64_t at_us_ = 0;
};

struct FrameInfo {
    // The data age the HUD bar shows (the session's, held by a HeldNumber).
    double video_age_ms = 0;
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
// The confirmation of a Send (modal, with the plan hash and STOP), while the
// state machine has one pending: inside the send panel, and alone over the
// video when fullscreen (Return must never confirm a plan nobody saw).
void draw_confirm_dialog(tars::client::OperatorSession &s, int64_t now);
// Fullscreen (an HMD): only the video, and over it the STOP button in the
// top-right corner, the newest two messages along the bottom and the
// confirmation when one is pending. The burned-in HUD of each eye carries
// the data age, link, e-stop and joints.
void draw_fullscreen_overlay(tars::client::OperatorSession &s, float width, float height,
                             int64_t now);
// The newest messages along the bottom of the video area.
void draw_messages(const tars::client::OperatorSession &s, float x0, float y0, float width,
                   int64_t now, size_t lines = 4, float alpha = 0.75f);
// The Depth panel (docs/stereo.md): occlusion on/off, the 3D pointer
// (with `pointing`, a click on a one-eye view points that pixel), the tape
// measure and "move tool there". Collapsed when first shown; its bottom-left
// corner at (x, bottom) in every frame, so it grows upwards from there
// (panel_layout: just above the messages, whatever the window's size).
struct DepthUi {
    bool pointing = false;
    std::string message; // the last refusal
};
void draw_depth_panel(DepthUi &ui, tars::client::FramePipeline &p, tars::client::OperatorSession &s,
                      float x, float bottom, int64_t now);
// The red STOP button (also inside the confirmation dialog, which blocks the rest).
bool stop_button(const char *id, float width, float height);

} // namespace tars::ui
