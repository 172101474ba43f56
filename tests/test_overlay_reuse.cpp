// The overlay's two savings for the operator's window (docs/performance.md):
// the eyes a view does not show are not drawn (their video stays as it
// came), and while the arm rests and nothing else changes, the previous
// overlay is blended into the new video instead of rendered again. Either
// way the operator must see exactly what a fresh render shows.
#include "test_overlay.hpp"

#include "stereo_overlay.hpp"

#include <opencv2/core.hpp>

#include <functional>
#include <vector>

#include <check.h>

namespace
{

tars::kin::JointVector rest_pose()
{
    tars::kin::JointVector q;
    q << 0.2, -0.4, 0.3, 0.1, 0.5, -0.2;
    return q;
}

// Video that is not flat, so a blend into the wrong frame shows.
cv::Mat video(int seed, const tars::render::CameraModel &cam)
{
    cv::Mat m(cam.height, cam.width, CV_8UC3);
    cv::RNG rng(static_cast<uint64_t>(seed)); // the same seed, the same video
    rng.fill(m, cv::RNG::UNIFORM, cv::Scalar::all(seed), cv::Scalar::all(seed + 60));
    return m;
}

std::unique_ptr<tars::client::StereoOverlay> make(const tars::client::OverlayOptions &opt)
{
    const auto cam = overlay_test::fixture_camera();
    std::string err;
    auto so =
        tars::client::StereoOverlay::create(tars::kin::RobotModel::puma560(), cam, cam, opt, &err);
    ck_assert_msg(so != nullptr, "%s", err.c_str());
    return so;
}

double diff(const cv::Mat &a, const cv::Mat &b)
{
    return cv::norm(a, b, cv::NORM_INF);
}

struct Pair {
    cv::Mat l, r;
};

Pair compose(tars::client::StereoOverlay &so, const tars::kin::JointVector &q, int seed,
             double gripper = 0.5)
{
    const auto cam = overlay_test::fixture_camera();
    Pair p{video(seed, cam), video(seed + 1, cam)};
    std::string err;
    ck_assert_msg(so.compose(q, gripper, p.l, p.r, &err), "%s", err.c_str());
    return p;
}

} // namespace

// One eye shown: that eye is drawn exactly as with both, the other is the
// video untouched; and switching back draws both again.
START_TEST(an_eye_not_shown_keeps_its_video)
{
    const auto cam = overlay_test::fixture_camera();
    tars::client::OverlayOptions both_opt;
    auto both = make(both_opt);
    const Pair ref = compose(*both, rest_pose(), 10);
    for (int shown = 0; shown < 2; shown++) {
        tars::client::OverlayOptions opt;
        opt.eyes = {shown == 0, shown == 1};
        auto one = make(opt);
        const Pair p = compose(*one, rest_pose(), 10);
        const cv::Mat &drawn = shown == 0 ? p.l : p.r, &kept = shown == 0 ? p.r : p.l;
        const cv::Mat &ref_drawn = shown == 0 ? ref.l : ref.r;
        ck_assert_msg(diff(drawn, ref_drawn) == 0, "eye %d differs from the two-eye render", shown);
        ck_assert_msg(diff(kept, video(shown == 0 ? 11 : 10, cam)) == 0,
                      "the eye not shown (%d) was drawn on", 1 - shown);
        ck_assert_msg(diff(drawn, video(shown == 0 ? 10 : 11, cam)) > 0, "no arm drawn");
        one->set_eyes({true, true});
        const Pair again = compose(*one, rest_pose(), 10);
        ck_assert(diff(again.l, ref.l) == 0 && diff(again.r, ref.r) == 0);
    }
}
END_TEST

// The arm at rest: the second pair reuses the overlay, and its pixels are
// those of a fresh render into that pair's video. Any change renders again.
START_TEST(an_arm_at_rest_reuses_the_overlay_and_shows_the_same_pixels)
{
    tars::client::OverlayOptions opt;
    tars::kin::JointVector ph = rest_pose();
    ph[0] += 0.3;
    opt.phantom = ph;
    auto so = make(opt);
    compose(*so, rest_pose(), 10);
    ck_assert_int_eq(so->reused(), 0);
    const Pair second = compose(*so, rest_pose(), 40);
    ck_assert_int_eq(so->reused(), 1);
    auto fresh = make(opt);
    const Pair ref = compose(*fresh, rest_pose(), 40);
    ck_assert_msg(diff(second.l, ref.l) == 0 && diff(second.r, ref.r) == 0,
                  "a reused overlay differs from a fresh render");
    // The same phantom set again (the window does it every pair): still reused.
    std::string err;
    ck_assert(so->set_phantom(ph, std::nullopt, &err));
    compose(*so, rest_pose(), 10);
    ck_assert_int_eq(so->reused(), 2);

    // Each change is drawn: the actual arm moving, its gripper, the phantom,
    // the camera pose, the plan, the eyes.
    struct Change {
        const char *what;
        std::function<void(tars::client::StereoOverlay &)> apply;
        tars::kin::JointVector q;
        double gripper;
    };
    tars::kin::JointVector moved = rest_pose();
    moved[1] += 1e-6; // less than a pixel: still a new state, still drawn
    const auto cam = overlay_test::fixture_camera();
    Eigen::Isometry3d nudged = cam.T_camera_base;
    nudged.translation().x() += 0.01;
    tars::kin::JointVector ph2 = ph;
    ph2[2] += 0.2;
    std::vector<Change> changes = {
        {"the actual arm", [](tars::client::StereoOverlay &) {}, moved, 0.5},
        {"the gripper", [](tars::client::StereoOverlay &) {}, rest_pose(), 0.6},
        {"the phantom",
         [&](tars::client::StereoOverlay &o) { ck_assert(o.set_phantom(ph2, std::nullopt, &err)); },
         rest_pose(), 0.5},
        {"the camera pose",
         [&](tars::client::StereoOverlay &o) { o.set_camera_poses(nudged, nudged); }, rest_pose(),
         0.5},
        {"the plan", [](tars::client::StereoOverlay &o) { o.set_plan({}, {}, {}); }, rest_pose(),
         0.5},
        {"the eyes",
         [](tars::client::StereoOverlay &o) {
             o.set_eyes({true, false});
         },
         rest_pose(), 0.5},
    };
    for (const Change &c : changes) {
        auto o = make(opt);
        compose(*o, rest_pose(), 10);
        c.apply(*o);
        compose(*o, c.q, 10, c.gripper);
        ck_assert_msg(o->reused() == 0, "%s changed and the old overlay was shown", c.what);
    }
}
END_TEST

Suite *overlay_reuse_suite()
{
    Suite *s = suite_create("overlay_reuse");
    TCase *tc = tcase_create("reuse");
    tcase_set_timeout(tc, 120);
    tcase_add_test(tc, an_eye_not_shown_keeps_its_video);
    tcase_add_test(tc, an_arm_at_rest_reuses_the_overlay_and_shows_the_same_pixels);
    suite_add_tcase(s, tc);
    return s;
}
