// What the operator trusts (issue 14): every joint beyond its limits shows
// red pixels a person sees, counted per joint in the composited image and in
// the overlay's label mask (the PUMA's J5 moves only a sphere hidden inside
// the housings of links 4 and 6: the red is the ring at the joint), and a
// plan that tars-plan validate rejects has its failing segment drawn red.
#include "test_overlay.hpp"

#include "kin/arm_geometry.hpp"
#include "operator/plan_check.hpp"
#include "operator/plan_doc.hpp"
#include "plan_ghost.hpp"
#include "render/renderer.hpp"
#include "stereo_overlay.hpp"

#include <opencv2/imgcodecs.hpp>

#include <check.h>

namespace
{

const std::string kPlans = std::string(TARS_TEST_DATA) + "/plans/";

// Red as a person reads it: strong R, little G and B (orange and magenta
// are not red).
bool is_red(const cv::Vec3b &p)
{
    return p[2] > 60 && p[1] < p[2] / 4 && p[0] < p[2] / 4;
}

int red_pixels(const cv::Mat &bgr)
{
    int n = 0;
    for (int y = 0; y < bgr.rows; ++y)
        for (int x = 0; x < bgr.cols; ++x)
            n += is_red(bgr.at<cv::Vec3b>(y, x));
    return n;
}

// A pose whose whole arm the fixture camera sees.
tars::kin::JointVector base_pose()
{
    tars::kin::JointVector q;
    q << 0.2, -0.4, 0.3, 0.1, 0.5, -0.2;
    return q;
}

} // namespace

// Per joint: beyond its upper limit, then beyond its lower one, the
// composited phantom over black shows red in both eyes; inside the limits
// none. And the label mask under the red pixels is the joint's own id (the
// link it moves or its ring), so the red is at the joint that is wrong.
START_TEST(every_joint_beyond_its_limits_shows_red)
{
    const auto cam = overlay_test::fixture_camera();
    const auto robot = tars::kin::RobotModel::puma560();
    std::string err;
    auto compose = [&](const tars::kin::JointVector &q, cv::Mat *l, cv::Mat *r) {
        tars::client::OverlayOptions opt;
        opt.collisions = false; // limits only
        opt.phantom = q;
        auto so = tars::client::StereoOverlay::create(robot, cam, cam, opt, &err);
        ck_assert_msg(so != nullptr, "%s", err.c_str());
        *l = cv::Mat(cam.height, cam.width, CV_8UC3, cv::Scalar::all(0));
        *r = l->clone();
        // The actual arm at the same pose: the phantom must show red through it.
        ck_assert_msg(so->compose(base_pose(), 0.5, *l, *r, &err), "%s", err.c_str());
    };
    cv::Mat l, r;
    compose(base_pose(), &l, &r);
    ck_assert_int_eq(red_pixels(l), 0);
    ck_assert_int_eq(red_pixels(r), 0);
    tars::render::Renderer ren(tars::render::make_gl_context("osmesa", cam.width, cam.height, &err));
    for (int i = 0; i < 6; ++i) {
        for (int side = 0; side < 2; ++side) {
            tars::kin::JointVector q = base_pose();
            const auto &lim = robot.limits(i);
            q[i] = side ? lim.min - 0.12 : lim.max + 0.12;
            compose(q, &l, &r);
            const int red_l = red_pixels(l), red_r = red_pixels(r);
            if (i == 4)
                cv::imwrite("/tmp/test_overlay_j5_limit.png", l);
            ck_assert_msg(red_l >= 150 && red_r >= 150,
                          "J%d at %.3f rad (%s its limit): %d red pixels left, %d right", i + 1,
                          q[i], side ? "under" : "over", red_l, red_r);
            // The mask of the hot geometry alone: the red belongs to joint i.
            tars::SceneGeometry g = tars::kin::arm_geometry(robot, q, 0.5), hot;
            std::array<bool, 6> out{};
            out[static_cast<size_t>(i)] = true;
            tars::client::split_violating_links(&g, out, &hot);
            tars::client::append_geometry(&hot, tars::kin::joint_ring(robot, q, i + 1));
            std::vector<tars::render::DrawItem> items = {
                {&g, tars::render::DrawStyle::phantom()},
                {&hot, tars::client::limit_highlight_style()}};
            tars::render::Overlay ov;
            ck_assert_msg(ren.draw(cam, items, &ov, &err), "%s", err.c_str());
            const int own = cv::countNonZero(ov.mask == i + 1);
            ck_assert_msg(own >= 150, "J%d: %d mask pixels of its id visible", i + 1, own);
        }
    }
}
END_TEST

// The ring alone: around the joint's axis, through the joint, wider than
// the widest housing there, with the joint's id.
START_TEST(joint_ring_geometry)
{
    const auto robot = tars::kin::RobotModel::puma560();
    const tars::kin::JointVector q = base_pose();
    const auto ring = tars::kin::joint_ring(robot, q, 5);
    ck_assert_uint_gt(ring.cylinders.size(), 8);
    const auto f = tars::kin::arm_geometry(robot, q, 0);
    double r_max = 0;
    Eigen::Vector3d wc = Eigen::Vector3d::Zero();
    for (const auto &s : f.spheres)
        if (s.id == 5)
            wc = s.centre_base;
    for (const auto &s : f.spheres)
        if ((s.centre_base - wc).norm() < 1e-6)
            r_max = std::max(r_max, s.radius);
    for (const auto &c : ring.cylinders) {
        ck_assert_int_eq(c.id, 5);
        const double d = (c.p0_base - wc).norm();
        ck_assert_msg(d - c.radius > r_max, "ring at %.3f m (tube %.3f) inside the %.3f housing",
                      d, c.radius, r_max);
    }
    ck_assert(tars::kin::joint_ring(robot, q, 0).cylinders.empty());
    ck_assert(tars::kin::joint_ring(robot, q, 7).cylinders.empty());
}
END_TEST

// tests/data/plans/reject_limit.yaml (tars-plan validate: JOINT_LIMIT, J3
// at waypoint 1): the client's check names the same rule, and the drawn plan
// has its failing segment's trail red and a red ring at J3 of the ghost;
// good.yaml draws no red at all.
START_TEST(rejected_plan_drawn_red)
{
    const auto cam = overlay_test::fixture_camera();
    const auto robot = tars::kin::RobotModel::puma560();
    tars::kin::CollisionChecker cc(robot);
    std::string err;
    int reds[2] = {0, 0};
    const char *files[2] = {"good.yaml", "reject_limit.yaml"};
    for (int bad = 0; bad < 2; ++bad) {
        tars::op::PlanDoc doc;
        ck_assert_msg(tars::op::load_plan_doc(kPlans + files[bad], &doc, &err), "%s", err.c_str());
        const auto chk = tars::op::check_plan(doc, robot, cc, {}, std::nullopt);
        ck_assert_int_eq(chk.ok, !bad);
        std::vector<bool> fails;
        for (const auto &s : chk.segments)
            fails.push_back(!s.ok);
        const auto lines = tars::op::check_failure_lines(chk);
        if (bad) {
            ck_assert_int_eq(chk.code, PLAN_ERR_JOINT_LIMIT);
            ck_assert(fails.size() == 1 && fails[0]);
            ck_assert_uint_eq(lines.size(), 2);
            ck_assert_msg(lines[0].find("JOINT_LIMIT") != std::string::npos &&
                              lines[0].find("J3") != std::string::npos,
                          "%s", lines[0].c_str());
            ck_assert_msg(lines[1].find("segment 0 (waypoint 0 -> 1) drawn red") !=
                              std::string::npos,
                          "%s", lines[1].c_str());
        } else {
            ck_assert(lines.empty());
        }
        tars::client::PlanGhost g;
        ck_assert_msg(tars::client::load_plan_ghost(kPlans + files[bad], robot, {}, &g, &err),
                      "%s", err.c_str());
        const size_t trail = g.trail.cylinders.size();
        tars::client::mark_plan_problems(robot, fails, false, &g);
        ck_assert_uint_eq(g.trail.cylinders.size() + g.trail_hot.cylinders.size(), trail);
        ck_assert_uint_eq(g.trail_hot.cylinders.size(), bad ? trail : 0);
        tars::client::OverlayOptions opt;
        opt.plan_ghosts = g.ghosts;
        opt.plan_ghosts_hot = g.ghosts_hot;
        opt.plan_trail = g.trail;
        opt.plan_trail_hot = g.trail_hot;
        auto so = tars::client::StereoOverlay::create(robot, cam, cam, opt, &err);
        ck_assert_msg(so != nullptr, "%s", err.c_str());
        cv::Mat l(cam.height, cam.width, CV_8UC3, cv::Scalar::all(0)), r = l.clone();
        ck_assert_msg(so->compose(base_pose(), 0.5, l, r, &err), "%s", err.c_str());
        if (bad)
            cv::imwrite("/tmp/test_overlay_reject_limit.png", l);
        reds[bad] = red_pixels(l);
    }
    ck_assert_int_eq(reds[0], 0);
    ck_assert_int_gt(reds[1], 100);
}
END_TEST

// A plan that does not start where the arm is: START_STATE, segment 0 and
// the whole first ghost red.
START_TEST(plan_off_the_current_pose_drawn_red)
{
    const auto robot = tars::kin::RobotModel::puma560();
    tars::kin::CollisionChecker cc(robot);
    std::string err;
    tars::op::PlanDoc doc;
    ck_assert_msg(tars::op::load_plan_doc(kPlans + "good.yaml", &doc, &err), "%s", err.c_str());
    tars::kin::JointVector here = doc.points[0].q;
    here[1] += 0.2;
    const auto chk = tars::op::check_plan(doc, robot, cc, {}, here);
    ck_assert(!chk.ok);
    ck_assert_int_eq(chk.code, PLAN_ERR_START_STATE);
    ck_assert(!chk.segments[0].ok);
    const auto lines = tars::op::check_failure_lines(chk);
    ck_assert_msg(!lines.empty() && lines[0].find("START_STATE") != std::string::npos &&
                      lines[0].find("J2") != std::string::npos,
                  "%s", lines.empty() ? "" : lines[0].c_str());
    tars::client::PlanGhost g;
    ck_assert(tars::client::load_plan_ghost(kPlans + "good.yaml", robot, {}, &g, &err));
    const auto first = tars::kin::arm_geometry(robot, g.waypoint_q[0], g.waypoint_gripper[0]);
    tars::client::mark_plan_problems(robot, {true, false}, true, &g);
    ck_assert_uint_ge(g.ghosts_hot.cylinders.size(), first.cylinders.size());
    ck_assert_uint_eq(g.ghosts_hot.boxes.size(), first.boxes.size());
    ck_assert_uint_gt(g.trail_hot.cylinders.size(), 0);
    ck_assert_uint_gt(g.trail.cylinders.size(), 0); // segment 1 keeps its colour
}
END_TEST

Suite *overlay_limits_suite()
{
    Suite *s = suite_create("overlay_limits");
    TCase *tc = tcase_create("red");
    tcase_set_timeout(tc, 120);
    tcase_add_test(tc, joint_ring_geometry);
    tcase_add_test(tc, every_joint_beyond_its_limits_shows_red);
    tcase_add_test(tc, rejected_plan_drawn_red);
    tcase_add_test(tc, plan_off_the_current_pose_drawn_red);
    suite_add_tcase(s, tc);
    return s;
}
