#include "plan_check.hpp"

#include <cmath>
#include <cstdio>

#include "kin/arm_geometry.hpp"

namespace tars::op
{
namespace
{

std::string verdict_text(const plan_verdict_t &v)
{
    return v.reason; // plan_validate's reason starts with the code's name
}

std::string link_list(const tars::kin::CollisionResult &r)
{
    std::string s;
    for (int i = 1; i < 8; i++)
        if (r.hit[static_cast<size_t>(i)])
            s += (s.empty() ? "" : ",") + (i == 7 ? std::string("gripper") : std::to_string(i));
    return s;
}

} // namespace

PlanCheck check_plan(const PlanDoc &doc, const tars::kin::RobotModel &robot,
                     const tars::kin::CollisionChecker &cc, const tars::SceneGeometry &scene,
                     const std::optional<tars::kin::JointVector> &q_measured)
{
    PlanCheck out;
    const int n = static_cast<int>(doc.points.size());
    out.segments.assign(static_cast<size_t>(std::max(0, n - 1)), SegmentCheck{});
    PlanPtr p = doc.to_plan();
    if (!p) {
        out.summary = "the plan has no waypoints";
        out.code = PLAN_ERR_TOO_FEW_POINTS;
        return out;
    }
    plan_rules_t rules;
    plan_rules_default(&rules);
    robot_model_t model;
    robot_model_puma560(&model);
    double qm[PLAN_JOINTS];
    if (q_measured)
        for (int i = 0; i < 6; i++)
            qm[i] = (*q_measured)[i];
    plan_verdict_t v;
    out.code = plan_validate(&rules, &model, p.get(), q_measured ? qm : nullptr, &v);
    std::string first_problem = out.code == PLAN_OK ? "" : verdict_text(v);
    if (out.code != PLAN_OK && v.waypoint >= 0 && v.waypoint < n - 1) {
        out.segments[static_cast<size_t>(v.waypoint)].ok = false;
        out.segments[static_cast<size_t>(v.waypoint)].problem = verdict_text(v);
    }
    // Each segment alone (start check off): ends at rest, as a two-point
    // plan, so a segment that breaks a rule on its own is named even when
    // the whole plan already failed earlier.
    for (int k = 0; k + 1 < n; k++) {
        PlanDoc seg;
        seg.robot = doc.robot;
        seg.points = {doc.points[static_cast<size_t>(k)], doc.points[static_cast<size_t>(k + 1)]};
        const double t0 = seg.points[0].t;
        seg.points[0].t = 0;
        seg.points[1].t -= t0;
        PlanPtr sp = seg.to_plan();
        plan_verdict_t sv;
        SegmentCheck &sc = out.segments[static_cast<size_t>(k)];
        if (plan_validate(&rules, &model, sp.get(), nullptr, &sv) != PLAN_OK && sc.ok) {
            sc.ok = false;
            sc.problem = verdict_text(sv);
        }
    }
    // Collisions along the interpolation the server will execute.
    const bool sampleable = out.code == PLAN_OK || out.code > PLAN_ERR_TIME_ORDER;
    for (int k = 0; sampleable && k + 1 < n; k++) {
        const double ta = doc.points[static_cast<size_t>(k)].t;
        const double tb = doc.points[static_cast<size_t>(k + 1)].t;
        const int steps = std::max(2, static_cast<int>(std::ceil((tb - ta) / 0.05)));
        for (int s = 0; s <= steps; s++) {
            const double t = ta + (tb - ta) * s / steps;
            double q[PLAN_JOINTS];
            if (plan_sample(p.get(), t, q, nullptr) < 0)
                break;
            tars::kin::JointVector qv;
            for (int i = 0; i < 6; i++)
                qv[i] = q[i];
            const auto geo = tars::kin::arm_geometry(robot, qv, plan_sample_gripper(p.get(), t));
            const auto r = cc.check(geo, scene);
            if (!link_list(r).empty()) {
                SegmentCheck &sc = out.segments[static_cast<size_t>(k)];
                char b[160];
                std::snprintf(b, sizeof b, "collision: link(s) %s at t = %.2f s",
                              link_list(r).c_str(), t);
                if (sc.ok) {
                    sc.ok = false;
                    sc.problem = b;
                }
                if (first_problem.empty())
                    first_problem = b;
                break;
            }
        }
    }
    bool all = out.code == PLAN_OK;
    for (const auto &s : out.segments)
        all = all && s.ok;
    out.ok = all;
    if (all) {
        char b[128];
        std::snprintf(b, sizeof b, "ok: %d waypoints, %.2f s, peak tool speed %.0f mm/s", n,
                      v.duration, v.peak_tool_speed * 1000);
        out.summary = b;
    } else {
        out.summary = first_problem.empty() ? "a segment fails (see the list)" : first_problem;
    }
    return out;
}

std::vector<std::string> check_failure_lines(const PlanCheck &c)
{
    std::vector<std::string> out;
    if (c.ok)
        return out;
    out.push_back("plan check FAILS: " + c.summary);
    for (size_t k = 0; k < c.segments.size(); k++)
        if (!c.segments[k].ok)
            out.push_back("plan check: segment " + std::to_string(k) + " (waypoint " +
                          std::to_string(k) + " -> " + std::to_string(k + 1) +
                          ") drawn red: " + c.segments[k].problem);
    return out;
}

} // namespace tars::op
