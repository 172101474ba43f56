// DIR/pairs.csv: one line per rendered pair, so a user (or a test) can tie
// each PNG to its stage timestamps and to the joint state that was drawn,
// and latency can be measured over every pair, written or not.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>

#include "tars/joint_state_t.hpp"
#include "tars/stereo_frame_t.hpp"

namespace tars::client
{

class PairLog
{
  public:
    PairLog() = default;
    PairLog(const PairLog &) = delete;
    PairLog &operator=(const PairLog &) = delete;
    ~PairLog();
    // Creates (truncates) the file and writes the header line.
    bool open(const std::string &path, std::string *err);
    // js may be null (no joint state known: the q columns are empty); png
    // says whether this pair's PNG files were written. reg_px: the live
    // registration error per eye (mean px), NaN or null = not measured
    // (empty columns).
    bool append(const tars::stereo_frame_t &f, const tars::joint_state_t *js, int64_t composited_us,
                bool png, std::string *err, const double *reg_px = nullptr);

  private:
    std::FILE *f_ = nullptr;
    std::string path_;
};

} // namespace tars::client
