#include "transport_harness.hpp"
#include "tars_time.h"

#include <lcm/lcm-cpp.hpp>

#include <algorithm>
#include <cstdint>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <dirent.h>
#include <fstream>
#include <map>
#include <sstream>
#include <unistd.h>

#include "proc_util.h"
#include "tars/stereo_frame_t.hpp"

namespace tars::test {

namespace {

struct Listener {
    int64_t count_from_us = 0;
    int64_t count_until_us = INT64_MAX; // pairs published after this are not counted
    bool started = false;
    int64_t first_id = 0, last_id = 0, first_dropped = 0, last_dropped = 0;
    int64_t last_seq[2] = {0, 0};
    TransportResult *r = nullptr;

    void on_stereo(const lcm::ReceiveBuffer *, const std::string &, const tars::stereo_frame_t *m)
    {
        int64_t now = tars_mono_us();
        if (now < count_from_us || m->publish_us > count_until_us)
            return;
        int64_t cap = std::max(m->left.capture_us, m->right.capture_us);
        if (!started) {
            started = true;
            first_id = m->pair_id;
            first_dropped = m->dropped_pairs;
        } else {
            // Pairs are formed from consecutive frames of both cameras: a
            // sequence jump beyond the pair ids skipped means lost frames.
            int64_t ids = m->pair_id - last_id;
            int64_t ds[2] = {m->left.sequence - last_seq[0], m->right.sequence - last_seq[1]};
            for (int64_t d : ds)
                if (d > ids)
                    r->sequence_gaps += d - ids;
        }
        last_id = m->pair_id;
        last_dropped = m->dropped_pairs;
        last_seq[0] = m->left.sequence;
        last_seq[1] = m->right.sequence;
        r->received++;
        if (m->left.format == tars::image_t::FORMAT_JPEG)
            r->jpeg_pairs++;
        r->capture_to_publish_ms.push_back((m->publish_us - cap) / 1000.0);
        r->capture_to_receive_ms.push_back((now - cap) / 1000.0);
    }
};

// utime+stime ticks of a process and of each of its threads (by name).
struct CpuSample {
    long long process = 0;
    std::map<std::string, long long> threads;
};

long long stat_ticks(const std::string &path, std::string *name)
{
    std::ifstream f(path);
    std::string s((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    auto open = s.find('('), close = s.rfind(')');
    if (open == std::string::npos || close == std::string::npos)
        return -1;
    if (name)
        *name = s.substr(open + 1, close - open - 1);
    std::istringstream rest(s.substr(close + 2));
    std::string field;
    long long utime = 0, stime = 0;
    for (int i = 3; i <= 15 && rest >> field; i++) {
        if (i == 14)
            utime = std::stoll(field);
        if (i == 15)
            stime = std::stoll(field);
    }
    return utime + stime;
}

pid_t find_child(pid_t parent, const char *comm)
{
    DIR *d = opendir("/proc");
    pid_t found = -1;
    while (dirent *e = d ? readdir(d) : nullptr) {
        pid_t pid = static_cast<pid_t>(std::atoi(e->d_name));
        if (pid <= 0)
            continue;
        std::ifstream f("/proc/" + std::string(e->d_name) + "/stat");
        std::string s((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
        auto close = s.rfind(')');
        auto open = s.find('(');
        if (close == std::string::npos || open == std::string::npos)
            continue;
        std::istringstream rest(s.substr(close + 2));
        char state;
        long ppid;
        rest >> state >> ppid;
        if (ppid == parent && s.substr(open + 1, close - open - 1) == comm) {
            found = pid;
            break;
        }
    }
    if (d)
        closedir(d);
    return found;
}

CpuSample sample_cpu(pid_t pid)
{
    CpuSample c;
    std::string base = "/proc/" + std::to_string(pid);
    c.process = stat_ticks(base + "/stat", nullptr);
    if (DIR *d = opendir((base + "/task").c_str())) {
        while (dirent *e = readdir(d)) {
            if (e->d_name[0] == '.')
                continue;
            std::string name;
            long long t = stat_ticks(base + "/task/" + e->d_name + "/stat", &name);
            if (t >= 0)
                c.threads[name] += t;
        }
        closedir(d);
    }
    return c;
}

} // namespace

double percentile(std::vector<double> v, double p)
{
    if (v.empty())
        return NAN;
    std::sort(v.begin(), v.end());
    double k = p / 100.0 * (v.size() - 1);
    size_t i = static_cast<size_t>(k);
    double f = k - i;
    return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

TransportResult run_transport(const TransportRun &run)
{
    TransportResult r;
    lcm::LCM lcm(run.url);
    if (!lcm.good()) {
        r.error = "cannot open LCM URL " + run.url;
        return r;
    }
    Listener l;
    l.r = &r;
    lcm.subscribe("TARS_STEREO", &Listener::on_stereo, &l);

    std::vector<std::string> args = {run.lab_bin, "--lcm", run.url};
    args.insert(args.end(), run.lab_args.begin(), run.lab_args.end());
    std::vector<char *> argv;
    for (auto &a : args)
        argv.push_back(a.data());
    argv.push_back(nullptr);
    test_proc_t lab;
    if (test_proc_start(&lab, argv.data(), nullptr, TEST_PROC_STDOUT) != 0) {
        r.error = "cannot start " + run.lab_bin;
        return r;
    }
    char line[512];
    if (int rc = test_proc_wait_line(&lab, "ready", 15000, line, sizeof line)) {
        test_proc_stop(&lab, 3000);
        r.error = std::string("tars-lab not ready: ") + std::strerror(-rc);
        return r;
    }
    pid_t server = find_child(lab.pid, "tars-server");
    int64_t t0 = tars_mono_us();
    l.count_from_us = t0 + static_cast<int64_t>(run.warmup_s * 1e6);
    int64_t end = l.count_from_us + static_cast<int64_t>(run.duration_s * 1e6);
    CpuSample c0;
    bool cpu_started = false;
    while (tars_mono_us() < end) {
        if (!cpu_started && tars_mono_us() >= l.count_from_us && server > 0) {
            c0 = sample_cpu(server);
            cpu_started = true;
        }
        lcm.handleTimeout(50);
    }
    CpuSample c1 = server > 0 ? sample_cpu(server) : CpuSample{};
    l.count_until_us = tars_mono_us();
    double window = (l.count_until_us - l.count_from_us) / 1e6;
    // Receive what is still in flight for pairs published inside the window
    // (same host: publish_us is on our clock); bounded, the lab goes on.
    int64_t drain_end = tars_mono_us() + 200000;
    while (tars_mono_us() < drain_end)
        lcm.handleTimeout(20);
    int lab_rc = test_proc_stop(&lab, 5000);
    r.seconds = window;
    if (l.started) {
        r.published_span = l.last_id - l.first_id + 1;
        r.server_dropped = l.last_dropped - l.first_dropped;
        r.lost_in_transport = r.published_span - r.server_dropped - r.received;
    }
    double hz = static_cast<double>(sysconf(_SC_CLK_TCK));
    if (cpu_started && window > 0) {
        r.cpu_server_percent = (c1.process - c0.process) / hz / window * 100.0;
        for (const auto &[name, ticks] : c1.threads)
            r.cpu_threads.emplace_back(name, (ticks - c0.threads[name]) / hz / window * 100.0);
    }
    r.ok = r.received > 0 && lab_rc == 0;
    if (!r.ok)
        r.error = r.received == 0 ? "no pair received" : "tars-lab exit " + std::to_string(lab_rc);
    return r;
}

} // namespace tars::test
