// The head-up display: a few lines of text in a dark translucent box at the
// top-left of an eye's image, telling the operator what the overlay shows
// and how old it is (docs/rendering.md, "Layouts and HUD").
//
//   HudState s;  s.pair_id = 42;  s.age_ms = 38.5;  ...
//   cv::Rect box;
//   if (!tars::render::draw_hud(frame_bgr, s, &box, &err)) ...
//
// The client draws it onto each eye at the same position before the eyes are
// packed into a layout: zero disparity puts the text on the screen plane in
// every stereo layout, and each half of side-by-side/above-below carries it.
// It knows nothing of LCM; the caller translates the joint state into this.
#pragma once

#include <opencv2/core.hpp>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace tars::render
{

enum class HudLink { Unknown, Connecting, Ok, Fault };

struct HudState {
    int64_t pair_id = 0;
    double age_ms = 0;                // capture -> composition, ms; non-finite = unknown
    bool have_joints = false;         // false: no joint state, the q lines say so
    std::array<double, 6> actual_q{}; // rad, the joint state at capture time
    std::array<bool, 6> actual_out{}; // joint i outside its limits
    // true: a fixed phantom (--phantom) is drawn besides the actual arm and
    // the mode reads PHANTOM; false: the phantom follows the actual arm.
    bool phantom_fixed = false;
    std::array<double, 6> phantom_q{}; // rad
    std::array<bool, 6> phantom_out{};
    HudLink link = HudLink::Unknown;
    bool enabled = false; // drives powered
    bool estop = false;   // emergency stop input active
    // The live registration error (client/calib/registration_error.hpp):
    // mean px per eye where the flange marker was measured this pair. No
    // line when neither eye measured; red with a warning when untrusted.
    std::array<bool, 2> reg_measured{};
    std::array<double, 2> reg_px{};
    bool reg_untrusted = false;
    // Frames skipped since the last one shown (undecodable, non-finite
    // joints, a size the calibration does not fit): > 0 means what is shown
    // is older than what arrived, and the HUD says STALE. bad_total counts all.
    long skipped_bad = 0;
    long bad_total = 0;
    bool joints_stale = false; // the joint state drawn is older than the frame's (its own was bad)
};

struct HudLine {
    std::string text;
    cv::Scalar bgr; // text colour: white normal, red for a limit, amber for a link problem
};

// The lines draw_hud writes, top to bottom (for tests and logs).
std::vector<HudLine> hud_lines(const HudState &s);

// The box draw_hud would touch in an image of `frame` size (clipped to it).
cv::Rect hud_box(const HudState &s, cv::Size frame);

// Darkens the box (pixel * 0.35) and writes the lines into it, in place.
// Pixels outside *box are never touched. False + *err for an empty or
// non-CV_8UC3 frame. `box` may be null.
bool draw_hud(cv::Mat &frame_bgr, const HudState &s, cv::Rect *box, std::string *err);

} // namespace tars::render
