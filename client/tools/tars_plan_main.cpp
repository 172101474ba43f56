// tars-plan: operator tool for motion plans. `validate` checks a plan file
// with exactly the server's C validator (server/plan) and its defaults;
// `send`, `stop` and `here` talk to tars-server (plan_net.cpp).
#include "plan_file.hpp"
#include "plan_net.hpp"
#include "joint_list.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

namespace
{

void usage(FILE *f)
{
    std::fprintf(
        f, "usage: tars-plan validate PLAN.yaml [--reduced-speed] [--start q1,q2,q3,q4,q5,q6]\n"
           "  Checks a plan file with the same validation code and default rules as\n"
           "  tars-server: joint limits, joint velocity/acceleration of the interpolation\n"
           "  the server executes, flange workspace box, and with --reduced-speed a\n"
           "  flange speed <= 250 mm/s. --start (rad) also checks that the first waypoint\n"
           "  is within 0.01 rad of that joint state. Format: docs/safety.md.\n"
           "  Prints 'ok: N waypoints, duration T s, peak tool speed V mm/s' or the reason.\n"
           "  Exit: 0 valid, 1 rejected, 2 usage or file error.\n"
           "usage: tars-plan send --key KEYFILE [--lcm URL] [--sender NAME] [--timeout S]\n"
           "                      [--reduced-speed] PLAN.yaml\n"
           "  Validates, signs and sends the plan to tars-server, heartbeats while it runs,\n"
           "  prints its status; exit 0 COMPLETED, 1 REJECTED/ABORTED/STOPPED, 3 no status.\n"
           "usage: tars-plan stop --key KEYFILE [--lcm URL] [--sender NAME] [--count N]\n"
           "                      [--timeout S]\n"
           "  Sends a signed STOP (several times) and prints the resulting status.\n"
           "usage: tars-plan here [--lcm URL] [--timeout S]\n"
           "  Prints the robot's current joints as a first waypoint line for a plan file.\n"
           "  COMMAND --help  details of one command\n");
}

int cmd_validate(int argc, char **argv)
{
    const char *file = nullptr;
    bool reduced = false, have_start = false;
    double start[PLAN_JOINTS];
    for (int i = 0; i < argc; ++i) {
        std::string a = argv[i];
        if (a == "--help" || a == "-h") {
            usage(stdout);
            return 0;
        } else if (a == "--reduced-speed") {
            reduced = true;
        } else if (a == "--start") {
            char why[256] = "no value";
            if (i + 1 >= argc ||
                tars_joint_list_parse(argv[i + 1], start, PLAN_JOINTS, why, sizeof why) < 0) {
                std::fprintf(stderr,
                             "tars-plan: --start needs 6 comma-separated finite angles "
                             "in rad (or with a deg suffix), e.g. --start "
                             "0,0.5,-1,0,0.3,0: %s\n",
                             why);
                return 2;
            }
            have_start = true;
            ++i;
        } else if (!a.empty() && a[0] == '-') {
            std::fprintf(stderr, "tars-plan: validate: unknown option '%s'\n", a.c_str());
            return 2;
        } else if (file) {
            std::fprintf(stderr, "tars-plan: validate: one plan file only (got '%s')\n", a.c_str());
            return 2;
        } else {
            file = argv[i];
        }
    }
    if (!file) {
        std::fprintf(stderr, "tars-plan: validate: no plan file\n");
        usage(stderr);
        return 2;
    }
    std::string err;
    plan_t *plan = tars::plan::load_plan_file(file, &err);
    if (!plan) {
        std::fprintf(stderr, "tars-plan: %s\n", err.c_str());
        return 2;
    }
    plan_rules_t rules;
    plan_rules_default(&rules);
    rules.reduced_speed = reduced;
    robot_model_t model;
    robot_model_puma560(&model);
    plan_verdict_t v;
    plan_code_t c = plan_validate(&rules, &model, plan, have_start ? start : nullptr, &v);
    int n = plan->num_points;
    plan_destroy(plan);
    if (c != PLAN_OK) {
        std::printf("%s: rejected (code %d): %s\n", file, static_cast<int>(c), v.reason);
        return 1;
    }
    std::printf("ok: %d waypoints, duration %.3f s, peak tool speed %.1f mm/s\n", n, v.duration,
                v.peak_tool_speed * 1e3);
    return 0;
}

} // namespace

int main(int argc, char **argv)
{
    if (argc < 2) {
        usage(stderr);
        return 2;
    }
    std::string cmd = argv[1];
    if (cmd == "--help" || cmd == "-h" || cmd == "help") {
        usage(stdout);
        return 0;
    }
    if (cmd == "validate")
        return cmd_validate(argc - 2, argv + 2);
    if (cmd == "send")
        return tars::plan::cmd_send(argc - 2, argv + 2);
    if (cmd == "stop")
        return tars::plan::cmd_stop(argc - 2, argv + 2);
    if (cmd == "here")
        return tars::plan::cmd_here(argc - 2, argv + 2);
    std::fprintf(stderr, "tars-plan: unknown command '%s'\n", cmd.c_str());
    usage(stderr);
    return 2;
}
