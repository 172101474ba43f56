// What tars-netem does to one message: drop it, delay it (with jitter),
// send it twice, let it overtake the queue (reordering), or hold it behind
// earlier ones on a bandwidth-limited link. Pure decisions, no I/O, so a
// seeded Impairer is reproducible. Units: ms for settings, µs for times.
#pragma once

#include <cstdint>
#include <random>
#include <string>

namespace tars::netem
{

struct Impairment {
    double delay_ms = 0;  // one-way delay added to every impaired message
    double jitter_ms = 0; // delay uniform in [delay - jitter, delay + jitter], >= 0
    double loss = 0;      // probability 0..1 that a message is dropped
    double duplicate = 0; // probability 0..1 that it is sent twice
    double reorder = 0;   // probability 0..1 that it is sent at once, overtaking delayed ones
    double rate_kbit = 0; // link rate in kbit/s (1000 bit/s); 0 = unlimited
    bool any() const
    {
        return delay_ms > 0 || jitter_ms > 0 || loss > 0 || duplicate > 0 || reorder > 0 ||
               rate_kbit > 0;
    }
};

// A named set of impairments (docs/latency.md lists them). False when the
// name is unknown.
bool preset(const std::string &name, Impairment *out);
// The preset names, comma-separated, for --help and error messages.
std::string preset_names();

// One direction's decisions. Not thread-safe: one per direction.
class Impairer
{
  public:
    Impairer(const Impairment &imp, uint64_t seed) : imp_(imp), rng_(seed) {}
    // For a message of `bytes` arriving at now_us: how many copies to send
    // (0 = lost, 1, or 2 = duplicated) and when each is released.
    int decide(int64_t now_us, size_t bytes, int64_t release_us[2], bool *reordered);

  private:
    double uniform()
    {
        return std::uniform_real_distribution<double>(0, 1)(rng_);
    }
    int64_t delay_us();
    Impairment imp_;
    std::mt19937_64 rng_;
    int64_t link_free_us_ = 0; // the bandwidth-capped link is busy until then
};

} // namespace tars::netem
