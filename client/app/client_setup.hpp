// From checked options to a ready pipeline setup: the robot model, the
// cameras, the scene and the --plan ghosts, each file's errors named.
#pragma once

#include <string>

#include "client_options.hpp"
#include "frame_pipeline.hpp"
#include "plan_ghost.hpp"

namespace tars::client
{

// Loads everything the options name into *setup. False + *err ("--scene
// FILE: ..."); warnings (phantom out of limits, colliding plan waypoints)
// go to stderr prefixed with `prog`.
bool build_pipeline_setup(const char *prog, Options &o, PipelineSetup *setup, std::string *err);

// The ghosts of a plan with its colliding waypoints' links in red; warnings
// for each colliding waypoint go to stderr unless prog is null.
void highlight_plan(const char *prog, const std::string &what, const PipelineSetup &setup,
                    PlanGhost *ghost);

} // namespace tars::client
