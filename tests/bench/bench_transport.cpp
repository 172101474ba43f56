// Transport benchmark: sustained pairs/s and loss, raw and JPEG, stage
// latencies and CPU per server thread, over real multicast on loopback.
// Prints one flat JSON object (tests/bench/run_bench.sh merges them).
#include <cstdio>
#include <string>

#include "transport_harness.hpp"

#ifndef TARS_BIN_DIR
#error "TARS_BIN_DIR must name build/bin"
#endif

using tars::test::percentile;

int main()
{
    std::string lab = std::string(TARS_BIN_DIR) + "/tars-lab";
    std::string out = "{";
    auto put = [&](const std::string &k, double v) {
        char buf[128];
        std::snprintf(buf, sizeof buf, "%s\"%s\": %.6g", out.size() > 1 ? ", " : "", k.c_str(), v);
        out += buf;
    };

    tars::test::TransportRun raw;
    raw.lab_bin = lab;
    raw.url = "udpm://239.255.76.67:7731?ttl=0&recv_buf_size=4194304";
    raw.lab_args = {"--fps", "30", "--format", "YUYV"};
    raw.duration_s = 20;
    auto r = tars::test::run_transport(raw);
    if (!r.ok) {
        std::fprintf(stderr, "bench_transport: raw run: %s\n", r.error.c_str());
        return 1;
    }
    put("transport_raw_vga30_pairs_per_s", r.received / r.seconds);
    put("transport_raw_vga30_lost", static_cast<double>(r.total_lost()));
    put("transport_raw_vga30_lost_in_transport", static_cast<double>(r.lost_in_transport));
    put("transport_raw_vga30_server_replaced", static_cast<double>(r.server_dropped));
    put("transport_raw_vga30_camera_gaps", static_cast<double>(r.sequence_gaps));
    put("transport_raw_vga30_p50_ms", percentile(r.capture_to_receive_ms, 50));
    put("transport_raw_vga30_p99_ms", percentile(r.capture_to_receive_ms, 99));
    put("transport_raw_vga30_publish_p50_ms", percentile(r.capture_to_publish_ms, 50));
    put("transport_raw_vga30_publish_p99_ms", percentile(r.capture_to_publish_ms, 99));
    put("transport_raw_vga30_server_cpu_percent", r.cpu_server_percent);
    for (const auto &[name, pct] : r.cpu_threads) {
        if (name.rfind("tars-", 0) == 0) {
            std::string key = name.substr(5);
            put("transport_raw_vga30_cpu_" + key + "_percent", pct);
        }
    }

    // JPEG: cameras at 240 fps, encoded by the server; what gets through
    // per second with the latest-pair policy is the sustained rate.
    tars::test::TransportRun jpeg = raw;
    jpeg.url = "udpm://239.255.76.67:7732?ttl=0&recv_buf_size=4194304";
    jpeg.lab_args = {"--fps", "240", "--format", "YUYV", "--encoding", "jpeg"};
    jpeg.duration_s = 10;
    auto j = tars::test::run_transport(jpeg);
    if (!j.ok) {
        std::fprintf(stderr, "bench_transport: jpeg run: %s\n", j.error.c_str());
        return 1;
    }
    put("transport_jpeg_max_pairs_per_s", j.received / j.seconds);
    put("transport_jpeg_lost_in_transport", static_cast<double>(j.lost_in_transport));
    put("transport_jpeg_publish_p50_ms", percentile(j.capture_to_publish_ms, 50));
    put("transport_jpeg_p99_ms", percentile(j.capture_to_receive_ms, 99));
    // Baseline in the same process: raw at the same 240 fps camera rate.
    tars::test::TransportRun raw_fast = jpeg;
    raw_fast.url = "udpm://239.255.76.67:7733?ttl=0&recv_buf_size=4194304";
    raw_fast.lab_args = {"--fps", "240", "--format", "YUYV"};
    auto b = tars::test::run_transport(raw_fast);
    if (b.ok) {
        put("transport_raw_240fps_pairs_per_s", b.received / b.seconds);
        put("transport_jpeg_vs_raw_pairs_ratio", (j.received / j.seconds) / (b.received / b.seconds));
    }
    // Larger cameras (issue 15): raw 720p and 1080p stereo at 30 fps, and
    // 1080p JPEG. Raw pairs are 3.7 MB and 8.3 MB: the receiver needs a
    // socket buffer of about two pairs (recv_buf_size in the URL, capped by
    // net.core.rmem_max; docs/performance.md).
    struct Big {
        const char *name, *w, *h, *encoding;
        int port;
        const char *recv_buf;
    } big[] = {{"transport_raw_720p30", "1280", "720", "raw", 7734, "8388608"},
               {"transport_raw_1080p30", "1920", "1080", "raw", 7735, "33554432"},
               {"transport_jpeg_1080p30", "1920", "1080", "jpeg", 7736, "8388608"}};
    for (const auto &bg : big) {
        tars::test::TransportRun run = raw;
        run.url = std::string("udpm://239.255.76.67:") + std::to_string(bg.port) +
                  "?ttl=0&recv_buf_size=" + bg.recv_buf;
        run.lab_args = {"--fps", "30", "--format", "YUYV", "--width", bg.w, "--height", bg.h,
                        "--encoding", bg.encoding};
        run.duration_s = 20;
        auto res = tars::test::run_transport(run);
        if (!res.ok) {
            std::fprintf(stderr, "bench_transport: %s: %s\n", bg.name, res.error.c_str());
            continue;
        }
        std::string n = bg.name;
        put(n + "_lost", static_cast<double>(res.total_lost()));
        put(n + "_lost_in_transport", static_cast<double>(res.lost_in_transport));
        put(n + "_pairs_per_s", res.received / res.seconds);
        put(n + "_p50_ms", percentile(res.capture_to_receive_ms, 50));
        put(n + "_p99_ms", percentile(res.capture_to_receive_ms, 99));
        put(n + "_publish_p50_ms", percentile(res.capture_to_publish_ms, 50));
    }
    std::printf("%s}\n", out.c_str());
    return 0;
}
