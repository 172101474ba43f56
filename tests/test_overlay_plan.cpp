// Plan ghost and trail (client/app/plan_ghost): ghosts sit at the
// waypoints, trail points are FK of the server's own plan_sample at their
// times, errors name the file and field, and the roles show in a render.
#include "test_overlay.hpp"
#include "mem_limit.hpp"

#include "kin/arm_geometry.hpp"
#include "kin/forward.hpp"
#include "plan_file.hpp"
#include "plan_ghost.hpp"
#include "stereo_overlay.hpp"

#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <unistd.h>

#include <check.h>

namespace {

const std::string kPlans = std::string(TARS_TEST_DATA) + "/plans/";

tars::client::PlanGhost good_ghost()
{
    tars::client::PlanGhost g;
    std::string err;
    ck_assert_msg(tars::client::load_plan_ghost(kPlans + "good.yaml",
                                                tars::kin::RobotModel::puma560(), {}, &g, &err),
                  "%s", err.c_str());
    return g;
}

} // namespace

START_TEST(ghosts_at_waypoints)
{
    const auto robot = tars::kin::RobotModel::puma560();
    const tars::client::PlanGhost g = good_ghost();
    ck_assert_uint_eq(g.waypoint_q.size(), 3);
    // good.yaml's second waypoint, by hand.
    ck_assert_double_eq_tol(g.waypoint_q[1][0], 0.6, 1e-15);
    ck_assert_double_eq_tol(g.waypoint_q[1][2], -0.3, 1e-15);
    // The ghosts are the arm at each waypoint, in order, nothing else.
    size_t cyl = 0, box = 0, sph = 0;
    for (size_t k = 0; k < 3; ++k) {
        const auto a = tars::kin::arm_geometry(robot, g.waypoint_q[k], g.waypoint_gripper[k]);
        for (const auto &c : a.cylinders) {
            ck_assert(c.p0_base == g.ghosts.cylinders.at(cyl).p0_base);
            ck_assert(c.p1_base == g.ghosts.cylinders.at(cyl++).p1_base);
        }
        for (const auto &b : a.boxes)
            ck_assert(b.T_base_box.matrix() == g.ghosts.boxes.at(box++).T_base_box.matrix());
        for (const auto &s : a.spheres)
            ck_assert(s.centre_base == g.ghosts.spheres.at(sph++).centre_base);
    }
    ck_assert_uint_eq(cyl, g.ghosts.cylinders.size());
    ck_assert_uint_eq(box, g.ghosts.boxes.size());
    ck_assert_uint_eq(sph, g.ghosts.spheres.size());
    // Gripper as in the file (1.0 at the start, 0.0 at the end).
    ck_assert_double_eq(g.waypoint_gripper[0], 1.0);
    ck_assert_double_eq(g.waypoint_gripper[2], 0.0);
}
END_TEST

START_TEST(trail_is_fk_of_plan_sample)
{
    const auto robot = tars::kin::RobotModel::puma560();
    const tars::client::PlanGhost g = good_ghost();
    std::string err;
    plan_t *p = tars::plan::load_plan_file(kPlans + "good.yaml", &err);
    ck_assert_msg(p != nullptr, "%s", err.c_str());
    // 3 s at <= 20 ms spacing, every waypoint time included, t increasing.
    ck_assert_uint_ge(g.trail_t.size(), 151);
    ck_assert_uint_eq(g.trail_t.size(), g.trail_points.size());
    ck_assert_double_eq(g.trail_t.front(), 0.0);
    ck_assert_double_eq(g.trail_t.back(), 3.0);
    bool has_mid = false;
    for (size_t i = 0; i < g.trail_t.size(); ++i) {
        if (i > 0) {
            ck_assert(g.trail_t[i] > g.trail_t[i - 1]);
            ck_assert(g.trail_t[i] - g.trail_t[i - 1] <= 0.02 + 1e-12);
        }
        has_mid |= g.trail_t[i] == 1.5;
        double q[PLAN_JOINTS];
        ck_assert_int_ge(plan_sample(p, g.trail_t[i], q, nullptr), 0);
        tars::kin::JointVector v;
        for (int j = 0; j < 6; ++j)
            v[j] = q[j];
        const Eigen::Vector3d want = tars::kin::flange_pose(robot, v).translation();
        ck_assert_double_eq_tol((want - g.trail_points[i]).norm(), 0.0, 1e-12);
    }
    ck_assert(has_mid);
    // At a waypoint time the executed path passes through the waypoint.
    const Eigen::Vector3d w1 = tars::kin::flange_pose(robot, g.waypoint_q[1]).translation();
    double best = INFINITY;
    for (const auto &pt : g.trail_points)
        best = std::min(best, (pt - w1).norm());
    ck_assert_double_eq_tol(best, 0.0, 1e-9);
    // Cylinders join consecutive points; a sphere marks each waypoint.
    ck_assert_uint_ge(g.trail.cylinders.size(), g.trail_points.size() - 5);
    ck_assert_uint_eq(g.trail.spheres.size(), 3);
    for (const auto &c : g.trail.cylinders)
        ck_assert_int_eq(c.id, tars::client::kMaskTrail);
    plan_destroy(p);
}
END_TEST

START_TEST(plan_errors_name_file_and_field)
{
    const auto robot = tars::kin::RobotModel::puma560();
    tars::client::PlanGhost g;
    std::string err;
    ck_assert(!tars::client::load_plan_ghost(kPlans + "bad_q_count.yaml", robot, {}, &g, &err));
    ck_assert_msg(err.find("bad_q_count.yaml:") != std::string::npos, "%s", err.c_str());
    ck_assert_msg(err.find("waypoints[1].q") != std::string::npos, "%s", err.c_str());
    ck_assert(!tars::client::load_plan_ghost(kPlans + "reject_robot.yaml", robot, {}, &g, &err));
    ck_assert_msg(err.find("reject_robot.yaml: robot:") != std::string::npos &&
                      err.find("ur5") != std::string::npos,
                  "%s", err.c_str());
    ck_assert(!tars::client::load_plan_ghost(kPlans + "no_such.yaml", robot, {}, &g, &err));
    ck_assert_msg(err.find("no_such.yaml") != std::string::npos, "%s", err.c_str());
}
END_TEST

// Writes a plan of n waypoints (block style, or flow style on one line).
static std::string write_big_plan(int n, bool flow)
{
    char path[] = "/tmp/tars-bigplan-XXXXXX";
    int fd = mkstemp(path);
    ck_assert_int_ge(fd, 0);
    FILE *f = fdopen(fd, "w");
    std::fprintf(f, "robot: puma560\nplan_id: 3\nwaypoints:%s", flow ? " [" : "\n");
    for (int k = 0; k < n; k++)
        std::fprintf(f, flow ? "%s{q: [0, 0.785, -3.14, 0, 0.785, 0], t: %d.0}" :
                               "%s  - {q: [0, 0.785, -3.14, 0, 0.785, 0], t: %d.0}\n",
                     flow && k ? ", " : "", k);
    std::fprintf(f, flow ? "]\n" : "");
    std::fclose(f);
    return path;
}

// Issue 14: 200,000 waypoints took 4.8 s and 1 GB before TOO_MANY_POINTS.
// The file is refused while it is read, at the server's limit (10000).
START_TEST(too_many_waypoints_refused_while_reading)
{
    std::string err;
    for (bool flow : {false, true}) {
        std::string big = write_big_plan(flow ? 50000 : 200000, flow);
        ck_assert(tars::plan::load_plan_file(big, &err) == nullptr);
        // Block style is counted waypoint by waypoint; one flow sequence of
        // 50,000 is refused for its values before yaml-cpp scans it whole.
        const char *why = flow ? "more than 161024 values" : "waypoints: more than 10000 (TOO_MANY_POINTS";
        ck_assert_msg(err.find(why) != std::string::npos, "%s", err.c_str());
        std::remove(big.c_str());
        std::string over = write_big_plan(10001, flow);
        ck_assert(tars::plan::load_plan_file(over, &err) == nullptr);
        ck_assert_msg(err.find("TOO_MANY_POINTS") != std::string::npos, "%s", err.c_str());
        std::remove(over.c_str());
    }
    std::string at = write_big_plan(10000, false);
    plan_t *p = tars::plan::load_plan_file(at, &err);
    ck_assert_msg(p != nullptr, "%s", err.c_str());
    ck_assert_int_eq(p->num_points, 10000);
    plan_destroy(p);
    std::remove(at.c_str());
}
END_TEST

// Found while fuzzing the loaders (issue 14): one waypoint with 10^6 joint
// values took 50 s and 480 MB in yaml-cpp before the loader refused it. Now
// the values are counted before a document is built: refused within a
// 128 MB address-space allowance, with the line and the budget named.
START_TEST(huge_plan_refused_before_it_is_built)
{
    limit_address_space(128ul << 20);
    std::string err;
    char path[] = "/tmp/tars-hugeplan-XXXXXX";
    int fd = mkstemp(path);
    ck_assert_int_ge(fd, 0);
    FILE *f = fdopen(fd, "w");
    std::fprintf(f, "robot: puma560\nplan_id: 3\nwaypoints:\n  - {t: 0.0, q: [0");
    for (int k = 1; k < 1000000; k++)
        std::fputs(", 0", f);
    std::fprintf(f, "]}\n  - {q: [0, 0, 0, 0, 0, 0], t: 1.0}\n");
    std::fclose(f);
    ck_assert(tars::plan::load_plan_file(path, &err) == nullptr);
    ck_assert_msg(err.find(std::string(path) + ":4: more than 161024 values") != std::string::npos,
                  "%s", err.c_str());
    // nested beyond any plan's shape
    f = std::fopen(path, "w");
    std::fprintf(f, "robot: puma560\nwaypoints: %s%s\n", std::string(200, '[').c_str(),
                 std::string(200, ']').c_str());
    std::fclose(f);
    ck_assert(tars::plan::load_plan_file(path, &err) == nullptr);
    ck_assert_msg(err.find("nested deeper than 8 levels") != std::string::npos, "%s", err.c_str());
    // more bytes than any plan: refused before parsing at all
    f = std::fopen(path, "w");
    std::string comment = "#" + std::string(1 << 20, 'x') + "\n";
    for (int k = 0; k < 17; k++)
        std::fputs(comment.c_str(), f);
    std::fclose(f);
    ck_assert(tars::plan::load_plan_file(path, &err) == nullptr);
    ck_assert_msg(err.find("larger than 16777216 bytes") != std::string::npos, "%s", err.c_str());
    std::remove(path);
}
END_TEST

// Found by fuzz_scene (issue 14): on a text that starts with ',' yaml-cpp's
// HandleNextDocument returns true forever without reading a byte, and the
// waypoint count looped on it: `tars-plan validate` never returned.
START_TEST(plan_starting_with_a_comma_is_refused)
{
    char path[] = "/tmp/tars-commaplan-XXXXXX";
    int fd = mkstemp(path);
    ck_assert_int_ge(fd, 0);
    const char text[] = ", robot: puma560\nwaypoints:\n  - {q: [0, 0, 0, 0, 0, 0], t: 0.0}\n";
    ck_assert(write(fd, text, sizeof text - 1) == ssize_t(sizeof text - 1));
    close(fd);
    std::string err;
    ck_assert(tars::plan::load_plan_file(path, &err) == nullptr);
    ck_assert_msg(err.find(path) == 0, "%s", err.c_str());
    std::remove(path);
}
END_TEST

// Ghosts and trail in the client's overlay: ghost pixels are faint
// (alpha 0.35 over black video: dim), trail pixels magenta.
START_TEST(ghost_and_trail_rendered)
{
    const auto cam = overlay_test::fixture_camera();
    const tars::client::PlanGhost g = good_ghost();
    tars::client::OverlayOptions opt;
    opt.plan_ghosts = g.ghosts;
    opt.plan_trail = g.trail;
    std::string err;
    auto so = tars::client::StereoOverlay::create(tars::kin::RobotModel::puma560(), cam, cam, opt,
                                                  &err);
    ck_assert_msg(so != nullptr, "%s", err.c_str());
    cv::Mat l(cam.height, cam.width, CV_8UC3, cv::Scalar::all(0)), r = l.clone();
    tars::kin::JointVector q;
    q << 0.6, 0.2, -0.3, 0.0, 0.4, 0.0;
    ck_assert_msg(so->compose(q, 0.5, l, r, &err), "%s", err.c_str());
    cv::imwrite("/tmp/test_overlay_plan.png", l);
    // Magenta (trail): R and B high, G low.
    int magenta = 0, faint = 0;
    for (int y = 0; y < l.rows; ++y)
        for (int x = 0; x < l.cols; ++x) {
            const cv::Vec3b p = l.at<cv::Vec3b>(y, x);
            if (p[2] > 100 && p[0] > 80 && 2 * p[1] < p[2])
                ++magenta;
            // ghost wire over black: cyan-ish grey, at most 0.35 * 255
            if (p[0] > 30 && p[0] <= 92 && p[2] <= 70 && p[1] <= 82 && p[0] >= p[2])
                ++faint;
        }
    ck_assert_int_gt(magenta, 80); // a 3 s path, ~3 px wide, partly behind the arm
    ck_assert_int_gt(faint, 200);
}
END_TEST

Suite *overlay_plan_suite()
{
    Suite *s = suite_create("overlay_plan");
    TCase *tc = tcase_create("ghost_trail");
    tcase_set_timeout(tc, 60);
    tcase_add_test(tc, ghosts_at_waypoints);
    tcase_add_test(tc, trail_is_fk_of_plan_sample);
    tcase_add_test(tc, plan_errors_name_file_and_field);
    tcase_add_test(tc, too_many_waypoints_refused_while_reading);
    tcase_add_test(tc, huge_plan_refused_before_it_is_built);
    tcase_add_test(tc, plan_starting_with_a_comma_is_refused);
    tcase_add_test(tc, ghost_and_trail_rendered);
    suite_add_tcase(s, tc);
    return s;
}
