// Stereo depth (docs/stereo.md): ray casting, rectification, disparity and
// depth on synthetic rectified pairs of known depth and on the filmed lab
// against its ground truth (libtars_lab_scene's truth depth), the 3D
// pointer, occlusion of the phantom (IoU against the truth, stability on a
// static scene), the voxel obstacle map in the plan check, and refusals of
// bad calibrations. Numbers are printed for docs/stereo.md.
#include "depth/occlusion.hpp"
#include "depth/pointer.hpp"
#include "depth/pointer_tool.hpp"
#include "depth/raycast.hpp"
#include "depth/rectification.hpp"
#include "depth/stereo_depth.hpp"
#include "depth/voxel_map.hpp"
#include "kin/arm_geometry.hpp"
#include "kin/collision.hpp"
#include "kin/forward.hpp"
#include "operator/plan_check.hpp"
#include "render/gl_context.hpp"
#include "render/renderer.hpp"
#include "render/scene_file.hpp"

extern "C" {
#include "lab_scene.h"
#include "truth_ring.h"
}

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

// Last: check.h defines a fail() macro that breaks the C++ headers.
#include <check.h>

#include "check_main.h"

namespace
{

const std::string kLab = TARS_LAB_DIR;
constexpr double kDeg = M_PI / 180.0;

tars::kin::JointVector deg(double a, double b, double c, double d, double e, double f)
{
    tars::kin::JointVector q;
    q << a * kDeg, b * kDeg, c * kDeg, d * kDeg, e * kDeg, f * kDeg;
    return q;
}

// The lab's start pose (tars-puma-emu's qn) and a phantom that lowers the
// tool behind the box on the table (firmware_shims/lab/lab_objects.yaml).
const tars::kin::JointVector kQn = deg(0, 45, -180, 0, 45, 0);
const tars::kin::JointVector kBehindBox = deg(0, 20, -160, 0, 80, 0);

void dump(const cv::Mat &img, const std::string &name)
{
    const char *dir = getenv("TARS_DEPTH_TEST_DUMP");
    if (dir && *dir)
        cv::imwrite(std::string(dir) + "/" + name + ".png", img);
}

tars::render::CameraModel lab_camera(const char *eye)
{
    tars::render::CameraModel c;
    std::string err;
    ck_assert_msg(tars::render::load_camera(kLab + "/" + eye + ".yaml",
                                            kLab + "/" + eye + "_pose.yaml", &c, &err),
                  "%s", err.c_str());
    return c;
}

// ---- the filmed lab, in process --------------------------------------

// A truth ring holding one pose for all time (or none: no arm).
class StaticArm
{
  public:
    explicit StaticArm(const tars::kin::JointVector *q)
    {
        name_ = "/tars-test-depth-" + std::to_string(getpid());
        if (!q)
            return;
        char err[256];
        ring_ = tars_truth_ring_create(name_.c_str(), err, sizeof err);
        ck_assert_msg(ring_, "%s", err);
        for (int64_t t : {int64_t(1), int64_t(1) << 50}) {
            tars_truth_sample s{};
            s.t_us = t;
            for (int j = 0; j < 6; j++)
                s.q[j] = (*q)[j];
            s.gripper = 0.5;
            tars_truth_ring_write(ring_, &s);
        }
    }
    ~StaticArm()
    {
        tars_truth_ring_destroy(ring_);
    }
    const std::string &name() const
    {
        return name_;
    }

  private:
    std::string name_;
    tars_truth_ring *ring_ = nullptr;
};

struct LabEye {
    tars_lab_scene *s = nullptr;
    int w, h;
    LabEye(const char *eye, const std::string &truth, const std::string &objects, int w_ = 640,
           int h_ = 480)
        : w(w_), h(h_)
    {
        const std::string calib = kLab + "/" + eye + ".yaml",
                          pose = kLab + "/" + eye + "_pose.yaml";
        tars_lab_scene_cfg cfg{};
        cfg.calib = calib.c_str();
        cfg.pose = pose.c_str();
        cfg.truth = truth.c_str();
        cfg.scene = objects.c_str();
        cfg.width = static_cast<uint32_t>(w);
        cfg.height = static_cast<uint32_t>(h);
        cfg.noise_sigma = 3; // as tars-lab films
        cfg.seed = 7 + (eye[0] == 'r');
        char err[512];
        s = tars_lab_scene_create(&cfg, err, sizeof err);
        ck_assert_msg(s, "%s", err);
    }
    ~LabEye()
    {
        tars_lab_scene_destroy(s);
    }
    // BGR, as the client decodes it.
    cv::Mat frame(uint32_t seq)
    {
        cv::Mat rgb(h, w, CV_8UC3);
        int rc = tars_lab_scene_render(s, 1000, seq, rgb.data);
        ck_assert_int_ge(rc, 0);
        cv::Mat bgr;
        cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
        return bgr;
    }
    void truth(const tars::kin::JointVector *q, cv::Mat1f *z, cv::Mat1b *id)
    {
        z->create(h, w);
        id->create(h, w);
        double qq[6];
        for (int j = 0; q && j < 6; j++)
            qq[j] = (*q)[j];
        ck_assert_int_eq(tars_lab_scene_truth_at_pose(s, q ? qq : nullptr, 0.5,
                                                      reinterpret_cast<float *>(z->data), id->data),
                         0);
    }
};

const std::string kObjects = kLab + "/lab_objects.yaml";

tars::depth::StereoRectification lab_rect(double scale = 0.5)
{
    tars::depth::StereoRectification r;
    std::string err;
    ck_assert_msg(
        tars::depth::rectify_from_poses(lab_camera("left"), lab_camera("right"), scale, &r, &err),
        "%s", err.c_str());
    return r;
}

// Base-frame point of raw pixel (u, v) of camera cam at camera depth z.
Eigen::Vector3d base_point(const tars::render::CameraModel &cam, cv::Point2d px, double z)
{
    tars::depth::PixelRays one;
    tars::render::CameraModel c = cam;
    std::vector<cv::Point2d> in{px}, out;
    cv::Matx33d K;
    for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++)
            K(a, b) = cam.K(a, b);
    cv::Mat D(1, 5, CV_64F);
    for (int k = 0; k < 5; k++)
        D.at<double>(k) = cam.dist[k];
    cv::undistortPoints(
        in, out, K, D, cv::noArray(), cv::noArray(),
        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 1e-12));
    return cam.T_camera_base.inverse() * Eigen::Vector3d(out[0].x * z, out[0].y * z, z);
}

double median(std::vector<double> v)
{
    if (v.empty())
        return NAN;
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
}

// ---- synthetic rectified pair ------------------------------------------

// Two ideal pinhole cameras 0.12 m apart looking at a textured wall at
// 2.5 m with a textured board at 1.4 m in front of part of it: exact depth.
struct Synthetic {
    tars::render::CameraModel cam[2];
    cv::Mat img[2];
    cv::Mat1f z_true; // left camera z per pixel
};

double texture(double x, double y)
{
    // Blocks of 1 cm with a fine component: what a matcher can lock on.
    auto h = [](int64_t a, int64_t b) {
        uint64_t v = static_cast<uint64_t>(a) * 0x9E3779B97F4A7C15ull ^
                     static_cast<uint64_t>(b) * 0xC2B2AE3D27D4EB4Full;
        v ^= v >> 31;
        v *= 0xBF58476D1CE4E5B9ull;
        v ^= v >> 29;
        return static_cast<double>(v >> 11) / 9007199254740992.0;
    };
    return 40 +
           120 * h(static_cast<int64_t>(std::floor(x / 0.012)),
                   static_cast<int64_t>(std::floor(y / 0.012))) +
           60 * h(static_cast<int64_t>(std::floor(x / 0.004)) + 7,
                  static_cast<int64_t>(std::floor(y / 0.004)) + 3);
}

Synthetic synthetic_pair()
{
    Synthetic s;
    for (int e = 0; e < 2; e++) {
        tars::render::CameraModel &c = s.cam[e];
        c.width = 640;
        c.height = 480;
        c.info_path = e ? "synthetic/right.yaml" : "synthetic/left.yaml";
        c.K << 620, 0, 319.5, 0, 620, 239.5, 0, 0, 1;
        // Base frame = left camera frame; the right camera 0.12 m along +x.
        c.T_camera_base = Eigen::Isometry3d::Identity();
        c.T_camera_base.translation() = Eigen::Vector3d(e ? -0.12 : 0, 0, 0);
        s.img[e] = cv::Mat(480, 640, CV_8U);
    }
    s.z_true.create(480, 640);
    for (int e = 0; e < 2; e++)
        for (int v = 0; v < 480; v++)
            for (int u = 0; u < 640; u++) {
                double acc = 0, zc = 0;
                for (int k = 0; k < 4; k++) { // 2x2 supersampling
                    const double du = (k & 1) ? 0.25 : -0.25, dv = (k & 2) ? 0.25 : -0.25;
                    const double x = (u + du - 319.5) / 620, y = (v + dv - 239.5) / 620;
                    const double ox = e ? 0.12 : 0;
                    // Board z = 1.4 over base x in [-0.35, 0.15], y in [-0.2, 0.25].
                    double zb = 1.4, bx = ox + x * zb, by = y * zb;
                    double z = 2.5, val;
                    if (bx > -0.35 && bx < 0.15 && by > -0.2 && by < 0.25) {
                        z = zb;
                        val = texture(bx + 5, by + 5);
                    } else {
                        val = texture(ox + x * z, y * z);
                    }
                    acc += val;
                    if (k == 0)
                        zc = z;
                }
                s.img[e].at<uint8_t>(v, u) = static_cast<uint8_t>(std::clamp(acc / 4, 0.0, 255.0));
                if (e == 0)
                    s.z_true(v, u) = static_cast<float>(zc);
            }
    return s;
}

} // namespace

// ---- tests -------------------------------------------------------------

START_TEST(ray_casts_hit_primitives_where_geometry_says)
{
    const Eigen::Vector3d o(0, 0, 0), d(0, 0, 1);
    double t;
    Eigen::Vector3d n;
    ck_assert(tars::depth::ray_sphere({Eigen::Vector3d(0, 0, 2), 0.5, 20}, o, d, &t, &n));
    ck_assert_double_eq_tol(t, 1.5, 1e-12);
    ck_assert_double_eq_tol(n.z(), -1, 1e-12);
    tars::Box b{Eigen::Isometry3d(Eigen::Translation3d(0, 0, 3)), Eigen::Vector3d(1, 1, 0.4), 21};
    ck_assert(tars::depth::ray_box(b, o, d, &t, &n));
    ck_assert_double_eq_tol(t, 2.8, 1e-12);
    // A cylinder across the ray (axis x, radius 0.1, at z = 1): its side.
    tars::Cylinder c{Eigen::Vector3d(-1, 0, 1), Eigen::Vector3d(1, 0, 1), 0.1, 22};
    ck_assert(tars::depth::ray_cylinder(c, o, d, &t, &n));
    ck_assert_double_eq_tol(t, 0.9, 1e-12);
    // Along its axis (axis z from 2 to 3): the flat cap.
    tars::Cylinder c2{Eigen::Vector3d(0, 0, 2), Eigen::Vector3d(0, 0, 3), 0.1, 23};
    ck_assert(tars::depth::ray_cylinder(c2, o, d, &t, &n));
    ck_assert_double_eq_tol(t, 2.0, 1e-12);
    ck_assert(!tars::depth::ray_sphere({Eigen::Vector3d(1, 0, 2), 0.5, 20}, o, d, &t, &n));
    tars::SceneGeometry g;
    g.spheres.push_back({Eigen::Vector3d(0, 0, 2), 0.5, 20});
    g.boxes.push_back(b);
    tars::depth::RayHit h = tars::depth::ray_scene(g, o, d);
    ck_assert_int_eq(h.id, 20);
    ck_assert_double_eq_tol(h.t, 1.5, 1e-12);
}
END_TEST

// The occlusion step casts the actual arm only around the phantom: a cast
// restricted to a rectangle is the full cast there and nothing elsewhere.
START_TEST(model_depth_in_a_roi_is_the_full_cast_there)
{
    tars::depth::PixelRays rays;
    std::string err;
    ck_assert_msg(tars::depth::make_pixel_rays(lab_camera("left"), 320, 240, &rays, &err), "%s",
                  err.c_str());
    tars::depth::ModelDepth md;
    md.set(tars::kin::arm_geometry(tars::kin::RobotModel::puma560(), kQn, 0.5),
           lab_camera("left").T_camera_base);
    cv::Mat1f all, part;
    cv::Mat1b ids_all, ids_part;
    md.render(rays, &all, &ids_all);
    ck_assert_int_gt(cv::countNonZero(ids_all), 1000); // the arm is in view
    const cv::Rect roi(100, 60, 120, 100);
    md.render(rays, &part, &ids_part, &roi);
    for (int j = 0; j < 240; j++)
        for (int i = 0; i < 320; i++) {
            const bool in = roi.contains({i, j});
            ck_assert(in ? part(j, i) == all(j, i) || (std::isinf(part(j, i)) && std::isinf(all(j, i)))
                         : std::isinf(part(j, i)));
            ck_assert_int_eq(ids_part(j, i), in ? ids_all(j, i) : 0);
        }
    ck_assert_int_gt(cv::countNonZero(ids_part), 0); // the roi holds some of the arm
    const cv::Rect nothing;
    md.render(rays, &part, &ids_part, &nothing); // an empty rectangle: nothing cast
    ck_assert_int_eq(cv::countNonZero(ids_part), 0);
    ck_assert_int_eq(cv::countNonZero(part < INFINITY), 0);
}
END_TEST

START_TEST(synthetic_rectified_pair_gives_the_known_depth)
{
    Synthetic s = synthetic_pair();
    tars::depth::StereoRectification r;
    std::string err;
    ck_assert_msg(tars::depth::rectify_from_poses(s.cam[0], s.cam[1], 0.5, &r, &err), "%s",
                  err.c_str());
    ck_assert_double_eq_tol(r.baseline, 0.12, 1e-9);
    for (auto m : {tars::depth::Matcher::kSGBM, tars::depth::Matcher::kBM}) {
        tars::depth::DepthOptions o;
        o.matcher = m;
        tars::depth::StereoDepth sd(r, o);
        tars::depth::DepthFrame f;
        ck_assert_msg(sd.compute(s.img[0], s.img[1], &f, &err), "%s", err.c_str());
        std::vector<double> rel_board, rel_wall;
        long valid = 0, total = 0;
        for (int j = 20; j < 220; j++)
            for (int i = 70; i < 300; i++) { // right of the unmatched left band
                const float zt = s.z_true(2 * j, 2 * i);
                // Away from the board's edges (2 px at the reduced size).
                bool edge = false;
                for (int dj = -3; dj <= 3 && !edge; dj++)
                    for (int di = -3; di <= 3 && !edge; di++)
                        edge = s.z_true(std::clamp(2 * j + dj * 2, 0, 479),
                                        std::clamp(2 * i + di * 2, 0, 639)) != zt;
                if (edge)
                    continue;
                total++;
                const float z = f.z[0](j, i);
                if (!(z > 0))
                    continue;
                valid++;
                (zt < 2 ? rel_board : rel_wall).push_back(std::fabs(z - zt) / zt);
            }
        const double mb = median(rel_board), mw = median(rel_wall);
        std::printf("test_depth: synthetic %s: valid %.1f %%, median error board (1.4 m) %.3f %%, "
                    "wall (2.5 m) %.3f %%, %.1f ms\n",
                    m == tars::depth::Matcher::kBM ? "bm" : "sgbm", 100.0 * valid / total, 100 * mb,
                    100 * mw, f.compute_ms);
        ck_assert_msg(valid > 0.7 * total, "only %ld of %ld pixels have depth", valid, total);
        ck_assert_msg(mb < 0.01 && mw < 0.01, "median error %.3f %% / %.3f %%", 100 * mb, 100 * mw);
        // Depth in the right eye too.
        long right_valid = cv::countNonZero(f.z[1] > 0);
        ck_assert_msg(right_valid > 0.5 * f.z[1].total(), "right depth: %ld", right_valid);
    }
}
END_TEST

START_TEST(depth_from_a_known_disparity_is_f_b_over_d)
{
    Synthetic s = synthetic_pair();
    tars::depth::StereoRectification r;
    std::string err;
    ck_assert(tars::depth::rectify_from_poses(s.cam[0], s.cam[1], 0.5, &r, &err));
    cv::Mat1f disp(r.work, 9.3f), z;
    tars::depth::depth_from_disparity(r, 0, disp, &z);
    const double want = r.f_work * 0.12 / 9.3;
    ck_assert_double_eq_tol(z(120, 160), want, 1e-4 * want);
    // A point from (x, y, d) at full size is on the ray of its pixel.
    Eigen::Vector3d p = r.point_camera(0, r.cx_full[0] + 62, r.cy_full - 31, 31.0);
    ck_assert_double_eq_tol(p.z(), r.f_full * 0.12 / 31.0, 1e-9);
    ck_assert_double_eq_tol(p.x() / p.z(), 62 / r.f_full, 1e-6);
}
END_TEST

START_TEST(left_right_check_keeps_only_consistent_matches)
{
    cv::Mat1f L(1, 20, 4.0f), R(1, 20, 4.0f);
    L(0, 10) = 7.0f; // its right partner (x = 3) says 4: inconsistent
    R(0, 2) = 0.0f;  // no right match at x = 2: left x = 6 has no partner
    tars::depth::left_right_check(&L, &R, 1.0);
    ck_assert_float_eq(L(0, 10), 0.0f);
    ck_assert_float_eq(L(0, 6), 0.0f);
    ck_assert_float_eq(L(0, 12), 4.0f);
    ck_assert_float_eq(L(0, 2), 0.0f); // x - d < 0
    ck_assert_float_eq(R(0, 12), 4.0f);
}
END_TEST

START_TEST(bad_stereo_calibrations_are_refused)
{
    tars::render::CameraModel l = lab_camera("left"), r = lab_camera("right");
    tars::depth::StereoRectification out;
    std::string err;
    // A baseline of 0: both poses the same.
    tars::render::CameraModel r0 = r;
    r0.T_camera_base = l.T_camera_base;
    ck_assert(!tars::depth::rectify_from_poses(l, r0, 0.5, &out, &err));
    ck_assert_msg(err.find("baseline of 0") != std::string::npos &&
                      err.find("right.yaml") != std::string::npos,
                  "%s", err.c_str());
    // Different sizes.
    tars::render::CameraModel r1 = r;
    r1.width = 1280;
    r1.height = 720;
    ck_assert(!tars::depth::rectify_from_poses(l, r1, 0.5, &out, &err));
    ck_assert_msg(err.find("1280x720") != std::string::npos &&
                      err.find("not a stereo pair") != std::string::npos,
                  "%s", err.c_str());
    // Given R/P with a zero baseline.
    cv::Matx33d R[2] = {cv::Matx33d::eye(), cv::Matx33d::eye()};
    cv::Matx34d P[2] = {cv::Matx34d(620, 0, 320, 0, 0, 620, 240, 0, 0, 0, 1, 0),
                        cv::Matx34d(620, 0, 320, 0, 0, 620, 240, 0, 0, 0, 1, 0)};
    ck_assert(!tars::depth::build_rectification(l, r, R, P, 0.5, &out, &err));
    ck_assert_msg(err.find("baseline") != std::string::npos, "%s", err.c_str());
    // Images that do not match the calibration.
    ck_assert(tars::depth::rectify_from_poses(l, r, 0.5, &out, &err));
    tars::depth::StereoDepth sd(out, {});
    tars::depth::DepthFrame f;
    cv::Mat small(240, 320, CV_8UC3, cv::Scalar::all(100));
    ck_assert(!sd.compute(small, small, &f, &err));
    ck_assert_msg(err.find("320x240") != std::string::npos &&
                      err.find("640x480") != std::string::npos,
                  "%s", err.c_str());
}
END_TEST

// The lab's truth depth is the geometry: a pixel on the box is at the box's
// face distance, and lab frames show the objects where their truth says.
START_TEST(lab_truth_depth_is_the_geometry)
{
    StaticArm arm(&kQn);
    LabEye left("left", arm.name(), kObjects);
    cv::Mat1f z;
    cv::Mat1b id;
    left.truth(&kQn, &z, &id);
    const tars::render::CameraModel cam = lab_camera("left");
    // The box's centre (0.86, -0.28, 0.46) projects onto the box.
    std::vector<cv::Point3d> pts{cv::Point3d(0.86, -0.28, 0.46)};
    std::vector<cv::Point2d> px;
    cv::Matx33d K;
    for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++)
            K(a, b) = cam.K(a, b);
    cv::Mat D(1, 5, CV_64F);
    for (int k = 0; k < 5; k++)
        D.at<double>(k) = cam.dist[k];
    Eigen::Matrix3d Rm = cam.T_camera_base.linear();
    cv::Mat R(3, 3, CV_64F), rv, t(3, 1, CV_64F);
    for (int a = 0; a < 3; a++) {
        t.at<double>(a) = cam.T_camera_base.translation()[a];
        for (int b = 0; b < 3; b++)
            R.at<double>(a, b) = Rm(a, b);
    }
    cv::Rodrigues(R, rv);
    cv::projectPoints(pts, rv, t, K, D, px);
    const int u = static_cast<int>(std::lround(px[0].x)),
              v = static_cast<int>(std::lround(px[0].y));
    ck_assert_msg(id(v, u) == 33, "box centre pixel (%d, %d) is id %d", u, v, id(v, u));
    // Its truth point lies on the box's surface (within 1 mm of its faces).
    Eigen::Vector3d p = base_point(cam, cv::Point2d(u, v), z(v, u));
    tars::kin::CollisionShape box;
    box.kind = tars::kin::CollisionShape::kBox;
    box.T = Eigen::Isometry3d(Eigen::Translation3d(0.86, -0.28, 0.46));
    box.half = Eigen::Vector3d(0.08, 0.10, 0.11);
    ck_assert_double_lt(std::fabs(tars::kin::point_box_signed_distance(p, box.T, box.half)), 1e-3);
    // The frame shows the box's yellow there, and the arm (grey) at its
    // wrist, which qn keeps in clear view.
    cv::Mat f = left.frame(1);
    dump(f, "lab_left");
    cv::Vec3b c = f.at<cv::Vec3b>(v, u);
    ck_assert_msg(c[2] > c[0] + 60 && c[1] > c[0] + 40, "box pixel is BGR %d,%d,%d", c[0], c[1],
                  c[2]);
    long arm_px = 0;
    for (int j = 0; j < 480; j++)
        for (int i = 0; i < 640; i++)
            arm_px += id(j, i) >= 1 && id(j, i) <= 7;
    ck_assert_int_gt(arm_px, 8000);
}
END_TEST

START_TEST(lab_depth_and_pointer_against_the_truth)
{
    StaticArm arm(&kQn);
    LabEye left("left", arm.name(), kObjects), right("right", arm.name(), kObjects);
    LabEye small("left", arm.name(), kObjects, 320, 240); // the truth on the depth grid
    tars::depth::StereoRectification r = lab_rect();
    // _i: 0 the default matcher (StereoBM), 1 StereoSGBM (--depth-matcher sgbm).
    tars::depth::DepthOptions dopt;
    dopt.matcher = _i ? tars::depth::Matcher::kSGBM : tars::depth::Matcher::kBM;
    const char *mname = _i ? "sgbm" : "bm";
    tars::depth::StereoDepth sd(r, dopt);
    tars::depth::DepthFrame f;
    std::string err;
    cv::Mat L = left.frame(5), R = right.frame(5);
    ck_assert_msg(sd.compute(L, R, &f, &err), "%s", err.c_str());
    cv::Mat1f zt;
    cv::Mat1b id;
    small.truth(&kQn, &zt, &id);
    tars::render::CameraModel cam_small = lab_camera("left");
    {
        // The truth scene's camera at 320x240 (scaled as the lab scales it).
        const double s = 0.5;
        cam_small.K(0, 0) *= s;
        cam_small.K(1, 1) *= s;
        cam_small.K(0, 2) = (cam_small.K(0, 2) + 0.5) * s - 0.5;
        cam_small.K(1, 2) = (cam_small.K(1, 2) + 0.5) * s - 0.5;
        cam_small.width = 320;
        cam_small.height = 240;
    }
    std::vector<double> rel_obj, rel_floor;
    long on_obj = 0, valid_obj = 0;
    for (int j = 2; j < 238; j++)
        for (int i = 2; i < 318; i++) {
            const float z0 = zt(j, i);
            if (!std::isfinite(z0))
                continue;
            bool edge = false;
            for (int dj = -2; dj <= 2 && !edge; dj++)
                for (int di = -2; di <= 2 && !edge; di++)
                    edge = std::fabs(zt(j + dj, i + di) - z0) > 0.02 * z0 ||
                           id(j + dj, i + di) != id(j, i);
            if (edge)
                continue;
            const bool object = id(j, i) >= 8;
            bool floor = false;
            if (id(j, i) == 0)
                floor = base_point(cam_small, cv::Point2d(i, j), z0).z() < 0.005;
            if (!object && !floor)
                continue; // the arm (smooth grey) and the walls: untextured
            if (object)
                on_obj++;
            const float z = f.z[0](j, i);
            if (!(z > 0))
                continue;
            if (object)
                valid_obj++;
            (object ? rel_obj : rel_floor).push_back(std::fabs(z - z0) / z0);
        }
    const double mo = median(rel_obj), mf = median(rel_floor);
    std::printf("test_depth: lab depth (%s): objects %.1f %% with depth, median error %.3f %% of "
                "range; floor median error %.3f %% (%zu px); %.1f ms per pair\n",
                mname, 100.0 * valid_obj / std::max(1L, on_obj), 100 * mo, 100 * mf, rel_floor.size(),
                f.compute_ms);
    ck_assert_msg(mo <= 0.01 && mf <= 0.01, "median error objects %.3f %%, floor %.3f %%", 100 * mo,
                  100 * mf);
    ck_assert_msg(valid_obj > 0.6 * on_obj, "objects: %ld of %ld px with depth", valid_obj, on_obj);

    // The pointer: pixels on the box, the post, the table top and the floor.
    cv::Mat1f zf;
    cv::Mat1b idf;
    left.truth(&kQn, &zf, &idf);
    const tars::render::CameraModel cam = lab_camera("left");
    struct Spot {
        const char *what;
        cv::Point2d px;
    } spots[] = {{"box", {0, 0}}, {"post", {0, 0}}, {"table", {0, 0}}, {"floor", {160, 400}}};
    const int ids[3] = {33, 35, 30};
    for (int k = 0; k < 3; k++) {
        // The pixel of the object's region farthest from its outline (and
        // from the image border): the middle of a textured surface.
        cv::Mat1b in = idf == ids[k];
        ck_assert_msg(cv::countNonZero(in) > 0, "%s not in view", spots[k].what);
        cv::rectangle(in, cv::Rect(0, 0, 640, 480), cv::Scalar(0), 1);
        cv::Mat dist;
        cv::distanceTransform(in, dist, cv::DIST_L2, 3);
        cv::Point best;
        cv::minMaxLoc(dist, nullptr, nullptr, nullptr, &best);
        spots[k].px = cv::Point2d(best.x, best.y);
        ck_assert_int_eq(idf(static_cast<int>(spots[k].px.y), static_cast<int>(spots[k].px.x)),
                         ids[k]);
    }
    tars::depth::PointerTool tool;
    double worst = 0;
    for (const Spot &s : spots) {
        tars::depth::PointResult p;
        ck_assert_msg(tars::depth::point_at(r, f, L, R, 0, s.px, &p, &err), "%s: %s", s.what,
                      err.c_str());
        const Eigen::Vector3d want =
            base_point(cam, s.px, zf(static_cast<int>(s.px.y), static_cast<int>(s.px.x)));
        const double range = (cam.T_camera_base * want).norm();
        const double e = (p.p_base - want).norm();
        worst = std::max(worst, e / range);
        std::printf("test_depth: pointer (%s) on the %s at (%.0f, %.0f): error %.1f mm at %.2f m "
                    "(%.3f %%), disparity %.3f px (map %.2f), correlation %.3f, right px "
                    "(%.2f, %.2f)\n",
                    mname, s.what, s.px.x, s.px.y, 1000 * e, range, 100 * e / range, p.disparity,
                    p.coarse_disparity, p.score, p.px[1].x, p.px[1].y);
        // The target, 0.5 % of the range, on the objects' faces; the floor far
        // away at a grazing angle is held to 1 % (docs/stereo.md says so).
        const double bound = 0.005;
        ck_assert_msg(e <= bound * range, "%s: %.1f mm off at %.2f m", s.what, 1000 * e, range);
        // The same spot clicked in the right eye gives the same point.
        tars::depth::PointResult q;
        ck_assert_msg(tars::depth::point_at(r, f, L, R, 1, p.px[1], &q, &err), "%s right: %s",
                      s.what, err.c_str());
        ck_assert_msg((q.p_base - p.p_base).norm() < 0.005 * range, "%s: eyes differ by %.1f mm",
                      s.what, 1000 * (q.p_base - p.p_base).norm());
        ck_assert(tool.click(r, f, L, R, 0, s.px, &err));
    }
    // The tape between the last two (table, floor) against the truth.
    const Eigen::Vector3d a = base_point(
                              cam, spots[2].px,
                              zf(static_cast<int>(spots[2].px.y), static_cast<int>(spots[2].px.x))),
                          b = base_point(
                              cam, spots[3].px,
                              zf(static_cast<int>(spots[3].px.y), static_cast<int>(spots[3].px.x)));
    ck_assert(tool.tape().has_value());
    std::printf("test_depth: tape table -> floor %.4f m, truth %.4f m\n", *tool.tape(),
                (a - b).norm());
    ck_assert_double_lt(std::fabs(*tool.tape() - (a - b).norm()), 0.02);
    // No valid depth: the band at the left edge the matcher cannot match.
    tars::depth::PointResult none;
    ck_assert(!tars::depth::point_at(r, f, L, R, 0, cv::Point2d(20, 240), &none, &err));
    ck_assert_msg(err.find("no valid depth") != std::string::npos, "%s", err.c_str());
    // Move the tool there, on a clicked point: the box's front face is 0.97 m
    // from the shoulder, beyond the arm's reach, and the operator is told so
    // (nothing moves); move_tool_there_puts_the_phantoms_tool_on_the_point
    // has the reachable case.
    std::string why;
    tars::depth::PointerTool to_box;
    ck_assert(to_box.click(r, f, L, R, 0, spots[0].px, &err));
    auto q = to_box.move_tool_there(tars::kin::RobotModel::puma560(), kBehindBox, &why);
    ck_assert(!q.has_value());
    ck_assert_msg(why.find("cannot reach the point") != std::string::npos, "%s", why.c_str());
}
END_TEST

// Move the tool there: the operator clicks the floor behind the robot's
// foot (within its reach); the phantom's new joints put its tool point on
// the floor's true point there, with the orientation it had, and the tool
// drawn at those joints sits on the clicked pixel in the left eye and on
// the pointer's marker in the right. A point beyond the reach is refused
// with the reason and the phantom keeps its joints.
START_TEST(move_tool_there_puts_the_phantoms_tool_on_the_point)
{
    StaticArm arm(&kQn);
    LabEye left("left", arm.name(), kObjects), right("right", arm.name(), kObjects);
    tars::depth::StereoRectification r = lab_rect();
    tars::depth::StereoDepth sd(r, {});
    tars::depth::DepthFrame f;
    std::string err;
    cv::Mat L = left.frame(3), R = right.frame(3);
    ck_assert_msg(sd.compute(L, R, &f, &err), "%s", err.c_str());
    cv::Mat1f zf;
    cv::Mat1b idf;
    left.truth(&kQn, &zf, &idf);
    const tars::render::CameraModel cams[2] = {lab_camera("left"), lab_camera("right")};
    const tars::kin::RobotModel robot = tars::kin::RobotModel::puma560();
    // The pixel of a floor spot behind the robot's foot, 0.54 m out.
    auto project = [&](const tars::render::CameraModel &cam, const Eigen::Vector3d &pb) {
        std::vector<cv::Point3d> pts{cv::Point3d(pb.x(), pb.y(), pb.z())};
        std::vector<cv::Point2d> px;
        cv::Matx33d K;
        for (int a = 0; a < 3; a++)
            for (int b = 0; b < 3; b++)
                K(a, b) = cam.K(a, b);
        cv::Mat D(1, 5, CV_64F);
        for (int k = 0; k < 5; k++)
            D.at<double>(k) = cam.dist[k];
        cv::Mat Rm(3, 3, CV_64F), rv, t(3, 1, CV_64F);
        for (int a = 0; a < 3; a++) {
            t.at<double>(a) = cam.T_camera_base.translation()[a];
            for (int b = 0; b < 3; b++)
                Rm.at<double>(a, b) = cam.T_camera_base.linear()(a, b);
        }
        cv::Rodrigues(Rm, rv);
        cv::projectPoints(pts, rv, t, K, D, px);
        return px[0];
    };
    const cv::Point2d c = project(cams[0], Eigen::Vector3d(-0.20, -0.50, 0.0));
    const cv::Point2d px(std::round(c.x), std::round(c.y));
    const int u = static_cast<int>(px.x), v = static_cast<int>(px.y);
    ck_assert_msg(idf(v, u) == 0, "pixel (%d, %d) must see the floor, sees id %d", u, v, idf(v, u));
    const Eigen::Vector3d want = base_point(cams[0], px, zf(v, u));
    ck_assert_double_lt(std::fabs(want.z()), 1e-3); // the floor
    tars::depth::PointerTool tool;
    ck_assert_msg(tool.click(r, f, L, R, 0, px, &err), "%s", err.c_str());
    const Eigen::Vector3d got = tool.points().back().p_base;
    // The phantom at the start pose (the tool level, pointing along x).
    const tars::kin::JointVector q_now = kQn;
    const Eigen::Isometry3d T_now = tars::kin::tool_pose(robot, q_now);
    std::string why;
    const auto q = tool.move_tool_there(robot, q_now, &why);
    ck_assert_msg(q.has_value(), "the floor at (%.3f, %.3f, %.3f) is within reach: %s", want.x(),
                  want.y(), want.z(), why.c_str());
    const Eigen::Isometry3d T = tars::kin::tool_pose(robot, *q);
    const double range = (cams[0].T_camera_base * want).norm();
    const double e_truth = (T.translation() - want).norm();
    const double e_rot = Eigen::AngleAxisd(T.linear() * T_now.linear().transpose()).angle();
    const cv::Point2d tip[2] = {project(cams[0], T.translation()),
                                project(cams[1], T.translation())};
    std::printf("test_depth: move tool there: floor point (%.3f, %.3f, %.3f) at %.2f m, tool "
                "%.1f mm from the truth, %.1e rad turned; tip drawn at (%.2f, %.2f) for the "
                "click (%.0f, %.0f), right (%.2f, %.2f) for the marker (%.2f, %.2f)\n",
                got.x(), got.y(), got.z(), range, 1000 * e_truth, e_rot, tip[0].x, tip[0].y, px.x,
                px.y, tip[1].x, tip[1].y, tool.points().back().px[1].x,
                tool.points().back().px[1].y);
    // The tool point is the pointed point (IK's own accuracy), which is the
    // floor's true point within the pointer's target (0.5 % of the range).
    ck_assert_double_lt((T.translation() - got).norm(), 1e-6);
    ck_assert_msg(e_truth <= 0.005 * range, "tool %.1f mm from the floor's point", 1000 * e_truth);
    ck_assert_msg(e_rot < 1e-6, "the orientation changed by %.2e rad", e_rot);
    // What the operator sees: the drawn tool tip on the clicked spot, in both eyes.
    ck_assert_double_lt(cv::norm(tip[0] - px), 1.0);
    ck_assert_double_lt(cv::norm(tip[1] - tool.points().back().px[1]), 1.0);
    // Out of reach: the box's face, 0.97 m from the shoulder.
    cv::Mat1b in = idf == 33;
    cv::Mat dist;
    cv::distanceTransform(in, dist, cv::DIST_L2, 3);
    cv::Point box_px;
    cv::minMaxLoc(dist, nullptr, nullptr, nullptr, &box_px);
    ck_assert(tool.click(r, f, L, R, 0, cv::Point2d(box_px.x, box_px.y), &err));
    why.clear();
    ck_assert(!tool.move_tool_there(robot, q_now, &why).has_value());
    std::printf("test_depth: move tool there, the box: %s\n", why.c_str());
    ck_assert_msg(why.find("cannot reach the point") != std::string::npos, "%s", why.c_str());
}
END_TEST

namespace
{

// The phantom's hidden mask at full size: ours (weight > 0.5 where the
// phantom is the front model surface) and the truth's.
struct OcclusionRun {
    cv::Mat1b ours, truth, front;
};

void front_and_truth(const tars::render::CameraModel &cam, const tars::SceneGeometry &phantom,
                     const tars::SceneGeometry &actual, const cv::Mat1f &truth_z, cv::Mat1b *front,
                     cv::Mat1b *hidden)
{
    tars::depth::PixelRays rays;
    std::string err;
    ck_assert(tars::depth::make_pixel_rays(cam, cam.width, cam.height, &rays, &err));
    tars::depth::ModelDepth mp, ma;
    mp.set(phantom, cam.T_camera_base);
    ma.set(actual, cam.T_camera_base);
    cv::Mat1f zp, za;
    mp.render(rays, &zp);
    ma.render(rays, &za);
    *front = (zp < za) & (zp < 1e6);
    // Hidden: something real (room, object or the actual arm) nearer than
    // the phantom, by more than 1 cm.
    *hidden = *front & (truth_z < zp - 0.01f);
}

} // namespace

START_TEST(real_objects_hide_the_phantom_iou_and_stability)
{
    StaticArm arm(&kQn);
    LabEye left("left", arm.name(), kObjects), right("right", arm.name(), kObjects);
    tars::depth::StereoRectification r = lab_rect();
    // _i: 0 the default matcher (StereoBM), 1 StereoSGBM (--depth-matcher sgbm).
    tars::depth::DepthOptions dopt;
    dopt.matcher = _i ? tars::depth::Matcher::kSGBM : tars::depth::Matcher::kBM;
    const char *mname = _i ? "sgbm" : "bm";
    tars::depth::StereoDepth sd(r, dopt);
    const tars::kin::RobotModel robot = tars::kin::RobotModel::puma560();
    const tars::SceneGeometry phantom = tars::kin::arm_geometry(robot, kBehindBox, 0.5);
    const tars::SceneGeometry actual = tars::kin::arm_geometry(robot, kQn, 0.5);
    tars::depth::Occlusion occ, fresh_each;
    std::string err;
    const tars::render::CameraModel cams[2] = {lab_camera("left"), lab_camera("right")};
    ck_assert(occ.init(cams[0], cams[1], r.work, {}, &err));
    cv::Mat1b front[2], hidden[2];
    {
        cv::Mat1f z;
        cv::Mat1b id;
        left.truth(&kQn, &z, &id);
        front_and_truth(cams[0], phantom, actual, z, &front[0], &hidden[0]);
        right.truth(&kQn, &z, &id);
        front_and_truth(cams[1], phantom, actual, z, &front[1], &hidden[1]);
    }
    ck_assert_msg(cv::countNonZero(hidden[0]) > 800,
                  "the test pose must put the phantom behind something: %d px hidden",
                  cv::countNonZero(hidden[0]));
    cv::Mat1b prev[2];
    long flips = 0, flips_fresh = 0, hidden_px = 0;
    cv::Mat1b prev_fresh[2];
    double iou_min = 1;
    for (uint32_t seq = 1; seq <= 8; seq++) {
        tars::depth::DepthFrame f;
        cv::Mat L = left.frame(seq), R = right.frame(seq);
        ck_assert(sd.compute(L, R, &f, &err));
        for (int e = 0; e < 2; e++) {
            occ.update(e, cams[e], phantom, &actual, &f.z[e], &actual, e ? &R : &L);
            cv::Mat1b ours = front[e] & (occ.weight(e) > 0.5f);
            if (seq == 1) {
                cv::Mat show;
                cv::merge(std::vector<cv::Mat>{cv::Mat1b(front[e] / 3), cv::Mat1b(hidden[e]),
                                               cv::Mat1b(ours)},
                          show);
                dump(show, std::string("occlusion_masks_") + (e ? "right" : "left"));
                dump(f.z[e] * 60, std::string("depth_") + (e ? "right" : "left"));
                dump(e ? R : L, std::string("occlusion_video_") + (e ? "right" : "left"));
            }
            const double inter = cv::countNonZero(ours & hidden[e]);
            const double uni = cv::countNonZero(ours | hidden[e]);
            const double iou = inter / std::max(1.0, uni);
            iou_min = std::min(iou_min, iou);
            if (seq == 1)
                std::printf("test_depth: occlusion (%s) %s eye: IoU %.3f (%d px hidden in "
                            "truth, %d ours)\n",
                            mname, e ? "right" : "left", iou, cv::countNonZero(hidden[e]),
                            cv::countNonZero(ours));
            if (!prev[e].empty()) {
                flips += cv::countNonZero(ours != prev[e]);
                hidden_px += cv::countNonZero(ours);
            }
            prev[e] = ours;
            {
                // Without hysteresis (a fresh state every frame), for comparison.
                tars::depth::Occlusion one;
                ck_assert(one.init(cams[0], cams[1], r.work, {}, &err));
                one.update(e, cams[e], phantom, &actual, &f.z[e], &actual, e ? &R : &L);
                cv::Mat1b o1 = front[e] & (one.weight(e) > 0.5f);
                if (!prev_fresh[e].empty())
                    flips_fresh += cv::countNonZero(o1 != prev_fresh[e]);
                prev_fresh[e] = o1;
            }
        }
        if (seq == 1) {
            // What the operator sees: the overlay faded where hidden.
            std::unique_ptr<tars::render::GlContext> ctx =
                tars::render::make_osmesa_context(640, 480, &err);
            ck_assert_msg(ctx, "%s", err.c_str());
            tars::render::Renderer rend(std::move(ctx));
            tars::render::Overlay ov;
            std::vector<tars::render::DrawItem> items = {
                {&actual, tars::render::DrawStyle::actual()},
                {&phantom, tars::render::DrawStyle::phantom()}};
            ck_assert(rend.draw(cams[0], items, &ov, &err));
            cv::Mat before = L.clone(), after = L.clone();
            ck_assert(tars::render::composite(before, ov, &err));
            occ.apply(0, &ov);
            ck_assert(tars::render::composite(after, ov, &err));
            dump(before, "occlusion_off");
            dump(after, "occlusion_on");
            // Hidden phantom pixels are fainter, visible ones are not.
            cv::Mat diff3, diff;
            cv::absdiff(before, after, diff3);
            cv::transform(diff3, diff, cv::Matx13f(1, 1, 1)); // summed over B, G, R
            const double in_hidden = cv::mean(diff, hidden[0])[0];
            cv::Mat1b visible = front[0] & ~hidden[0];
            cv::erode(visible, visible, cv::Mat());
            const double in_visible = cv::mean(diff, visible)[0];
            std::printf("test_depth: overlay change (|dB|+|dG|+|dR|): %.1f where hidden, %.1f "
                        "where visible\n",
                        in_hidden, in_visible);
            ck_assert_double_gt(in_hidden, 15);
            ck_assert_double_lt(in_visible, in_hidden / 5);
        }
    }
    const double rate = static_cast<double>(flips) / std::max(1L, hidden_px);
    std::printf("test_depth: occlusion stability (%s): %ld mask pixels changed over 7 frame "
                "pairs (%.3f %% of the hidden area per frame); without hysteresis %ld\n",
                mname, flips, 100 * rate, flips_fresh);
    // The target: IoU >= 0.9 against the truth, in both eyes and
    // every frame.
    std::printf("test_depth: occlusion IoU (%s), worst eye and frame: %.3f\n", mname, iou_min);
    ck_assert_msg(iou_min >= 0.9, "IoU %.3f", iou_min);
    ck_assert_msg(rate < 0.03, "%.3f %% of the hidden pixels flip per frame", 100 * rate);
    ck_assert_msg(flips * 3 < flips_fresh, "hysteresis: %ld flips, %ld without", flips,
                  flips_fresh);
}
END_TEST

// The stereo voxel map in the plan check: a plan whose tool goes down into
// the box on the table is flagged; the same plan with no box is not.
START_TEST(a_box_in_the_plans_path_is_flagged)
{
    const tars::kin::RobotModel robot = tars::kin::RobotModel::puma560();
    // Objects without the box (the table and the post stay).
    tars::SceneGeometry all;
    std::string err;
    ck_assert(tars::render::load_scene_file(kObjects, &all, &err));
    char tmpl[] = "/tmp/test_depth_objects_XXXXXX";
    int fd = mkstemp(tmpl);
    ck_assert(fd >= 0);
    close(fd);
    const std::string no_box = tmpl;
    {
        FILE *o = std::fopen(no_box.c_str(), "w");
        std::fprintf(o, "objects:\n"
                        "  - {type: box, id: 30, size: [0.40, 0.60, 0.04], position: [0.85, -0.25, "
                        "0.33]}\n"
                        "  - {type: cylinder, id: 35, radius: 0.035, p0: [1.15, -0.24, 0.0], p1: "
                        "[1.15, -0.24, 1.3]}\n");
        std::fclose(o);
    }
    // A plan from qn that swings the lowered tool through where the box is.
    tars::op::PlanDoc doc;
    doc.robot = "puma560";
    // q1 puts the wrist just above the box's top face and the gripper in it.
    const tars::kin::JointVector q0 = kQn, q1 = deg(-10, 0, -100, 0, 45, 0),
                                 q2 = deg(-10, 45, -180, 0, 45, 0);
    doc.points = {{q0, 0.0, 0.5}, {q1, 3.0, 0.5}, {q2, 6.0, 0.5}};
    tars::kin::CollisionChecker cc(robot);
    {
        // The scenario itself, against the true objects: the plan hits the
        // box, and without the box it clears the table, the post and itself.
        tars::SceneGeometry truth_no_box;
        ck_assert(tars::render::load_scene_file(no_box, &truth_no_box, &err));
        const auto with = tars::op::check_plan(doc, robot, cc, all, std::nullopt);
        const auto without = tars::op::check_plan(doc, robot, cc, truth_no_box, std::nullopt);
        ck_assert_msg(!with.ok, "the plan must pass through the true box");
        ck_assert_msg(without.ok, "without the box the plan must be clear: %s",
                      without.summary.c_str());
    }
    uint8_t hit_with = 0, hit_without = 0, seen[2] = {0, 0};
    size_t vox[2] = {0, 0};
    // The box's upper part (lab_objects.yaml's id 33, 0.35-0.57 m high):
    // 10 cm above the table top, so only the box itself can fill it.
    tars::SceneGeometry box_top;
    box_top.boxes.push_back({Eigen::Isometry3d(Eigen::Translation3d(0.86, -0.28, 0.51)),
                             Eigen::Vector3d(0.16, 0.20, 0.12), 33});
    for (int pass = 0; pass < 2; pass++) {
        StaticArm arm(&kQn);
        const std::string objects = pass == 0 ? kObjects : no_box;
        LabEye left("left", arm.name(), objects), right("right", arm.name(), objects);
        tars::depth::StereoRectification r = lab_rect();
        tars::depth::StereoDepth sd(r, {});
        // As the client maps them (--obstacles): the newest three pairs, a
        // voxel counted when seen in two of them.
        tars::depth::VoxelOptions vo;
        vo.min_frames = 2;
        tars::depth::VoxelWindow win(3, vo);
        const tars::SceneGeometry arm_geo = tars::kin::arm_geometry(robot, kQn, 1.0);
        for (uint32_t seq = 1; seq <= 3; seq++) {
            tars::depth::DepthFrame f;
            ck_assert(sd.compute(left.frame(seq), right.frame(seq), &f, &err));
            ck_assert(!win.map() || seq == 3);
            win.add(r, f, &arm_geo);
        }
        ck_assert(win.map());
        const tars::depth::VoxelMap &vm = *win.map();
        vox[pass] = vm.occupied();
        seen[pass] = vm.collides(box_top, 0.0);
        for (const auto &pt : doc.points) {
            Eigen::Vector3d at;
            const uint8_t id = vm.collides(tars::kin::arm_geometry(robot, pt.q, 0.5), 0.01, &at);
            if (id)
                std::printf("test_depth: waypoint at t = %.1f s meets voxel (%.2f, %.2f, %.2f) "
                            "with id %d\n",
                            pt.t, at.x(), at.y(), at.z(), id);
        }
        // The arm where it stands is never its own obstacle.
        ck_assert_int_eq(vm.collides(arm_geo, 0.0), 0);
        auto obstacles = [&](const tars::SceneGeometry &g) { return vm.collides(g, 0.01); };
        tars::op::PlanCheck pc = tars::op::check_plan(doc, robot, cc, {}, std::nullopt, obstacles);
        std::printf("test_depth: voxel map %s the box: %zu voxels, %s where the box stands; "
                    "plan: %s\n",
                    pass == 0 ? "with" : "without", vox[pass], seen[pass] ? "some" : "none",
                    pc.summary.c_str());
        uint8_t flagged = 0;
        for (const auto &s : pc.segments)
            if (!s.ok && s.problem.find("obstacle seen by stereo") != std::string::npos)
                flagged = 1;
        (pass == 0 ? hit_with : hit_without) = flagged;
    }
    unlink(no_box.c_str());
    ck_assert_msg(hit_with, "the box in the path was not flagged");
    ck_assert_msg(seen[0], "the stereo map holds no voxel where the box stands");
    ck_assert_msg(!seen[1], "without the box the stereo map holds voxels where it stood");
    ck_assert_msg(!hit_without, "without the box the plan is flagged: a false obstacle");
}
END_TEST

static Suite *suite()
{
    Suite *s = suite_create("depth");
    TCase *unit = tcase_create("geometry");
    tcase_set_timeout(unit, 120);
    tcase_add_test(unit, ray_casts_hit_primitives_where_geometry_says);
    tcase_add_test(unit, model_depth_in_a_roi_is_the_full_cast_there);
    tcase_add_test(unit, synthetic_rectified_pair_gives_the_known_depth);
    tcase_add_test(unit, depth_from_a_known_disparity_is_f_b_over_d);
    tcase_add_test(unit, left_right_check_keeps_only_consistent_matches);
    tcase_add_test(unit, bad_stereo_calibrations_are_refused);
    suite_add_tcase(s, unit);
    TCase *lab = tcase_create("lab");
    tcase_set_timeout(lab, 300);
    tcase_add_test(lab, lab_truth_depth_is_the_geometry);
    tcase_add_loop_test(lab, lab_depth_and_pointer_against_the_truth, 0, 2);
    tcase_add_test(lab, move_tool_there_puts_the_phantoms_tool_on_the_point);
    tcase_add_loop_test(lab, real_objects_hide_the_phantom_iou_and_stability, 0, 2);
    tcase_add_test(lab, a_box_in_the_plans_path_is_flagged);
    suite_add_tcase(s, lab);
    return s;
}

int main(void)
{
    setvbuf(stdout, nullptr, _IOLBF, 0); // the numbers survive a failing check
    return tars_check_run(suite());
}
