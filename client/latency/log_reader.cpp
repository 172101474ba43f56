#include "log_reader.hpp"

#include <sys/stat.h>

#include <cerrno>
#include <cstdio>
#include <cstdint>
#include <cstring>

namespace tars::latency
{

namespace
{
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
        *err = path + (size_ == 0 ? ": empty log file"
                                  : ": no LCM log event at offset 0 "
                                    "(not an lcm-logger file, or corrupt)");
        return false;
    }
    first_us_ = e->timestamp;
    std::fseek(log_->getFilePtr(), 0, SEEK_SET);
    expect_ = 0;
    return true;
}

namespace
{

bool read_be(FILE *fp, int64_t at, int n, int64_t *out)
{
    unsigned char b[8];
    if (std::fseek(fp, at, SEEK_SET) != 0 ||
        std::fread(b, 1, static_cast<size_t>(n), fp) != static_cast<size_t>(n))
        return false;
    uint64_t v = 0;
    for (int i = 0; i < n; i++)
        v = v << 8 | b[i];
    *out = n == 4 ? static_cast<int32_t>(v) : static_cast<int64_t>(v);
    return true;
}

constexpr int64_t kMagic = static_cast<int32_t>(0xEDA1DA01u);

// The first offset >= from where the sync word starts, or -1.
int64_t find_sync(FILE *fp, int64_t from)
{
    if (std::fseek(fp, from, SEEK_SET) != 0)
        return -1;
    uint32_t w = 0;
    int64_t pos = from;
    int c, have = 0;
    while ((c = std::fgetc(fp)) != EOF) {
        w = w << 8 | static_cast<uint32_t>(c);
        pos++;
        if (++have >= 4 && w == 0xEDA1DA01u)
            return pos - 4;
    }
    return -1;
}

} // namespace

int LogReader::next(LogEventView *ev, std::string *err)
{
    if (ended_)
        return 0;
    FILE *fp = log_->getFilePtr();
    std::string damage;
    for (;;) {
        int64_t before = std::ftell(fp);
        const lcm::LogEvent *e = log_->readNextEvent();
        int64_t after = std::ftell(fp);
        if (e) {
            int64_t len = kEventHeader + static_cast<int64_t>(e->channel.size()) + e->datalen;
            int64_t start = after - len;
            ev->timestamp_us = e->timestamp;
            ev->offset = start;
            ev->channel = e->channel;
            ev->data = e->data;
            ev->size = e->datalen;
            if (start > expect_ && damage.empty()) {
                // LCM's reader searched for the next sync word itself: the
                // bytes between were not an event.
                skipped_ += static_cast<long>(start - expect_);
                damage = path_ + ": corrupt log: " + std::to_string(start - expect_) +
                         " bytes at offset " + std::to_string(expect_) +
                         " are not an LCM event; skipped to the next event at offset " +
                         std::to_string(start);
            }
            expect_ = after;
            if (damage.empty())
                return 1;
            *err = damage;
            return -2;
        }
        if (before >= size_) {
            ended_ = true;
            if (damage.empty())
                return 0;
            *err = damage;
            return -1;
        }
        // LCM gives up on an event that is cut short, has an impossible
        // header, or is not followed by a sync word (it checks the next
        // header). Find where the damage starts: at `before` when its own
        // header is bad, else where this event ends.
        int64_t magic = 0, chan = 0, data = 0, bad_at = before;
        bool header = read_be(fp, before, 4, &magic) && magic == kMagic &&
                      read_be(fp, before + 20, 4, &chan) && read_be(fp, before + 24, 4, &data) &&
                      chan > 0 && chan < 1000 && data >= 0;
        int64_t event_end = header ? before + kEventHeader + chan + data : -1;
        if (header && event_end > size_) {
            ended_ = true;
            *err = (damage.empty() ? "" : damage + "; then ") + path_ +
                   ": truncated log: the event at offset " + std::to_string(before) + " needs " +
                   std::to_string(event_end - before) + " bytes, the file has " +
                   std::to_string(size_ - before) + " left (of " + std::to_string(size_) + ")";
            return -1;
        }
        if (header)
            bad_at = event_end;
        int64_t next = find_sync(fp, bad_at + (bad_at == before ? 1 : 0));
        if (next < 0) {
            ended_ = true;
            *err = (damage.empty() ? "" : damage + "; then ") + path_ +
                   ": truncated or corrupt log: nothing readable at offset " +
                   std::to_string(bad_at) + " or after (the file has " + std::to_string(size_) +
                   " bytes)";
            return -1;
        }
        skipped_ += static_cast<long>(next - before);
        if (damage.empty())
            damage = path_ + ": corrupt log: " + std::to_string(next - bad_at) +
                     " bytes at offset " + std::to_string(bad_at) + " are not an LCM event" +
                     (header ? " (so the event at offset " + std::to_string(before) +
                                   " before them is lost too)"
                             : std::string()) +
                     "; skipped to the next sync word at offset " + std::to_string(next);
        std::fseek(fp, next, SEEK_SET);
        expect_ = next;
    }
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
