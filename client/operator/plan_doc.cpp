#include "plan_doc.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "plan_file.hpp" // tars-plan's reader: one parser for one format

namespace tars::op
{

double segment_time(const tars::kin::RobotModel &robot, const tars::kin::JointVector &a,
                    const tars::kin::JointVector &b, double speed_pct)
{
    const double s = std::clamp(speed_pct, 1.0, 100.0) / 100.0;
    double T = 0.1;
    for (int i = 0; i < 6; i++) {
        const double dq = std::fabs(b[i] - a[i]);
        const auto &lim = robot.limits(i);
        T = std::max(T, 1.5 * dq / (s * lim.vel_max));
        T = std::max(T, std::sqrt(6.0 * dq / (s * lim.acc_max)));
    }
    return std::ceil(T * 100.0 - 1e-9) / 100.0;
}

PlanPtr PlanDoc::to_plan() const
{
    if (points.empty())
        return nullptr;
    PlanPtr p(plan_create(6, static_cast<int>(points.size())));
    if (!p)
        return nullptr;
    p->plan_id = plan_id;
    std::snprintf(p->robot, sizeof p->robot, "%s", robot.c_str());
    for (size_t k = 0; k < points.size(); k++) {
        p->t[k] = points[k].t;
        p->gripper[k] = points[k].gripper;
        for (int i = 0; i < 6; i++)
            plan_q(p.get(), static_cast<int>(k))[i] = points[k].q[i];
    }
    return p;
}

bool PlanDoc::from_plan(const plan_t &p, std::string *err)
{
    if (p.num_joints != 6) {
        *err = "the plan has " + std::to_string(p.num_joints) + " joints, want 6";
        return false;
    }
    std::vector<Waypoint> pts(static_cast<size_t>(p.num_points));
    for (int k = 0; k < p.num_points; k++) {
        pts[static_cast<size_t>(k)].t = p.t[k];
        pts[static_cast<size_t>(k)].gripper = p.gripper[k];
        for (int i = 0; i < 6; i++)
            pts[static_cast<size_t>(k)].q[i] = plan_q(&p, k)[i];
    }
    robot = p.robot;
    plan_id = p.plan_id;
    points = std::move(pts);
    return true;
}

bool save_plan_doc(const PlanDoc &doc, const std::string &path, std::string *err)
{
    const std::string tmp = path + ".tmp";
    std::FILE *f = std::fopen(tmp.c_str(), "w");
    if (!f) {
        *err = tmp + ": " + std::strerror(errno);
        return false;
    }
    std::fprintf(f, "# written by tars-client: %zu waypoints, %.3f s\n", doc.points.size(),
                 doc.points.empty() ? 0.0 : doc.points.back().t);
    std::fprintf(f, "robot: %s\n", doc.robot.c_str());
    if (doc.plan_id > 0)
        std::fprintf(f, "plan_id: %lld\n", static_cast<long long>(doc.plan_id));
    std::fprintf(f, "waypoints:\n");
    for (const Waypoint &w : doc.points) {
        std::fprintf(f, "  - {q: [");
        for (int i = 0; i < 6; i++)
            std::fprintf(f, "%s%.17g", i ? ", " : "", w.q[i]);
        std::fprintf(f, "], t: %.17g, gripper: %.17g}\n", w.t, w.gripper);
    }
    const bool ok = std::ferror(f) == 0;
    if (std::fclose(f) != 0 || !ok || std::rename(tmp.c_str(), path.c_str()) != 0) {
        *err = path + ": cannot write (" + std::strerror(errno) + ")";
        std::remove(tmp.c_str());
        return false;
    }
    return true;
}

bool load_plan_doc(const std::string &path, PlanDoc *doc, std::string *err)
{
    plan_t *p = tars::plan::load_plan_file(path, err);
    if (!p)
        return false;
    PlanPtr guard(p);
    PlanDoc d;
    if (!d.from_plan(*p, err)) {
        *err = path + ": " + *err;
        return false;
    }
    *doc = std::move(d);
    return true;
}

} // namespace tars::op
