#include "headless_loop.hpp"
#include "tars_time.h"

#include <filesystem>
#include <sys/stat.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>

#include "log_replay.hpp"
#include "png_sink.hpp"

namespace tars::client
{
namespace
{

std::atomic<bool> g_stop{false};
void on_signal(int)
{
    g_stop = true;
}

} // namespace

int run_headless(const char *prog, const Options &o, lcm::LCM &lcm, LcmInput &in,
                 FramePipeline &pipeline, LoopHook *hook)
{
    std::string err;
    // --log: the pairs and joint states of an lcm-logger file stand in for LCM.
    std::unique_ptr<LogReplay> replay;
    if (!o.log_file.empty()) {
        replay = std::make_unique<LogReplay>();
        if (!replay->open(o.log_file, o.seek_s, &err)) {
            std::fprintf(stderr, "%s: --log %s\n", prog, err.c_str());
            return 1;
        }
    }
    // Only now, with every input checked, touch the output folder.
    std::error_code ec;
    std::filesystem::create_directories(o.out_dir, ec); // with its parents (--out A/B)
    if (ec) {
        std::fprintf(stderr, "%s: --out %s: %s\n", prog, o.out_dir.c_str(), ec.message().c_str());
        return 1;
    }
    PngSink sink;
    if (!sink.open(o.out_dir, o.every, o.save_raw, &err)) {
        std::fprintf(stderr, "%s: %s\n", prog, err.c_str());
        return 1;
    }
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    const char *url = o.lcm_url.empty() ? "LCM's default URL" : o.lcm_url.c_str();
    if (!replay)
        std::fprintf(stderr, "%s: waiting for TARS_STEREO on %s\n", prog, url);
    int64_t last_rx = tars_mono_us(), last_progress = 0;
    const int64_t stop_at =
        o.duration_s > 0 ? tars_mono_us() + static_cast<int64_t>(o.duration_s * 1e6) : INT64_MAX;
    int rc = 0;
    int64_t logged_us = 0;
    while (!g_stop && (o.count == 0 || sink.written() < o.count) && tars_mono_us() < stop_at &&
           !(hook && hook->done())) {
        if (replay) {
            auto next = std::make_unique<tars::stereo_frame_t>();
            std::vector<std::string> warnings;
            int r = replay->next(
                [&in](const tars::joint_state_t &j) {
                    in.last_joints = j;
                    in.have_joints = true;
                },
                next.get(), &logged_us, &warnings);
            for (const auto &w : warnings)
                std::fprintf(stderr, "%s: --log %s\n", prog, w.c_str());
            if (r == 0)
                break;
            in.received++;
            in.latest = std::move(next);
            pipeline.set_logged_us(logged_us);
        }
        if (auto *stamps = pipeline.stamps())
            stamps->tick();
        // Drain everything queued, keeping the newest pair (from a log:
        // only what the hook may have published, without waiting).
        if (!in.drain(lcm, replay ? 0 : 100)) {
            if (g_stop)
                break; // SIGTERM/SIGINT interrupted the wait: an orderly exit
            std::fprintf(stderr, "%s: LCM receive failed\n", prog);
            rc = 1;
            break;
        }
        if (hook && !hook->before_pair(in, pipeline)) {
            rc = 1;
            break;
        }
        if (!in.latest) {
            if ((tars_mono_us() - last_rx) / 1e6 > o.timeout_s) {
                std::fprintf(stderr,
                             "%s: no TARS_STEREO pair for %.1f s on %s; is tars-server "
                             "running there?\n",
                             prog, o.timeout_s, url);
                rc = 1;
                break;
            }
            continue;
        }
        last_rx = tars_mono_us();
        log_bad_datagrams(prog, in);
        pipeline.set_input_health(in.bad_since_good, in.bad_frames());
        if (!replay)
            pipeline.set_received_us(tars::latency::wall_to_mono_us(in.latest_recv_utime));
        const int64_t pair_id = in.latest->pair_id;
        PairOutcome out = pipeline.process(std::move(in.latest),
                                           in.have_joints ? &in.last_joints : nullptr, sink, &err);
        if (out == PairOutcome::kDropped) {
            if (pipeline.dropped() <= 5)
                std::fprintf(stderr, "%s: %s\n", prog, err.c_str());
            continue;
        }
        if (out == PairOutcome::kFatal) {
            std::fprintf(stderr, "%s: %s\n", prog, err.c_str());
            rc = 1;
            break;
        }
        if (sink.written() > 0 &&
            (tars_mono_us() - last_progress > 1000000 || sink.written() == o.count)) {
            last_progress = tars_mono_us();
            std::fprintf(stderr, "%s: wrote %ld%s%s pairs (latest pair %lld)\n", prog,
                         sink.written(), o.count ? "/" : "",
                         o.count ? std::to_string(o.count).c_str() : "",
                         static_cast<long long>(pair_id));
        }
    }
    const LatencyStats &lat = pipeline.capture_to_composited();
    char med[96] = "nothing was rendered";
    if (replay)
        std::snprintf(med, sizeof med, "no capture->composited latency from a log");
    else if (lat.count())
        std::snprintf(med, sizeof med, "capture->composited median %.1f ms, p99 %.1f ms",
                      lat.quantile_ms(0.5), lat.quantile_ms(0.99));
    std::fprintf(stderr,
                 "%s: received %ld pairs, rendered %ld, wrote %ld to %s; skipped %ld "
                 "(newer pair arrived), %ld without joint state, %ld undecodable, %ld with "
                 "non-finite joints, %ld of a size the calibration does not fit; %ld bad "
                 "TARS_JOINT_STATE; %s\n",
                 prog, in.received, pipeline.rendered(), sink.written(), o.out_dir.c_str(),
                 in.superseded, pipeline.without_joints(),
                 pipeline.dropped() - pipeline.size_mismatches() + in.undecodable, in.bad_joints,
                 pipeline.size_mismatches(), in.bad_joint_state, med);
    if (rc == 0 && replay && replay->damaged()) {
        std::fprintf(stderr, "%s: --log %s is damaged (see above); rendered what was readable\n",
                     prog, o.log_file.c_str());
        rc = 1;
    }
    return rc;
}

} // namespace tars::client
