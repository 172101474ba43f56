// tars-client without --headless: the operator's window. One loop on the
// main thread: drain LCM, step the session (state machine, commands,
// heartbeats), SDL events -> ImGui and the state machine, the newest pair
// through the frame pipeline into the texture, panels, present.
#pragma once

#include <lcm/lcm-cpp.hpp>

#include "client_options.hpp"
#include "frame_pipeline.hpp"
#include "lcm_input.hpp"
#include "operator_session.hpp"

namespace tars::ui
{

// Exit code: 0 when the window was closed, 1 on a runtime failure, 2 when
// no window can be opened (no display: the message names --headless).
int run_window(const char *prog, const tars::client::Options &o, lcm::LCM &lcm,
               tars::client::LcmInput &in, tars::client::FramePipeline &pipeline,
               tars::client::OperatorSession &session);

} // namespace tars::ui
