#include "impairment.hpp"

#include <algorithm>
#include <cmath>

namespace tars::netem
{

namespace
{

struct Preset {
    const char *name;
    Impairment imp;
};

// The thesis's LAN (§5, Table 5.3 conditions): client and server on a
// campus network through 100 Mbit/s NICs; the thesis gives no delay or loss
// figures, so a switched LAN's fraction of a millisecond stands in. The WAN
// profiles are typical round-trip figures halved (one way), with the loss
// and capacity of such links; "space-4s" is the thesis's anchor experiment
// (a PUMA tapping task at up to 4 s delay, §2).
const Preset kPresets[] = {
    {"lan-2005", {0.25, 0.1, 0, 0, 0, 100000}},
    {"wan-metro", {5, 1, 0.0001, 0, 0, 50000}},
    {"wan-continental", {40, 5, 0.001, 0, 0, 20000}},
    {"wan-intercontinental", {120, 15, 0.005, 0, 0.001, 10000}},
    {"satellite", {300, 30, 0.01, 0, 0, 5000}},
    {"space-4s", {4000, 0, 0, 0, 0, 0}},
};

} // namespace

bool preset(const std::string &name, Impairment *out)
{
    for (const auto &p : kPresets) {
        if (name == p.name) {
            *out = p.imp;
            return true;
        }
    }
    return false;
}

std::string preset_names()
{
    std::string s;
    for (const auto &p : kPresets)
        s += (s.empty() ? "" : ", ") + std::string(p.name);
    return s;
}

int64_t Impairer::delay_us()
{
    double d = imp_.delay_ms;
    if (imp_.jitter_ms > 0)
        d += (2 * uniform() - 1) * imp_.jitter_ms;
    return static_cast<int64_t>(std::llround(std::max(0.0, d) * 1000));
}

int Impairer::decide(int64_t now_us, size_t bytes, int64_t release_us[2], bool *reordered)
{
    *reordered = false;
    if (imp_.loss > 0 && uniform() < imp_.loss)
        return 0;
    // The link serialises messages: a message starts once the previous one
    // has left, and takes bytes * 8 / rate. Delay is added after it (a
    // propagation delay), as Linux netem does with `rate`.
    int64_t sent_us = now_us;
    if (imp_.rate_kbit > 0) {
        int64_t tx_us = static_cast<int64_t>(std::ceil(bytes * 8.0 / imp_.rate_kbit * 1000.0));
        sent_us = std::max(now_us, link_free_us_) + tx_us;
        link_free_us_ = sent_us;
    }
    // Reordering as in Linux netem: this message skips the delay and so
    // overtakes the ones still held.
    if (imp_.reorder > 0 && uniform() < imp_.reorder) {
        *reordered = true;
        release_us[0] = sent_us;
    } else {
        release_us[0] = sent_us + delay_us();
    }
    if (imp_.duplicate > 0 && uniform() < imp_.duplicate) {
        release_us[1] = sent_us + delay_us();
        return 2;
    }
    return 1;
}

} // namespace tars::netem
