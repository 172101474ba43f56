// tars-client --headless: the frame pipeline with the PNG sink, run until
// --count pairs are written, --duration passes, no pair arrives for
// --timeout, or SIGINT/SIGTERM. A ClientSession (operator/) may ride along:
// it is fed the --script events at their times and sets the phantom and
// plan of each pair.
#pragma once

#include <lcm/lcm-cpp.hpp>

#include "client_options.hpp"
#include "frame_pipeline.hpp"
#include "lcm_input.hpp"

namespace tars::client
{

// Called once per loop iteration with the input just drained, before the
// newest pair (if any) goes through the pipeline. False stops the loop
// with exit code 1 (the hook printed why).
struct LoopHook {
    virtual ~LoopHook() = default;
    virtual bool before_pair(LcmInput &in, FramePipeline &p) = 0;
    virtual bool done() const
    {
        return false;
    } // e.g. the script has ended
};

// Returns the exit code (0, or 1 on a runtime failure).
int run_headless(const char *prog, const Options &o, lcm::LCM &lcm, LcmInput &in,
                 FramePipeline &pipeline, LoopHook *hook);

} // namespace tars::client
