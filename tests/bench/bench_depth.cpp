// bench_depth: the stereo depth pipeline on the filmed lab (640x480 per eye,
// its objects, the arm at qn): cost per pair of rectify + match + left-right
// check + depth in both eyes, per matcher (StereoBM, the default; StereoSGBM
// 3-way; and SGBM with 48 instead of 64 disparities) at the default 320x240;
// the occlusion step per eye; one pointer query; and the depth thread fed at 30 fps for 4 s: how many pairs it computed, how many
// it skipped, and how far behind the newest submitted pair its result ever was (the client waits
// for at least the previous pair's depth, so "behind" is at most 1 by construction; skipped > 0
// means it cannot keep up). Each matcher's median is also given as a share of the 30 fps budget
// (33.3 ms a pair) and as a ratio to a baseline measured in the same
// process (grey + reduce + remap of the pair: the pipeline's own prep);
// one pair into the obstacle voxel map too. Prints one flat JSON object
// (make bench merges them).
#include "depth/depth_worker.hpp"
#include "depth/occlusion.hpp"
#include "depth/pointer.hpp"
#include "depth/rectification.hpp"
#include "depth/stereo_depth.hpp"
#include "depth/voxel_map.hpp"
#include "kin/arm_geometry.hpp"
#include "render/camera_model.hpp"

extern "C" {
#include "lab_scene.h"
#include "truth_ring.h"
}

#include <opencv2/imgproc.hpp>

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

namespace
{

const std::string kLab = TARS_LAB_DIR;

double now_ms()
{
    return std::chrono::duration<double, std::milli>(
               std::chrono::steady_clock::now().time_since_epoch())
        .count();
}

double pct(std::vector<double> v, double p)
{
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, static_cast<size_t>(p * v.size()))];
}

cv::Mat film(const char *eye, const std::string &truth, uint32_t seq)
{
    const std::string calib = kLab + "/" + eye + ".yaml", pose = kLab + "/" + eye + "_pose.yaml",
                      objects = kLab + "/lab_objects.yaml";
    tars_lab_scene_cfg cfg{};
    cfg.calib = calib.c_str();
    cfg.pose = pose.c_str();
    cfg.truth = truth.c_str();
    cfg.scene = objects.c_str();
    cfg.width = 640;
    cfg.height = 480;
    cfg.noise_sigma = 3;
    cfg.seed = 7;
    char err[512];
    tars_lab_scene *s = tars_lab_scene_create(&cfg, err, sizeof err);
    if (!s) {
        std::fprintf(stderr, "bench_depth: %s\n", err);
        std::exit(1);
    }
    cv::Mat rgb(480, 640, CV_8UC3), bgr;
    tars_lab_scene_render(s, 1000, seq, rgb.data);
    tars_lab_scene_destroy(s);
    cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
    return bgr;
}

} // namespace

int main()
{
    const double kDeg = M_PI / 180;
    tars::kin::JointVector qn;
    qn << 0, 45 * kDeg, -180 * kDeg, 0, 45 * kDeg, 0;
    const std::string ring_name = "/tars-bench-depth-" + std::to_string(getpid());
    char err[256];
    tars_truth_ring *ring = tars_truth_ring_create(ring_name.c_str(), err, sizeof err);
    if (!ring) {
        std::fprintf(stderr, "bench_depth: %s\n", err);
        return 1;
    }
    for (int64_t t : {int64_t(1), int64_t(1) << 50}) {
        tars_truth_sample s{};
        s.t_us = t;
        for (int j = 0; j < 6; j++)
            s.q[j] = qn[j];
        tars_truth_ring_write(ring, &s);
    }
    const cv::Mat L = film("left", ring_name, 1), R = film("right", ring_name, 1);
    tars_truth_ring_destroy(ring);

    tars::render::CameraModel cam[2];
    std::string e;
    if (!tars::render::load_camera(kLab + "/left.yaml", kLab + "/left_pose.yaml", &cam[0], &e) ||
        !tars::render::load_camera(kLab + "/right.yaml", kLab + "/right_pose.yaml", &cam[1], &e)) {
        std::fprintf(stderr, "bench_depth: %s\n", e.c_str());
        return 1;
    }
    tars::depth::StereoRectification rect;
    if (!tars::depth::rectify_from_poses(cam[0], cam[1], 0.5, &rect, &e)) {
        std::fprintf(stderr, "bench_depth: %s\n", e.c_str());
        return 1;
    }
    double baseline_ms = 1;
    std::printf("{");
    // The baseline, in this process on this machine now: what the pipeline
    // does to a pair before it matches (grey, reduce, remap both eyes), so
    // the ratios below hold across machines and loads better than ms do.
    {
        std::vector<double> ms;
        cv::Mat g, small, out;
        for (int i = 0; i < 33; i++) {
            const double t0 = now_ms();
            for (const cv::Mat *img : {&L, &R}) {
                cv::cvtColor(*img, g, cv::COLOR_BGR2GRAY);
                cv::resize(g, small, rect.work, 0, 0, cv::INTER_AREA);
                cv::remap(small, out, rect.map1[0], rect.map2[0], cv::INTER_LINEAR);
            }
            if (i >= 3)
                ms.push_back(now_ms() - t0);
        }
        baseline_ms = pct(ms, 0.5);
        std::printf("\"depth_baseline_prep_ms_p50\": %.4f, ", baseline_ms);
    }
    // bm (the default), sgbm; sgbm48: SGBM with 48 disparities instead of 64 (the
    // nearest surface then 0.78 m from the lab's cameras; the lab's nearest
    // object, the post, is 1.0 m away): what a range narrowed to the known
    // workspace saves.
    const char *names[3] = {"bm", "sgbm", "sgbm48"};
    tars::depth::DepthFrame frame;
    for (int m = 0; m < 3; m++) {
        tars::depth::DepthOptions o;
        o.matcher = m == 0 ? tars::depth::Matcher::kBM : tars::depth::Matcher::kSGBM;
        if (m == 2)
            o.num_disparities = 48;
        tars::depth::StereoDepth sd(rect, o);
        std::vector<double> ms;
        for (int i = 0; i < 33; i++) {
            tars::depth::DepthFrame f;
            const double t0 = now_ms();
            sd.compute(L, R, &f, &e);
            if (i >= 3)
                ms.push_back(now_ms() - t0);
            if (m == 0)
                frame = f;
        }
        // Against the 30 fps budget (33.3 ms a pair) and the baseline.
        std::printf("\"depth_pair_ms_%s_p50\": %.3f, \"depth_pair_ms_%s_p90\": %.3f, "
                    "\"depth_pair_%s_budget_share_30fps\": %.3f, \"depth_pair_%s_ratio_baseline\": "
                    "%.2f, ",
                    names[m], pct(ms, 0.5), names[m], pct(ms, 0.9), names[m],
                    pct(ms, 0.5) / (1000.0 / 30), names[m], pct(ms, 0.5) / baseline_ms);
    }
    // Occlusion per eye: the phantom lowered behind the box.
    {
        const auto robot = tars::kin::RobotModel::puma560();
        tars::kin::JointVector qp;
        qp << 0, 20 * kDeg, -160 * kDeg, 0, 80 * kDeg, 0;
        const auto phantom = tars::kin::arm_geometry(robot, qp, 0.5);
        const auto actual = tars::kin::arm_geometry(robot, qn, 0.5);
        tars::depth::Occlusion occ;
        occ.init(cam[0], cam[1], rect.work, {}, &e);
        tars::render::Overlay ov;
        ov.bgra = cv::Mat(480, 640, CV_8UC4, cv::Scalar(10, 20, 30, 128));
        ov.mask = cv::Mat(480, 640, CV_8U, cv::Scalar(3));
        std::vector<double> ms;
        for (int i = 0; i < 33; i++) {
            const double t0 = now_ms();
            occ.update(0, cam[0], phantom, &actual, &frame.z[0], &actual, &L);
            occ.apply(0, &ov);
            if (i >= 3)
                ms.push_back(now_ms() - t0);
        }
        std::printf("\"occlusion_eye_ms_p50\": %.3f, ", pct(ms, 0.5));
    }
    // One pair into the obstacle voxel map (the client's --obstacles), the
    // arm at qn removed.
    {
        const auto robot = tars::kin::RobotModel::puma560();
        const auto arm = tars::kin::arm_geometry(robot, qn, 1.0);
        std::vector<double> ms;
        for (int i = 0; i < 13; i++) {
            tars::depth::VoxelMap vm;
            const double t0 = now_ms();
            vm.add(rect, frame, &arm);
            if (i >= 3)
                ms.push_back(now_ms() - t0);
        }
        std::printf("\"obstacle_map_pair_ms_p50\": %.3f, ", pct(ms, 0.5));
    }
    // One pointer query (on the box).
    {
        std::vector<double> ms;
        tars::depth::PointResult p;
        for (int i = 0; i < 20; i++) {
            const double t0 = now_ms();
            tars::depth::point_at(rect, frame, L, R, 0, cv::Point2d(350, 380), &p, &e);
            ms.push_back(now_ms() - t0);
        }
        std::printf("\"pointer_ms_p50\": %.3f, ", pct(ms, 0.5));
    }
    // The thread at 30 fps for 4 s.
    {
        tars::depth::DepthWorker w(rect, {});
        const double period = 1000.0 / 30;
        const double t0 = now_ms();
        long behind_max = 0;
        const int n = 120;
        for (int i = 0; i < n; i++) {
            while (now_ms() < t0 + i * period)
                std::this_thread::sleep_for(std::chrono::microseconds(200));
            w.submit(L, R, 0, i, nullptr);
            auto d = w.latest();
            if (i > 0)
                behind_max = std::max(behind_max, i - (d ? d->index : -1));
        }
        w.wait_for(n - 1, 2000);
        std::printf("\"depth_worker_30fps_computed\": %ld, \"depth_worker_30fps_skipped\": %ld, "
                    "\"depth_worker_30fps_max_pairs_behind_newest\": %ld",
                    w.computed(), w.skipped(), behind_max);
    }
    std::printf("}\n");
    return 0;
}
