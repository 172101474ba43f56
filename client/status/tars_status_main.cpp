// tars-status: a live view of a TARS site from the bus (docs/bring-up.md):
// the server's TARS_STATUS (cameras, links, faults), the robot and master
// arm states, the executor's TARS_PLAN_STATUS and the rate of every channel.
// Refreshes like top; --once prints one snapshot (--json: for scripts).
#include <lcm/lcm-cpp.hpp>

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>
#include <unistd.h>

#include "untrusted_decode.hpp"
#include "host_check.h"
#include "tars_time.h"
#include "status_view.hpp"

namespace
{

const char *prog = "tars-status";
volatile std::sig_atomic_t g_stop = 0;

void on_signal(int)
{
    g_stop = 1;
}

void usage(FILE *f)
{
    std::fprintf(
        f,
        "usage: %s [--lcm URL] [--once] [--json] [--interval S] [--timeout S]\n"
        "Shows what a TARS site publishes: per camera its state, rate, drops (sequence\n"
        "gaps) and error frames; the robot link (enabled, e-stop); the master arm;\n"
        "faults; the executor's plan state; plans refused by reason code; and the\n"
        "message rate and bandwidth of every LCM channel. Refreshes every S seconds\n"
        "(default 1) until Ctrl-C.\n"
        "  --lcm URL     LCM URL (default: LCM's; use the server's, with recv_buf_size\n"
        "                for video, e.g. udpm://239.255.76.67:7667?ttl=0&recv_buf_size=8388608)\n"
        "  --once        print one snapshot after S seconds and a TARS_STATUS, and exit\n"
        "  --json        print the snapshot as one JSON object per line\n"
        "  --timeout S   with --once: exit 1 when no TARS_STATUS arrives in S seconds\n"
        "                (default 5)\n"
        "  -h, --help    this text\n"
        "Exit: 0, 1 no TARS_STATUS (--once) or LCM failure, 2 usage.\n",
        prog);
}

bool parse_seconds(const char *flag, const char *v, double *out)
{
    char *end;
    double s = std::strtod(v, &end);
    if (end == v || *end || !(s > 0) || s > 3600) {
        std::fprintf(stderr, "%s: %s: '%s' is not a time in seconds (0 < S <= 3600)\n", prog, flag,
                     v);
        return false;
    }
    *out = s;
    return true;
}

struct Feed {
    tars::status::StatusView view;
    // Untrusted bytes: the generated decoders alone throw on a negative
    // count and allocate what an int32 count claims (issue 14).
    template <class T> static bool decode(const lcm::ReceiveBuffer *rb, T *m)
    {
        return tars::untrusted::decode_untrusted(rb->data, rb->data_size, m);
    }
    void on_any(const lcm::ReceiveBuffer *rb, const std::string &channel)
    {
        int64_t now = tars_mono_us();
        view.on_message(channel, rb->data_size, now);
        if (channel == "TARS_STATUS") {
            tars::server_status_t m;
            if (decode(rb, &m))
                view.on_status(m, now);
        } else if (channel == "TARS_JOINT_STATE") {
            tars::joint_state_t m;
            if (decode(rb, &m))
                view.on_joints(m, now);
        } else if (channel == "TARS_MASTER_ARM") {
            tars::master_arm_t m;
            if (decode(rb, &m))
                view.on_master(m, now);
        } else if (channel == "TARS_PLAN_STATUS") {
            tars::plan_status_t m;
            if (decode(rb, &m))
                view.on_plan_status(m, now);
        }
    }
};

} // namespace

int main(int argc, char **argv)
{
    std::string url;
    bool once = false, json = false;
    double interval_s = 1.0, timeout_s = 5.0;
    for (int i = 1; i < argc; i++) {
        std::string a = argv[i];
        auto value = [&]() -> const char * {
            if (i + 1 >= argc) {
                std::fprintf(stderr, "%s: %s needs a value (see --help)\n", prog, a.c_str());
                std::exit(2);
            }
            return argv[++i];
        };
        if (a == "-h" || a == "--help") {
            usage(stdout);
            return 0;
        } else if (a == "--lcm") {
            url = value();
        } else if (a == "--once") {
            once = true;
        } else if (a == "--json") {
            json = true;
        } else if (a == "--interval") {
            if (!parse_seconds("--interval", value(), &interval_s))
                return 2;
        } else if (a == "--timeout") {
            if (!parse_seconds("--timeout", value(), &timeout_s))
                return 2;
        } else {
            std::fprintf(stderr, "%s: unknown argument '%s' (see --help)\n", prog, a.c_str());
            return 2;
        }
    }
    char err[512];
    if (tars_lcm_route_check(url.c_str(), err, sizeof err) < 0) {
        std::fprintf(stderr, "%s: %s\n", prog, err);
        return 1;
    }
    lcm::LCM lcm(url);
    if (!lcm.good()) {
        std::fprintf(stderr, "%s: --lcm '%s': cannot open this LCM URL\n", prog, url.c_str());
        return 1;
    }
    Feed feed;
    lcm.subscribe(".*", &Feed::on_any, &feed);
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    const bool tty = !json && isatty(STDOUT_FILENO);
    const int64_t start = tars_mono_us();
    int64_t next = start + static_cast<int64_t>(interval_s * 1e6);
    feed.view.close_window(start);
    while (!g_stop) {
        int64_t now = tars_mono_us();
        if (now < next) {
            lcm.handleTimeout(static_cast<int>((next - now) / 1000) + 1);
            continue;
        }
        feed.view.close_window(now);
        next = now + static_cast<int64_t>(interval_s * 1e6);
        if (once && !feed.view.have_status()) {
            if (now - start < static_cast<int64_t>(timeout_s * 1e6))
                continue; // rates keep being measured until the first TARS_STATUS
            std::fprintf(stderr,
                         "%s: no TARS_STATUS within %.1f s on '%s' (is tars-server "
                         "running on this LCM URL? docs/bring-up.md)\n",
                         prog, timeout_s, url.empty() ? "(LCM default)" : url.c_str());
            return 1;
        }
        std::string page = json ? feed.view.json(now) + "\n" : feed.view.text(now);
        if (tty && !once)
            page = "\033[H\033[2J" + std::string("tars-status  ") +
                   (url.empty() ? "(LCM default URL)" : url) + "  (Ctrl-C quits)\n\n" + page;
        std::fwrite(page.data(), 1, page.size(), stdout);
        std::fflush(stdout);
        if (once)
            return 0;
    }
    return 0;
}
