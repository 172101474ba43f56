// Reading an LCM log file (lcm-logger's format) event by event through
// LCM's own EventLog API, with the byte offset of every event, so a
// truncated or corrupt log is reported where it breaks instead of ending
// quietly (LCM's reader skips garbage to the next sync word and stops at
// a short read without saying so).
#pragma once

#include <lcm/lcm-cpp.hpp>

#include <cstdint>
#include <memory>
#include <string>

namespace tars::latency
{

struct LogEventView {
    int64_t timestamp_us = 0; // the logger's wall clock at receipt
    int64_t offset = 0;       // byte offset of the event in the file
    std::string channel;
    const void *data = nullptr;
    int32_t size = 0;
};

class LogReader
{
  public:
    // False + *err ("FILE: reason") when the file cannot be opened as a log.
    bool open(const std::string &path, std::string *err);
    // 1: *ev filled (valid until the next call); 0: clean end of file;
    // -1: the log ends in a truncated or unreadable event (*err names its
    // offset; next() then returns 0); -2: a corrupt stretch was skipped
    // (*err names its offset and length) and *ev is the event after it.
    int next(LogEventView *ev, std::string *err);
    // Seeks to the first event at or after the log's first timestamp + s.
    bool seek_seconds(double s, std::string *err);
    int64_t first_timestamp_us() const
    {
        return first_us_;
    }
    long skipped_bytes() const
    {
        return skipped_;
    }
    const std::string &path() const
    {
        return path_;
    }

  private:
    std::unique_ptr<lcm::LogFile> log_;
    std::string path_;
    int64_t size_ = 0, expect_ = 0, first_us_ = 0;
    long skipped_ = 0;
    bool ended_ = false;
};

} // namespace tars::latency
