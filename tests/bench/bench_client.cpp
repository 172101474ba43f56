// Capture -> composited pair latency of the whole chain on one machine:
// tars-lab (emulated cameras at 30 fps, tars-server) -> multicast ->
// tars-client --headless rendering every pair (PNG only for the first).
// Reads the client's pairs.csv (one line per rendered pair, server and
// client monotonic stamps on one host). One flat JSON object on stdout.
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

int main()
{
    const std::string url = "udpm://239.255.76.67:7741?ttl=0&recv_buf_size=4194304";
    std::string lab = std::string(TARS_BIN_DIR) + "/tars-lab";
    std::string client = std::string(TARS_BIN_DIR) + "/tars-client";
    char tmpl[] = "/tmp/tars-bench-client-XXXXXX";
    std::string out = mkdtemp(tmpl);
    std::vector<std::string> lab_args = {lab, "--lcm", url, "--motion", "demo"};
    std::vector<std::string> cl_args = {client, "--headless", "--lcm", url, "--calib", TARS_LAB_CALIB,
                                        "--out", out, "--duration", "15", "--every", "1000000"};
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
        return 1;
    }
    int rc = test_proc_start(&cp, ca.data(), nullptr, 0) ? -1 : test_proc_wait(&cp, 60000);
    test_proc_stop(&lp, 5000);
    if (rc != 0) {
        std::fprintf(stderr, "bench_client: tars-client exit %d\n", rc);
        return 1;
    }
    std::ifstream f(out + "/pairs.csv");
    std::string row;
    std::getline(f, row);
    std::vector<double> lat, pub_to_comp;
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
        lat.push_back((comp - cap) / 1000.0);
        pub_to_comp.push_back((comp - pub) / 1000.0);
    }
    std::string rm = "rm -rf '" + out + "'";
    if (std::system(rm.c_str()) != 0)
        std::fprintf(stderr, "bench_client: could not remove %s\n", out.c_str());
    if (lat.size() < 10) {
        std::fprintf(stderr, "bench_client: only %zu pairs rendered\n", lat.size());
        return 1;
    }
    using tars::test::percentile;
    std::printf("{\"client_capture_to_composited_p50_ms\": %.4g, "
                "\"client_capture_to_composited_p99_ms\": %.4g, "
                "\"client_publish_to_composited_p50_ms\": %.4g, "
                "\"client_rendered_pairs_per_s\": %.4g}\n",
                percentile(lat, 50), percentile(lat, 99), percentile(pub_to_comp, 50),
                (lat.size() - 1) / ((last - first) / 1e6));
    return 0;
}
