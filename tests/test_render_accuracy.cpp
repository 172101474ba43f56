// Registration accuracy of tars_render against an oracle that shares none of
// its code: OpenCV's cv::projectPoints (plus K applied by hand for the skew
// variant, since projectPoints ignores K[0][1]). DESIGN.md's budget: mean
// error <= 0.5 px, max <= 1.5 px with a known calibration, distortion
// included, across the whole image.
#include "kin/arm_geometry.hpp"
#include "kin/forward.hpp"
#include "kin/robot_model.hpp"
#include "render/camera_model.hpp"
#include "render/renderer.hpp"

#include <check.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "render_test_support.hpp"

using tars::render::CameraModel;
using tars::render::DrawStyle;
using tars::render::Overlay;
using tars::render::Renderer;

namespace {

using tars::render::test::camera;
using tars::render::test::kCams;

std::unique_ptr<Renderer> renderer() { return tars::render::test::osmesa_renderer(); }

// The oracle: base-frame points to distorted pixels.
std::vector<cv::Point2d> oracle_project(const CameraModel &cam,
                                        const std::vector<Eigen::Vector3d> &pts_base)
{
    cv::Matx33d R;
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c)
            R(r, c) = cam.T_camera_base.linear()(r, c);
    cv::Vec3d rvec, tvec(cam.T_camera_base.translation().x(), cam.T_camera_base.translation().y(),
                         cam.T_camera_base.translation().z());
    cv::Rodrigues(R, rvec);
    std::vector<cv::Point3d> obj;
    for (const auto &p : pts_base)
        obj.emplace_back(p.x(), p.y(), p.z());
    std::vector<double> d(cam.dist.begin(), cam.dist.end());
    std::vector<cv::Point2d> img;
    if (cam.K(0, 1) == 0.0) {
        cv::Matx33d K(cam.K(0, 0), 0, cam.K(0, 2), 0, cam.K(1, 1), cam.K(1, 2), 0, 0, 1);
        cv::projectPoints(obj, rvec, tvec, K, d, img);
        return img;
    }
    // Distorted normalized coordinates from OpenCV, then the full K.
    cv::projectPoints(obj, rvec, tvec, cv::Matx33d::eye(), d, img);
    for (auto &p : img)
        p = {cam.K(0, 0) * p.x + cam.K(0, 1) * p.y + cam.K(0, 2), cam.K(1, 1) * p.y + cam.K(1, 2)};
    return img;
}

// Centroid of every label in the mask.
std::map<int, cv::Point2d> centroids(const cv::Mat &mask)
{
    std::map<int, cv::Point2d> sum;
    std::map<int, int> count;
    for (int v = 0; v < mask.rows; ++v)
        for (int u = 0; u < mask.cols; ++u) {
            int id = mask.at<uint8_t>(v, u);
            if (!id)
                continue;
            sum[id] += cv::Point2d(u, v);
            ++count[id];
        }
    for (auto &kv : sum)
        kv.second *= 1.0 / count[kv.first];
    return sum;
}

// A grid of small spheres (radius 1.5 cm, ~1.5 m away) covering the image
// out to ~14 px from every edge, including the corners, where plumb_bob
// distortion is strongest.
void sphere_grid_accuracy(const char *info)
{
    CameraModel cam = camera(info);
    const int cols = 9, rows = 7;
    const double depth = 1.5, radius = 0.015;
    std::vector<cv::Point2d> want_px;
    for (int j = 0; j < rows; ++j)
        for (int i = 0; i < cols; ++i)
            want_px.emplace_back(14.0 + i * (cam.width - 29.0) / (cols - 1),
                                 14.0 + j * (cam.height - 29.0) / (rows - 1));
    // Rays through those pixels (ignoring skew: placement need not be exact).
    std::vector<cv::Point2d> rays;
    cv::Matx33d K(cam.K(0, 0), 0, cam.K(0, 2), 0, cam.K(1, 1), cam.K(1, 2), 0, 0, 1);
    std::vector<double> d(cam.dist.begin(), cam.dist.end());
    cv::undistortPoints(want_px, rays, K, d, cv::noArray(), cv::noArray(),
                        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-12));
    tars::SceneGeometry g;
    std::vector<Eigen::Vector3d> centres;
    const Eigen::Isometry3d T_base_camera = cam.T_camera_base.inverse();
    for (size_t k = 0; k < rays.size(); ++k) {
        Eigen::Vector3d p_cam(rays[k].x, rays[k].y, 1.0);
        p_cam *= depth / p_cam.norm();
        tars::Sphere s{T_base_camera * p_cam, radius, static_cast<uint8_t>(10 + k)};
        g.spheres.push_back(s);
        centres.push_back(s.centre_base);
    }
    auto r = renderer();
    Overlay ov;
    std::string err;
    DrawStyle st;
    st.segments = 64;
    ck_assert_msg(r->draw(cam, g, st, &ov, &err), "%s", err.c_str());
    ck_assert_int_eq(ov.mask.cols, cam.width);
    ck_assert_int_eq(ov.mask.rows, cam.height);
    auto got = centroids(ov.mask);
    auto want = oracle_project(cam, centres);
    double sum = 0, worst = 0;
    for (size_t k = 0; k < centres.size(); ++k) {
        int id = 10 + static_cast<int>(k);
        ck_assert_msg(got.count(id), "%s: sphere %d at (%.1f, %.1f) not drawn", info, id,
                      want[k].x, want[k].y);
        double e = cv::norm(got[id] - want[k]);
        sum += e;
        worst = std::max(worst, e);
        ck_assert_msg(e <= 1.5, "%s: sphere %d: centroid (%.2f, %.2f) vs projectPoints (%.2f, %.2f)",
                      info, id, got[id].x, got[id].y, want[k].x, want[k].y);
    }
    double mean = sum / centres.size();
    std::printf("%s: sphere registration over %zu points: mean %.3f px, max %.3f px\n", info,
                centres.size(), mean, worst);
    ck_assert_msg(mean <= 0.5, "%s: mean registration error %.3f px", info, mean);
}

} // namespace

START_TEST(spheres_land_where_projectpoints_puts_them)
{
    sphere_grid_accuracy("left.yaml");
}
END_TEST

START_TEST(spheres_land_right_with_skew)
{
    sphere_grid_accuracy("skew.yaml");
}
END_TEST

START_TEST(spheres_land_right_without_distortion)
{
    sphere_grid_accuracy("pinhole.yaml");
}
END_TEST

// A rotated box near the lower-right corner. Oracle silhouette: every face's
// boundary densely sampled (edges bend under distortion), projected with
// projectPoints and filled; the union of all faces is the silhouette. Every
// pixel where the rendered mask disagrees must lie on the oracle's boundary
// (within one pixel), and the corners must be where projectPoints says.
START_TEST(box_silhouette_matches_projectpoints)
{
    CameraModel cam = camera("left.yaml");
    const Eigen::Isometry3d T_base_camera = cam.T_camera_base.inverse();
    Eigen::Isometry3d T_cam_box = Eigen::Isometry3d::Identity();
    T_cam_box.linear() = (Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitX()) *
                          Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitY()) *
                          Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()))
                             .toRotationMatrix();
    T_cam_box.translation() = Eigen::Vector3d(0.55, 0.38, 1.6);
    tars::Box box{T_base_camera * T_cam_box, Eigen::Vector3d(0.22, 0.16, 0.12), 42};
    tars::SceneGeometry g;
    g.boxes.push_back(box);

    auto r = renderer();
    Overlay ov;
    std::string err;
    ck_assert_msg(r->draw(cam, g, DrawStyle(), &ov, &err), "%s", err.c_str());

    // Oracle fill at 16x subpixel precision (fillPoly shift = 4).
    cv::Mat oracle = cv::Mat::zeros(cam.height, cam.width, CV_8U);
    const int n = 400;
    std::vector<Eigen::Vector3d> corners;
    for (int axis = 0; axis < 3; ++axis) {
        for (double sgn : {-0.5, 0.5}) {
            // Face boundary: 4 edges walked in order.
            const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
            const double su[5] = {-0.5, 0.5, 0.5, -0.5, -0.5}, sv[5] = {-0.5, -0.5, 0.5, 0.5, -0.5};
            std::vector<Eigen::Vector3d> pts;
            for (int e = 0; e < 4; ++e)
                for (int k = 0; k < n; ++k) {
                    double t = double(k) / n;
                    Eigen::Vector3d u = Eigen::Vector3d::Zero();
                    u[axis] = sgn;
                    u[a1] = su[e] + t * (su[e + 1] - su[e]);
                    u[a2] = sv[e] + t * (sv[e + 1] - sv[e]);
                    pts.push_back(box.T_base_box * box.size.cwiseProduct(u));
                }
            auto px = oracle_project(cam, pts);
            std::vector<cv::Point> poly;
            for (auto &p : px)
                poly.emplace_back(cvRound(p.x * 16.0), cvRound(p.y * 16.0));
            cv::fillPoly(oracle, std::vector<std::vector<cv::Point>>{poly}, cv::Scalar(255),
                         cv::LINE_8, 4);
        }
    }
    for (int c = 0; c < 8; ++c) {
        Eigen::Vector3d u((c & 1) ? 0.5 : -0.5, (c & 2) ? 0.5 : -0.5, (c & 4) ? 0.5 : -0.5);
        corners.push_back(box.T_base_box * box.size.cwiseProduct(u));
    }
    cv::Mat rendered = ov.mask == 42;
    cv::Mat band;
    cv::morphologyEx(oracle, band, cv::MORPH_GRADIENT, cv::Mat::ones(3, 3, CV_8U));
    cv::Mat wrong = (rendered != oracle) & ~band;
    int area = cv::countNonZero(oracle);
    ck_assert_msg(area > 2000, "oracle silhouette too small (%d px)", area);
    ck_assert_msg(cv::countNonZero(wrong) == 0,
                  "%d mask pixels disagree with the projectPoints silhouette off its boundary",
                  cv::countNonZero(wrong));
    int diff = cv::countNonZero(rendered != oracle);
    ck_assert_msg(diff < area / 20, "%d of %d pixels differ", diff, area);

    // Corners on the silhouette: a rendered box pixel within 1.5 px.
    auto cpx = oracle_project(cam, corners);
    std::vector<cv::Point> nz;
    cv::findNonZero(rendered, nz);
    for (auto &p : cpx) {
        double best = 1e9;
        for (auto &q : nz)
            best = std::min(best, std::hypot(q.x - p.x, q.y - p.y));
        ck_assert_msg(best <= 1.5, "box corner (%.1f, %.1f): nearest box pixel %.2f px away", p.x,
                      p.y, best);
    }
}
END_TEST

// The PUMA from tars_kin: every DH frame origin (joint centre) projected with
// projectPoints lands on a pixel labelled with a link whose body contains it.
START_TEST(arm_joint_centres_inside_their_links)
{
    CameraModel cam = camera("left.yaml");
    auto model = tars::kin::RobotModel::puma560();
    tars::kin::JointVector q;
    q << 0.3, 0.5, -0.4, 0.2, 0.6, 0.1;
    auto frames = tars::kin::link_frames(model, q);
    tars::SceneGeometry arm = tars::kin::arm_geometry(model, q, 0.5);
    auto r = renderer();
    Overlay ov;
    std::string err;
    ck_assert_msg(r->draw(cam, arm, DrawStyle::actual(), &ov, &err), "%s", err.c_str());

    std::vector<Eigen::Vector3d> origins;
    for (const auto &T : frames)
        origins.push_back(T.translation());
    auto px = oracle_project(cam, origins);
    for (size_t i = 0; i < origins.size(); ++i) {
        std::set<int> owners; // links whose solid contains the joint centre
        const Eigen::Vector3d &p = origins[i];
        for (const auto &c : arm.cylinders) {
            Eigen::Vector3d d = c.p1_base - c.p0_base;
            double t = std::clamp((p - c.p0_base).dot(d) / d.squaredNorm(), 0.0, 1.0);
            if ((c.p0_base + t * d - p).norm() <= c.radius + 1e-9)
                owners.insert(c.id);
        }
        for (const auto &s : arm.spheres)
            if ((s.centre_base - p).norm() <= s.radius + 1e-9)
                owners.insert(s.id);
        ck_assert_msg(!owners.empty(), "frame %zu origin is inside no primitive", i);
        int u = cvRound(px[i].x), v = cvRound(px[i].y);
        ck_assert_msg(u >= 0 && v >= 0 && u < cam.width && v < cam.height,
                      "frame %zu projects outside the image (%d, %d)", i, u, v);
        int label = ov.mask.at<uint8_t>(v, u);
        ck_assert_msg(owners.count(label), "frame %zu origin at (%d, %d): mask says %d", i, u, v,
                      label);
    }
}
END_TEST

void add_accuracy_tests(Suite *s)
{
    TCase *tc = tcase_create("accuracy");
    tcase_set_timeout(tc, 60);
    tcase_add_test(tc, spheres_land_where_projectpoints_puts_them);
    tcase_add_test(tc, spheres_land_right_with_skew);
    tcase_add_test(tc, spheres_land_right_without_distortion);
    tcase_add_test(tc, box_silhouette_matches_projectpoints);
    tcase_add_test(tc, arm_joint_centres_inside_their_links);
    suite_add_tcase(s, tc);
}
