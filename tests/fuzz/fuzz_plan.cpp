// libFuzzer target for plan files (client/plan/plan_file; make fuzz): the
// YAML that tars-plan and tars-client --plan read, then the server's own
// validation (proto/plan) of what it yields, as `tars-plan validate` does.
//
// Properties (abort() on violation): no out-of-bounds access, UB or escaping
// exception (ASan/UBSan), and libFuzzer's -timeout and -rss_limit_mb bound
// the time and memory a file may take; a plan that loads has 6 joints and no
// more waypoints than the server accepts (TOO_MANY_POINTS is refused while
// reading); plan_validate returns a known code; a plan it accepts samples to
// finite joints and velocities within [0, duration]; a refusal says why.
#include "fuzz_file.h"
#include "plan_file.hpp"

#include <cmath>
#include <cstdlib>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t len)
{
    std::string err;
    plan_t *p = tars::plan::load_plan_file(fuzz_file(data, len), &err);
    if (!p) {
        if (err.empty())
            std::abort();
        return 0;
    }
    plan_rules_t rules;
    plan_rules_default(&rules);
    if (p->num_joints != PLAN_JOINTS || p->num_points < 0 || p->num_points > rules.max_points)
        std::abort();
    robot_model_t model;
    robot_model_puma560(&model);
    plan_verdict_t v;
    plan_code_t c = plan_validate(&rules, &model, p, nullptr, &v);
    if (c < PLAN_OK || c >= PLAN_ERR_NUM_CODES || c != v.code)
        std::abort();
    uint8_t h[32];
    plan_hash(p, h);
    if (c == PLAN_OK) {
        const double dur = plan_duration(p);
        for (int k = 0; k <= 16; k++) {
            double q[PLAN_JOINTS], qd[PLAN_JOINTS];
            if (plan_sample(p, dur * k / 16, q, qd) < 0)
                std::abort();
            for (int j = 0; j < PLAN_JOINTS; j++)
                if (!std::isfinite(q[j]) || !std::isfinite(qd[j]))
                    std::abort();
            if (!std::isfinite(plan_sample_gripper(p, dur * k / 16)))
                std::abort();
        }
    }
    plan_destroy(p);
    return 0;
}
