/* Names of the executor's reason codes and states (exec_codes.h). */
#include "exec_codes.h"

#include "plan.h"
#include "tars_plan_status_t.h"

const char *exec_code_name(int code)
{
    static const char *names[] = {
        "LEASE_HELD",      "BUSY",         "ROBOT_NOT_READY", "STOP_COMMAND",     "HEARTBEAT_LOST",
        "FOLLOWING_ERROR", "LINK_FAULT",   "ESTOP",           "CONTROLLER_FAULT", "NO_PLAN",
        "UNSUPPORTED",     "DISABLED",     "NOT_SETTLED",     "BAD_PLAN",         "DEADMAN",
        "STREAM_STALE",    "STREAM_ORDER", "STREAM_RATE",     "STREAM_JUMP",      "COMMANDS_LOST"};
    if (code == 0)
        return "OK";
    if (code > 0 && code < PLAN_ERR_NUM_CODES)
        return plan_code_name((plan_code_t)code);
    if (code >= EXEC_ERR_LEASE_HELD && code < EXEC_ERR_MAX)
        return names[code - EXEC_ERR_LEASE_HELD];
    return "UNKNOWN";
}

const char *exec_state_name(int state)
{
    switch (state) {
    case EXEC_IDLE:
        return "IDLE";
    case TARS_PLAN_STATUS_T_RECEIVED:
        return "RECEIVED";
    case TARS_PLAN_STATUS_T_REJECTED:
        return "REJECTED";
    case EXEC_ACCEPTED:
        return "ACCEPTED";
    case EXEC_EXECUTING:
        return "EXECUTING";
    case EXEC_PAUSED:
        return "PAUSED";
    case EXEC_COMPLETED:
        return "COMPLETED";
    case EXEC_ABORTED:
        return "ABORTED";
    case EXEC_STOPPED:
        return "STOPPED";
    default:
        return "?";
    }
}
