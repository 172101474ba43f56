// The relay of tars-netem: every message received on one LCM handle is
// impaired (impairment.hpp) and re-published on the other, both ways.
//
// It must not relay its own output back: LCM's UDP multicast delivers a
// message to every subscriber in the group, the publisher included, so what
// the relay publishes on B is received again by its own B subscription. Each
// side keeps the hashes of what it published (EchoFilter) and drops exactly
// those on receipt.
#pragma once

#include <lcm/lcm.h>

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <regex>
#include <string>
#include <thread>
#include <unordered_map>
#include <vector>

#include "impairment.hpp"
#include "tars_time.h"

namespace tars::netem
{

// Hashes (channel + payload) of the messages one handle published, counted,
// each forgotten after a few seconds if it never came back.
class EchoFilter
{
  public:
    void add(const std::string &channel, const void *data, size_t n, int64_t now_us);
    // True (and forgets one instance) when this message is one we published.
    bool consume(const std::string &channel, const void *data, size_t n, int64_t now_us);

  private:
    static uint64_t hash(const std::string &channel, const void *data, size_t n);
    void expire(int64_t now_us);
    std::mutex mu_;
    std::unordered_multimap<uint64_t, int64_t> seen_; // hash -> publish time
    int64_t last_expire_us_ = 0;
};

struct DirectionStats {
    std::atomic<long> received{0}, lost{0}, duplicated{0}, reordered{0}, overflow{0}, sent{0},
        failed{0}, passthrough{0};
};

struct RelayConfig {
    Impairment a_to_b, b_to_a;          // per direction (both equal unless a flag says otherwise)
    std::string impair_channels = ".*"; // channels that get the impairments (full match)
    size_t queue_bytes = 1024ul << 20;  // per direction; a message beyond it is dropped (overflow)
    uint64_t seed = 1;
};

class Direction;

class Relay
{
  public:
    // a and b stay owned by the caller and must outlive the relay.
    Relay(lcm_t *a, lcm_t *b, const RelayConfig &cfg);
    ~Relay();
    // Subscribes `channels` (an LCM regex) on both handles. False on failure.
    bool start(const std::string &channels, std::string *err);
    // Stops the sender threads; messages still held are discarded.
    void stop();
    const DirectionStats &stats(int dir) const; // 0 = A->B, 1 = B->A
    size_t held(int dir) const;

  private:
    static void on_a(const lcm_recv_buf_t *rbuf, const char *channel, void *user);
    static void on_b(const lcm_recv_buf_t *rbuf, const char *channel, void *user);
    lcm_t *a_, *b_;
    EchoFilter echo_[2]; // [0]: what we published on A, [1]: on B
    std::unique_ptr<Direction> dir_[2];
    std::vector<lcm_subscription_t *> subs_;
};

} // namespace tars::netem
