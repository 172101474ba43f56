// Clock offset between this host and the server, NTP-style over LCM
// (docs/latency.md): we send clock_ping_t{t1} on TARS_CLOCK_PING, the server
// answers clock_pong_t{t1, t2, t3}, we note t4 on receipt. For one exchange
//   offset = ((t1 - t2) + (t4 - t3)) / 2      (ours - server's)
//   delay  = (t4 - t1) - (t3 - t2)            (the round trip on the wire)
// and the true offset lies within delay / 2 of the estimate whatever the
// asymmetry of the two paths, so the exchange with the smallest delay in a
// recent window gives the estimate and its uncertainty.
#pragma once

#include <lcm/lcm-cpp.hpp>

#include <cstdint>
#include <deque>
#include <functional>
#include <string>

#include "tars/clock_pong_t.hpp"
#include "tars_time.h"

namespace tars::latency
{

inline constexpr const char *kPingChannel = "TARS_CLOCK_PING";
inline constexpr const char *kPongChannel = "TARS_CLOCK_PONG";

struct OffsetEstimate {
    bool valid = false;
    int64_t offset_us = 0;       // our clock - server clock
    int64_t uncertainty_us = -1; // |true - estimate| <= this
    long samples = 0;            // exchanges in the window
};

// The pure estimator: no clock, no I/O.
class OffsetEstimator
{
  public:
    explicit OffsetEstimator(size_t window = 32) : window_(window) {}
    // Ignores impossible samples (t4 < t1, t3 < t2, or a negative delay).
    void add(int64_t t1, int64_t t2, int64_t t3, int64_t t4);
    OffsetEstimate estimate() const;

  private:
    struct Sample {
        int64_t offset2, delay; // 2 * offset (exact), delay
    };
    size_t window_;
    std::deque<Sample> samples_;
};

// Sends pings on an LCM handle the caller pumps, and keeps the estimate.
class ClockPinger
{
  public:
    // now: this host's CLOCK_MONOTONIC µs (replaceable for tests).
    ClockPinger(lcm::LCM *lcm, double period_s = 0.25, std::function<int64_t()> now = nullptr);
    ~ClockPinger();
    // Sends a ping when one is due; call from the loop that handles lcm.
    void tick();
    OffsetEstimate estimate() const
    {
        return est_.estimate();
    }
    long pongs() const
    {
        return pongs_;
    }
    // TARS_CLOCK_PONG datagrams that did not decode (skipped).
    long bad() const
    {
        return bad_;
    }
    const std::string &sender() const
    {
        return sender_;
    }

  private:
    void on_pong(const lcm::ReceiveBuffer *rb, const std::string &channel); // raw: untrusted
    lcm::LCM *lcm_;
    lcm::Subscription *sub_ = nullptr;
    int64_t period_us_;
    std::function<int64_t()> now_;
    std::string sender_;
    int64_t seq_ = 0, next_us_ = 0;
    long pongs_ = 0, bad_ = 0;
    OffsetEstimator est_;
};

int64_t wall_us();
// "host:pid", naming this process in pings and stamps.
std::string process_name();

} // namespace tars::latency
