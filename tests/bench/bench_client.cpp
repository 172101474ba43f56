// Capture -> composited pair latency of the whole chain on one machine:
// tars-lab (emulated cameras at 30 fps, tars-server) -> multicast ->
// tars-client --headless rendering every pair (PNG only for the first).
// Reads the client's pairs.csv (one line per rendered pair, server and
// client monotonic stamps on one host); then the same with --occlusion on.
// One flat JSON object on stdout.
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "proc_util.h"
#include "transport_harness.hpp"

#ifndef TARS_BIN_DIR
#error "TARS_BIN_DIR must name build/bin"
#endif
#ifndef TARS_LAB_CALIB
#error "TARS_LAB_CALIB must name firmware_shims/lab"
#endif

namespace
{

struct Run {
    std::vector<double> lat, pub_to_comp;
    double pairs_per_s = 0;
};

// tars-lab and tars-client --headless for 15 s with `extra` client flags;
// false (and a message) when a process fails or too few pairs came.
bool run_chain(const std::vector<std::string> &extra, Run *r)
{
    const std::string url = "udpm://239.255.76.67:7741?ttl=0&recv_buf_size=4194304";
    std::string lab = std::string(TARS_BIN_DIR) + "/tars-lab";
    std::string client = std::string(TARS_BIN_DIR) + "/tars-client";
    char tmpl[] = "/tmp/tars-bench-client-XXXXXX";
    std::string out = mkdtemp(tmpl);
    std::vector<std::string> lab_args = {lab, "--lcm", url, "--motion", "demo"};
    std::vector<std::string> cl_args = {client, "--headless", "--lcm", url, "--calib", TARS_LAB_CALIB,
                                        "--out", out, "--duration", "15", "--every", "1000000"};
    cl_args.insert(cl_args.end(), extra.begin(), extra.end());
    auto argv_of = [](std::vector<std::string> &v) {
        std::vector<char *> a;
        for (auto &s : v)
            a.push_back(s.data());
        a.push_back(nullptr);
        return a;
    };
    auto la = argv_of(lab_args), ca = argv_of(cl_args);
    test_proc_t lp, cp;
    char line[256];
    if (test_proc_start(&lp, la.data(), nullptr, TEST_PROC_STDOUT) ||
        test_proc_wait_line(&lp, "ready", 15000, line, sizeof line)) {
        std::fprintf(stderr, "bench_client: tars-lab did not start\n");
        return false;
    }
    int rc = test_proc_start(&cp, ca.data(), nullptr, 0) ? -1 : test_proc_wait(&cp, 60000);
    test_proc_stop(&lp, 5000);
    if (rc != 0) {
        std::fprintf(stderr, "bench_client: tars-client exit %d\n", rc);
        return false;
    }
    std::ifstream f(out + "/pairs.csv");
    std::string row;
    std::getline(f, row);
    long long first = 0, last = 0;
    while (std::getline(f, row)) {
        std::vector<std::string> c;
        std::stringstream ss(row);
        std::string cell;
        while (std::getline(ss, cell, ','))
            c.push_back(cell);
        if (c.size() < 9)
            continue;
        long long cap = std::max(std::stoll(c[1]), std::stoll(c[2]));
        long long pub = std::stoll(c[7]), comp = std::stoll(c[8]);
        if (!first)
            first = comp;
        last = comp;
        r->lat.push_back((comp - cap) / 1000.0);
        r->pub_to_comp.push_back((comp - pub) / 1000.0);
    }
    std::string rm = "rm -rf '" + out + "'";
    if (std::system(rm.c_str()) != 0)
        std::fprintf(stderr, "bench_client: could not remove %s\n", out.c_str());
    if (r->lat.size() < 10) {
        std::fprintf(stderr, "bench_client: only %zu pairs rendered\n", r->lat.size());
        return false;
    }
    r->pairs_per_s = (r->lat.size() - 1) / ((last - first) / 1e6);
    return true;
}

} // namespace

int main()
{
    // The plain chain, then the same with stereo occlusion on (the depth
    // thread and the occlusion step every pair: docs/stereo.md), in this
    // process one after the other, so the ratio compares like with like.
    Run plain, occ;
    if (!run_chain({}, &plain) || !run_chain({"--occlusion", "on"}, &occ))
        return 1;
    using tars::test::percentile;
    std::printf("{\"client_capture_to_composited_p50_ms\": %.4g, "
                "\"client_capture_to_composited_p99_ms\": %.4g, "
                "\"client_publish_to_composited_p50_ms\": %.4g, "
                "\"client_rendered_pairs_per_s\": %.4g, "
                "\"client_occlusion_capture_to_composited_p50_ms\": %.4g, "
                "\"client_occlusion_capture_to_composited_p99_ms\": %.4g, "
                "\"client_occlusion_rendered_pairs_per_s\": %.4g, "
                "\"client_occlusion_pairs_per_s_ratio_plain\": %.3f}\n",
                percentile(plain.lat, 50), percentile(plain.lat, 99),
                percentile(plain.pub_to_comp, 50), plain.pairs_per_s, percentile(occ.lat, 50),
                percentile(occ.lat, 99), occ.pairs_per_s, occ.pairs_per_s / plain.pairs_per_s);
    return 0;
}
