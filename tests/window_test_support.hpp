// test_window's helpers: an Xvfb server of its own, the lab, the client in
// its window, key presses with xdotool and screenshots with ImageMagick.
#pragma once

#include <opencv2/core.hpp>

#include <string>
#include <vector>

#include "proc_util.h"

namespace wt {

std::string bin(const char *name);
std::string make_tmpdir();
// Runs a shell command, returns its exit status (stdout into *out if given).
int sh(const std::string &cmd, std::string *out = nullptr);

struct Xvfb {
    int display = -1;
    test_proc_t proc{};
    bool start(); // a free :N, 1280x800x24; waits until it answers
    void stop();
    std::string name() const { return ":" + std::to_string(display); }
};

struct Lab {
    test_proc_t proc{};
    bool start(const char *url, const std::vector<std::string> &extra);
    int stop();
};

// The client's stderr, merged into one pipe we read lines from.
struct Client {
    test_proc_t proc{};
    std::string log; // every line read so far
    bool start(const std::vector<std::string> &args, const std::string &display);
    // Reads lines until one contains `needle`; false on timeout or exit.
    bool wait_for(const std::string &needle, int timeout_ms);
    int stop(); // SIGTERM: exit status
};

// xdotool: finds the window by title, focuses it and types `keys`
// (xdotool key names, e.g. "F1", "ctrl+s", "Insert").
bool press_keys(const std::string &display, const std::vector<std::string> &keys);
// Holds `hold` (an xdotool key name, e.g. "x") down while typing `keys`:
// the X/Y/Z chords of docs/operator.md.
bool chord_keys(const std::string &display, const std::string &hold,
                const std::vector<std::string> &keys);
bool resize_window(const std::string &display, int w, int h);
// import -window root: the whole screen.
cv::Mat screenshot(const std::string &display, const std::string &path);
// Pixels in rect where the two screenshots differ by more than `thresh`
// (sum over channels).
int changed_pixels(const cv::Mat &a, const cv::Mat &b, const cv::Rect &r, int thresh);

} // namespace wt
