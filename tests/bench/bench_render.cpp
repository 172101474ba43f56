// bench_render: render + composite one 640x480 stereo pair (both eyes) of
// the PUMA at a fixed pose, per segment count and mode. Median over many
// pairs, after warm-up (first-use map and display-list builds excluded, as
// in the client's steady state). Baseline in the same run: the empty-scene
// pair (clear + read back + warp + composite), reported as a ratio.
// Prints one flat JSON object on stdout.
#include "kin/arm_geometry.hpp"
#include "kin/robot_model.hpp"
#include "render/camera_model.hpp"
#include "render/renderer.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#ifndef TARS_TEST_DATA
#error "TARS_TEST_DATA must name tests/data"
#endif

using namespace tars::render;

namespace {

double now_ms()
{
    return std::chrono::duration<double, std::milli>(
               std::chrono::steady_clock::now().time_since_epoch())
        .count();
}

struct Eye {
    CameraModel cam;
    std::unique_ptr<Renderer> r;
    Overlay ov;
    cv::Mat frame;
};

double median_pair_ms(std::vector<Eye> &eyes, const std::vector<DrawItem> &items, int n)
{
    std::vector<double> t;
    std::string err;
    for (int i = 0; i < n + 5; ++i) {
        double t0 = now_ms();
        for (Eye &e : eyes) {
            if (!e.r->draw(e.cam, items, &e.ov, &err) || !composite(e.frame, e.ov, &err)) {
                std::fprintf(stderr, "bench_render: %s\n", err.c_str());
                std::exit(1);
            }
        }
        if (i >= 5) // warm-up
            t.push_back(now_ms() - t0);
    }
    std::nth_element(t.begin(), t.begin() + t.size() / 2, t.end());
    return t[t.size() / 2];
}

} // namespace

int main(int argc, char **argv)
{
    int n = 200;
    for (int i = 1; i < argc; ++i) {
        if (!std::strcmp(argv[i], "--help")) {
            std::printf("usage: bench_render [--pairs N]\n"
                        "Median ms to render + composite one 640x480 stereo pair; JSON on stdout.\n");
            return 0;
        }
        if (!std::strcmp(argv[i], "--pairs") && i + 1 < argc)
            n = std::max(10, std::atoi(argv[++i]));
    }
    const std::string dir = std::string(TARS_TEST_DATA) + "/cameras/";
    std::vector<Eye> eyes(2);
    std::string err;
    // Two distorted cameras (the skew fixture stands in for the right eye).
    const char *infos[2] = {"left.yaml", "skew.yaml"};
    for (int k = 0; k < 2; ++k) {
        if (!load_camera(dir + infos[k], dir + "left_pose.yaml", &eyes[k].cam, &err)) {
            std::fprintf(stderr, "bench_render: %s\n", err.c_str());
            return 1;
        }
        auto ctx = make_osmesa_context(640, 480, &err);
        if (!ctx) {
            std::fprintf(stderr, "bench_render: %s\n", err.c_str());
            return 1;
        }
        eyes[k].r = std::make_unique<Renderer>(std::move(ctx));
        eyes[k].frame = cv::Mat(480, 640, CV_8UC3, cv::Scalar(90, 110, 130));
    }
    auto model = tars::kin::RobotModel::puma560();
    tars::kin::JointVector q;
    q << 0.3, 0.5, -0.4, 0.2, 0.6, 0.1;
    const tars::SceneGeometry arm = tars::kin::arm_geometry(model, q, 0.5);
    const tars::SceneGeometry empty;

    const double base = median_pair_ms(eyes, {{&empty, DrawStyle::actual()}}, n);
    std::printf("{\"render_pair_ms_empty_baseline\": %.4f", base);
    for (const char *mode : {"solid", "wire"}) {
        for (int seg : {8, 50, 100}) {
            DrawStyle st = DrawStyle::actual();
            st.segments = seg;
            st.mode = std::strcmp(mode, "wire") ? DrawMode::Solid : DrawMode::Wire;
            double ms = median_pair_ms(eyes, {{&arm, st}}, n);
            std::printf(", \"render_pair_ms_seg%d_%s\": %.4f, \"render_pair_ratio_seg%d_%s\": %.3f",
                        seg, mode, ms, seg, mode, ms / base);
        }
    }
    // The client's case: actual arm + phantom in one overlay per eye.
    tars::kin::JointVector q2 = q;
    q2[1] += 0.3;
    const tars::SceneGeometry phantom = tars::kin::arm_geometry(model, q2, 0.2);
    double both = median_pair_ms(eyes, {{&arm, DrawStyle::actual()}, {&phantom, DrawStyle::phantom()}}, n);
    std::printf(", \"render_pair_ms_actual_phantom_seg50_solid\": %.4f", both);
    std::printf(", \"render_pairs_per_s_seg50_solid\": %.1f}\n",
                1000.0 / median_pair_ms(eyes, {{&arm, DrawStyle::actual()}}, n));
    return 0;
}
