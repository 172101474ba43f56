#include "clock_sync.hpp"

#include <unistd.h>

#include <algorithm>

#include "tars/clock_ping_t.hpp"
#include "untrusted_decode.hpp"
#include "tars_time.h"

namespace tars::latency
{

int64_t wall_us()
{
    return tars_wall_us();
}

std::string process_name()
{
    char host[256] = "";
    if (gethostname(host, sizeof host - 1) != 0)
        host[0] = '\0';
    return std::string(host[0] ? host : "localhost") + ":" + std::to_string(getpid());
}

void OffsetEstimator::add(int64_t t1, int64_t t2, int64_t t3, int64_t t4)
{
    int64_t delay = (t4 - t1) - (t3 - t2);
    if (t4 < t1 || t3 < t2 || delay < 0)
        return;
    samples_.push_back({(t1 - t2) + (t4 - t3), delay});
    while (samples_.size() > window_)
        samples_.pop_front();
}

OffsetEstimate OffsetEstimator::estimate() const
{
    OffsetEstimate e;
    if (samples_.empty())
        return e;
    auto best =
        std::min_element(samples_.begin(), samples_.end(),
                         [](const Sample &a, const Sample &b) { return a.delay < b.delay; });
    e.valid = true;
    // Rounded away from the exact half-values so the bound stays a bound.
    e.offset_us = best->offset2 >= 0 ? best->offset2 / 2 : -((-best->offset2) / 2);
    e.uncertainty_us = (best->delay + 1) / 2 + 1;
    e.samples = static_cast<long>(samples_.size());
    return e;
}

ClockPinger::ClockPinger(lcm::LCM *lcm, double period_s, std::function<int64_t()> now)
    : lcm_(lcm), period_us_(static_cast<int64_t>(period_s * 1e6)),
      now_(now ? std::move(now) : std::function<int64_t()>(tars_mono_us)), sender_(process_name())
{
    sub_ = lcm_->subscribe(kPongChannel, &ClockPinger::on_pong, this);
}

ClockPinger::~ClockPinger()
{
    if (sub_)
        lcm_->unsubscribe(sub_);
}

void ClockPinger::tick()
{
    int64_t now = now_();
    if (now < next_us_)
        return;
    next_us_ = now + period_us_;
    tars::clock_ping_t p;
    p.utime = wall_us();
    p.sender = sender_;
    p.seq = ++seq_;
    p.t1_us = now_();
    lcm_->publish(kPingChannel, &p);
}

void ClockPinger::on_pong(const lcm::ReceiveBuffer *rb, const std::string &)
{
    int64_t t4 = now_();
    tars::clock_pong_t m;
    if (!untrusted::decode_untrusted(rb->data, rb->data_size, &m)) {
        bad_++;
        return;
    }
    if (m.sender != sender_ || m.seq < 1 || m.seq > seq_)
        return;
    pongs_++;
    est_.add(m.t1_us, m.t2_us, m.t3_us, t4);
}

} // namespace tars::latency
