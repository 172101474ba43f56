#include "stage_stats.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>

namespace tars::latency
{

double percentile(std::vector<double> v, double p)
{
    if (v.empty())
        return NAN;
    std::sort(v.begin(), v.end());
    double k = p / 100.0 * static_cast<double>(v.size() - 1);
    size_t i = static_cast<size_t>(k);
    double f = k - static_cast<double>(i);
    return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

Summary summarize(const std::vector<double> &v)
{
    Summary s;
    s.n = static_cast<long>(v.size());
    if (v.empty())
        return s;
    s.p50 = percentile(v, 50);
    s.p90 = percentile(v, 90);
    s.p99 = percentile(v, 99);
    s.max = *std::max_element(v.begin(), v.end());
    s.min = *std::min_element(v.begin(), v.end());
    double sum = 0;
    for (double x : v)
        sum += x;
    s.mean = sum / static_cast<double>(v.size());
    return s;
}

void StageStats::put(const char *name, int64_t from_us, int64_t to_us)
{
    // A stage one side never reached (0) has no sample.
    if (from_us == 0 || to_us == 0)
        return;
    stages_[name].push_back(static_cast<double>(to_us - from_us) / 1000.0);
}

void StageStats::add_frame(const tars::stereo_frame_t &f)
{
    frames_++;
    // A pair is complete when its later image is: the later capture and
    // dequeue times are the pair's.
    int64_t cap = std::max(f.left.capture_us, f.right.capture_us);
    int64_t deq = std::max(f.left.dequeue_us, f.right.dequeue_us);
    put("capture_to_dequeue_ms", cap, deq);
    put("dequeue_to_paired_ms", deq, f.paired_us);
    put("paired_to_publish_ms", f.paired_us, f.publish_us);
    put("capture_to_publish_ms", cap, f.publish_us);
}

void StageStats::add_stamps(const tars::latency_stamps_t &s)
{
    stamps_++;
    ClientInfo &c = clients_[s.client];
    c.stamps++;
    if (s.code_capture_us)
        c.codes++;
    if (s.clock_uncertainty_us >= 0) {
        c.offset.valid = true;
        c.offset.offset_us = s.clock_offset_us;
        c.offset.uncertainty_us = s.clock_uncertainty_us;
    }
    // Client-clock stages need no offset.
    put("received_to_decoded_ms", s.received_us, s.decoded_us);
    put("decoded_to_rendered_ms", s.decoded_us, s.rendered_us);
    put("rendered_to_composited_ms", s.rendered_us, s.composited_us);
    put("composited_to_displayed_ms", s.composited_us, s.displayed_us);
    put("received_to_composited_ms", s.received_us, s.composited_us);
    // Server -> client stages: server times moved onto the client's clock.
    bool synced = s.clock_uncertainty_us >= 0 || same_host_;
    if (!synced) {
        unsynced_++;
        return;
    }
    int64_t off = s.clock_uncertainty_us >= 0 ? s.clock_offset_us : 0;
    auto on_client = [off](int64_t server_us) { return server_us ? server_us + off : 0; };
    put("publish_to_received_ms", on_client(s.publish_us), s.received_us);
    put("capture_to_received_ms", on_client(s.capture_us), s.received_us);
    put("capture_to_composited_ms", on_client(s.capture_us), s.composited_us);
    put("capture_to_displayed_ms", on_client(s.capture_us), s.displayed_us);
    // Glass-to-glass from the code read in the composited image.
    put("code_to_composited_ms", on_client(s.code_capture_us), s.composited_us);
    put("code_to_displayed_ms", on_client(s.code_capture_us), s.displayed_us);
}

bool StageStats::write_json(const std::string &path, const OffsetEstimate &own,
                            std::string *err) const
{
    std::string tmp = path + ".tmp";
    FILE *f = std::fopen(tmp.c_str(), "w");
    if (!f) {
        *err = path + ": " + std::strerror(errno);
        return false;
    }
    std::fprintf(f, "{\n");
    for (const auto &[name, v] : stages_) {
        Summary s = summarize(v);
        std::fprintf(f,
                     "  \"%s\": {\"p50\": %.4f, \"p90\": %.4f, \"p99\": %.4f, \"max\": %.4f, "
                     "\"min\": %.4f, \"mean\": %.4f, \"n\": %ld},\n",
                     name.c_str(), s.p50, s.p90, s.p99, s.max, s.min, s.mean, s.n);
    }
    if (own.valid)
        std::fprintf(f,
                     "  \"clock\": {\"offset_us\": %lld, \"uncertainty_us\": %lld, "
                     "\"samples\": %ld},\n",
                     static_cast<long long>(own.offset_us),
                     static_cast<long long>(own.uncertainty_us), own.samples);
    std::fprintf(f, "  \"clients\": {");
    bool first = true;
    for (const auto &[name, c] : clients_) {
        std::string esc;
        for (char ch : name)
            if (ch != '"' && ch != '\\' && static_cast<unsigned char>(ch) >= 0x20)
                esc += ch;
        std::fprintf(f, "%s\n    \"%s\": {\"stamps\": %ld, \"codes\": %ld", first ? "" : ",",
                     esc.c_str(), c.stamps, c.codes);
        if (c.offset.valid)
            std::fprintf(f, ", \"offset_us\": %lld, \"uncertainty_us\": %lld",
                         static_cast<long long>(c.offset.offset_us),
                         static_cast<long long>(c.offset.uncertainty_us));
        std::fprintf(f, "}");
        first = false;
    }
    std::fprintf(f, "%s},\n", first ? "" : "\n  ");
    std::fprintf(f,
                 "  \"counts\": {\"frames\": %ld, \"stamps\": %ld, \"unsynchronised\": %ld}\n}\n",
                 frames_, stamps_, unsynced_);
    bool ok = std::fflush(f) == 0 && !std::ferror(f);
    ok = std::fclose(f) == 0 && ok;
    if (!ok || std::rename(tmp.c_str(), path.c_str()) != 0) {
        *err = path + ": cannot write (" + std::strerror(errno) + ")";
        std::remove(tmp.c_str());
        return false;
    }
    return true;
}

} // namespace tars::latency
