// tars-plan's network commands: `send` (sign, publish, heartbeat, follow
// TARS_PLAN_STATUS), `stop` (signed STOP, a few times) and `here` (the
// current joint state as a plan waypoint line). docs/safety.md, "Execution".
#pragma once

#include <string>

#include "plan.h"

namespace tars::plan
{

// Each takes the arguments after the command name; returns the exit code.
// send: 0 COMPLETED, 1 REJECTED/ABORTED/STOPPED (the server's reason is
// printed), 2 usage/file/key error or invalid locally, 3 no status in time,
// 130 interrupted (after sending STOP).
int cmd_send(int argc, char **argv);
// The body of `send` for a plan built in memory (tars-calib register):
// validates with the server's default rules, signs with key_file, publishes,
// heartbeats at 20 Hz and prints status lines until the plan ends; the same
// exit codes as send. Ctrl-C (SIGINT/SIGTERM) sends STOP and returns 130.
struct PlanSendOptions {
    std::string key_file, url, sender; // url "" = LCM's default; sender "" = tars-plan@HOST
    double timeout_s = 5.0;            // no status for this long -> 3
    bool reduced_speed = false;
};
int send_plan(const PlanSendOptions &o, plan_t *plan);
// stop: 0 when a STOPPED status came back, 3 when none did, 2 usage.
int cmd_stop(int argc, char **argv);
// here: 0 and one YAML line, 3 when no TARS_JOINT_STATE arrived.
int cmd_here(int argc, char **argv);

} // namespace tars::plan
