#include "relay.hpp"

#include <cstring>

#include "tars_time.h"

namespace tars::netem
{

namespace
{
constexpr int64_t kEchoForgetUs = 5000000; // an own message not back after 5 s never will be
}

uint64_t EchoFilter::hash(const std::string &channel, const void *data, size_t n)
{
    // FNV-1a over the channel, then over the payload 8 bytes at a time (a
    // raw 1.8 MB stereo pair hashes in a fraction of a millisecond).
    uint64_t h = 1469598103934665603ull;
    auto mix = [&h](uint64_t v) {
        h ^= v;
        h *= 1099511628211ull;
    };
    for (unsigned char c : channel)
        mix(c);
    mix(0x100 | (n & 0xff));
    mix(n);
    const unsigned char *p = static_cast<const unsigned char *>(data);
    size_t i = 0;
    for (; i + 8 <= n; i += 8) {
        uint64_t w;
        std::memcpy(&w, p + i, 8);
        mix(w);
    }
    for (; i < n; i++)
        mix(p[i]);
    return h;
}

void EchoFilter::expire(int64_t now_us)
{
    if (now_us - last_expire_us_ < 1000000)
        return;
    last_expire_us_ = now_us;
    for (auto it = seen_.begin(); it != seen_.end();)
        it = now_us - it->second > kEchoForgetUs ? seen_.erase(it) : std::next(it);
}

void EchoFilter::add(const std::string &channel, const void *data, size_t n, int64_t now_us)
{
    uint64_t h = hash(channel, data, n);
    std::lock_guard<std::mutex> lk(mu_);
    expire(now_us);
    seen_.emplace(h, now_us);
}

bool EchoFilter::consume(const std::string &channel, const void *data, size_t n, int64_t now_us)
{
    uint64_t h = hash(channel, data, n);
    std::lock_guard<std::mutex> lk(mu_);
    auto it = seen_.find(h);
    if (it == seen_.end())
        return false;
    seen_.erase(it);
    return true;
}

// One direction: a queue ordered by release time and a thread that
// publishes each message when its time comes (publishing a big frame blocks
// for milliseconds; the receiving side must never wait for it).
class Direction
{
  public:
    Direction(lcm_t *to, EchoFilter *to_echo, const Impairment &imp, const std::string &impair_re,
              size_t queue_bytes, uint64_t seed)
        : to_(to), echo_(to_echo), impairer_(imp, seed), impaired_(imp.any()),
          impair_re_(impair_re, std::regex::extended), queue_bytes_(queue_bytes),
          thread_([this] { run(); })
    {
    }
    ~Direction()
    {
        stop();
    }
    void stop()
    {
        {
            std::lock_guard<std::mutex> lk(mu_);
            stopping_ = true;
        }
        cv_.notify_all();
        if (thread_.joinable())
            thread_.join();
    }
    void push(const char *channel, const void *data, size_t n)
    {
        int64_t now = tars_mono_us();
        stats.received++;
        int64_t release[2] = {now, now};
        int copies = 1;
        bool reordered = false;
        bool impaired = impaired_ && std::regex_match(channel, impair_re_);
        if (impaired) {
            copies = impairer_.decide(now, n, release, &reordered);
        } else {
            stats.passthrough++;
        }
        if (copies == 0) {
            stats.lost++;
            return;
        }
        if (copies == 2)
            stats.duplicated++;
        if (reordered)
            stats.reordered++;
        std::lock_guard<std::mutex> lk(mu_);
        for (int k = 0; k < copies; k++) {
            if (held_bytes_ + n > queue_bytes_) {
                stats.overflow++;
                continue;
            }
            held_bytes_ += n;
            const unsigned char *p = static_cast<const unsigned char *>(data);
            // Same release time: first in, first out (multimap keeps insertion order).
            queue_.emplace(release[k], Msg{channel, std::vector<unsigned char>(p, p + n)});
        }
        cv_.notify_one();
    }
    size_t held() const
    {
        std::lock_guard<std::mutex> lk(mu_);
        return queue_.size();
    }
    DirectionStats stats;

  private:
    struct Msg {
        std::string channel;
        std::vector<unsigned char> data;
    };
    void run()
    {
        std::unique_lock<std::mutex> lk(mu_);
        while (!stopping_) {
            if (queue_.empty()) {
                cv_.wait(lk);
                continue;
            }
            int64_t due = queue_.begin()->first, now = tars_mono_us();
            if (due > now) {
                cv_.wait_for(lk, std::chrono::microseconds(due - now));
                continue;
            }
            Msg m = std::move(queue_.begin()->second);
            queue_.erase(queue_.begin());
            held_bytes_ -= m.data.size();
            lk.unlock();
            echo_->add(m.channel, m.data.data(), m.data.size(), tars_mono_us());
            if (lcm_publish(to_, m.channel.c_str(), m.data.data(),
                            static_cast<unsigned>(m.data.size())) == 0)
                stats.sent++;
            else
                stats.failed++;
            lk.lock();
        }
    }
    lcm_t *to_;
    EchoFilter *echo_;
    Impairer impairer_;
    bool impaired_;
    std::regex impair_re_;
    size_t queue_bytes_, held_bytes_ = 0;
    mutable std::mutex mu_;
    std::condition_variable cv_;
    std::multimap<int64_t, Msg> queue_;
    bool stopping_ = false;
    std::thread thread_; // last: started once everything above exists
};

Relay::Relay(lcm_t *a, lcm_t *b, const RelayConfig &cfg) : a_(a), b_(b)
{
    dir_[0] = std::make_unique<Direction>(b, &echo_[1], cfg.a_to_b, cfg.impair_channels,
                                          cfg.queue_bytes, cfg.seed);
    dir_[1] = std::make_unique<Direction>(a, &echo_[0], cfg.b_to_a, cfg.impair_channels,
                                          cfg.queue_bytes, cfg.seed * 7919 + 1);
}

Relay::~Relay()
{
    stop();
    for (size_t i = 0; i < subs_.size(); i++)
        lcm_unsubscribe(i % 2 ? b_ : a_, subs_[i]);
}

void Relay::on_a(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    Relay *r = static_cast<Relay *>(user);
    if (r->echo_[0].consume(channel, rbuf->data, rbuf->data_size, tars_mono_us()))
        return;
    r->dir_[0]->push(channel, rbuf->data, rbuf->data_size);
}

void Relay::on_b(const lcm_recv_buf_t *rbuf, const char *channel, void *user)
{
    Relay *r = static_cast<Relay *>(user);
    if (r->echo_[1].consume(channel, rbuf->data, rbuf->data_size, tars_mono_us()))
        return;
    r->dir_[1]->push(channel, rbuf->data, rbuf->data_size);
}

bool Relay::start(const std::string &channels, std::string *err)
{
    lcm_subscription_t *sa = lcm_subscribe(a_, channels.c_str(), on_a, this);
    lcm_subscription_t *sb = lcm_subscribe(b_, channels.c_str(), on_b, this);
    if (!sa || !sb) {
        *err = "cannot subscribe to '" + channels + "'";
        return false;
    }
    // LCM keeps 30 messages per subscription by default and drops beyond;
    // a burst of small messages must be queued in the relay, not lost here.
    lcm_subscription_set_queue_capacity(sa, 1000);
    lcm_subscription_set_queue_capacity(sb, 1000);
    subs_ = {sa, sb};
    return true;
}

void Relay::stop()
{
    for (auto &d : dir_)
        if (d)
            d->stop();
}

const DirectionStats &Relay::stats(int dir) const
{
    return dir_[dir]->stats;
}
size_t Relay::held(int dir) const
{
    return dir_[dir]->held();
}

} // namespace tars::netem
