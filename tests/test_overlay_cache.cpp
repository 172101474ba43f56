// Per-primitive vertex reuse in the renderer (thesis Table 5.4): moving
// joint k recomputes only the vertices of the primitives that moved (links
// >= k and the gripper), and a warm cache gives exactly the pixels of a cold
// one.
#include "test_overlay.hpp"

#include "kin/arm_geometry.hpp"
#include "render/renderer.hpp"

#include <cmath>
#include <cstring>
#include <string>

#include <check.h>

using tars::render::DrawItem;
using tars::render::DrawStyle;
using tars::render::Overlay;
using tars::render::Renderer;

namespace {

std::unique_ptr<Renderer> make_renderer(const tars::render::CameraModel &cam)
{
    std::string err;
    auto ctx = tars::render::make_osmesa_context(cam.width, cam.height, &err);
    ck_assert_msg(ctx != nullptr, "%s", err.c_str());
    return std::make_unique<Renderer>(std::move(ctx));
}

tars::kin::JointVector pose0()
{
    tars::kin::JointVector q;
    q << 0.2, -0.4, 0.3, 0.1, 0.5, -0.2;
    return q;
}

bool same_bits(const Eigen::Vector3d &a, const Eigen::Vector3d &b)
{
    return std::memcmp(a.data(), b.data(), sizeof(double) * 3) == 0;
}

// The primitives of b that differ bit for bit from a's (same order, as
// arm_geometry makes them), with their ids.
tars::SceneGeometry moved(const tars::SceneGeometry &a, const tars::SceneGeometry &b)
{
    tars::SceneGeometry m;
    for (size_t i = 0; i < b.cylinders.size(); ++i)
        if (!same_bits(a.cylinders[i].p0_base, b.cylinders[i].p0_base) ||
            !same_bits(a.cylinders[i].p1_base, b.cylinders[i].p1_base))
            m.cylinders.push_back(b.cylinders[i]);
    for (size_t i = 0; i < b.boxes.size(); ++i)
        if (std::memcmp(a.boxes[i].T_base_box.data(), b.boxes[i].T_base_box.data(),
                        sizeof(double) * 16) != 0)
            m.boxes.push_back(b.boxes[i]);
    for (size_t i = 0; i < b.spheres.size(); ++i)
        if (!same_bits(a.spheres[i].centre_base, b.spheres[i].centre_base))
            m.spheres.push_back(b.spheres[i]);
    return m;
}

void draw(Renderer &r, const tars::render::CameraModel &cam, const tars::SceneGeometry &g,
          Overlay *ov, const DrawStyle &st = DrawStyle::phantom())
{
    std::string err;
    ck_assert_msg(r.draw(cam, std::vector<DrawItem>{{&g, st}}, ov, &err), "%s", err.c_str());
}

} // namespace

START_TEST(warm_cache_same_pixels_as_cold)
{
    const auto cam = overlay_test::fixture_camera();
    const auto robot = tars::kin::RobotModel::puma560();
    tars::kin::JointVector q = pose0(), q2 = q;
    q2[1] += 0.3;
    q2[4] -= 0.4;
    const tars::SceneGeometry g = tars::kin::arm_geometry(robot, q, 0.5);
    const tars::SceneGeometry g2 = tars::kin::arm_geometry(robot, q2, 0.5);
    for (int wire = 0; wire < 2; ++wire) {
        DrawStyle st = DrawStyle::phantom();
        st.mode = wire ? tars::render::DrawMode::Wire : tars::render::DrawMode::Solid;
        auto cold = make_renderer(cam);
        Overlay oc;
        draw(*cold, cam, g, &oc, st);
        ck_assert_int_gt(cold->last_stats().vertices_recomputed, 0);
        ck_assert_int_eq(cold->last_stats().vertices_reused, 0);
        // Warm: a different pose first (half the links cached, half not),
        // then the same pose again (everything cached).
        auto warm = make_renderer(cam);
        Overlay ow;
        draw(*warm, cam, g2, &ow, st);
        draw(*warm, cam, g, &ow, st);
        ck_assert_int_gt(warm->last_stats().vertices_reused, 0);
        ck_assert_int_gt(warm->last_stats().vertices_recomputed, 0);
        draw(*warm, cam, g, &ow, st);
        ck_assert_int_eq(warm->last_stats().vertices_recomputed, 0);
        ck_assert_int_eq(warm->last_stats().vertices_reused,
                         cold->last_stats().vertices_recomputed);
        ck_assert(oc.roi == ow.roi);
        ck_assert_int_eq(cv::norm(oc.bgra, ow.bgra, cv::NORM_INF), 0);
        ck_assert_int_eq(cv::norm(oc.mask, ow.mask, cv::NORM_INF), 0);
        ck_assert_int_gt(cv::countNonZero(oc.mask), 1000);
    }
}
END_TEST

// Moving joint k alone: exactly the vertices of the primitives that moved
// are recomputed (counted independently by drawing only those on a cold
// renderer), those are of links >= k and the gripper, and the hand moved.
START_TEST(moving_joint_k_recomputes_links_from_k)
{
    const auto cam = overlay_test::fixture_camera();
    const auto robot = tars::kin::RobotModel::puma560();
    const tars::kin::JointVector q = pose0();
    const tars::SceneGeometry g = tars::kin::arm_geometry(robot, q, 0.5);
    auto r = make_renderer(cam);
    Overlay ov;
    draw(*r, cam, g, &ov);
    const long total = r->last_stats().vertices_recomputed;
    long prev = total + 1;
    for (int k = 1; k <= 6; ++k) {
        tars::kin::JointVector qk = q;
        qk[k - 1] += 0.05;
        const tars::SceneGeometry gk = tars::kin::arm_geometry(robot, qk, 0.5);
        draw(*r, cam, g, &ov); // back to the reference pose, cached
        draw(*r, cam, gk, &ov);
        const long n = r->last_stats().vertices_recomputed;
        const long reused = r->last_stats().vertices_reused;
        const tars::SceneGeometry mv = moved(g, gk);
        bool link_above[8] = {};
        auto look = [&](uint8_t id) {
            ck_assert_msg(id >= k || id == tars::kMaskGripper, "joint %d moved link %d", k, id);
            link_above[id] = true;
        };
        for (const auto &c : mv.cylinders) look(c.id);
        for (const auto &b : mv.boxes) look(b.id);
        for (const auto &s : mv.spheres) look(s.id);
        // The PUMA's wrist: links 5 and 6 are only spheres at the wrist
        // centre, which no wrist joint moves; the hand always moves.
        ck_assert_msg(link_above[tars::kMaskGripper], "joint %d did not move the gripper", k);
        ck_assert_msg(k >= 4 || link_above[4], "joint %d did not move link 4", k);
        auto fresh = make_renderer(cam);
        Overlay of;
        draw(*fresh, cam, mv, &of);
        ck_assert_int_eq(n, fresh->last_stats().vertices_recomputed);
        // Reused + recomputed = the whole arm at qk (sphere slices follow
        // the size on screen, so not always the total at q).
        auto whole = make_renderer(cam);
        draw(*whole, cam, gk, &of);
        ck_assert_int_eq(n + reused, whole->last_stats().vertices_recomputed);
        ck_assert_int_lt(n, total);
        ck_assert_int_le(n, prev); // fewer links move the further out the joint
        prev = n;
    }
}
END_TEST

// Two camera poses through one Renderer (both eyes) keep separate caches:
// alternating eyes at a fixed pose recomputes nothing once warm.
START_TEST(two_eyes_keep_their_caches)
{
    auto left = overlay_test::fixture_camera();
    auto right = left;
    right.T_camera_base.translation().x() -= 0.12;
    const tars::SceneGeometry g =
        tars::kin::arm_geometry(tars::kin::RobotModel::puma560(), pose0(), 0.5);
    auto r = make_renderer(left);
    Overlay ov;
    draw(*r, left, g, &ov);
    draw(*r, right, g, &ov);
    for (int i = 0; i < 2; ++i) {
        draw(*r, left, g, &ov);
        ck_assert_int_eq(r->last_stats().vertices_recomputed, 0);
        draw(*r, right, g, &ov);
        ck_assert_int_eq(r->last_stats().vertices_recomputed, 0);
    }
}
END_TEST

Suite *overlay_cache_suite()
{
    Suite *s = suite_create("overlay_cache");
    TCase *tc = tcase_create("vertex_reuse");
    tcase_set_timeout(tc, 60);
    tcase_add_test(tc, warm_cache_same_pixels_as_cold);
    tcase_add_test(tc, moving_joint_k_recomputes_links_from_k);
    tcase_add_test(tc, two_eyes_keep_their_caches);
    suite_add_tcase(s, tc);
    return s;
}
