// tars-latency's bookkeeping: stage samples from the server's pairs
// (TARS_STEREO) and the clients' stamps (TARS_LATENCY), their percentiles
// and the JSON file. Stage names are "<from>_to_<to>_ms"; a stage without a
// sample is never reported (docs/latency.md lists them).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "clock_sync.hpp"
#include "tars/latency_stamps_t.hpp"
#include "tars/stereo_frame_t.hpp"

namespace tars::latency
{

struct Summary {
    long n = 0;
    double p50 = 0, p90 = 0, p99 = 0, max = 0, min = 0, mean = 0;
};

// p in 0..100, linear between order statistics; v need not be sorted.
double percentile(std::vector<double> v, double p);
Summary summarize(const std::vector<double> &v);

struct ClientInfo {
    long stamps = 0, codes = 0;
    OffsetEstimate offset; // the client's latest estimate
};

class StageStats
{
  public:
    // same_host: take client - server offset as 0 for clients without an
    // estimate (only right when they share the server's machine).
    explicit StageStats(bool same_host = false) : same_host_(same_host) {}
    void add_frame(const tars::stereo_frame_t &f);
    void add_stamps(const tars::latency_stamps_t &s);
    const std::map<std::string, std::vector<double>> &stages() const
    {
        return stages_;
    }
    long frames() const
    {
        return frames_;
    }
    long stamps() const
    {
        return stamps_;
    }
    long unsynchronised() const
    {
        return unsynced_;
    }
    const std::map<std::string, ClientInfo> &clients() const
    {
        return clients_;
    }
    // The JSON file: one object per stage, then "clock" (tars-latency's own
    // offset to the server, when it has one), "clients" and "counts".
    bool write_json(const std::string &path, const OffsetEstimate &own, std::string *err) const;

  private:
    void put(const char *name, int64_t from_us, int64_t to_us);
    bool same_host_;
    std::map<std::string, std::vector<double>> stages_;
    std::map<std::string, ClientInfo> clients_;
    long frames_ = 0, stamps_ = 0, unsynced_ = 0;
};

} // namespace tars::latency
