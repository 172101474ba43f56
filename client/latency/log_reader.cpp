#include "log_reader.hpp"

#include <sys/stat.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace tars::latency {

namespace {
// magic, event number, timestamp, channel length, data length
constexpr int64_t kEventHeader = 4 + 8 + 8 + 4 + 4;
} // namespace

bool LogReader::open(const std::string &path, std::string *err)
{
    path_ = path;
    struct stat st;
    if (stat(path.c_str(), &st) != 0) {
        *err = path + ": " + std::strerror(errno);
        return false;
    }
    if (!S_ISREG(st.st_mode)) {
        *err = path + ": not a regular file";
        return false;
    }
    size_ = st.st_size;
    log_ = std::make_unique<lcm::LogFile>(path, "r");
    if (!log_->good()) {
        *err = path + ": cannot open as an LCM log (" + std::strerror(errno) + ")";
        return false;
    }
    // The first timestamp (for seeking by time), then back to the start.
    const lcm::LogEvent *e = log_->readNextEvent();
    if (!e) {
        *err = path + (size_ == 0 ? ": empty log file" : ": no LCM log event at offset 0 "
                                                          "(not an lcm-logger file, or corrupt)");
        return false;
    }
    first_us_ = e->timestamp;
    std::fseek(log_->getFilePtr(), 0, SEEK_SET);
    expect_ = 0;
    return true;
}

int LogReader::next(LogEventView *ev, std::string *err)
{
    if (ended_)
        return 0;
    FILE *fp = log_->getFilePtr();
    long before = std::ftell(fp);
    const lcm::LogEvent *e = log_->readNextEvent();
    long after = std::ftell(fp);
    if (!e) {
        ended_ = true;
        if (before >= size_)
            return 0;
        *err = path_ + ": truncated or corrupt log: the event at offset " +
               std::to_string(before) + " is incomplete (" + std::to_string(size_ - before) +
               " bytes left of " + std::to_string(size_) + ")";
        return -1;
    }
    int64_t len = kEventHeader + static_cast<int64_t>(e->channel.size()) + e->datalen;
    int64_t start = after - len;
    ev->timestamp_us = e->timestamp;
    ev->offset = start;
    ev->channel = e->channel;
    ev->data = e->data;
    ev->size = e->datalen;
    if (start != expect_ && start > expect_) {
        // LCM's reader searched for the next sync word: the bytes between
        // were not an event.
        int64_t bad = expect_;
        skipped_ += static_cast<long>(start - expect_);
        expect_ = after;
        *err = path_ + ": corrupt log: " + std::to_string(start - bad) +
               " bytes at offset " + std::to_string(bad) + " are not an LCM event (skipped to " +
               "the next event at offset " + std::to_string(start) + ")";
        return -2;
    }
    expect_ = after;
    return 1;
}

bool LogReader::seek_seconds(double s, std::string *err)
{
    if (s <= 0)
        return true;
    int64_t t = first_us_ + static_cast<int64_t>(s * 1e6);
    if (log_->seekToTimestamp(t) != 0) {
        *err = path_ + ": cannot seek to " + std::to_string(s) + " s";
        return false;
    }
    expect_ = std::ftell(log_->getFilePtr());
    return true;
}

} // namespace tars::latency
