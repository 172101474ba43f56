// tars-client --log FILE: the stereo pairs and joint states of an
// lcm-logger file, handed to the frame loop one pair at a time in log
// order (every pair, none skipped), read through LCM's EventLog API
// (tars::latency::LogReader). Damage is reported with its byte offset.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "log_reader.hpp"
#include "tars/joint_state_t.hpp"
#include "tars/stereo_frame_t.hpp"

namespace tars::client
{

class LogReplay
{
  public:
    // seek_s: start at the first event this many seconds into the log.
    bool open(const std::string &path, double seek_s, std::string *err);
    // Reads up to and including the next TARS_STEREO pair, calling
    // on_joints for every TARS_JOINT_STATE before it. 1: *frame filled and
    // *logged_us is the logger's wall-clock receive time of it; 0: end of
    // the log. Damage (a corrupt stretch, an event that does not decode, a
    // truncated end) goes to *warnings with its offset and is skipped.
    int next(const std::function<void(const tars::joint_state_t &)> &on_joints,
             tars::stereo_frame_t *frame, int64_t *logged_us, std::vector<std::string> *warnings);
    // True when anything was wrong with the log so far.
    bool damaged() const
    {
        return damaged_;
    }

  private:
    tars::latency::LogReader log_;
    bool damaged_ = false;
};

} // namespace tars::client
