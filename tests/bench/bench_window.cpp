// The operator's window's budget (DESIGN.md): tars-lab (filmed lab, arm
// moving, 640x480 at 30 fps) -> LCM -> tars-client in its SDL window on an
// Xvfb of our own (software renderer), panels open, for 20 s. Reports
//   client_capture_to_presented_p99_ms  capture -> the frame showing it presented
//   ui_frame_ms_p99                     one UI frame (events, session, pipeline, panels, present)
//   client_cpu_percent_vga30            the client's CPU time / wall time, seconds 5..20
// from the client's closing line and /proc/PID/stat. One flat JSON object.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <thread>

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

} // namespace

int main()
{
    const char *url = "udpm://239.255.76.68:7742?ttl=0&recv_buf_size=4194304";
    wt::Xvfb x;
    if (!x.start()) {
        std::fprintf(stderr, "bench_window: Xvfb did not start\n");
        return 1;
    }
    wt::Lab lab;
    if (!lab.start(url, {"--motion", "demo"})) {
        std::fprintf(stderr, "bench_window: tars-lab did not start\n");
        x.stop();
        return 1;
    }
    wt::Client c;
    c.start({wt::bin("tars-client"), "--lcm", url, "--calib", TARS_LAB_CALIB}, x.name());
    if (!c.wait_for("first pair shown", 30000)) {
        std::fprintf(stderr, "bench_window: no video in the window: %s\n", c.log.c_str());
        c.stop();
        lab.stop();
        x.stop();
        return 1;
    }
    std::this_thread::sleep_for(std::chrono::seconds(5));
    const auto t0 = std::chrono::steady_clock::now();
    const double cpu0 = cpu_seconds(c.proc.pid);
    std::this_thread::sleep_for(std::chrono::seconds(15));
    const double cpu1 = cpu_seconds(c.proc.pid);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    c.stop();
    c.wait_for("window closed", 1000);
    lab.stop();
    x.stop();
    const size_t at = c.log.find("window closed:");
    long frames = 0, received = 0, shown = 0;
    double ui50 = 0, ui99 = 0, p50 = 0, p99 = 0;
    if (at == std::string::npos ||
        std::sscanf(c.log.c_str() + at,
                    "window closed: %ld ui frames (p50 %lf ms, p99 %lf ms); received %ld pairs, "
                    "shown %ld; capture->presented p50 %lf ms, p99 %lf ms",
                    &frames, &ui50, &ui99, &received, &shown, &p50, &p99) != 7 || shown < 30) {
        std::fprintf(stderr, "bench_window: no usable closing line: %s\n", c.log.c_str());
        return 1;
    }
    std::printf("{\"client_capture_to_presented_p99_ms\": %.3f, \"client_capture_to_presented_p50_ms\": "
                "%.3f, \"ui_frame_ms_p99\": %.3f, \"ui_frame_ms_p50\": %.3f, "
                "\"client_cpu_percent_vga30\": %.2f, \"client_window_pairs_shown\": %ld}\n",
                p99, p50, ui99, ui50, 100.0 * (cpu1 - cpu0) / wall, shown);
    return 0;
}
