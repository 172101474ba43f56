// The latency harness measured: the clock-offset error of tars-latency
// against a server clock skewed by a known amount, the delay error of
// tars-netem at a 1 s setting, and glass-to-glass (the emulator's capture
// code read back from the composited image) with every stage's p50/p99 on
// the emulated lab, as tars-latency reports them. One flat JSON object.
#include <lcm/lcm.h>

#include <opencv2/core.hpp>
#include <opencv2/core/persistence.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>
#include <thread>
#include <vector>

#include "clock_pong.h"
#include "proc_util.h"
#include "stage_stats.hpp"

#ifndef TARS_BIN_DIR
#error "TARS_BIN_DIR must name build/bin"
#endif
#ifndef TARS_LAB_CALIB
#error "TARS_LAB_CALIB must name firmware_shims/lab"
#endif

namespace {

std::string out = "{";
void put(const std::string &k, double v)
{
    char buf[160];
    std::snprintf(buf, sizeof buf, "%s\"%s\": %.6g", out.size() > 1 ? ", " : "", k.c_str(), v);
    out += buf;
}

std::string url(int port)
{
    return "udpm://239.255.76.67:" + std::to_string(port) + "?ttl=0&recv_buf_size=8388608";
}
std::string bin(const char *n) { return std::string(TARS_BIN_DIR) + "/" + n; }

int64_t mono_us()
{
    timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<int64_t>(ts.tv_sec) * 1000000 + ts.tv_nsec / 1000;
}

const int64_t kSkew = 3141592;
int64_t skewed() { return mono_us() + kSkew; }

bool start(test_proc_t *p, std::vector<std::string> args, const char *ready)
{
    std::vector<char *> a;
    for (auto &s : args)
        a.push_back(s.data());
    a.push_back(nullptr);
    if (test_proc_start(p, a.data(), nullptr, ready ? TEST_PROC_STDOUT : 0))
        return false;
    char line[512];
    return !ready || test_proc_wait_line(p, ready, 20000, line, sizeof line) == 0;
}

std::string tmpdir()
{
    char t[] = "/tmp/tars-bench-latency-XXXXXX";
    return mkdtemp(t);
}

bool clock_offset()
{
    lcm_t *lcm = lcm_create(url(7861).c_str());
    clock_pong_t *pong = lcm ? clock_pong_create(lcm, skewed) : nullptr;
    if (!pong)
        return false;
    std::atomic<bool> stop{false};
    std::thread t([&] {
        while (!stop)
            lcm_handle_timeout(lcm, 20);
    });
    std::string dir = tmpdir(), json = dir + "/clock.json";
    test_proc_t p;
    bool ok = start(&p, {bin("tars-latency"), "--lcm", url(7861), "--duration", "5", "--json",
                         json, "--no-frames", "--quiet"},
                    nullptr) &&
              test_proc_wait(&p, 30000) == 0;
    stop = true;
    t.join();
    clock_pong_destroy(pong);
    lcm_destroy(lcm);
    if (!ok)
        return false;
    cv::FileStorage fs(json, cv::FileStorage::READ | cv::FileStorage::FORMAT_JSON);
    double off = fs["clock"]["offset_us"].real(), unc = fs["clock"]["uncertainty_us"].real();
    put("clock_offset_error_us", std::fabs(off + kSkew));
    put("clock_offset_uncertainty_us", unc);
    if (std::system(("rm -rf '" + dir + "'").c_str()) != 0)
        std::fprintf(stderr, "bench_latency: cannot remove %s\n", dir.c_str());
    return true;
}

struct Probe {
    std::vector<int64_t> delay_us;
    static void on(const lcm_recv_buf_t *rb, const char *, void *u)
    {
        int64_t t;
        if (rb->data_size >= 8) {
            std::memcpy(&t, rb->data, 8);
            static_cast<Probe *>(u)->delay_us.push_back(mono_us() - t);
        }
    }
};

bool netem_delay()
{
    test_proc_t n;
    if (!start(&n, {bin("tars-netem"), "--in", url(7862), "--out", url(7863), "--delay-ms", "1000"},
               "ready"))
        return false;
    lcm_t *a = lcm_create(url(7862).c_str()), *b = lcm_create(url(7863).c_str());
    Probe pr;
    lcm_subscribe(b, "BENCH_PROBE", Probe::on, &pr);
    for (int i = 0; i < 100; i++) {
        int64_t t = mono_us();
        lcm_publish(a, "BENCH_PROBE", &t, sizeof t);
        int64_t next = t + 20000;
        while (mono_us() < next)
            lcm_handle_timeout(b, 1);
    }
    int64_t end = mono_us() + 1500000;
    while (mono_us() < end)
        lcm_handle_timeout(b, 10);
    test_proc_stop(&n, 3000);
    lcm_destroy(a);
    lcm_destroy(b);
    if (pr.delay_us.size() < 50)
        return false;
    std::vector<double> err_ms;
    for (int64_t d : pr.delay_us)
        err_ms.push_back(std::fabs(d / 1000.0 - 1000.0));
    put("netem_delay_error_ms", tars::latency::percentile(err_ms, 50));
    put("netem_delay_error_p99_ms", tars::latency::percentile(err_ms, 99));
    return true;
}

bool glass_to_glass()
{
    std::string dir = tmpdir(), json = dir + "/lab.json";
    test_proc_t lab, client, lat;
    if (!start(&lab, {bin("tars-lab"), "--lcm", url(7864), "--motion", "demo"}, "ready"))
        return false;
    bool ok = start(&client, {bin("tars-client"), "--headless", "--lcm", url(7864), "--calib",
                              TARS_LAB_CALIB, "--out", dir + "/c", "--every", "1000000",
                              "--duration", "17"},
                    nullptr);
    ok = ok && start(&lat, {bin("tars-latency"), "--lcm", url(7864), "--duration", "15", "--json",
                            json, "--quiet"},
                     nullptr) &&
         test_proc_wait(&lat, 40000) == 0;
    test_proc_stop(&client, 5000);
    test_proc_stop(&lab, 5000);
    if (!ok)
        return false;
    cv::FileStorage fs(json, cv::FileStorage::READ | cv::FileStorage::FORMAT_JSON);
    cv::FileNode g = fs["code_to_composited_ms"];
    if (g.empty())
        return false;
    put("glass_to_glass_code_p50_ms", g["p50"].real());
    put("glass_to_glass_code_p99_ms", g["p99"].real());
    // Every stage tars-latency saw, for the profile in docs/performance.md.
    for (cv::FileNodeIterator it = fs.root().begin(); it != fs.root().end(); ++it) {
        std::string name = (*it).name();
        if (name.size() > 3 && name.compare(name.size() - 3, 3, "_ms") == 0 && (*it).isMap()) {
            std::string base = name.substr(0, name.size() - 3);
            put("latency_" + base + "_p50_ms", (*it)["p50"].real());
            put("latency_" + base + "_p99_ms", (*it)["p99"].real());
        }
    }
    if (std::system(("rm -rf '" + dir + "'").c_str()) != 0)
        std::fprintf(stderr, "bench_latency: cannot remove %s\n", dir.c_str());
    return true;
}

} // namespace

int main()
{
    if (!clock_offset())
        std::fprintf(stderr, "bench_latency: clock offset run failed\n");
    if (!netem_delay())
        std::fprintf(stderr, "bench_latency: netem delay run failed\n");
    if (!glass_to_glass())
        std::fprintf(stderr, "bench_latency: glass-to-glass run failed\n");
    std::printf("%s}\n", out.c_str());
    return out.size() > 1 ? 0 : 1;
}
