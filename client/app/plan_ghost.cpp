// Ghost arms and the flange trail of a plan. The trail samples plan_sample,
// the very function the server's executor calls every tick, so what the
// operator sees is the path the arm will take, not a straight-line or
// spline approximation of it.
#include "plan_ghost.hpp"

#include "kin/arm_geometry.hpp"
#include "kin/forward.hpp"
#include "plan_file.hpp"
#include "stereo_overlay.hpp"

#include <algorithm>
#include <cmath>

namespace tars::client
{

namespace
{

void append(tars::SceneGeometry *to, const tars::SceneGeometry &g)
{
    to->cylinders.insert(to->cylinders.end(), g.cylinders.begin(), g.cylinders.end());
    to->boxes.insert(to->boxes.end(), g.boxes.begin(), g.boxes.end());
    to->spheres.insert(to->spheres.end(), g.spheres.begin(), g.spheres.end());
}

} // namespace

bool make_plan_ghost(const plan_t *p, const tars::kin::RobotModel &robot,
                     const PlanOverlayOptions &opt, PlanGhost *out, std::string *err)
{
    *out = PlanGhost();
    if (!p || p->num_joints != PLAN_JOINTS || p->num_points < 1) {
        *err = "plan: want " + std::to_string(PLAN_JOINTS) + " joints and at least one waypoint";
        return false;
    }
    if (robot.name() != p->robot) {
        *err = std::string("robot: plan is for '") + p->robot + "' but the client draws '" +
               robot.name() + "' (--robot)";
        return false;
    }
    for (int k = 0; k < p->num_points; ++k) {
        const double *q = plan_q(p, k);
        tars::kin::JointVector v;
        for (int i = 0; i < PLAN_JOINTS; ++i) {
            if (!std::isfinite(q[i])) {
                *err = "waypoints[" + std::to_string(k) + "].q[" + std::to_string(i) +
                       "]: not a finite number";
                return false;
            }
            v[i] = q[i];
        }
        if (!std::isfinite(p->t[k]) || (k > 0 && !(p->t[k] > p->t[k - 1]))) {
            *err = "waypoints[" + std::to_string(k) + "].t: not after the previous waypoint";
            return false;
        }
        out->waypoint_q.push_back(v);
        out->waypoint_gripper.push_back(p->gripper[k]);
        append(&out->ghosts, tars::kin::arm_geometry(robot, v, p->gripper[k]));
        out->trail.spheres.push_back(
            {tars::kin::flange_pose(robot, v).translation(), 2.0 * opt.trail_radius, kMaskTrail});
    }
    // Dense samples of the executed interpolation: at least every
    // max_step_s, always including every waypoint time (the path's corners).
    const double T = plan_duration(p);
    for (int k = 0; k < p->num_points; ++k) {
        const double t0 = p->t[k];
        const double t1 = k + 1 < p->num_points ? p->t[k + 1] : t0;
        int steps = std::max(1, static_cast<int>(std::ceil((t1 - t0) / opt.max_step_s)));
        steps = std::min(steps, std::max(1, opt.max_samples / p->num_points));
        if (k + 1 == p->num_points)
            steps = 1; // the last waypoint only
        for (int s = 0; s < steps; ++s) {
            const double t = std::min(T, t0 + (t1 - t0) * s / steps);
            double q[PLAN_JOINTS];
            if (plan_sample(p, t, q, nullptr) < 0) {
                *err = "plan: plan_sample failed at t = " + std::to_string(t) + " s";
                return false;
            }
            tars::kin::JointVector v;
            for (int i = 0; i < PLAN_JOINTS; ++i)
                v[i] = q[i];
            out->trail_t.push_back(t);
            out->trail_points.push_back(tars::kin::flange_pose(robot, v).translation());
        }
    }
    for (size_t i = 1; i < out->trail_points.size(); ++i) {
        const Eigen::Vector3d &a = out->trail_points[i - 1], &b = out->trail_points[i];
        if ((b - a).norm() <= 1e-6) // holds (q unchanged) give no cylinder axis
            continue;
        out->trail.cylinders.push_back({a, b, opt.trail_radius, kMaskTrail});
        // The segment the piece starts in: the last waypoint at or before it.
        const double *t_begin = p->t, *t_end = p->t + p->num_points;
        const auto k = std::upper_bound(t_begin, t_end, out->trail_t[i - 1]) - t_begin - 1;
        out->trail_segment.push_back(
            static_cast<int>(std::clamp<long>(k, 0, std::max(0, p->num_points - 2))));
    }
    return true;
}

void mark_plan_problems(const tars::kin::RobotModel &robot, const std::vector<bool> &segment_fails,
                        bool start_wrong, PlanGhost *g)
{
    tars::SceneGeometry keep;
    std::vector<int> keep_segment;
    g->trail_hot.cylinders.clear();
    for (size_t c = 0; c < g->trail.cylinders.size(); ++c) {
        const int k = c < g->trail_segment.size() ? g->trail_segment[c] : -1;
        const bool hot = k >= 0 && static_cast<size_t>(k) < segment_fails.size() &&
                         segment_fails[static_cast<size_t>(k)];
        if (hot) {
            g->trail_hot.cylinders.push_back(g->trail.cylinders[c]);
        } else {
            keep.cylinders.push_back(g->trail.cylinders[c]);
            keep_segment.push_back(k);
        }
    }
    g->trail.cylinders = std::move(keep.cylinders);
    g->trail_segment = std::move(keep_segment);
    // The ghosts, rebuilt per waypoint: collision, limit and start marks.
    g->ghosts = tars::SceneGeometry();
    g->ghosts_hot = tars::SceneGeometry();
    tars::SceneGeometry hot;
    for (size_t k = 0; k < g->waypoint_q.size(); ++k) {
        tars::SceneGeometry a =
            tars::kin::arm_geometry(robot, g->waypoint_q[k], g->waypoint_gripper[k]);
        std::array<bool, 8> ids{};
        if (k < g->waypoint_collision.size())
            ids = g->waypoint_collision[k].hit;
        const auto out = joints_out_of_limits(robot, g->waypoint_q[k]);
        for (size_t i = 0; i < 6; ++i)
            ids[i + 1] = ids[i + 1] || out[i] || (k == 0 && start_wrong);
        ids[tars::kMaskGripper] = ids[tars::kMaskGripper] || out[5] || (k == 0 && start_wrong);
        split_links(&a, ids, &hot);
        for (int i = 0; i < 6; ++i)
            if (out[static_cast<size_t>(i)])
                append(&hot, tars::kin::joint_ring(robot, g->waypoint_q[k], i + 1));
        append(&g->ghosts, a);
        append(&g->ghosts_hot, hot);
    }
}

int highlight_ghost_collisions(const tars::kin::CollisionChecker &cc,
                               const tars::kin::RobotModel &robot, const tars::SceneGeometry &scene,
                               PlanGhost *g)
{
    g->ghosts = tars::SceneGeometry();
    g->ghosts_hot = tars::SceneGeometry();
    g->waypoint_collision.clear();
    int n = 0;
    tars::SceneGeometry hot;
    for (size_t k = 0; k < g->waypoint_q.size(); ++k) {
        tars::SceneGeometry a =
            tars::kin::arm_geometry(robot, g->waypoint_q[k], g->waypoint_gripper[k]);
        const tars::kin::CollisionResult r = cc.check(a, scene);
        g->waypoint_collision.push_back(r);
        split_links(&a, r.hit, &hot);
        n += hot.cylinders.empty() && hot.boxes.empty() && hot.spheres.empty() ? 0 : 1;
        append(&g->ghosts, a);
        append(&g->ghosts_hot, hot);
    }
    return n;
}

bool load_plan_ghost(const std::string &path, const tars::kin::RobotModel &robot,
                     const PlanOverlayOptions &opt, PlanGhost *out, std::string *err)
{
    plan_t *p = tars::plan::load_plan_file(path, err);
    if (!p)
        return false; // *err already names file:line and the field
    const bool ok = make_plan_ghost(p, robot, opt, out, err);
    plan_destroy(p);
    if (!ok)
        *err = path + ": " + *err;
    return ok;
}

} // namespace tars::client
