// Bounded latency statistics: a fixed histogram instead of one sample per
// pair kept forever (a client running for days with --count 0 must not grow).
// Resolution 0.05 ms up to 2 s, an overflow bin above; count, mean and the
// exact maximum besides. Quantiles are the upper edge of their bin, so they
// are never reported lower than measured.
#pragma once

#include <cstdint>
#include <vector>

namespace tars::client
{

class LatencyStats
{
  public:
    static constexpr double kBinMs = 0.05;
    static constexpr int kBins = 40000; // 0 .. 2000 ms

    LatencyStats();
    void add(double ms); // negative values (clock skew) count in bin 0
    int64_t count() const
    {
        return count_;
    }
    double max_ms() const
    {
        return count_ ? max_ : 0;
    }
    double mean_ms() const
    {
        return count_ ? sum_ / double(count_) : 0;
    }
    // q in [0, 1]; 0 when empty. Samples in the overflow bin report max_ms().
    double quantile_ms(double q) const;
    void clear();

  private:
    std::vector<uint32_t> bins_; // kBins + 1 (overflow)
    int64_t count_ = 0;
    double sum_ = 0, max_ = 0;
};

} // namespace tars::client
