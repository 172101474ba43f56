// The rectified-video option (client/app/rectify): the overlay drawn for
// the undistorted camera lands where cv::undistortPoints of
// cv::projectPoints says, and so does the video after rectify_frame; with a
// skewed camera (our own map, not OpenCV's) the rectified raw overlay
// matches the overlay drawn for the rectified camera.
#include "test_overlay.hpp"

#include "rectify.hpp"
#include "render/renderer.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>

#include <check.h>

namespace {

cv::Mat cvK(const tars::render::CameraModel &c)
{
    cv::Mat K(3, 3, CV_64F);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            K.at<double>(i, j) = c.K(i, j);
    return K;
}

cv::Mat cvD(const tars::render::CameraModel &c)
{
    return cv::Mat(1, 5, CV_64F, const_cast<double *>(c.dist.data())).clone();
}

// Centroid of the non-zero pixels of a CV_8U image, weighted by value.
cv::Point2d centroid(const cv::Mat &m)
{
    const cv::Moments mo = cv::moments(m, false);
    ck_assert(mo.m00 > 0);
    return {mo.m10 / mo.m00, mo.m01 / mo.m00};
}

tars::render::CameraModel camera(const char *info)
{
    tars::render::CameraModel cam;
    std::string err;
    ck_assert_msg(tars::render::load_camera(overlay_test::kCams + info,
                                            overlay_test::kCams + "left_pose.yaml", &cam, &err),
                  "%s", err.c_str());
    return cam;
}

// Base-frame points spread over the image, corners included, from pixels.
std::vector<Eigen::Vector3d> points_across(const tars::render::CameraModel &cam)
{
    std::vector<Eigen::Vector3d> out;
    const Eigen::Isometry3d T_bc = cam.T_camera_base.inverse();
    for (double fu : {0.12, 0.5, 0.88})
        for (double fv : {0.12, 0.5, 0.88}) {
            // Pinhole ray at depth 1.5 m (its distorted image is elsewhere,
            // which is the point).
            const double y = (fv * cam.height - cam.K(1, 2)) / cam.K(1, 1);
            const double x = (fu * cam.width - cam.K(0, 2) - cam.K(0, 1) * y) / cam.K(0, 0);
            out.push_back(T_bc * Eigen::Vector3d(1.5 * x, 1.5 * y, 1.5));
        }
    return out;
}

} // namespace

START_TEST(overlay_and_video_land_on_undistorted_projection)
{
    const auto cam = overlay_test::fixture_camera();
    tars::client::Rectifier rect;
    std::string err;
    ck_assert_msg(tars::client::make_rectifier(cam, &rect, &err), "%s", err.c_str());
    ck_assert(!rect.rectified.has_distortion());
    auto ctx = tars::render::make_osmesa_context(cam.width, cam.height, &err);
    ck_assert_msg(ctx != nullptr, "%s", err.c_str());
    tars::render::Renderer r(std::move(ctx));
    const cv::Mat K = cvK(cam), D = cvD(cam);
    cv::Mat rvec, tvec;
    cv::Mat R(3, 3, CV_64F);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            R.at<double>(i, j) = cam.T_camera_base.linear()(i, j);
    cv::Rodrigues(R, rvec);
    tvec = (cv::Mat_<double>(3, 1) << cam.T_camera_base.translation().x(),
            cam.T_camera_base.translation().y(), cam.T_camera_base.translation().z());
    int n = 0;
    for (const Eigen::Vector3d &p : points_across(cam)) {
        std::vector<cv::Point3d> obj{{p.x(), p.y(), p.z()}};
        std::vector<cv::Point2d> raw, und;
        cv::projectPoints(obj, rvec, tvec, K, D, raw);
        // 1e-12 and many iterations: OpenCV's default 5 leave ~1 px in corners.
        cv::undistortPoints(raw, und, K, D, cv::noArray(), K,
                            cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS,
                                             200, 1e-12));
        // Overlay: a 6 mm ball drawn for the rectified camera.
        tars::SceneGeometry g;
        g.spheres.push_back({p, 0.006, 1});
        tars::render::Overlay ov;
        ck_assert_msg(r.draw(rect.rectified, g, tars::render::DrawStyle::actual(), &ov, &err),
                      "%s", err.c_str());
        const cv::Point2d c = centroid(ov.mask);
        ck_assert_msg(std::hypot(c.x - und[0].x, c.y - und[0].y) < 0.3,
                      "overlay at (%.2f, %.2f), undistorted projection (%.2f, %.2f)", c.x, c.y,
                      und[0].x, und[0].y);
        // Video: a blob at the raw projection, rectified.
        if (raw[0].x < 3 || raw[0].y < 3 || raw[0].x > cam.width - 4 || raw[0].y > cam.height - 4)
            continue;
        cv::Mat frame(cam.height, cam.width, CV_8UC3, cv::Scalar::all(0));
        for (int v = -4; v <= 4; v++)
            for (int u = -4; u <= 4; u++) {
                const int x = static_cast<int>(std::lround(raw[0].x)) + u;
                const int y = static_cast<int>(std::lround(raw[0].y)) + v;
                const double w =
                    std::exp(-(std::pow(x - raw[0].x, 2) + std::pow(y - raw[0].y, 2)) / 2.0);
                frame.at<cv::Vec3b>(y, x) = cv::Vec3b::all(static_cast<uchar>(255 * w));
            }
        cv::Mat out, grey;
        ck_assert_msg(tars::client::rectify_frame(rect, frame, &out, &err), "%s", err.c_str());
        cv::cvtColor(out, grey, cv::COLOR_BGR2GRAY);
        const cv::Point2d b = centroid(grey);
        ck_assert_msg(std::hypot(b.x - und[0].x, b.y - und[0].y) < 0.3,
                      "video blob at (%.2f, %.2f), undistorted projection (%.2f, %.2f)", b.x, b.y,
                      und[0].x, und[0].y);
        n++;
    }
    ck_assert_int_ge(n, 8);
}
END_TEST

// Raw overlay (distorted render) rectified == overlay of the rectified
// camera: for the fixture and for a skewed camera (our map).
START_TEST(rectified_raw_overlay_matches_rectified_render)
{
    for (const char *info : {"left.yaml", "skew.yaml"}) {
        const auto cam = camera(info);
        tars::client::Rectifier rect;
        std::string err;
        ck_assert_msg(tars::client::make_rectifier(cam, &rect, &err), "%s", err.c_str());
        auto ctx = tars::render::make_osmesa_context(cam.width, cam.height, &err);
        ck_assert_msg(ctx != nullptr, "%s", err.c_str());
        tars::render::Renderer r(std::move(ctx));
        double sum = 0;
        int n = 0;
        for (const Eigen::Vector3d &p : points_across(cam)) {
            tars::SceneGeometry g;
            g.spheres.push_back({p, 0.01, 1});
            tars::render::Overlay raw_ov, rect_ov;
            ck_assert(r.draw(cam, g, tars::render::DrawStyle::actual(), &raw_ov, &err));
            ck_assert(r.draw(rect.rectified, g, tars::render::DrawStyle::actual(), &rect_ov, &err));
            if (cv::countNonZero(raw_ov.mask) < 20)
                continue; // outside the raw view
            cv::Mat m3, out, grey;
            cv::cvtColor(raw_ov.mask * 255, m3, cv::COLOR_GRAY2BGR);
            ck_assert(tars::client::rectify_frame(rect, m3, &out, &err));
            cv::cvtColor(out, grey, cv::COLOR_BGR2GRAY);
            const cv::Point2d a = centroid(grey), b = centroid(rect_ov.mask * 255);
            // A 1 cm ball's binary mask resampled where the distortion is
            // strongest, and the renderer's own registration (test_render:
            // mean <= 0.5, max <= 1.5 px): measured 0.0-0.55 px, either map.
            const double e = std::hypot(a.x - b.x, a.y - b.y);
            sum += e;
            ++n;
            ck_assert_msg(e < 0.8,
                          "%s: rectified raw overlay at (%.2f, %.2f), rectified render at "
                          "(%.2f, %.2f)", info, a.x, a.y, b.x, b.y);
        }
        ck_assert_int_ge(n, 8);
        ck_assert_msg(sum / n < 0.35, "%s: mean %.3f px", info, sum / n);
    }
}
END_TEST

// Our map (used with skew) is OpenCV's where OpenCV's is defined: skew 0.
START_TEST(own_map_equals_opencv_without_skew)
{
    auto cam = camera("skew.yaml");
    cam.K(0, 1) = 0.0;
    cv::Mat ours = tars::client::plumb_bob_rectify_map(cam), cv_map;
    cv::initUndistortRectifyMap(cvK(cam), cvD(cam), cv::Mat(), cvK(cam),
                                cv::Size(cam.width, cam.height), CV_32FC2, cv_map, cv::noArray());
    ck_assert(ours.size() == cv_map.size() && ours.type() == CV_32FC2);
    ck_assert_double_lt(cv::norm(ours, cv_map, cv::NORM_INF), 2e-3);
    // With the skew the map must change: without distortion skew cancels
    // out (K K^-1), so only the distortion's share moves, ~0.19 px here.
    cam.K(0, 1) = 3.0;
    ck_assert_double_gt(cv::norm(tars::client::plumb_bob_rectify_map(cam), cv_map, cv::NORM_INF),
                        0.05);
}
END_TEST

START_TEST(rectify_errors)
{
    const auto cam = overlay_test::fixture_camera();
    tars::client::Rectifier rect;
    std::string err;
    ck_assert(tars::client::make_rectifier(cam, &rect, &err));
    cv::Mat small(10, 10, CV_8UC3), out;
    ck_assert(!tars::client::rectify_frame(rect, small, &out, &err));
    ck_assert_msg(err.find("10x10") != std::string::npos &&
                      err.find("left.yaml") != std::string::npos,
                  "%s", err.c_str());
}
END_TEST

Suite *overlay_rectify_suite()
{
    Suite *s = suite_create("overlay_rectify");
    TCase *tc = tcase_create("rectify");
    tcase_set_timeout(tc, 60);
    tcase_add_test(tc, overlay_and_video_land_on_undistorted_projection);
    tcase_add_test(tc, rectified_raw_overlay_matches_rectified_render);
    tcase_add_test(tc, own_map_equals_opencv_without_skew);
    tcase_add_test(tc, rectify_errors);
    suite_add_tcase(s, tc);
    return s;
}
