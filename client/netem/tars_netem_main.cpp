// tars-netem: an impaired LCM relay between two LCM URLs (docs/latency.md).
// Everything published on URL_A is re-published on URL_B and vice versa,
// with delay, jitter, loss, duplication, reordering and a bandwidth cap, so
// a client and a server on either side run unchanged over a "WAN".
#include <getopt.h>
#include <lcm/lcm.h>
#include <poll.h>

#include <atomic>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <regex>
#include <string>

#include "impairment.hpp"
#include "tars_time.h"
#include "relay.hpp"

namespace
{

const char *prog = "tars-netem";
volatile std::sig_atomic_t g_stop = 0;
void on_signal(int)
{
    g_stop = 1;
}

void usage(FILE *out)
{
    std::fprintf(
        out,
        "usage: %s --in URL_A --out URL_B [--delay-ms D] [--jitter-ms J] [--loss P]\n"
        "       [--channels REGEX] [--duplicate P] [--reorder P] [--rate-kbit R]\n"
        "       [--preset NAME] [--direction both|a-to-b|b-to-a] [--impair-channels REGEX]\n"
        "       [--queue-mb M] [--seed N] [--stats-interval S]\n"
        "\n"
        "Relays every LCM message between URL_A and URL_B, both ways, with impairments,\n"
        "until SIGINT/SIGTERM. The two URLs must differ (e.g. two ports of one group:\n"
        "udpm://239.255.76.67:7667?ttl=0 and udpm://239.255.76.67:7668?ttl=0).\n"
        "  --delay-ms D         one-way delay, ms (0..60000)\n"
        "  --jitter-ms J        delay uniform in [D-J, D+J] (never below 0); like Linux\n"
        "                       netem, jitter lets messages overtake each other\n"
        "  --loss P             drop probability, 0..1 or a percentage (\"2%%\")\n"
        "  --duplicate P        probability a message is sent twice (each copy delayed)\n"
        "  --reorder P          probability a message skips the delay (overtakes)\n"
        "  --rate-kbit R        link capacity in kbit/s; messages queue behind each other\n"
        "  --preset NAME        start from a profile: %s\n"
        "                       (flags given as well override its values)\n"
        "  --direction DIR      impair both directions (default) or only a-to-b / b-to-a;\n"
        "                       the other direction is relayed unimpaired\n"
        "  --channels REGEX     relay only these channels (LCM regex; default all)\n"
        "  --impair-channels RE impair only these of the relayed channels (default all)\n"
        "  --queue-mb M         bytes held per direction before new messages are dropped\n"
        "                       (default 1024; 4 s of raw VGA stereo is ~220 MB)\n"
        "  --seed N             random seed (default 1: runs are reproducible)\n"
        "  --stats-interval S   print counters to stderr every S seconds (default 0: at exit)\n"
        "Receiving URLs of stereo video need recv_buf_size (e.g. &recv_buf_size=8388608).\n",
        prog, tars::netem::preset_names().c_str());
}

bool parse_double(const char *s, double lo, double hi, double *out)
{
    char *end;
    errno = 0;
    double v = std::strtod(s, &end);
    if (errno || end == s || *end || !std::isfinite(v) || v < lo || v > hi)
        return false;
    *out = v;
    return true;
}

// 0..1, or 0..100 followed by '%'.
bool parse_probability(const char *s, double *out)
{
    std::string t(s);
    if (!t.empty() && t.back() == '%') {
        t.pop_back();
        if (!parse_double(t.c_str(), 0, 100, out))
            return false;
        *out /= 100;
        return true;
    }
    return parse_double(s, 0, 1, out);
}

struct Overrides {
    std::optional<double> delay, jitter, loss, duplicate, reorder, rate;
};

void print_stats(const tars::netem::Relay &r)
{
    const char *names[2] = {"A->B", "B->A"};
    for (int d = 0; d < 2; d++) {
        const auto &s = r.stats(d);
        std::fprintf(stderr,
                     "%s: %s: received %ld, sent %ld, lost %ld, duplicated %ld, "
                     "reordered %ld, queue overflow %ld, publish failed %ld, held %zu\n",
                     prog, names[d], s.received.load(), s.sent.load(), s.lost.load(),
                     s.duplicated.load(), s.reordered.load(), s.overflow.load(), s.failed.load(),
                     r.held(d));
    }
}

} // namespace

int main(int argc, char **argv)
{
    enum {
        IN = 1000,
        OUT,
        DELAY,
        JITTER,
        LOSS,
        CHANNELS,
        DUP,
        REORDER,
        RATE,
        PRESET,
        DIRECTION,
        IMPAIR,
        QUEUE,
        SEED,
        STATS,
        HELP
    };
    static const option opts[] = {{"in", required_argument, nullptr, IN},
                                  {"out", required_argument, nullptr, OUT},
                                  {"delay-ms", required_argument, nullptr, DELAY},
                                  {"jitter-ms", required_argument, nullptr, JITTER},
                                  {"loss", required_argument, nullptr, LOSS},
                                  {"channels", required_argument, nullptr, CHANNELS},
                                  {"duplicate", required_argument, nullptr, DUP},
                                  {"reorder", required_argument, nullptr, REORDER},
                                  {"rate-kbit", required_argument, nullptr, RATE},
                                  {"preset", required_argument, nullptr, PRESET},
                                  {"direction", required_argument, nullptr, DIRECTION},
                                  {"impair-channels", required_argument, nullptr, IMPAIR},
                                  {"queue-mb", required_argument, nullptr, QUEUE},
                                  {"seed", required_argument, nullptr, SEED},
                                  {"stats-interval", required_argument, nullptr, STATS},
                                  {"help", no_argument, nullptr, HELP},
                                  {nullptr, 0, nullptr, 0}};
    std::string url_a, url_b, channels = ".*", preset_name, direction = "both";
    tars::netem::RelayConfig cfg;
    Overrides ov;
    double v, stats_s = 0, queue_mb = 1024, seed = 1;
    int c;
    auto bad = [](const char *flag, const char *arg, const char *want) {
        std::fprintf(stderr, "%s: %s: '%s' is not %s\n", prog, flag, arg, want);
        return 2;
    };
    argv[0] = const_cast<char *>(prog); // getopt's messages name the tool, not its path
    while ((c = getopt_long(argc, argv, "h", opts, nullptr)) != -1) {
        switch (c) {
        case IN:
            url_a = optarg;
            break;
        case OUT:
            url_b = optarg;
            break;
        case DELAY:
            if (!parse_double(optarg, 0, 60000, &v))
                return bad("--delay-ms", optarg, "a delay of 0..60000 ms");
            ov.delay = v;
            break;
        case JITTER:
            if (!parse_double(optarg, 0, 60000, &v))
                return bad("--jitter-ms", optarg, "a jitter of 0..60000 ms");
            ov.jitter = v;
            break;
        case LOSS:
            if (!parse_probability(optarg, &v))
                return bad("--loss", optarg, "a probability (0..1 or N%)");
            ov.loss = v;
            break;
        case DUP:
            if (!parse_probability(optarg, &v))
                return bad("--duplicate", optarg, "a probability (0..1 or N%)");
            ov.duplicate = v;
            break;
        case REORDER:
            if (!parse_probability(optarg, &v))
                return bad("--reorder", optarg, "a probability (0..1 or N%)");
            ov.reorder = v;
            break;
        case RATE:
            if (!parse_double(optarg, 1, 1e8, &v))
                return bad("--rate-kbit", optarg, "a rate of 1..1e8 kbit/s");
            ov.rate = v;
            break;
        case CHANNELS:
            channels = optarg;
            break;
        case IMPAIR:
            cfg.impair_channels = optarg;
            break;
        case PRESET:
            preset_name = optarg;
            break;
        case DIRECTION:
            direction = optarg;
            break;
        case QUEUE:
            if (!parse_double(optarg, 1, 65536, &queue_mb))
                return bad("--queue-mb", optarg, "1..65536 MB");
            break;
        case SEED:
            if (!parse_double(optarg, 0, 1e15, &seed) || seed != std::floor(seed))
                return bad("--seed", optarg, "a whole number");
            break;
        case STATS:
            if (!parse_double(optarg, 0.1, 86400, &stats_s))
                return bad("--stats-interval", optarg, "0.1..86400 s");
            break;
        case 'h':
        case HELP:
            usage(stdout);
            return 0;
        default:
            usage(stderr);
            return 2;
        }
    }
    if (optind < argc) {
        std::fprintf(stderr, "%s: unexpected argument '%s' (see --help)\n", prog, argv[optind]);
        return 2;
    }
    if (url_a.empty() || url_b.empty()) {
        std::fprintf(stderr, "%s: %s is required (see --help)\n", prog,
                     url_a.empty() ? "--in URL_A" : "--out URL_B");
        return 2;
    }
    if (url_a == url_b) {
        // Same bus on both sides: every relayed message would be relayed again.
        std::fprintf(stderr,
                     "%s: --in and --out are the same URL '%s'; the relay needs two "
                     "separate buses (e.g. two ports)\n",
                     prog, url_a.c_str());
        return 2;
    }
    tars::netem::Impairment imp;
    if (!preset_name.empty() && !tars::netem::preset(preset_name, &imp)) {
        std::fprintf(stderr, "%s: --preset: '%s' is not one of %s\n", prog, preset_name.c_str(),
                     tars::netem::preset_names().c_str());
        return 2;
    }
    if (ov.delay)
        imp.delay_ms = *ov.delay;
    if (ov.jitter)
        imp.jitter_ms = *ov.jitter;
    if (ov.loss)
        imp.loss = *ov.loss;
    if (ov.duplicate)
        imp.duplicate = *ov.duplicate;
    if (ov.reorder)
        imp.reorder = *ov.reorder;
    if (ov.rate)
        imp.rate_kbit = *ov.rate;
    if (direction == "both") {
        cfg.a_to_b = cfg.b_to_a = imp;
    } else if (direction == "a-to-b") {
        cfg.a_to_b = imp;
    } else if (direction == "b-to-a") {
        cfg.b_to_a = imp;
    } else {
        return bad("--direction", direction.c_str(), "both, a-to-b or b-to-a");
    }
    try {
        std::regex re(cfg.impair_channels, std::regex::extended);
        std::regex re2(channels, std::regex::extended);
    } catch (const std::regex_error &e) {
        std::fprintf(stderr, "%s: --channels/--impair-channels: not a regular expression: %s\n",
                     prog, e.what());
        return 2;
    }
    cfg.queue_bytes = static_cast<size_t>(queue_mb * 1048576);
    cfg.seed = static_cast<uint64_t>(seed);

    lcm_t *a = lcm_create(url_a.c_str());
    if (!a) {
        std::fprintf(stderr, "%s: --in '%s': cannot open this LCM URL\n", prog, url_a.c_str());
        return 2;
    }
    lcm_t *b = lcm_create(url_b.c_str());
    if (!b) {
        std::fprintf(stderr, "%s: --out '%s': cannot open this LCM URL\n", prog, url_b.c_str());
        lcm_destroy(a);
        return 2;
    }
    int rc = 0;
    {
        tars::netem::Relay relay(a, b, cfg);
        std::string err;
        if (!relay.start(channels, &err)) {
            std::fprintf(stderr, "%s: --channels: %s\n", prog, err.c_str());
            rc = 2;
        }
        std::signal(SIGINT, on_signal);
        std::signal(SIGTERM, on_signal);
        char rate[32] = "unlimited";
        if (imp.rate_kbit > 0)
            std::snprintf(rate, sizeof rate, "%.6g", imp.rate_kbit);
        if (rc == 0) {
            std::fprintf(stderr,
                         "%s: relaying %s <-> %s: delay %.3g ms, jitter %.3g ms, loss %.3g, "
                         "duplicate %.3g, reorder %.3g, rate %s kbit/s (%s)\n",
                         prog, url_a.c_str(), url_b.c_str(), imp.delay_ms, imp.jitter_ms, imp.loss,
                         imp.duplicate, imp.reorder, rate, direction.c_str());
            std::printf("%s: ready\n", prog);
            std::fflush(stdout);
        }
        pollfd fds[2] = {{lcm_get_fileno(a), POLLIN, 0}, {lcm_get_fileno(b), POLLIN, 0}};
        int64_t next_stats = tars_mono_us() + static_cast<int64_t>(stats_s * 1e6);
        while (rc == 0 && !g_stop) {
            int n = poll(fds, 2, 100);
            if (n < 0 && errno != EINTR) {
                std::fprintf(stderr, "%s: poll: %s\n", prog, std::strerror(errno));
                rc = 1;
                break;
            }
            if (n > 0 && (fds[0].revents & POLLIN) && lcm_handle(a) < 0) {
                std::fprintf(stderr, "%s: --in %s: LCM receive failed\n", prog, url_a.c_str());
                rc = 1;
            }
            if (n > 0 && (fds[1].revents & POLLIN) && lcm_handle(b) < 0) {
                std::fprintf(stderr, "%s: --out %s: LCM receive failed\n", prog, url_b.c_str());
                rc = 1;
            }
            if (stats_s > 0 && tars_mono_us() >= next_stats) {
                next_stats += static_cast<int64_t>(stats_s * 1e6);
                print_stats(relay);
            }
        }
        relay.stop();
        print_stats(relay);
    }
    lcm_destroy(a);
    lcm_destroy(b);
    return rc;
}
