// The emulated lab, filmed (docs/lab_scene.md): the truth ring, the scene
// source's spec keys, and frames read through the real V4L2 API under
// LD_PRELOAD that show the arm where the ground truth says it was at each
// frame's timestamp, registered with the client's overlay.
//
// A fake controller (a thread of the test) writes a known joint trajectory
// into the truth ring at 1 kHz, as tars-puma-emu does with --truth.
extern "C" {
#include "emu_config.h" // plain C, no extern "C" of its own
}
#include "lab_scene.h"
#include "tars_time.h"
#include "truth_ring.h"

#include "kin/arm_geometry.hpp"
#include "kin/forward.hpp"
#include "kin/robot_model.hpp"
#include "render/camera_model.hpp"
#include "render/gl_context.hpp"
#include "render/renderer.hpp"

#include <dlfcn.h>
#include <fcntl.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <atomic>
#include <cerrno>
#include <cstdint>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

// Last: check.h defines a fail() macro that breaks the C++ headers.
#include <check.h>

namespace {

const std::string kLab = TARS_LAB_DIR; // ground-truth calibration of tars-lab
constexpr int W = 640, H = 480;
constexpr int kCodeRows = 16; // the producer's frame code

// Set by main() before the re-exec, so it is the same in every forked test.
std::string truth_name()
{
    const char *pid = getenv("TARS_LAB_SCENE_TEST_PID");
    return std::string("/tars-test-lab-scene-") + (pid ? pid : "0");
}

std::unique_ptr<tars::render::GlContext> gl_context()
{
    std::string err;
    auto ctx = tars::render::make_osmesa_context(W, H, &err);
    ck_assert_msg(ctx, "OSMesa: %s", err.c_str());
    return ctx;
}

// ---- the fake controller ------------------------------------------------

using Trajectory = std::function<tars::kin::JointVector(int64_t t_us)>;

class FakeController {
public:
    explicit FakeController(Trajectory traj) : traj_(std::move(traj))
    {
        char err[300];
        ring_ = tars_truth_ring_create(truth_name().c_str(), err, sizeof err);
        ck_assert_msg(ring_, "%s", err);
        // The trajectory is a function of time, so the samples are written
        // up to kAheadUs ahead of the clock, a millisecond apart: the scene
        // then always finds the truth of a frame's stamp, however late this
        // (ordinary, on a loaded machine starved) thread runs. Written only
        // at the time, a 20 ms stall left the renderer extrapolating pose A
        // past the switch to B, and the test blamed the emulator.
        thread_ = std::thread([this] {
            constexpr int64_t kAheadUs = 100000, kStepUs = 1000;
            int64_t next = tars_mono_us();
            while (!stop_) {
                for (const int64_t until = tars_mono_us() + kAheadUs; next <= until;
                     next += kStepUs) {
                    tars_truth_sample s{};
                    s.t_us = next;
                    tars::kin::JointVector q = traj_(s.t_us);
                    for (int j = 0; j < 6; j++)
                        s.q[j] = q[j];
                    s.gripper = 0.5;
                    tars_truth_ring_write(ring_, &s);
                }
                timespec ts{0, 1000000};
                nanosleep(&ts, nullptr);
            }
        });
    }
    ~FakeController()
    {
        stop_ = true;
        thread_.join();
        tars_truth_ring_destroy(ring_);
    }

private:
    Trajectory traj_;
    tars_truth_ring *ring_ = nullptr;
    std::atomic<bool> stop_{false};
    std::thread thread_;
};

// ---- a V4L2 capture, as the server does it ------------------------------

struct Frame {
    cv::Mat rgb; // CV_8UC3, R G B order as the device gives it
    int64_t t_us;
    uint32_t sequence;
};

class Capture {
public:
    explicit Capture(const char *path)
    {
        fd_ = open(path, O_RDWR | O_NONBLOCK);
        ck_assert_msg(fd_ >= 0, "open %s: %s", path, strerror(errno));
        v4l2_format f{};
        f.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        f.fmt.pix.width = W;
        f.fmt.pix.height = H;
        f.fmt.pix.pixelformat = V4L2_PIX_FMT_RGB24;
        ck_assert_int_eq(ioctl(fd_, VIDIOC_S_FMT, &f), 0);
        ck_assert_uint_eq(f.fmt.pix.pixelformat, V4L2_PIX_FMT_RGB24);
        v4l2_requestbuffers rb{};
        rb.count = 4;
        rb.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        rb.memory = V4L2_MEMORY_MMAP;
        ck_assert_int_eq(ioctl(fd_, VIDIOC_REQBUFS, &rb), 0);
        for (unsigned i = 0; i < rb.count; i++) {
            v4l2_buffer b{};
            b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
            b.memory = V4L2_MEMORY_MMAP;
            b.index = i;
            ck_assert_int_eq(ioctl(fd_, VIDIOC_QUERYBUF, &b), 0);
            void *p = mmap(nullptr, b.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, b.m.offset);
            ck_assert(p != MAP_FAILED);
            maps_.push_back({p, b.length});
            ck_assert_int_eq(ioctl(fd_, VIDIOC_QBUF, &b), 0);
        }
        int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        ck_assert_int_eq(ioctl(fd_, VIDIOC_STREAMON, &type), 0);
    }
    ~Capture()
    {
        for (auto &m : maps_)
            munmap(m.first, m.second);
        close(fd_);
    }
    Frame next()
    {
        pollfd p{fd_, POLLIN, 0};
        // Generous: the first frame waits for the room to be built (~0.7 s
        // optimised, many times that in the -O0 sanitizer build).
        ck_assert_msg(poll(&p, 1, 30000) == 1, "no frame within 30 s");
        v4l2_buffer b{};
        b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
        b.memory = V4L2_MEMORY_MMAP;
        ck_assert_int_eq(ioctl(fd_, VIDIOC_DQBUF, &b), 0);
        ck_assert(!(b.flags & V4L2_BUF_FLAG_ERROR));
        Frame f;
        f.rgb = cv::Mat(H, W, CV_8UC3, maps_[b.index].first).clone();
        f.t_us = static_cast<int64_t>(b.timestamp.tv_sec) * 1000000 + b.timestamp.tv_usec;
        f.sequence = b.sequence;
        ck_assert_int_eq(ioctl(fd_, VIDIOC_QBUF, &b), 0);
        return f;
    }

private:
    int fd_ = -1;
    std::vector<std::pair<void *, size_t>> maps_;
};

// ---- what the overlay would draw -----------------------------------------

tars::render::CameraModel camera(const char *eye)
{
    tars::render::CameraModel cam;
    std::string err;
    ck_assert_msg(tars::render::load_camera(kLab + "/" + eye + ".yaml",
                                            kLab + "/" + eye + "_pose.yaml", &cam, &err),
                  "%s", err.c_str());
    return cam;
}

// The client's view of the arm at q: the renderer's mask (any style).
cv::Mat overlay_mask(tars::render::Renderer &r, const tars::render::CameraModel &cam,
                     const tars::kin::JointVector &q)
{
    tars::SceneGeometry g = tars::kin::arm_geometry(tars::kin::RobotModel::puma560(), q, 0.5);
    tars::render::Overlay ov;
    std::string err;
    ck_assert_msg(r.draw(cam, g, tars::render::DrawStyle::actual(), &ov, &err), "%s", err.c_str());
    cv::Mat m = ov.mask > 0;
    m.rowRange(0, kCodeRows + 1).setTo(0);
    return m;
}

cv::Point2d project(const tars::render::CameraModel &cam, const Eigen::Vector3d &p_base)
{
    Eigen::Matrix3d R = cam.T_camera_base.linear();
    cv::Mat Rm(3, 3, CV_64F), rvec, tvec(3, 1, CV_64F), K(3, 3, CV_64F), D(1, 5, CV_64F);
    for (int i = 0; i < 3; i++) {
        tvec.at<double>(i) = cam.T_camera_base.translation()[i];
        for (int j = 0; j < 3; j++) {
            Rm.at<double>(i, j) = R(i, j);
            K.at<double>(i, j) = cam.K(i, j);
        }
    }
    for (int i = 0; i < 5; i++)
        D.at<double>(i) = cam.dist[i];
    cv::Rodrigues(Rm, rvec);
    std::vector<cv::Point3d> in{{p_base.x(), p_base.y(), p_base.z()}};
    std::vector<cv::Point2d> out;
    cv::projectPoints(in, rvec, tvec, K, D, out);
    return out[0];
}

cv::Point2d wrist_pixel(const tars::render::CameraModel &cam, const tars::kin::JointVector &q)
{
    auto frames = tars::kin::link_frames(tars::kin::RobotModel::puma560(), q);
    return project(cam, frames[4].translation());
}

// The filmed arm: steel grey is the only low-chroma thing in the room. A
// 3x3 blur first, so sensor noise does not speckle the silhouette.
cv::Mat segment_arm(const cv::Mat &rgb)
{
    cv::Mat blur;
    cv::blur(rgb, blur, cv::Size(3, 3));
    cv::Mat m(rgb.size(), CV_8U, cv::Scalar(0));
    // Row kCodeRows is blurred with the black and white code cells above it.
    for (int v = kCodeRows + 1; v < rgb.rows; v++)
        for (int u = 0; u < rgb.cols; u++) {
            const cv::Vec3b &p = blur.at<cv::Vec3b>(v, u);
            int mx = std::max({p[0], p[1], p[2]}), mn = std::min({p[0], p[1], p[2]});
            m.at<uint8_t>(v, u) = (mx - mn < 22 && mx > 30) ? 255 : 0;
        }
    return m;
}

double iou(const cv::Mat &a, const cv::Mat &b)
{
    double i = cv::countNonZero(a & b), u = cv::countNonZero(a | b);
    return u > 0 ? i / u : 0.0;
}

cv::Point2d centroid(const cv::Mat &m)
{
    cv::Moments mo = cv::moments(m, true);
    return {mo.m10 / mo.m00, mo.m01 / mo.m00};
}

// TARS_LAB_SCENE_TEST_DUMP=DIR writes the frames looked at as PNGs (BGR).
void dump(const Frame &f, const char *what)
{
    const char *dir = getenv("TARS_LAB_SCENE_TEST_DUMP");
    if (!dir)
        return;
    cv::Mat bgr;
    cv::cvtColor(f.rgb, bgr, cv::COLOR_RGB2BGR);
    cv::imwrite(std::string(dir) + "/" + what + "_" + std::to_string(f.sequence) + ".png", bgr);
}

bool is_arm(const cv::Mat &seg, cv::Point2d p)
{
    return seg.at<uint8_t>(static_cast<int>(std::lround(p.y)), static_cast<int>(std::lround(p.x))) != 0;
}

tars::kin::JointVector joints(double a, double b, double c, double d, double e, double f)
{
    tars::kin::JointVector q;
    q << a, b, c, d, e, f;
    return q;
}

} // namespace

// ---- the truth ring ---------------------------------------------------------

START_TEST(truth_ring_interpolates_and_says_when_it_cannot)
{
    std::string name = truth_name() + "-unit";
    char err[300];
    tars_truth_ring *w = tars_truth_ring_create(name.c_str(), err, sizeof err);
    ck_assert_msg(w, "%s", err);
    tars_truth_ring *r = tars_truth_ring_open(name.c_str(), err, sizeof err);
    ck_assert_msg(r, "%s", err);
    tars_truth_sample s{};
    ck_assert_int_eq(tars_truth_ring_at(r, 100, &s), -ENODATA);
    // Samples every 1000 us, q1 = t / 1e6 rad, more than a ring lap.
    for (int64_t k = 0; k < 2 * TARS_TRUTH_RING_SLOTS; k++) {
        tars_truth_sample in{};
        in.t_us = 1000 * k;
        in.q[0] = static_cast<double>(in.t_us) * 1e-6;
        in.gripper = 1.0;
        ck_assert_int_eq(tars_truth_ring_write(w, &in), 0);
    }
    const int64_t last = 1000 * (2 * TARS_TRUTH_RING_SLOTS - 1);
    ck_assert_int_eq(tars_truth_ring_at(r, last - 2500, &s), 0);
    ck_assert_double_eq_tol(s.q[0], (last - 2500) * 1e-6, 1e-9);
    ck_assert_int_eq(s.t_us, last - 2500);
    ck_assert_int_eq(tars_truth_ring_at(r, last + 10, &s), -EAGAIN);
    ck_assert_int_eq(s.t_us, last);
    ck_assert_int_eq(tars_truth_ring_at(r, 5000, &s), -ERANGE); // overwritten long ago
    ck_assert_int_gt(s.t_us, 5000);
    tars_truth_sample old{};
    old.t_us = last - 1;
    ck_assert_int_eq(tars_truth_ring_write(w, &old), -EINVAL); // time never runs back
    tars_truth_ring_destroy(r);
    tars_truth_ring_destroy(w);
    // The writer unlinks its name; a reader is told what is missing.
    ck_assert_ptr_null(tars_truth_ring_open(name.c_str(), err, sizeof err));
    ck_assert_msg(strstr(err, name.c_str()) && strstr(err, "no such ring"), "%s", err);
    ck_assert_ptr_null(tars_truth_ring_open("no-slash", err, sizeof err));
    ck_assert_msg(strstr(err, "no-slash"), "%s", err);
}
END_TEST

// ---- spec keys --------------------------------------------------------------

START_TEST(scene_spec_keys_are_checked)
{
    emu_dev_cfg d;
    char err[300];
    const std::string ok = "/dev/video9?source=scene&calib=/a.yaml&pose=/b.yaml&truth=/t&noise=2.5";
    ck_assert_int_eq(emu_config_parse_spec(ok.c_str(), ok.size(), 0, &d, err, sizeof err), 0);
    ck_assert_str_eq(d.source, "scene");
    ck_assert_str_eq(d.calib, "/a.yaml");
    ck_assert_str_eq(d.truth, "/t");
    ck_assert_double_eq_tol(d.noise, 2.5, 1e-9);
    struct {
        const char *spec, *want;
    } bad[] = {
        {"/dev/video9?source=scene&calib=/a.yaml&truth=/t", "key \"pose\": needed by source=scene"},
        {"/dev/video9?calib=/a.yaml", "key \"calib\": only with source=scene"},
        {"/dev/video9?source=scene&calib=a.yaml&pose=/b&truth=/t", "key \"calib\": expected"},
        {"/dev/video9?source=scene&calib=/a&pose=/b&truth=/t/x", "key \"truth\": expected"},
        {"/dev/video9?source=scene&calib=/a&pose=/b&truth=/t&noise=loud", "key \"noise\": expected"},
        {"/dev/video9?source=scene&calib=/a&pose=/b&truth=/t&noise=51", "key \"noise\": expected"},
    };
    for (const auto &b : bad) {
        ck_assert_int_eq(emu_config_parse_spec(b.spec, strlen(b.spec), 0, &d, err, sizeof err),
                         -EINVAL);
        ck_assert_msg(strstr(err, b.want), "%s: got \"%s\"", b.spec, err);
    }
}
END_TEST

// ---- frames through V4L2 --------------------------------------------------

// Pose A until t_switch, then pose B: each frame shows the pose of its own
// timestamp, so frames stamped just after the switch already show B.
START_TEST(frames_show_the_pose_at_their_timestamp)
{
    const tars::kin::JointVector qa = joints(-0.6, -0.4, 0.3, 0.0, 0.5, 0.0);
    const tars::kin::JointVector qb = joints(0.8, -0.4, 0.3, 0.0, 0.5, 0.0);
    // The switch is set once the stream runs (its start loads the plugin
    // and precomputes the room, which takes a while on a loaded machine).
    std::atomic<int64_t> t_switch{INT64_MAX};
    FakeController ctl([&](int64_t t) { return t < t_switch.load() ? qa : qb; });
    const tars::render::CameraModel cam = camera("left");
    tars::render::Renderer r(gl_context());
    const cv::Mat mask_a = overlay_mask(r, cam, qa), mask_b = overlay_mask(r, cam, qb);
    const cv::Point2d wa = wrist_pixel(cam, qa), wb = wrist_pixel(cam, qb);
    const cv::Point2d far(30, 450); // floor, bottom left
    // The test means something only if the two poses are apart on screen.
    ck_assert(is_arm(mask_a, wa) && !is_arm(mask_b, wa));
    ck_assert(is_arm(mask_b, wb) && !is_arm(mask_a, wb));
    ck_assert(!is_arm(mask_a, far) && !is_arm(mask_b, far));

    Capture c("/dev/video40");
    // Half a period off the frame grid: a frame stamped exactly at the step
    // would rightly show the interpolation between the poses.
    // And well ahead of what the fake controller has already written (it
    // runs up to 100 ms ahead of the clock): whole periods later if the
    // capture was late.
    int64_t base = c.next().t_us;
    while (base + 316667 < tars_mono_us() + 200000)
        base += 333333;
    t_switch = base + 316667;
    int seen_a = 0, seen_b = 0;
    for (int i = 0; i < 45 && (seen_b < 5 || seen_a < 5); i++) {
        Frame f = c.next();
        dump(f, "step");
        cv::Mat seg = segment_arm(f.rgb);
        bool is_a = f.t_us < t_switch;
        (is_a ? seen_a : seen_b)++;
        ck_assert_msg(is_arm(seg, is_a ? wa : wb) && !is_arm(seg, is_a ? wb : wa),
                      "frame %u at %+lld us from the switch: the arm is not where pose %s puts "
                      "its wrist (%.1f, %.1f)",
                      f.sequence, static_cast<long long>(f.t_us - t_switch), is_a ? "A" : "B",
                      (is_a ? wa : wb).x, (is_a ? wa : wb).y);
        ck_assert_msg(!is_arm(seg, far), "frame %u: background pixel is grey", f.sequence);
    }
    ck_assert_int_ge(seen_a, 5);
    ck_assert_int_ge(seen_b, 5);
}
END_TEST

// The arm swings; every frame matches the overlay at its own timestamp
// better than at the timestamps of its neighbours (one period earlier or
// later): a picture that lagged its stamp would match the earlier one.
START_TEST(moving_arm_matches_its_stamp_not_its_neighbours)
{
    // The swing starts 200 ms after the first frame came (past what the
    // fake controller has written ahead), so the frames judged are those of its
    // first second however late a loaded machine starts the capture: later
    // on, the arm turns towards the camera and neighbouring frames look alike.
    std::atomic<int64_t> t0{INT64_MAX};
    auto traj = [&t0](int64_t t) {
        double s = t < t0.load() ? 0.0 : static_cast<double>(t - t0.load()) * 1e-6;
        // Constant speed (0.7 rad/s at the base, about 9 px per frame at
        // the wrist): no turning point where neighbours look alike.
        return joints(-0.7 + 0.7 * s, -0.4, 0.3, 0.0, 0.5, 0.0);
    };
    FakeController ctl(traj);
    const tars::render::CameraModel cam = camera("right");
    tars::render::Renderer r(gl_context());
    Capture c("/dev/video41");
    const int64_t period = 33333;
    c.next();                        // the stream runs
    t0 = tars_mono_us() + 200000; // beyond the 100 ms already written ahead
    int judged = 0;
    for (int i = 0; i < 150 && judged < 10; i++) {
        Frame f = c.next();
        if (f.t_us < t0.load() + period)
            continue; // not yet moving on both sides of the stamp
        judged++;
        cv::Mat seg = segment_arm(f.rgb);
        double now = iou(seg, overlay_mask(r, cam, traj(f.t_us)));
        double before = iou(seg, overlay_mask(r, cam, traj(f.t_us - period)));
        double after = iou(seg, overlay_mask(r, cam, traj(f.t_us + period)));
        std::printf("test_lab_scene: moving frame %u (%.2f s into the swing): IoU at stamp %.3f, "
                    "-1 period %.3f, +1 period %.3f\n",
                    f.sequence, (f.t_us - t0.load()) * 1e-6, now, before, after);
        ck_assert_msg(now > 0.85 && now > before && now > after,
                      "frame %u: IoU %.3f at its stamp, %.3f one period before, %.3f after",
                      f.sequence, now, before, after);
    }
    ck_assert_int_eq(judged, 10);
}
END_TEST

// Registration of the overlay on the filmed arm, both eyes, arm static.
START_TEST(overlay_registers_on_the_filmed_arm)
{
    const tars::kin::JointVector q = joints(0.3, -0.6, 0.5, 0.4, 0.7, 0.2);
    FakeController ctl([&](int64_t) { return q; });
    const char *eyes[] = {"left", "right"};
    const char *dev[] = {"/dev/video40", "/dev/video41"};
    for (int e = 0; e < 2; e++) {
        const tars::render::CameraModel cam = camera(eyes[e]);
        tars::render::Renderer r(gl_context());
        cv::Mat want = overlay_mask(r, cam, q);
        Capture c(dev[e]);
        Frame f = c.next();
        f = c.next();
        dump(f, eyes[e]);
        cv::Mat seg = segment_arm(f.rgb);
        double j = iou(seg, want);
        cv::Point2d d = centroid(seg) - centroid(want);
        std::printf("test_lab_scene: %s eye: silhouette IoU %.4f, centroid offset (%.2f, %.2f) "
                    "px, %d arm px filmed, %d in the overlay\n",
                    eyes[e], j, d.x, d.y, cv::countNonZero(seg), cv::countNonZero(want));
        ck_assert_msg(j > 0.85, "%s eye: IoU %.3f", eyes[e], j);
        ck_assert_msg(std::hypot(d.x, d.y) < 1.5, "%s eye: centroid off by (%.2f, %.2f) px",
                      eyes[e], d.x, d.y);
    }
}
END_TEST

// Scene objects are filmed (painted, not grey) where their centre projects;
// without a truth ring the room is filmed without the arm.
START_TEST(scene_objects_are_filmed_and_no_ring_means_no_arm)
{
    const tars::render::CameraModel cam = camera("left");
    Capture c("/dev/video42"); // scene=lab_objects.yaml, truth ring never written
    Frame f = c.next();
    dump(f, "objects");
    cv::Point2d sphere = project(cam, Eigen::Vector3d(0.55, -0.45, 0.35));
    cv::Vec3b p = f.rgb.at<cv::Vec3b>(static_cast<int>(sphere.y), static_cast<int>(sphere.x));
    ck_assert_msg(p[0] > p[1] + 60 && p[0] > p[2] + 60, "sphere pixel (%.0f, %.0f) is %d,%d,%d",
                  sphere.x, sphere.y, p[0], p[1], p[2]);
    cv::Mat seg = segment_arm(f.rgb);
    cv::Rect where = cv::boundingRect(seg);
    ck_assert_msg(cv::countNonZero(seg) < 200, "%d grey pixels without an arm, in %dx%d+%d+%d",
                  cv::countNonZero(seg), where.width, where.height, where.x, where.y);
}
END_TEST

static Suite *suite()
{
    Suite *s = suite_create("lab_scene");
    TCase *unit = tcase_create("unit");
    tcase_add_test(unit, truth_ring_interpolates_and_says_when_it_cannot);
    tcase_add_test(unit, scene_spec_keys_are_checked);
    suite_add_tcase(s, unit);
    TCase *film = tcase_create("film");
    tcase_set_timeout(film, 120);
    tcase_add_test(film, frames_show_the_pose_at_their_timestamp);
    tcase_add_test(film, moving_arm_matches_its_stamp_not_its_neighbours);
    tcase_add_test(film, overlay_registers_on_the_filmed_arm);
    tcase_add_test(film, scene_objects_are_filmed_and_no_ring_means_no_arm);
    suite_add_tcase(s, film);
    return s;
}

// Preloads the emulator and re-executes, as test_v4l2emu does. The truth
// ring's name carries this (parent) process's pid, so parallel runs differ.
static void reexec_with_emulator(char **argv)
{
    if (getenv("TARS_LAB_SCENE_TEST_REEXEC")) {
        std::fprintf(stderr, "test_lab_scene: %s was not preloaded\n", TARS_V4L2EMU_SO);
        std::exit(1);
    }
    std::string pid = std::to_string(getpid());
    std::string common = "width=640&height=480&fps=30&formats=RGB24&source=scene&noise=3&seed=7";
    std::string truth = "&truth=/tars-test-lab-scene-" + pid;
    std::string specs;
    const char *eyes[] = {"left", "right"};
    for (int e = 0; e < 2; e++)
        specs += "/dev/video4" + std::to_string(e) + "?" + common + "&name=" + eyes[e] +
                 "&calib=" + kLab + "/" + eyes[e] + ".yaml&pose=" + kLab + "/" + eyes[e] +
                 "_pose.yaml" + truth + ";";
    specs += "/dev/video42?" + common + "&calib=" + kLab + "/left.yaml&pose=" + kLab +
             "/left_pose.yaml&truth=/tars-test-lab-scene-none-" + pid +
             "&scene=" + TARS_TEST_DATA "/scenes/lab_objects.yaml";
    const char *old = getenv("LD_PRELOAD");
    std::string pre = std::string(TARS_V4L2EMU_SO) + (old && *old ? std::string(":") + old : "");
    setenv("LD_PRELOAD", pre.c_str(), 1);
    setenv("TARS_V4L2EMU", specs.c_str(), 1);
    unsetenv("TARS_V4L2EMU_CONFIG");
    setenv("TARS_V4L2EMU_SCOPE", ("test_lab_scene-" + pid).c_str(), 1);
    setenv("TARS_LAB_SCENE_TEST_REEXEC", "1", 1);
    setenv("TARS_LAB_SCENE_TEST_PID", pid.c_str(), 1);
    execv("/proc/self/exe", argv);
    std::fprintf(stderr, "test_lab_scene: exec /proc/self/exe: %s\n", strerror(errno));
    std::exit(1);
}

int main(int, char **argv)
{
    if (!dlsym(RTLD_DEFAULT, "tars_v4l2emu_version"))
        reexec_with_emulator(argv);
    close(open("/dev/null", O_RDONLY)); // parse the configuration before Check forks
    SRunner *sr = srunner_create(suite());
    srunner_run_all(sr, CK_NORMAL);
    int failed = srunner_ntests_failed(sr);
    srunner_free(sr);
    return failed ? 1 : 0;
}
