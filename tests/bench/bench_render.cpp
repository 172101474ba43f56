// bench_render: render + composite one 640x480 stereo pair (both eyes) of
// the PUMA at a fixed pose, per segment count and mode (thesis Table 5.2:
// 8/50/100 segments x solid/wire, exactly that many facets;
// seg50_solid_adaptive is the client's default, as many as a 0.25 px
// silhouette needs). Median over many pairs, after warm-up (first-use map
// and display-list builds excluded, as in the client's steady state).
// Baselines in the same run: the empty-scene pair and the GL floor (a 1 cm
// sphere); ratios are against the GL floor. Per stage medians (clear, GL
// submit, rasterize + read back, warp, composite) say where the time goes;
// render_context_bytes is the resident-memory growth of creating one
// context + Renderer and drawing a first frame (maps, meshes, scratch).
// Both eyes share one Renderer, as in the client;
// seg50_solid_context_per_eye is the one-context-per-eye case. Prints one
// flat JSON object of numbers (make bench merges them).
#include "kin/arm_geometry.hpp"
#include "kin/robot_model.hpp"
#include "render/camera_model.hpp"
#include "render/renderer.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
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

// CPU time of the whole process (all threads, llvmpipe's included): less
// sensitive than wall time to other jobs on a shared machine.
double cpu_ms()
{
    timespec ts{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec / 1e6;
}

// Resident set size in bytes, from /proc/self/statm.
long rss_bytes()
{
    FILE *f = std::fopen("/proc/self/statm", "r");
    if (!f)
        return -1;
    long size = 0, rss = -1;
    if (std::fscanf(f, "%ld %ld", &size, &rss) != 2)
        rss = -1;
    std::fclose(f);
    return rss < 0 ? -1 : rss * 4096L;
}

struct Eye {
    CameraModel cam;
    Renderer *r = nullptr; // shared by both eyes, or one each
    Overlay ov;
    cv::Mat frame;
};

struct Result {
    double pair_ms, cpu_ms, clear, gl, read, warp, comp;
    cv::Rect src, roi; // left eye's pinhole box and output ROI
};

double median(std::vector<double> v)
{
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
}

std::unique_ptr<Renderer> make_renderer(const std::string &backend, std::string *err)
{
    auto ctx = make_gl_context(backend, 640, 480, err);
    if (!ctx)
        return nullptr;
    return std::make_unique<Renderer>(std::move(ctx));
}

// With `alt`, pairs alternate between items and *alt (an arm that moves
// every pair, so the vertex cache cannot serve the links that moved).
Result run(std::vector<Eye> &eyes, const std::vector<DrawItem> &items, int n,
           const std::vector<DrawItem> *alt = nullptr)
{
    std::vector<double> t, c, st[5];
    Result res{};
    std::string err;
    for (int i = 0; i < n + 5; ++i) {
        double t0 = now_ms(), c0 = cpu_ms();
        double s[5] = {0, 0, 0, 0, 0};
        const std::vector<DrawItem> &now = (alt && (i & 1)) ? *alt : items;
        for (Eye &e : eyes) {
            if (!e.r->draw(e.cam, now, &e.ov, &err)) {
                std::fprintf(stderr, "bench_render: %s\n", err.c_str());
                std::exit(1);
            }
            double tc = now_ms();
            if (!composite(e.frame, e.ov, &err)) {
                std::fprintf(stderr, "bench_render: %s\n", err.c_str());
                std::exit(1);
            }
            const FrameStats &fs = e.r->last_stats();
            s[0] += fs.clear_ms;
            s[1] += fs.gl_ms;
            s[2] += fs.read_ms;
            s[3] += fs.warp_ms;
            s[4] += now_ms() - tc;
        }
        if (i >= 5) { // warm-up
            t.push_back(now_ms() - t0);
            c.push_back(cpu_ms() - c0);
            for (int k = 0; k < 5; ++k)
                st[k].push_back(s[k]);
        }
    }
    res.pair_ms = median(t);
    res.cpu_ms = median(c);
    res.clear = median(st[0]);
    res.gl = median(st[1]);
    res.read = median(st[2]);
    res.warp = median(st[3]);
    res.comp = median(st[4]);
    res.src = eyes[0].r->last_stats().src;
    res.roi = eyes[0].r->last_stats().roi;
    return res;
}

void print(const char *name, const Result &r, double base)
{
    std::printf(", \"render_pair_ms_%s\": %.4f, \"render_pair_ratio_%s\": %.3f"
                ", \"render_pair_cpu_ms_%s\": %.4f",
                name, r.pair_ms, name, base > 0 ? r.pair_ms / base : 0.0, name, r.cpu_ms);
    const double stage[5] = {r.clear, r.gl, r.read, r.warp, r.comp};
    const char *stage_name[5] = {"clear", "gl", "read", "warp", "composite"};
    for (int k = 0; k < 5; ++k)
        std::printf(", \"render_stage_ms_%s_%s\": %.4f", name, stage_name[k], stage[k]);
    std::printf(", \"render_src_px_%s\": %d, \"render_roi_px_%s\": %d", name,
                r.src.width * r.src.height, name, r.roi.width * r.roi.height);
}

} // namespace

int main(int argc, char **argv)
{
    int n = 200;
    std::string backend = "osmesa";
    for (int i = 1; i < argc; ++i) {
        if (!std::strcmp(argv[i], "--help")) {
            std::printf("usage: bench_render [--pairs N] [--gl osmesa|egl|auto]\n"
                        "Median ms to render + composite one 640x480 stereo pair, per stage;\n"
                        "JSON on stdout. LP_NUM_THREADS sets llvmpipe's rasterizer threads\n"
                        "(tars_render defaults it to 0, the calling thread, if unset).\n");
            return 0;
        }
        if (!std::strcmp(argv[i], "--pairs") && i + 1 < argc) {
            n = std::max(10, std::atoi(argv[++i]));
        } else if (!std::strcmp(argv[i], "--gl") && i + 1 < argc) {
            backend = argv[++i];
        } else {
            std::fprintf(stderr, "bench_render: unknown argument '%s' (see --help)\n", argv[i]);
            return 2;
        }
    }
    const std::string dir = std::string(TARS_TEST_DATA) + "/cameras/";
    std::vector<Eye> eyes(2);
    std::string err;
    auto model = tars::kin::RobotModel::puma560();
    tars::kin::JointVector q;
    q << 0.3, 0.5, -0.4, 0.2, 0.6, 0.1;
    const tars::SceneGeometry arm = tars::kin::arm_geometry(model, q, 0.5);
    const tars::SceneGeometry empty;
    // Two distorted cameras (the skew fixture stands in for the right eye).
    const char *infos[2] = {"left.yaml", "skew.yaml"};
    for (int k = 0; k < 2; ++k) {
        if (!load_camera(dir + infos[k], dir + "left_pose.yaml", &eyes[k].cam, &err)) {
            std::fprintf(stderr, "bench_render: %s\n", err.c_str());
            return 1;
        }
        eyes[k].frame = cv::Mat(480, 640, CV_8UC3, cv::Scalar(90, 110, 130));
    }
    // Memory of one context + Renderer, warm (first frame drawn: distortion
    // map, meshes, driver buffers). Measured for a second context: the first
    // one also pays the driver's one-time setup (LLVM, shader cache).
    std::vector<std::unique_ptr<Renderer>> renderers;
    long rss_delta = 0;
    for (int k = 0; k < 3; ++k) {
        const long rss0 = rss_bytes();
        renderers.push_back(make_renderer(backend, &err));
        Overlay ov;
        if (!renderers.back() ||
            !renderers.back()->draw(eyes[k % 2].cam, arm, DrawStyle::actual(), &ov, &err)) {
            std::fprintf(stderr, "bench_render: %s\n", err.c_str());
            return 1;
        }
        if (k == 1)
            rss_delta = rss_bytes() - rss0;
    }
    // The client's configuration: one Renderer (one GL context) for both
    // eyes. renderers[1] and [2] give the one-context-per-eye comparison.
    eyes[0].r = eyes[1].r = renderers[0].get();

    // make bench wants numbers only: the backend and thread count go to stderr.
    const char *lp = std::getenv("LP_NUM_THREADS");
    std::fprintf(stderr, "bench_render: %s, LP_NUM_THREADS=%s\n",
                 eyes[0].r->context().describe().c_str(), lp ? lp : "(default)");
    std::printf("{\"render_context_bytes\": %ld", rss_delta);
    std::printf(", \"render_lp_num_threads\": %d", lp ? std::atoi(lp) : -1);
    // Baselines. The empty scene costs almost nothing (no GL round trip at
    // all: it only clears the previous ROI), so ratios are taken against the
    // GL floor instead: one 1 cm sphere per eye, i.e. clear + draw + read
    // back + warp + composite of a tiny box.
    const Result empty_base = run(eyes, {{&empty, DrawStyle::actual()}}, n);
    std::printf(", \"render_pair_ms_empty_baseline\": %.4f", empty_base.pair_ms);
    tars::SceneGeometry dot;
    dot.spheres.push_back({arm.spheres.at(0).centre_base, 0.01, 1});
    const Result base = run(eyes, {{&dot, DrawStyle::actual()}}, n);
    std::printf(", \"render_pair_ms_gl_floor_baseline\": %.4f", base.pair_ms);
    for (const char *mode : {"solid", "wire"}) {
        for (int seg : {8, 50, 100}) {
            DrawStyle st = DrawStyle::actual();
            st.segments = seg;
            st.facet_tol_px = 0; // Table 5.2: exactly seg facets
            st.mode = std::strcmp(mode, "wire") ? DrawMode::Solid : DrawMode::Wire;
            char name[64];
            std::snprintf(name, sizeof name, "seg%d_%s", seg, mode);
            print(name, run(eyes, {{&arm, st}}, n), base.pair_ms);
        }
    }
    // The client's default: up to 50 facets, as many as 0.25 px needs.
    print("seg50_solid_adaptive", run(eyes, {{&arm, DrawStyle::actual()}}, n), base.pair_ms);
    // The client's case: actual arm + phantom in one overlay per eye.
    tars::kin::JointVector q2 = q;
    q2[1] += 0.3;
    const tars::SceneGeometry phantom = tars::kin::arm_geometry(model, q2, 0.2);
    const Result both =
        run(eyes, {{&arm, DrawStyle::actual()}, {&phantom, DrawStyle::phantom()}}, n);
    print("actual_phantom_seg50_solid", both, base.pair_ms);
    {
        // The same with every cylinder at its full 50 facets (before the
        // adaptive count): the in-process baseline of the saving.
        DrawStyle a = DrawStyle::actual(), ph = DrawStyle::phantom();
        a.facet_tol_px = ph.facet_tol_px = 0;
        print("actual_phantom_seg50_solid_exact", run(eyes, {{&arm, a}, {&phantom, ph}}, n),
              base.pair_ms);
    }
    const double shared = run(eyes, {{&arm, DrawStyle::actual()}}, n).pair_ms;
    // Per-link vertex reuse (thesis Table 5.4, s = 50): vertices recomputed
    // in one eye's draw when only joint k moved since the last draw, and
    // the pair time of a static arm vs one whose joint 1 (everything
    // recomputed) or joint 6 (the hand only) moves every pair.
    {
        Renderer &r = *eyes[0].r;
        Overlay ov;
        const std::vector<DrawItem> still = {{&arm, DrawStyle::actual()}};
        auto draw = [&](const std::vector<DrawItem> &it) {
            if (!r.draw(eyes[0].cam, it, &ov, &err)) {
                std::fprintf(stderr, "bench_render: %s\n", err.c_str());
                std::exit(1);
            }
        };
        draw(still);
        std::printf(", \"render_vertices_total_seg50\": %ld",
                    r.last_stats().vertices_recomputed + r.last_stats().vertices_reused);
        for (int k = 1; k <= 6; ++k) {
            tars::kin::JointVector qk = q;
            qk[k - 1] += 0.01;
            const tars::SceneGeometry gk = tars::kin::arm_geometry(model, qk, 0.5);
            draw(still);
            draw({{&gk, DrawStyle::actual()}});
            std::printf(", \"render_vertices_recomputed_joint%d\": %ld", k,
                        r.last_stats().vertices_recomputed);
        }
        std::printf(", \"render_pair_ms_seg50_solid_static\": %.4f", run(eyes, still, n).pair_ms);
        for (int k : {1, 6}) {
            tars::kin::JointVector qk = q;
            qk[k - 1] += 0.01;
            const tars::SceneGeometry gk = tars::kin::arm_geometry(model, qk, 0.5);
            const std::vector<DrawItem> moving = {{&gk, DrawStyle::actual()}};
            std::printf(", \"render_pair_ms_seg50_solid_moving_joint%d\": %.4f", k,
                        run(eyes, still, n, &moving).pair_ms);
        }
    }
    std::printf(", \"render_pairs_per_s_seg50_solid\": %.1f", 1000.0 / shared);
    // One context per eye: with OSMesa every switch between contexts copies
    // the whole colour buffer (OSMesa's front-buffer flush).
    eyes[0].r = renderers[1].get();
    eyes[1].r = renderers[2].get();
    print("seg50_solid_context_per_eye", run(eyes, {{&arm, DrawStyle::actual()}}, n),
          base.pair_ms);
    std::printf("}\n");
    return 0;
}
