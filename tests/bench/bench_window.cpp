// The operator's window's budget (DESIGN.md): tars-lab (640x480 at 30 fps)
// -> LCM -> tars-client in its SDL window on an Xvfb of our own (software
// renderer), panels open, 5 s warm-up then 15 s measured, in three runs:
//   moving  the test-pattern cameras, the arm moving (tars-lab --motion demo):
//             client_capture_to_presented_p99_ms / _p50_ms (capture -> the
//             frame showing that pair presented), client_cpu_percent_vga30
//             (the client's CPU time / wall time), client_window_pairs_shown,
//             ui_frame_ms_moving_p99 / _p50
//   idle    the same cameras, the arm at rest ("idle video, panels open"):
//             ui_frame_ms_p99 / _p50 (one UI frame: events, session,
//             pipeline, panels, present), client_cpu_percent_vga30_idle,
//             client_capture_to_presented_idle_p99_ms
//   scene   the filmed lab (--video scene: the arm in the video, its scene
//             rendered by tars-lab on the same two cores), the arm moving:
//             client_window_scene_* (capture -> presented, UI frame, CPU)
// The pattern cameras keep the emulator's own rendering (10-20 ms a frame
// a camera, on the client's cores) out of the client's figures, as
// bench_client does; the scene run shows what make demo's operator sees.
// From the client's closing line and /proc/PID/stat. One flat JSON object.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <thread>
#include <vector>

#include "window_test_support.hpp"

namespace {

double cpu_seconds(pid_t pid)
{
    std::ifstream f("/proc/" + std::to_string(pid) + "/stat");
    std::string s((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    const size_t close = s.rfind(')');
    if (close == std::string::npos)
        return -1;
    std::istringstream in(s.substr(close + 2));
    std::string field;
    unsigned long long utime = 0, stime = 0;
    for (int i = 3; i <= 15 && in >> field; i++) {
        if (i == 14) utime = std::stoull(field);
        if (i == 15) stime = std::stoull(field);
    }
    return double(utime + stime) / double(sysconf(_SC_CLK_TCK));
}

struct Run {
    double p50 = 0, p99 = 0, ui50 = 0, ui99 = 0, cpu = 0;
    long shown = 0;
};

// One run: lab (with `lab_args`) and client for 5 + 15 s. False: said why.
bool run(const char *name, const std::vector<std::string> &lab_args, Run *out)
{
    const char *url = "udpm://239.255.76.68:7742?ttl=0&recv_buf_size=4194304";
    wt::Xvfb x;
    if (!x.start()) {
        std::fprintf(stderr, "bench_window: %s: Xvfb did not start\n", name);
        return false;
    }
    wt::Lab lab;
    if (!lab.start(url, lab_args)) {
        std::fprintf(stderr, "bench_window: %s: tars-lab did not start\n", name);
        x.stop();
        return false;
    }
    wt::Client c;
    c.start({wt::bin("tars-client"), "--lcm", url, "--calib", TARS_LAB_CALIB}, x.name());
    if (!c.wait_for("first pair shown", 30000)) {
        std::fprintf(stderr, "bench_window: %s: no video in the window: %s\n", name, c.log.c_str());
        c.stop();
        lab.stop();
        x.stop();
        return false;
    }
    std::this_thread::sleep_for(std::chrono::seconds(5));
    const auto t0 = std::chrono::steady_clock::now();
    const double cpu0 = cpu_seconds(c.proc.pid);
    std::this_thread::sleep_for(std::chrono::seconds(15));
    const double cpu1 = cpu_seconds(c.proc.pid);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    c.stop();
    c.wait_for("ui frame p50 parts", 1000);
    lab.stop();
    x.stop();
    const size_t at = c.log.find("window closed:");
    long frames = 0, received = 0;
    if (at == std::string::npos ||
        std::sscanf(c.log.c_str() + at,
                    "window closed: %ld ui frames (p50 %lf ms, p99 %lf ms); received %ld pairs, "
                    "shown %ld; capture->presented p50 %lf ms, p99 %lf ms",
                    &frames, &out->ui50, &out->ui99, &received, &out->shown, &out->p50,
                    &out->p99) != 7 ||
        out->shown < 30) {
        std::fprintf(stderr, "bench_window: %s: no usable closing line: %s\n", name, c.log.c_str());
        return false;
    }
    out->cpu = 100.0 * (cpu1 - cpu0) / wall;
    const size_t parts = c.log.find("ui frame p50 parts:");
    std::fprintf(stderr, "bench_window: %s: %s", name,
                 c.log.substr(at, c.log.find('\n', at) - at + 1).c_str());
    if (parts != std::string::npos)
        std::fprintf(stderr, "bench_window: %s: %s", name,
                     c.log.substr(parts, c.log.find('\n', parts) - parts + 1).c_str());
    return true;
}

} // namespace

int main()
{
    Run moving, idle, scene;
    if (!run("moving", {"--motion", "demo", "--video", "pattern"}, &moving) ||
        !run("idle", {"--video", "pattern"}, &idle) ||
        !run("scene", {"--motion", "demo", "--video", "scene"}, &scene))
        return 1;
    std::printf("{\"client_capture_to_presented_p99_ms\": %.3f, "
                "\"client_capture_to_presented_p50_ms\": %.3f, \"client_cpu_percent_vga30\": %.2f, "
                "\"client_window_pairs_shown\": %ld, \"ui_frame_ms_moving_p99\": %.3f, "
                "\"ui_frame_ms_moving_p50\": %.3f, "
                "\"ui_frame_ms_p99\": %.3f, \"ui_frame_ms_p50\": %.3f, "
                "\"client_cpu_percent_vga30_idle\": %.2f, "
                "\"client_capture_to_presented_idle_p99_ms\": %.3f, "
                "\"client_window_scene_capture_to_presented_p99_ms\": %.3f, "
                "\"client_window_scene_capture_to_presented_p50_ms\": %.3f, "
                "\"client_window_scene_ui_frame_ms_p99\": %.3f, "
                "\"client_window_scene_cpu_percent\": %.2f, "
                "\"client_window_scene_pairs_shown\": %ld}\n",
                moving.p99, moving.p50, moving.cpu, moving.shown, moving.ui99, moving.ui50,
                idle.ui99, idle.ui50, idle.cpu, idle.p99, scene.p99, scene.p50, scene.ui99, scene.cpu,
                scene.shown);
    return 0;
}
