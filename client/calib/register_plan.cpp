#include "calib/register_plan.hpp"

#include "kin/forward.hpp"
#include "kin/ik.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>

namespace tars::calib
{

namespace
{

constexpr double kDeg = M_PI / 180;
// The most a joint moves between two registration stops (rad): J1-J3 and
// the wrist. The tilts and rolls need the wrist, the positions little of
// the arm.
constexpr double kMaxArmStepRad = 0.6, kMaxWristStepRad = 1.6;

// A segment time at which no joint exceeds `fraction` of its speed and
// acceleration limits: a cubic Hermite with zero end slopes (every segment
// here runs stop to stop) peaks at 1.5 dq / T in speed and 6 dq / T^2 in
// acceleration. Gentle by design: the server's following-error watchdog
// trips when a joint trails the range of its last 100 ms of setpoints by
// 0.05 rad, so the slack for a late state or a starved thread is
// 100 ms + 0.05 rad / speed; at vel_max / 1.6 (J4: 1.9 rad/s) that was
// 126 ms, and the survey's wrist turns were aborted on a loaded machine.
double segment_time(const kin::JointVector &a, const kin::JointVector &b, const robot_model_t &lim,
                    double fraction)
{
    double T = 1.0;
    for (int j = 0; j < 6; ++j) {
        double dq = std::abs(b[j] - a[j]);
        T = std::max(T, 1.5 * dq / (fraction * lim.vel_max[j]));
        T = std::max(T, std::sqrt(6 * dq / (fraction * lim.acc_max[j])));
    }
    return std::ceil(T * 10) / 10;
}

// The plan start -> stops (each held dwell_s) -> start, validated.
bool build_plan(const kin::JointVector &start, const std::vector<kin::JointVector> &stops,
                const PlanOptions &o, PlannedPoses *out, std::string *err, int *bad_stop)
{
    robot_model_t lim;
    robot_model_puma560(&lim);
    std::vector<kin::JointVector> pts;
    std::vector<double> t;
    std::vector<double> arrive;
    pts.push_back(start);
    t.push_back(0);
    for (const kin::JointVector &q : stops) {
        t.push_back(t.back() + segment_time(pts.back(), q, lim, o.speed_fraction));
        pts.push_back(q);
        arrive.push_back(t.back());
        t.push_back(t.back() + o.dwell_s);
        pts.push_back(q);
    }
    t.push_back(t.back() + segment_time(pts.back(), start, lim, o.speed_fraction));
    pts.push_back(start);
    PlanPtr p(plan_create(6, int(pts.size())));
    if (!p) {
        *err = "plan: out of memory";
        return false;
    }
    std::snprintf(p->robot, sizeof p->robot, "puma560");
    for (size_t k = 0; k < pts.size(); ++k) {
        p->t[k] = t[k];
        for (int j = 0; j < 6; ++j)
            plan_q(p.get(), int(k))[j] = pts[k][j];
        p->gripper[k] = 0;
    }
    plan_rules_t rules;
    plan_rules_default(&rules);
    plan_verdict_t v;
    if (plan_validate(&rules, &lim, p.get(), nullptr, &v) != PLAN_OK) {
        *err = std::string("plan rejected locally (") + plan_code_name(v.code) + "): " + v.reason;
        // Waypoint 2k+1 / 2k+2 is stop k.
        *bad_stop = v.waypoint >= 1 ? std::min(int(stops.size()) - 1, (v.waypoint - 1) / 2) : -1;
        return false;
    }
    out->q = stops;
    out->plan = std::move(p);
    out->dwell_start = arrive;
    return true;
}

bool flange_ik(const kin::RobotModel &robot, const Eigen::Isometry3d &T_base_flange,
               const kin::JointVector &ref, kin::JointVector *q)
{
    // The model's tool transform sits beyond the flange; IK wants the tool.
    Eigen::Isometry3d T_tool =
        T_base_flange * (kin::flange_pose(robot, ref).inverse() * kin::tool_pose(robot, ref));
    kin::IkResult r = kin::ik_analytic(robot, T_tool, ref);
    int k = kin::nearest_solution(r, ref);
    if (k < 0)
        return false;
    *q = r.solutions[size_t(k)].q;
    Eigen::Isometry3d back = kin::flange_pose(robot, *q);
    return (back.translation() - T_base_flange.translation()).norm() < 1e-6 &&
           Eigen::AngleAxisd(back.linear().transpose() * T_base_flange.linear()).angle() < 1e-6;
}

bool in_box(const Eigen::Vector3d &p, double shrink)
{
    plan_rules_t r;
    plan_rules_default(&r);
    for (int a = 0; a < 3; ++a)
        if (p[a] < r.workspace_min[a] + shrink || p[a] > r.workspace_max[a] - shrink)
            return false;
    return true;
}

// Whether every marker corner lands inside the image with a margin, the
// printed side faces the camera within 55 degrees, and the plate's
// squares are big enough to find.
bool predicted_visible(const RegCamera &c, const Eigen::Isometry3d &T_cam_base,
                       const Eigen::Isometry3d &T_base_flange, const FlangeMarker &m)
{
    Eigen::Isometry3d T_cm = T_cam_base * T_base_flange * m.T_flange_marker;
    Eigen::Vector3d n = T_cm.linear().col(2), to_cam = -T_cm.translation().normalized();
    if (-n.dot(to_cam) < std::cos(55 * kDeg))
        return false;
    std::vector<cv::Point2f> px = project_marker(c, T_cam_base, T_base_flange, m);
    const float margin = 25;
    for (const cv::Point2f &p : px)
        if (!(p.x > margin && p.y > margin && p.x < c.width - margin && p.y < c.height - margin))
            return false;
    double side = cv::norm(px[1] - px[0]);
    return side > 6;
}

} // namespace

Eigen::Isometry3d facing_pose(const FlangeMarker &m, const Eigen::Vector3d &p,
                              const Eigen::Vector3d &toward, double tilt,
                              const Eigen::Vector3d &tilt_axis, double roll)
{
    // Flange z = the marker's outward normal (FlangeMarker: board z is
    // -flange z): first pointing at `toward`, then tilted and rolled.
    Eigen::Vector3d d = (toward - p).normalized();
    Eigen::Vector3d up =
        std::abs(d.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
    Eigen::Vector3d x = up.cross(d).normalized(), y = d.cross(x);
    Eigen::Matrix3d R;
    R << x, y, d;
    R = Eigen::AngleAxisd(tilt, tilt_axis.normalized()) * Eigen::AngleAxisd(roll, d) * R;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = R;
    // p is where the marker's centre should be; the flange sits behind it.
    Eigen::Vector3d centre_in_flange =
        m.T_flange_marker * Eigen::Vector3d(0.5 * (m.board.cols - 1) * m.board.square,
                                            0.5 * (m.board.rows - 1) * m.board.square, 0);
    T.translation() = p - R * centre_in_flange;
    return T;
}

bool plan_survey(const kin::RobotModel &robot, const kin::JointVector &start, const FlangeMarker &m,
                 const PlanOptions &o, PlannedPoses *out, std::string *err)
{
    std::vector<kin::JointVector> stops;
    kin::JointVector ref = start;
    for (int k = 0; k < 8; ++k) {
        double az = k * 45 * kDeg;
        Eigen::Vector3d dir(std::cos(az) * std::cos(15 * kDeg), std::sin(az) * std::cos(15 * kDeg),
                            std::sin(15 * kDeg));
        Eigen::Isometry3d T =
            facing_pose(m, o.centre, o.centre + dir, 0, Eigen::Vector3d::UnitX(), 0);
        kin::JointVector q;
        if (flange_ik(robot, T, ref, &q)) {
            stops.push_back(q);
            ref = q;
        }
    }
    if (stops.size() < 3) {
        *err = "survey: the arm cannot turn the marker around the centre point";
        return false;
    }
    int bad = -1;
    while (!build_plan(start, stops, o, out, err, &bad)) {
        if (bad < 0 || stops.size() <= 3)
            return false;
        stops.erase(stops.begin() + bad);
    }
    return true;
}

bool plan_registration(const kin::RobotModel &robot, const kin::JointVector &start,
                       const FlangeMarker &m, const RegCamera cams[2],
                       const Eigen::Isometry3d est[2], int n, const PlanOptions &o,
                       PlannedPoses *out, std::string *err)
{
    // Aim at the point between the two cameras.
    Eigen::Vector3d eye = 0.5 * (est[0].inverse().translation() + est[1].inverse().translation());
    std::mt19937 rng(o.seed);
    std::uniform_real_distribution<double> u(-1, 1);
    std::vector<kin::JointVector> stops;
    kin::JointVector ref = start;
    int tries = 0;
    while (int(stops.size()) < n && tries < 4000) {
        ++tries;
        Eigen::Vector3d p = o.centre + Eigen::Vector3d(u(rng) * o.spread.x(), u(rng) * o.spread.y(),
                                                       u(rng) * o.spread.z());
        if (!in_box(p, 0.1))
            continue;
        Eigen::Vector3d d = (eye - p).normalized();
        Eigen::Vector3d a = d.unitOrthogonal();
        a = Eigen::AngleAxisd(u(rng) * M_PI, d) * a;
        // Tilts alternate in sign and grow from a third of the maximum, so
        // that the rotations between stops span two axes.
        double tilt = o.max_tilt_deg * kDeg * (0.35 + 0.65 * std::abs(u(rng)));
        double roll = o.max_roll_deg * kDeg * u(rng);
        Eigen::Isometry3d T = facing_pose(m, p, eye, tilt, a, roll);
        kin::JointVector q;
        if (!flange_ik(robot, T, ref, &q))
            continue;
        // Stay on the arm's branch: the nearest IK solution can still be
        // the other elbow or shoulder (one lab plan swung J3 by 3.8 rad
        // between stops, 112 s for 15 stops, and a loaded machine's late
        // state then tripped the following-error watchdog on the way).
        // (The first stop is wherever the branch nearest the start is.)
        if (!stops.empty() && ((q - ref).head<3>().cwiseAbs().maxCoeff() > kMaxArmStepRad ||
                               (q - ref).tail<3>().cwiseAbs().maxCoeff() > kMaxWristStepRad))
            continue;
        bool vis = true;
        for (int e = 0; e < 2 && vis; ++e)
            vis = predicted_visible(cams[e], est[e], T, m);
        if (!vis)
            continue;
        stops.push_back(q);
        ref = q;
        int bad = -1;
        if (int(stops.size()) == n && !build_plan(start, stops, o, out, err, &bad)) {
            if (bad < 0)
                return false;
            stops.erase(stops.begin() + bad);
            ref = stops.empty() ? start : stops.back();
        }
    }
    if (int(stops.size()) < n) {
        *err = "found only " + std::to_string(stops.size()) + " of " + std::to_string(n) +
               " poses with the marker in view of both cameras inside the limits and the "
               "workspace box";
        return false;
    }
    return out->plan != nullptr;
}

} // namespace tars::calib
