// Drives tars-lab and listens to TARS_STEREO over real UDP multicast, for
// the transport test (zero loss for 30 s) and the transport benchmark.
// Counts every loss there is between the cameras and this receiver:
// frames the driver dropped (sequence gaps), pairs the server formed but
// replaced before publishing (latest-pair policy), and pairs published but
// never received here (UDP fragments lost).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace tars::test {

struct TransportRun {
    std::string lab_bin;          // build/bin/tars-lab
    std::string url;              // udpm://...?ttl=0&recv_buf_size=...
    std::vector<std::string> lab_args; // e.g. {"--fps", "30"}
    double warmup_s = 1.0;        // pairs received before this are not counted
    double duration_s = 30.0;
};

struct TransportResult {
    bool ok = false;              // the lab ran and pairs arrived
    std::string error;
    long received = 0;
    long published_span = 0;      // last - first pair_id + 1 over the window
    long server_dropped = 0;      // latest-pair drops inside the window
    long lost_in_transport = 0;   // published but not received
    long sequence_gaps = 0;       // frames the cameras skipped (both eyes)
    long jpeg_pairs = 0;          // pairs whose images came as JPEG
    double seconds = 0;           // window length
    std::vector<double> capture_to_publish_ms;  // publish_us - later capture
    std::vector<double> capture_to_receive_ms;  // receive - later capture (same host)
    double cpu_server_percent = 0; // tars-server process (incl. emulator threads)
    std::vector<std::pair<std::string, double>> cpu_threads; // per thread name, %
    long total_lost() const { return lost_in_transport + server_dropped + sequence_gaps; }
};

TransportResult run_transport(const TransportRun &run);

double percentile(std::vector<double> v, double p); // p in 0..100; NaN when empty

} // namespace tars::test
