// Collision geometry (client/kin/collision) against hand-computed
// distances, the checker on the PUMA (scene and self), and the red links in
// the client's overlay.
#include "test_overlay.hpp"

#include "kin/arm_geometry.hpp"
#include "kin/collision.hpp"
#include "kin/forward.hpp"
#include "plan_ghost.hpp"
#include "stereo_overlay.hpp"

#include <opencv2/imgcodecs.hpp>

#include <cmath>

#include <check.h>

using tars::kin::CollisionShape;
using tars::kin::shape_distance;
using V = Eigen::Vector3d;

namespace {

constexpr double kTol = 1e-9;

CollisionShape sphere(const V &c, double r)
{
    CollisionShape s;
    s.a = s.b = c;
    s.r = r;
    return s;
}

CollisionShape capsule(const V &a, const V &b, double r)
{
    CollisionShape s;
    s.kind = CollisionShape::kCapsule;
    s.a = a;
    s.b = b;
    s.r = r;
    return s;
}

CollisionShape box(const V &centre, const V &half, double yaw = 0)
{
    CollisionShape s;
    s.kind = CollisionShape::kBox;
    s.T = Eigen::Translation3d(centre) * Eigen::AngleAxisd(yaw, V::UnitZ());
    s.half = half;
    return s;
}

// Both argument orders: the dispatch must be symmetric.
double dist(const CollisionShape &a, const CollisionShape &b)
{
    const double d = shape_distance(a, b);
    ck_assert(!std::isnan(d));
    ck_assert_double_eq_tol(d, shape_distance(b, a), 1e-12);
    return d;
}

} // namespace

START_TEST(sphere_and_capsule_distances)
{
    // Spheres 1 m apart, radii 0.2 + 0.3: 0.5.
    ck_assert_double_eq_tol(dist(sphere({0, 0, 0}, 0.2), sphere({1, 0, 0}, 0.3)), 0.5, kTol);
    const CollisionShape z = capsule({0, 0, 0}, {0, 0, 1}, 0.1);
    // Beside the axis: 0.5 - 0.1 - 0.1.
    ck_assert_double_eq_tol(dist(z, sphere({0.5, 0, 0.5}, 0.1)), 0.3, kTol);
    // Beyond the end cap: from (0,0,1) to (0,0,1.5).
    ck_assert_double_eq_tol(dist(z, sphere({0, 0, 1.5}, 0.1)), 0.3, kTol);
    // Off the end diagonally: |(0.3, 0, 0.4)| = 0.5.
    ck_assert_double_eq_tol(dist(z, sphere({0.3, 0, 1.4}, 0.1)), 0.3, kTol);
    // Touching.
    ck_assert_double_eq_tol(dist(z, sphere({0.2, 0, 0.5}, 0.1)), 0.0, kTol);
    // Centre on the axis: inside, -(0.1 + 0.1).
    ck_assert_double_eq_tol(dist(z, sphere({0, 0, 0.5}, 0.1)), -0.2, kTol);
}
END_TEST

START_TEST(capsule_capsule_distances)
{
    // Skew, crossing 1 m apart: 1 - 0.2.
    ck_assert_double_eq_tol(dist(capsule({-1, 0, 0}, {1, 0, 0}, 0.1),
                                 capsule({0, -1, 1}, {0, 1, 1}, 0.1)),
                            0.8, kTol);
    // Skew but the closest point past an end: B's end (2, 0, 0.5)... A ends at x = 1.
    ck_assert_double_eq_tol(dist(capsule({-1, 0, 0}, {1, 0, 0}, 0.1),
                                 capsule({2, -1, 0}, {2, 1, 0}, 0.1)),
                            0.8, kTol);
    const CollisionShape z = capsule({0, 0, 0}, {0, 0, 1}, 0.1);
    // Parallel, overlapping along the axis, 0.5 apart.
    ck_assert_double_eq_tol(dist(z, capsule({0.5, 0, 0.5}, {0.5, 0, 2}, 0.1)), 0.3, kTol);
    // Parallel, antiparallel direction, same result.
    ck_assert_double_eq_tol(dist(z, capsule({0.5, 0, 2}, {0.5, 0, 0.5}, 0.1)), 0.3, kTol);
    // Collinear, disjoint: gap 1 between the ends.
    ck_assert_double_eq_tol(dist(z, capsule({0, 0, 2}, {0, 0, 3}, 0.1)), 0.8, kTol);
    // Collinear, overlapping: inside, -0.2.
    ck_assert_double_eq_tol(dist(z, capsule({0, 0, 0.5}, {0, 0, 3}, 0.1)), -0.2, kTol);
    // Parallel, side by side, touching.
    ck_assert_double_eq_tol(dist(z, capsule({0.2, 0, -1}, {0.2, 0, 0.2}, 0.1)), 0.0, kTol);
    // Degenerate capsules (points).
    ck_assert_double_eq_tol(dist(capsule({0, 0, 0}, {0, 0, 0}, 0.1),
                                 capsule({0, 3, 0}, {0, 3, 0}, 0.1)),
                            2.8, kTol);
}
END_TEST

START_TEST(capsule_and_sphere_against_box)
{
    const CollisionShape b = box({0, 0, 0}, {0.5, 0.5, 0.5});
    // Face: x = 0.5 to x = 1, minus r.
    ck_assert_double_eq_tol(dist(b, capsule({1, -1, 0}, {1, 1, 0}, 0.1)), 0.4, kTol);
    // Edge (x = y = 0.5): sqrt(0.5^2 + 0.5^2), r = 0.
    ck_assert_double_eq_tol(dist(b, capsule({1, 1, -1}, {1, 1, 1}, 0.0)), std::sqrt(0.5), 1e-7);
    // Corner, sphere: |(0.5, 0.5, 0.5)| - 0.1.
    ck_assert_double_eq_tol(dist(b, sphere({1, 1, 1}, 0.1)), std::sqrt(0.75) - 0.1, kTol);
    // Sphere beside a face, touching.
    ck_assert_double_eq_tol(dist(b, sphere({0.6, 0, 0}, 0.1)), 0.0, kTol);
    // Capsule through the box centre: -(0.5 + 0.1).
    ck_assert_double_eq_tol(dist(b, capsule({0, 0, -0.1}, {0, 0, 0.1}, 0.1)), -0.6, 1e-7);
    // Capsule passing through the box from far outside: its axis crosses
    // the centre, so the depth is the same.
    ck_assert_double_eq_tol(dist(b, capsule({-3, 0, 0}, {3, 0, 0}, 0.1)), -0.6, 1e-7);
    // Rotated 45 deg: the corner reaches x = sqrt(0.5).
    const CollisionShape r = box({0, 0, 0}, {0.5, 0.5, 0.5}, M_PI / 4);
    ck_assert_double_eq_tol(dist(r, capsule({1, 0, -1}, {1, 0, 1}, 0.05)),
                            1 - std::sqrt(0.5) - 0.05, 1e-7);
    // Closest point mid-segment, to the edge x = y = 0.5: the 2-D distance
    // of (0.5, 0.5) from the line through (-2, 1.5) along (4, -0.6).
    ck_assert_double_eq_tol(dist(b, capsule({-2, 1.5, 0}, {2, 0.9, 0}, 0.0)),
                            2.5 / std::sqrt(16.36), 1e-7);
    ck_assert_double_eq_tol(dist(b, capsule({2, 2, 0}, {-2, 2, 0}, 0.25)), 1.25, 1e-7);
}
END_TEST

START_TEST(box_box_and_bad_input)
{
    const CollisionShape a = box({0, 0, 0}, {0.5, 0.5, 0.5});
    // Face to face, gap 0.2: the separating axis gives it exactly.
    ck_assert_double_eq_tol(dist(a, box({1.2, 0, 0}, {0.5, 0.5, 0.5})), 0.2, kTol);
    // Overlapping by 0.1 along x.
    ck_assert_double_eq_tol(dist(a, box({0.9, 0, 0}, {0.5, 0.5, 0.5})), -0.1, kTol);
    // Corner to corner, apart along the diagonal: positive, and a lower
    // bound of the true distance (sqrt(3) * 0.2).
    const double d = dist(a, box({1.2, 1.2, 1.2}, {0.5, 0.5, 0.5}));
    ck_assert(d > 0 && d <= std::sqrt(3.0) * 0.2 + kTol);
    // Rotated 45 deg about z, corner toward a: reaches sqrt(0.5) from its centre.
    ck_assert_double_eq_tol(dist(a, box({1.5, 0, 0}, {0.5, 0.5, 0.5}, M_PI / 4)),
                            1.5 - 0.5 - std::sqrt(0.5), 1e-9);
    // Non-finite shapes: in collision (-inf), never NaN.
    ck_assert(shape_distance(sphere({NAN, 0, 0}, 0.1), a) == -INFINITY);
    ck_assert(shape_distance(capsule({0, 0, 0}, {0, INFINITY, 0}, 0.1), sphere({0, 0, 0}, 1)) ==
              -INFINITY);
    CollisionShape bad = a;
    bad.half.x() = NAN;
    ck_assert(shape_distance(bad, bad) == -INFINITY);
}
END_TEST

START_TEST(checker_scene_and_self)
{
    const auto robot = tars::kin::RobotModel::puma560();
    tars::kin::CollisionChecker cc(robot);
    // The PUMA's wrist spheres share one centre: structural, ignored.
    ck_assert_uint_gt(cc.ignored_pairs(), 0);
    tars::kin::JointVector q;
    q << 0.2, -0.4, 0.3, 0.1, 0.5, -0.2;
    const auto arm = tars::kin::arm_geometry(robot, q, 0.5);
    tars::SceneGeometry none;
    auto r = cc.check(arm, none);
    for (bool h : r.hit)
        ck_assert(!h);
    ck_assert(std::isfinite(r.min_self_distance) && r.min_self_distance > 0);
    // A ball at the flange hits the gripper; one 2 m away hits nothing.
    tars::SceneGeometry ball;
    ball.spheres.push_back({tars::kin::flange_pose(robot, q).translation(), 0.03, 8});
    r = cc.check(arm, ball);
    ck_assert(r.hit[tars::kMaskGripper]);
    ck_assert(!r.hit[1] && !r.hit[2]);
    ck_assert(r.min_scene_distance < 0);
    ball.spheres[0].centre_base = V(3, 3, 3);
    r = cc.check(arm, ball);
    for (bool h : r.hit)
        ck_assert(!h);
    ck_assert(r.min_scene_distance > 1.0);
    // Self: a hand-made "arm" whose links 1 and 3 cross (not adjacent), and
    // 1 and 2 touch (adjacent: allowed).
    tars::SceneGeometry fake;
    fake.cylinders.push_back({V(0, 0, 0), V(0, 0, 1), 0.05, 1});
    fake.cylinders.push_back({V(0, 0, 1), V(1, 0, 1), 0.05, 2});
    fake.cylinders.push_back({V(0.5, -1, 0.5), V(0.5, 1, 0.5), 0.05, 3});
    fake.cylinders.push_back({V(-1, -1, 0.5), V(-1, 1, 0.5), 0.05, 5});
    r = cc.check(fake, none);
    ck_assert(!r.hit[1] && !r.hit[2] && !r.hit[3] && !r.hit[5]);
    fake.cylinders[2] = {V(0.0, -1, 0.5), V(0.0, 1, 0.5), 0.05, 3};
    r = cc.check(fake, none);
    ck_assert(r.hit[1] && r.hit[3] && !r.hit[2] && !r.hit[5]);
    tars::kin::CollisionOptions no_self;
    no_self.self_collision = false;
    r = tars::kin::CollisionChecker(robot, no_self).check(fake, none);
    ck_assert(!r.hit[1] && !r.hit[3]);
}
END_TEST

// A scene box on the gripper: the phantom's hand is drawn red, the rest
// stays orange; without collisions it is orange.
START_TEST(colliding_links_drawn_red)
{
    const auto cam = overlay_test::fixture_camera();
    const auto robot = tars::kin::RobotModel::puma560();
    tars::kin::JointVector q;
    q << 0.2, -0.4, 0.3, 0.1, 0.5, -0.2;
    tars::client::OverlayOptions opt;
    tars::Box b;
    b.T_base_box = tars::kin::flange_pose(robot, q);
    b.T_base_box.translation() += b.T_base_box.linear().col(2) * 0.09; // between the fingers
    b.size = V(0.03, 0.03, 0.03);
    b.id = 9;
    opt.scene.boxes.push_back(b);
    auto red_px = [&](const cv::Mat &m) {
        int n = 0;
        for (int y = 0; y < m.rows; ++y)
            for (int x = 0; x < m.cols; ++x) {
                const cv::Vec3b p = m.at<cv::Vec3b>(y, x);
                n += p[2] > 60 && p[1] < p[2] / 4 && p[0] < p[2] / 4;
            }
        return n;
    };
    std::string err;
    int reds[2];
    for (int on = 0; on < 2; ++on) {
        opt.collisions = on;
        auto so = tars::client::StereoOverlay::create(robot, cam, cam, opt, &err);
        ck_assert_msg(so != nullptr, "%s", err.c_str());
        cv::Mat l(cam.height, cam.width, CV_8UC3, cv::Scalar::all(0)), r = l.clone();
        ck_assert_msg(so->compose(q, 0.5, l, r, &err), "%s", err.c_str());
        ck_assert(so->last_collision().hit[tars::kMaskGripper] == (on == 1));
        ck_assert(!so->last_collision().hit[1]);
        if (on)
            cv::imwrite("/tmp/test_overlay_collision.png", l);
        reds[on] = red_px(l);
    }
    ck_assert_int_eq(reds[0], 0);
    ck_assert_int_gt(reds[1], 30);
}
END_TEST

// Plan ghosts: a waypoint whose arm is inside a box has its links moved to
// ghosts_hot; the others stay plain ghosts.
START_TEST(ghost_collisions)
{
    const auto robot = tars::kin::RobotModel::puma560();
    tars::client::PlanGhost g;
    std::string err;
    ck_assert_msg(tars::client::load_plan_ghost(std::string(TARS_TEST_DATA) + "/plans/good.yaml",
                                                robot, {}, &g, &err),
                  "%s", err.c_str());
    const size_t all = g.ghosts.cylinders.size() + g.ghosts.spheres.size() + g.ghosts.boxes.size();
    tars::SceneGeometry scene;
    scene.spheres.push_back(
        {tars::kin::flange_pose(robot, g.waypoint_q[2]).translation(), 0.05, 8});
    tars::kin::CollisionChecker cc(robot);
    ck_assert_int_eq(tars::client::highlight_ghost_collisions(cc, robot, scene, &g), 1);
    ck_assert(!g.waypoint_collision[0].hit[tars::kMaskGripper]);
    ck_assert(g.waypoint_collision[2].hit[tars::kMaskGripper]);
    ck_assert_uint_gt(g.ghosts_hot.boxes.size(), 0);
    ck_assert_uint_eq(g.ghosts.cylinders.size() + g.ghosts.spheres.size() + g.ghosts.boxes.size() +
                          g.ghosts_hot.cylinders.size() + g.ghosts_hot.spheres.size() +
                          g.ghosts_hot.boxes.size(),
                      all);
}
END_TEST

Suite *overlay_collision_suite()
{
    Suite *s = suite_create("overlay_collision");
    TCase *geo = tcase_create("geometry");
    tcase_add_test(geo, sphere_and_capsule_distances);
    tcase_add_test(geo, capsule_capsule_distances);
    tcase_add_test(geo, capsule_and_sphere_against_box);
    tcase_add_test(geo, box_box_and_bad_input);
    suite_add_tcase(s, geo);
    TCase *use = tcase_create("highlight");
    tcase_set_timeout(use, 60);
    tcase_add_test(use, checker_scene_and_self);
    tcase_add_test(use, colliding_links_drawn_red);
    tcase_add_test(use, ghost_collisions);
    suite_add_tcase(s, use);
    return s;
}
