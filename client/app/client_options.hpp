// tars-client's command line: the options and their checks, shared by the
// headless recorder and the operator's window (docs/operator.md).
#pragma once

#include <string>

#include "frame_pipeline.hpp"
#include "render/layout.hpp"
#include "stereo_overlay.hpp"

namespace tars::client
{

struct Options {
    bool headless = false;
    std::string lcm_url;
    std::string calib_dir;
    std::string left_camera, right_camera, left_pose, right_pose;
    std::string robot_file;
    std::string out_dir = "tars-client-out";
    long count = 0; // 0 = until stopped
    long every = 1;
    bool save_raw = false;
    double timeout_s = 10.0;
    double duration_s = 0; // 0 = no limit
    tars::client::OverlayOptions overlay;
    tars::render::Layout layout = tars::render::Layout::Separate;
    bool hud = true;
    std::string scene_file;
    std::string plan_file;
    bool rectify = false;
    // The operator's window and scripted sessions (docs/operator.md).
    std::string script_file; // --script: timed key / master-arm events
    std::string key_file;    // --key: signs plans and commands (Send)
    std::string sender;      // --sender: the name plans are signed with
    int display = 0;         // --display N: the monitor for --fullscreen
    bool fullscreen = false;
    bool phantom_given = false; // --phantom was on the command line
    std::string log_file;       // --log: pairs from an lcm-logger file instead of LCM (headless)
    double seek_s = 0;          // --seek: start this far into --log
    bool stamps = true;         // publish TARS_LATENCY stage stamps (live only; --no-stamps)
    DepthSetup depth;           // --occlusion, --point, --depth-scale, --depth-matcher
    // --registration: the live registration error measured on its own
    // thread, at most every 200 ms, the newest shown and logged (Newest);
    // in line on every pair (Every: exact per pair, at the pipeline's
    // cost); or not at all (Off).
    enum class Registration { Newest, Every, Off } registration = Registration::Newest;
};

// Parses argv into *o. 0 when the client should run; 2 (usage error, the
// message printed) otherwise; -1 after printing --help (exit 0).
int parse_client_args(int argc, char **argv, Options *o);

// "q1,...,q6" in radians, exactly six finite numbers.
bool parse_joints(const char *s, tars::kin::JointVector *q, std::string *why);

} // namespace tars::client
