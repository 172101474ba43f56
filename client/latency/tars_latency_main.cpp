// tars-latency: per-stage latency of the TARS pipeline, live over LCM or
// from an lcm-logger file (docs/latency.md). Server stages come from the
// pairs on TARS_STEREO, client stages from the clients' TARS_LATENCY stamps,
// the clock offset from an NTP-style exchange the server answers.
#include <getopt.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <lcm/lcm-cpp.hpp>
#include <memory>

#include "untrusted_decode.hpp"
#include <string>

#include "clock_sync.hpp"
#include "tars_time.h"
#include "log_reader.hpp"
#include "stage_plot.hpp"
#include "stage_stamps.hpp"
#include "stage_stats.hpp"

namespace
{

const char *prog = "tars-latency";
volatile std::sig_atomic_t g_stop = 0;
void on_signal(int)
{
    g_stop = 1;
}

struct Options {
    std::string lcm_url, log_file, json, plot;
    double duration_s = 0;
    bool same_host = false, frames = true, quiet = false, have_lcm = false;
};

void usage(FILE *out)
{
    std::fprintf(
        out,
        "usage: %s --lcm URL --duration S --json FILE [--plot FILE.png] [--same-host]\n"
        "       [--no-frames] [--quiet]\n"
        "       %s --log LOGFILE [--duration S] --json FILE [--plot FILE.png] [--same-host]\n"
        "\n"
        "Measures the latency of every stage a stereo pair passes, per pair:\n"
        "capture -> dequeue -> paired -> publish (server, from TARS_STEREO), then\n"
        "received -> decoded -> rendered -> composited (-> displayed in the window) in\n"
        "every client (their TARS_LATENCY stamps), and glass-to-glass from the capture\n"
        "time coded into the emulator's image (code_to_composited_ms). Server times are\n"
        "moved onto each client's clock with the client's NTP-style estimate; its own\n"
        "estimate (TARS_CLOCK_PING/PONG, answered by tars-server) goes to \"clock\".\n"
        "  --lcm URL       measure live for --duration S seconds (SIGINT ends early);\n"
        "                  TARS_STEREO needs recv_buf_size in the URL\n"
        "  --log LOGFILE   measure an lcm-logger file (TARS_STEREO and TARS_LATENCY\n"
        "                  events); --duration limits it to the first S seconds\n"
        "  --json FILE     one object per stage with data, \"<from>_to_<to>_ms\":\n"
        "                  {p50, p90, p99, max, min, mean, n}; a stage without data is\n"
        "                  absent; then \"clock\", \"clients\" and \"counts\"\n"
        "  --plot FILE.png histogram and CDF of every stage\n"
        "  --same-host     clients without a clock estimate share the server's clock\n"
        "  --no-frames     do not receive TARS_STEREO (server stages then absent)\n"
        "  --quiet         no progress bar\n"
        "Exit 0 when anything was measured, 1 when nothing arrived, 2 on bad usage.\n",
        prog, prog);
}

int parse_args(int argc, char **argv, Options *o)
{
    enum { LCM = 1000, LOG, DURATION, JSON, PLOT, SAME, NOFRAMES, QUIET, HELP };
    static const option opts[] = {{"lcm", required_argument, nullptr, LCM},
                                  {"log", required_argument, nullptr, LOG},
                                  {"duration", required_argument, nullptr, DURATION},
                                  {"json", required_argument, nullptr, JSON},
                                  {"plot", required_argument, nullptr, PLOT},
                                  {"same-host", no_argument, nullptr, SAME},
                                  {"no-frames", no_argument, nullptr, NOFRAMES},
                                  {"quiet", no_argument, nullptr, QUIET},
                                  {"help", no_argument, nullptr, HELP},
                                  {nullptr, 0, nullptr, 0}};
    int c;
    argv[0] = const_cast<char *>(prog); // getopt's messages name the tool, not its path
    while ((c = getopt_long(argc, argv, "h", opts, nullptr)) != -1) {
        switch (c) {
        case LCM:
            o->lcm_url = optarg;
            o->have_lcm = true;
            break;
        case LOG:
            o->log_file = optarg;
            break;
        case DURATION: {
            char *end;
            errno = 0;
            o->duration_s = std::strtod(optarg, &end);
            if (errno || end == optarg || *end || !(o->duration_s > 0) || o->duration_s > 1e7) {
                std::fprintf(stderr, "%s: --duration: '%s' is not a time in seconds\n", prog,
                             optarg);
                return 2;
            }
            break;
        }
        case JSON:
            o->json = optarg;
            break;
        case PLOT:
            o->plot = optarg;
            break;
        case SAME:
            o->same_host = true;
            break;
        case NOFRAMES:
            o->frames = false;
            break;
        case QUIET:
            o->quiet = true;
            break;
        case 'h':
        case HELP:
            usage(stdout);
            std::exit(0);
        default:
            usage(stderr);
            return 2;
        }
    }
    if (optind < argc) {
        std::fprintf(stderr, "%s: unexpected argument '%s' (see --help)\n", prog, argv[optind]);
        return 2;
    }
    if (o->have_lcm == !o->log_file.empty()) {
        std::fprintf(stderr, "%s: give exactly one of --lcm URL and --log LOGFILE\n", prog);
        return 2;
    }
    if (o->have_lcm && o->duration_s <= 0) {
        std::fprintf(stderr, "%s: --lcm needs --duration S\n", prog);
        return 2;
    }
    if (o->json.empty()) {
        std::fprintf(stderr, "%s: --json FILE is required\n", prog);
        return 2;
    }
    return 0;
}

// "[#####-----] 12.0/30 s, 360 pairs, 358 stamps"; in place on a terminal.
class Progress
{
  public:
    Progress(bool quiet, double total_s) : on_(!quiet), tty_(isatty(2)), total_(total_s) {}
    void update(double done_s, long frames, long stamps, bool last = false)
    {
        if (!on_)
            return;
        int64_t now = tars_mono_us();
        if (!last && now - last_us_ < (tty_ ? 250000 : 5000000))
            return;
        last_us_ = now;
        const int width = 30;
        double f = total_ > 0 ? std::min(1.0, done_s / total_) : 0;
        std::string bar(static_cast<size_t>(f * width), '#');
        bar.resize(width, '-');
        std::fprintf(stderr, "%s%s: [%s] %.1f/%.0f s, %ld pairs, %ld stamps%s", tty_ ? "\r" : "",
                     prog, bar.c_str(), done_s, total_, frames, stamps, tty_ && !last ? "" : "\n");
    }

  private:
    bool on_, tty_;
    double total_;
    int64_t last_us_ = 0;
};

int run_live(const Options &o, tars::latency::StageStats *st, tars::latency::OffsetEstimate *own)
{
    lcm::LCM lcm(o.lcm_url);
    if (!lcm.good()) {
        std::fprintf(stderr, "%s: --lcm '%s': cannot open this LCM URL\n", prog, o.lcm_url.c_str());
        return 2;
    }
    struct Sink {
        tars::latency::StageStats *st;
        long bad = 0; // datagrams that did not decode (untrusted_decode.hpp)
        // Raw: the generated decoders trust the bytes' counts (issue 14).
        void frame(const lcm::ReceiveBuffer *rb, const std::string &)
        {
            tars::stereo_frame_t m;
            if (tars::untrusted::decode_untrusted(rb->data, rb->data_size, &m))
                st->add_frame(m);
            else
                bad++;
        }
        void stamps(const lcm::ReceiveBuffer *rb, const std::string &)
        {
            tars::latency_stamps_t m;
            if (tars::untrusted::decode_untrusted(rb->data, rb->data_size, &m))
                st->add_stamps(m);
            else
                bad++;
        }
    } sink{st};
    if (o.frames)
        lcm.subscribe("TARS_STEREO", &Sink::frame, &sink);
    lcm.subscribe(tars::latency::kStampsChannel, &Sink::stamps, &sink);
    tars::latency::ClockPinger pinger(&lcm);
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    Progress bar(o.quiet, o.duration_s);
    int64_t t0 = tars_mono_us(), end = t0 + static_cast<int64_t>(o.duration_s * 1e6);
    while (!g_stop && tars_mono_us() < end) {
        pinger.tick();
        if (lcm.handleTimeout(50) < 0) {
            std::fprintf(stderr, "%s: --lcm %s: LCM receive failed\n", prog, o.lcm_url.c_str());
            return 1;
        }
        bar.update((tars_mono_us() - t0) / 1e6, st->frames(), st->stamps());
    }
    bar.update((tars_mono_us() - t0) / 1e6, st->frames(), st->stamps(), true);
    if (sink.bad || pinger.bad())
        std::fprintf(stderr, "%s: %ld datagrams did not decode and were skipped\n", prog,
                     sink.bad + pinger.bad());
    *own = pinger.estimate();
    return 0;
}

int run_log(const Options &o, tars::latency::StageStats *st)
{
    tars::latency::LogReader log;
    std::string err;
    if (!log.open(o.log_file, &err)) {
        std::fprintf(stderr, "%s: --log %s\n", prog, err.c_str());
        return 1;
    }
    Progress bar(o.quiet, o.duration_s);
    int64_t end = o.duration_s > 0
                      ? log.first_timestamp_us() + static_cast<int64_t>(o.duration_s * 1e6)
                      : INT64_MAX;
    tars::latency::LogEventView ev;
    long bad = 0;
    int r;
    while (!g_stop && (r = log.next(&ev, &err)) != 0) {
        if (r < 0)
            std::fprintf(stderr, "%s: --log %s\n", prog, err.c_str());
        if (r == -1)
            return st->frames() + st->stamps() > 0 ? 0 : 1;
        if (ev.timestamp_us > end)
            break;
        if (ev.channel == "TARS_STEREO" && o.frames) {
            tars::stereo_frame_t f;
            if (f.decode(ev.data, 0, ev.size) == ev.size)
                st->add_frame(f);
            else if (bad++ < 5)
                std::fprintf(stderr,
                             "%s: --log %s: TARS_STEREO event at offset %lld does not "
                             "decode as stereo_frame_t\n",
                             prog, o.log_file.c_str(), static_cast<long long>(ev.offset));
        } else if (ev.channel == tars::latency::kStampsChannel) {
            tars::latency_stamps_t s;
            if (s.decode(ev.data, 0, ev.size) == ev.size)
                st->add_stamps(s);
            else if (bad++ < 5)
                std::fprintf(stderr,
                             "%s: --log %s: TARS_LATENCY event at offset %lld does not "
                             "decode as latency_stamps_t\n",
                             prog, o.log_file.c_str(), static_cast<long long>(ev.offset));
        }
        bar.update((ev.timestamp_us - log.first_timestamp_us()) / 1e6, st->frames(), st->stamps());
    }
    bar.update((ev.timestamp_us - log.first_timestamp_us()) / 1e6, st->frames(), st->stamps(),
               true);
    return 0;
}

} // namespace

int main(int argc, char **argv)
{
    Options o;
    if (int rc = parse_args(argc, argv, &o))
        return rc;
    tars::latency::StageStats st(o.same_host);
    tars::latency::OffsetEstimate own;
    int rc = o.have_lcm ? run_live(o, &st, &own) : run_log(o, &st);
    if (rc == 2)
        return rc;
    std::string err;
    if (!st.write_json(o.json, own, &err)) {
        std::fprintf(stderr, "%s: --json %s\n", prog, err.c_str());
        return 1;
    }
    if (!o.plot.empty() && !tars::latency::write_stage_plot(o.plot, st.stages(), &err)) {
        std::fprintf(stderr, "%s: --plot %s\n", prog, err.c_str());
        return 1;
    }
    for (const auto &[name, v] : st.stages()) {
        auto s = tars::latency::summarize(v);
        std::fprintf(stderr, "%s: %-28s n %6ld  p50 %8.3f  p90 %8.3f  p99 %8.3f  max %8.3f ms\n",
                     prog, name.c_str(), s.n, s.p50, s.p90, s.p99, s.max);
    }
    if (own.valid)
        std::fprintf(stderr, "%s: clock offset to the server %+lld us +- %lld us (%ld exchanges)\n",
                     prog, static_cast<long long>(own.offset_us),
                     static_cast<long long>(own.uncertainty_us), own.samples);
    if (st.unsynchronised())
        std::fprintf(stderr,
                     "%s: warning: %ld stamps without a clock estimate; their "
                     "server-to-client stages are left out (--same-host takes the offset as 0)\n",
                     prog, st.unsynchronised());
    if (rc)
        return rc;
    if (st.stages().empty() && !own.valid) {
        std::fprintf(stderr,
                     "%s: nothing measured: no TARS_STEREO, TARS_LATENCY or clock answer "
                     "on %s\n",
                     prog, o.have_lcm ? o.lcm_url.c_str() : o.log_file.c_str());
        return 1;
    }
    return 0;
}
