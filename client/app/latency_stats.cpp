#include "latency_stats.hpp"

#include <algorithm>
#include <cmath>

namespace tars::client
{

LatencyStats::LatencyStats() : bins_(kBins + 1, 0) {}

void LatencyStats::add(double ms)
{
    if (!std::isfinite(ms))
        return;
    int bin = ms <= 0 ? 0 : static_cast<int>(ms / kBinMs);
    bin = std::min(bin, kBins);
    bins_[static_cast<size_t>(bin)]++;
    count_++;
    sum_ += ms;
    max_ = count_ == 1 ? ms : std::max(max_, ms);
}

double LatencyStats::quantile_ms(double q) const
{
    if (count_ == 0)
        return 0;
    q = std::clamp(q, 0.0, 1.0);
    // The smallest bin whose cumulative count reaches ceil(q * count).
    int64_t want = std::max<int64_t>(1, static_cast<int64_t>(std::ceil(q * double(count_))));
    int64_t seen = 0;
    for (int b = 0; b <= kBins; b++) {
        seen += bins_[static_cast<size_t>(b)];
        if (seen >= want)
            return b == kBins ? max_ : std::min(max_, (b + 1) * kBinMs);
    }
    return max_;
}

void LatencyStats::clear()
{
    std::fill(bins_.begin(), bins_.end(), 0);
    count_ = 0;
    sum_ = max_ = 0;
}

} // namespace tars::client
