// tars-plan's network commands: `send` (sign, publish, heartbeat, follow
// TARS_PLAN_STATUS), `stop` (signed STOP, a few times) and `here` (the
// current joint state as a plan waypoint line). docs/safety.md, "Execution".
#pragma once

namespace tars::plan
{

// Each takes the arguments after the command name; returns the exit code.
// send: 0 COMPLETED, 1 REJECTED/ABORTED/STOPPED (the server's reason is
// printed), 2 usage/file/key error or invalid locally, 3 no status in time,
// 130 interrupted (after sending STOP).
int cmd_send(int argc, char **argv);
// stop: 0 when a STOPPED status came back, 3 when none did, 2 usage.
int cmd_stop(int argc, char **argv);
// here: 0 and one YAML line, 3 when no TARS_JOINT_STATE arrived.
int cmd_here(int argc, char **argv);

} // namespace tars::plan
