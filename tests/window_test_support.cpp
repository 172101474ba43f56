#include "window_test_support.hpp"

#include <opencv2/imgcodecs.hpp>

#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <chrono>
#include <thread>

extern char **environ;

namespace wt {

std::string bin(const char *name) { return std::string(TARS_BIN_DIR) + "/" + name; }

std::string make_tmpdir()
{
    char tmpl[] = "/tmp/tars-win-XXXXXX";
    char *d = mkdtemp(tmpl);
    return d ? d : "";
}

int sh(const std::string &cmd, std::string *out)
{
    FILE *p = popen(cmd.c_str(), "r");
    if (!p)
        return -1;
    char buf[512];
    std::string all;
    while (fgets(buf, sizeof buf, p))
        all += buf;
    int st = pclose(p);
    if (out)
        *out = all;
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

namespace
{

// test_proc_start with the arguments as strings (environment inherited).
int start_args(test_proc_t *p, std::vector<std::string> &args, int capture)
{
    std::vector<char *> argv;
    for (auto &a : args)
        argv.push_back(a.data());
    argv.push_back(nullptr);
    return test_proc_start(p, argv.data(), nullptr, capture);
}

} // namespace

bool Xvfb::start()
{
    // Xvfb picks a free display itself (its own lock files, atomic) and
    // writes the number on stdout once it accepts clients (-displayfd).
    // Choosing the number here raced: a rig's new server took the number of
    // one still shutting down, and its client met the old server's screens.
    std::vector<std::string> args = {"/usr/bin/Xvfb", "-displayfd", "1"};
    for (size_t k = 0; k < screens.size(); k++)
        args.insert(args.end(), {"-screen", std::to_string(k), screens[k]});
    args.insert(args.end(), {"-nolisten", "tcp"});
    if (start_args(&proc, args, TEST_PROC_STDOUT) != 0)
        return false;
    char line[64];
    int n = -1;
    if (test_proc_wait_line(&proc, "", 20000, line, sizeof line) != 0 ||
        std::sscanf(line, "%d", &n) != 1 || n < 0) {
        test_proc_stop(&proc, 1000);
        return false;
    }
    display = n;
    // The server answering is ours: its screens are the ones asked for.
    std::string info;
    if (sh("xdpyinfo -display " + name() + " 2>/dev/null | grep dimensions:", &info) != 0)
        return false;
    size_t at = 0;
    for (const std::string &sc : screens) {
        const std::string wh = sc.substr(0, sc.rfind('x')) + " pixels";
        at = info.find(wh, at);
        if (at == std::string::npos) {
            std::fprintf(stderr, "Xvfb %s: screens '%s', not the %zu asked for\n", name().c_str(),
                         info.c_str(), screens.size());
            return false;
        }
    }
    return true;
}

void Xvfb::stop()
{
    if (display >= 0)
        test_proc_stop(&proc, 2000);
    display = -1;
}

bool Lab::start(const char *url, const std::vector<std::string> &extra)
{
    std::vector<std::string> args = {bin("tars-lab"), "--lcm", url};
    args.insert(args.end(), extra.begin(), extra.end());
    bool video = false;
    for (const auto &a : extra)
        video = video || a == "--video";
    if (!video) { // the filmed lab by default: the arm in the video
        args.push_back("--video");
        args.push_back("scene");
    }
    if (start_args(&proc, args, TEST_PROC_STDOUT) != 0)
        return false;
    char line[512];
    if (test_proc_wait_line(&proc, "ready", 20000, line, sizeof line) != 0) {
        test_proc_stop(&proc, 3000);
        return false;
    }
    return true;
}

int Lab::stop() { return test_proc_stop(&proc, 5000); }

bool Client::start(const std::vector<std::string> &args, const std::string &display)
{
    std::vector<std::string> env;
    for (char **e = environ; *e; e++)
        if (std::strncmp(*e, "DISPLAY=", 8) != 0)
            env.push_back(*e);
    if (!display.empty())
        env.push_back("DISPLAY=" + display);
    std::vector<char *> envp, argv;
    for (auto &e : env)
        envp.push_back(e.data());
    envp.push_back(nullptr);
    std::vector<std::string> a = args;
    for (auto &s : a)
        argv.push_back(s.data());
    argv.push_back(nullptr);
    return test_proc_start(&proc, argv.data(), envp.data(),
                           TEST_PROC_STDOUT | TEST_PROC_MERGE_STDERR) == 0;
}

bool Client::wait_for(const std::string &needle, int timeout_ms)
{
    if (log.find(needle) != std::string::npos)
        return true;
    char line[2048];
    const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    for (;;) {
        const int left = static_cast<int>(std::chrono::duration_cast<std::chrono::milliseconds>(
                                              end - std::chrono::steady_clock::now())
                                              .count());
        if (left <= 0)
            return false;
        if (test_proc_wait_line(&proc, "", left, line, sizeof line) != 0)
            return false;
        log += std::string(line) + "\n";
        if (std::strstr(line, needle.c_str()))
            return true;
    }
}

int Client::stop()
{
    // SIGTERM first and the closing lines read (for failure messages)
    // before the wait, which closes the pipe.
    if (proc.pid > 0)
        kill(proc.pid, SIGTERM);
    char line[2048];
    while (test_proc_wait_line(&proc, "", 3000, line, sizeof line) == 0)
        log += std::string(line) + "\n";
    return test_proc_stop(&proc, 5000);
}

bool press_keys(const std::string &display, const std::vector<std::string> &keys)
{
    std::string id;
    if (sh("DISPLAY=" + display + " xdotool search --sync --name 'TARS operator' | head -n1",
           &id) != 0 || id.empty())
        return false;
    id.erase(id.find_last_not_of("\n") + 1);
    std::string cmd = "DISPLAY=" + display + " xdotool windowfocus --sync " + id + " key --delay 60";
    for (const auto &k : keys)
        cmd += " " + k;
    return sh(cmd + " >/dev/null 2>&1") == 0;
}

bool chord_keys(const std::string &display, const std::string &hold,
                const std::vector<std::string> &keys)
{
    std::string id;
    if (sh("DISPLAY=" + display + " xdotool search --sync --name 'TARS operator' | head -n1",
           &id) != 0 || id.empty())
        return false;
    id.erase(id.find_last_not_of("\n") + 1);
    std::string cmd = "DISPLAY=" + display + " xdotool windowfocus --sync " + id + " keydown " +
                      hold + " sleep 0.1 key --delay 60";
    for (const auto &k : keys)
        cmd += " " + k;
    cmd += " sleep 0.1 keyup " + hold;
    return sh(cmd + " >/dev/null 2>&1") == 0;
}

bool resize_window(const std::string &display, int w, int h)
{
    return sh("DISPLAY=" + display + " xdotool search --sync --name 'TARS operator' windowsize %@ " +
              std::to_string(w) + " " + std::to_string(h) + " >/dev/null 2>&1") == 0;
}

cv::Mat screenshot(const std::string &display, const std::string &path)
{
    if (sh("import -display " + display + " -window root " + path + " >/dev/null 2>&1") != 0)
        return cv::Mat();
    return cv::imread(path, cv::IMREAD_COLOR);
}

int changed_pixels(const cv::Mat &a, const cv::Mat &b, const cv::Rect &r, int thresh)
{
    int n = 0;
    for (int y = r.y; y < r.y + r.height; y++)
        for (int x = r.x; x < r.x + r.width; x++) {
            const cv::Vec3b p = a.at<cv::Vec3b>(y, x), q = b.at<cv::Vec3b>(y, x);
            n += std::abs(p[0] - q[0]) + std::abs(p[1] - q[1]) + std::abs(p[2] - q[2]) > thresh;
        }
    return n;
}

} // namespace wt
