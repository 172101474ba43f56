#include "calib/stereo_live.hpp"

#include "frame_decode.hpp"
#include "frame_rx.hpp"
#include "tars_time.h"

#include <lcm/lcm-cpp.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <future>
#include <map>
#include <memory>

namespace tars::calib
{

std::string progress_bar(double fraction, int w)
{
    int n = int(std::lround(std::clamp(fraction, 0.0, 1.0) * w));
    return "[" + std::string(size_t(n), '#') + std::string(size_t(w - n), '-') + "]";
}

LiveCoverage::LiveCoverage(cv::Size image, int cols, int rows)
    : size_(image), cols_(cols), rows_(rows), pose_(27, false)
{
    for (auto &c : cell_)
        c.assign(size_t(cols * rows), false);
}

std::vector<int> LiveCoverage::cells(int, const std::vector<cv::Point2f> &pts) const
{
    std::vector<int> out;
    for (const cv::Point2f &p : pts) {
        int cx = std::clamp(int(p.x * cols_ / size_.width), 0, cols_ - 1);
        int cy = std::clamp(int(p.y * rows_ / size_.height), 0, rows_ - 1);
        out.push_back(cy * cols_ + cx);
    }
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
}

// The board's inner-corner rectangle in the image (through the homography
// of the corners found): its size against the image (3 bins) and how much
// its opposite edges differ in length, i.e. the tilt about the board's x
// and y axes (3 bins each: toward, flat, away).
int LiveCoverage::pose_bin(const Board &b, const std::vector<int> &ids,
                           const std::vector<cv::Point2f> &pts) const
{
    std::vector<cv::Point2f> obj;
    for (int id : ids) {
        cv::Point3f c = b.corner(id);
        obj.emplace_back(c.x, c.y);
    }
    cv::Mat H = cv::findHomography(obj, pts);
    if (H.empty())
        return -1;
    const float w = float((b.cols - 1) * b.square), h = float((b.rows - 1) * b.square);
    std::vector<cv::Point2f> rect = {{0, 0}, {w, 0}, {0, h}, {w, h}}, q;
    cv::perspectiveTransform(rect, q, H);
    double top = cv::norm(q[1] - q[0]), bottom = cv::norm(q[3] - q[2]);
    double left = cv::norm(q[2] - q[0]), right = cv::norm(q[3] - q[1]);
    std::vector<cv::Point2f> quad = {q[0], q[1], q[3], q[2]};
    double side = std::sqrt(std::abs(cv::contourArea(quad)) / (double(size_.area())));
    auto bin3 = [](double x, double lo, double hi) { return x < lo ? 0 : x < hi ? 1 : 2; };
    const double k = 1.04; // about 20 deg of tilt at arm's length
    int s = bin3(side, 0.22, 0.32);
    int tx = bin3(top / std::max(bottom, 1e-9), 1 / k, k);
    int ty = bin3(left / std::max(right, 1e-9), 1 / k, k);
    return (s * 3 + tx) * 3 + ty;
}

LiveCoverage::Gain LiveCoverage::gain(const Board &b, const std::vector<int> &ids,
                                      const std::vector<cv::Point2f> &l,
                                      const std::vector<cv::Point2f> &r) const
{
    Gain g;
    for (int e = 0; e < 2; ++e)
        for (int c : cells(e, e ? r : l))
            g.cells += !cell_[e][size_t(c)];
    int p = pose_bin(b, ids, l);
    g.pose = p >= 0 && !pose_[size_t(p)];
    return g;
}

void LiveCoverage::add(const Board &b, const std::vector<int> &ids,
                       const std::vector<cv::Point2f> &l, const std::vector<cv::Point2f> &r)
{
    for (int e = 0; e < 2; ++e)
        for (int c : cells(e, e ? r : l))
            cell_[e][size_t(c)] = true;
    int p = pose_bin(b, ids, l);
    if (p >= 0)
        pose_[size_t(p)] = true;
}

double LiveCoverage::fraction(int eye) const
{
    return double(std::count(cell_[eye].begin(), cell_[eye].end(), true)) / cell_[eye].size();
}

int LiveCoverage::poses() const
{
    return int(std::count(pose_.begin(), pose_.end(), true));
}

namespace
{

// The newest TARS_STEREO datagram (older ones queued behind a slow
// detection are skipped: the board view that matters is the current one).
struct Latest {
    std::vector<uint8_t> data;
    bool fresh = false;
    int64_t received = 0;
    void on_raw(const lcm::ReceiveBuffer *rb, const std::string &)
    {
        const uint8_t *p = static_cast<const uint8_t *>(rb->data);
        data.assign(p, p + rb->data_size);
        fresh = true;
        ++received;
    }
};

double max_motion(const std::map<int, cv::Point2f> &prev, const std::vector<int> &ids,
                  const std::vector<cv::Point2f> &pts)
{
    double m = 0;
    for (size_t i = 0; i < ids.size(); ++i) {
        auto it = prev.find(ids[i]);
        if (it == prev.end())
            return 1e9; // another set of corners: not the same view
        m = std::max(m, double(cv::norm(pts[i] - it->second)));
    }
    return m;
}

std::map<int, cv::Point2f> by_id(const std::vector<int> &ids, const std::vector<cv::Point2f> &p)
{
    std::map<int, cv::Point2f> m;
    for (size_t i = 0; i < ids.size(); ++i)
        m[ids[i]] = p[i];
    return m;
}

} // namespace

int collect_live(const LiveOptions &o, const Board &b, const std::atomic<bool> &stop,
                 std::vector<LivePair> *kept, std::string *err, const LiveProgress &progress)
{
    lcm::LCM lcm(o.url);
    if (!lcm.good()) {
        *err = "--lcm " + o.url + ": cannot open";
        return 2;
    }
    Latest latest;
    lcm.subscribe("TARS_STEREO", &Latest::on_raw, &latest);
    const int64_t t0 = tars_mono_us();
    std::unique_ptr<LiveCoverage> cov;
    cv::Size size;
    std::map<int, cv::Point2f> prev[2];
    int64_t pairs_seen = 0, bad = 0;
    std::string last_bad;
    auto status = [&](const std::string &what, bool keep_line) {
        double f = cov ? 0.5 * (cov->fraction(0) + cov->fraction(1)) : 0;
        char b2[256];
        std::snprintf(b2, sizeof b2,
                      "live %s coverage %3.0f %% (L %.0f R %.0f), %2d poses, views %d/%d: %s",
                      progress_bar(f, 20).c_str(), f * 100, cov ? cov->fraction(0) * 100 : 0.0,
                      cov ? cov->fraction(1) * 100 : 0.0, cov ? cov->poses() : 0, int(kept->size()),
                      o.target_views, what.c_str());
        progress(b2, keep_line);
    };
    while (!stop && int(kept->size()) < o.target_views) {
        lcm.handleTimeout(100);
        while (lcm.handleTimeout(0) > 0) {
        }
        if (!latest.fresh) {
            if (pairs_seen == 0 && tars_mono_us() - t0 > int64_t(o.timeout_s * 1e6)) {
                char b2[160];
                std::snprintf(b2, sizeof b2, "no TARS_STEREO frame on %s within %g s (--timeout)",
                              o.url.c_str(), o.timeout_s);
                *err = b2;
                return 1;
            }
            continue;
        }
        latest.fresh = false;
        tars::stereo_frame_t f;
        std::string why;
        cv::Mat bgr[2], grey[2];
        if (!client::decode_stereo(latest.data.data(), latest.data.size(), &f, &why) ||
            !client::decode_image(f.left, "left", &bgr[0], &why) ||
            !client::decode_image(f.right, "right", &bgr[1], &why)) {
            ++bad;
            last_bad = why;
            continue;
        }
        ++pairs_seen;
        for (int e = 0; e < 2; ++e)
            cv::cvtColor(bgr[e], grey[e], cv::COLOR_BGR2GRAY);
        if (!cov) {
            if (grey[0].size() != grey[1].size()) {
                *err = "the left and right images differ in size";
                return 1;
            }
            size = grey[0].size();
            if (!board_fits(b, size.width, size.height)) {
                char b2[200];
                std::snprintf(b2, sizeof b2,
                              "--board %dx%d cannot fit in the cameras' %dx%d images", b.cols,
                              b.rows, size.width, size.height);
                *err = b2;
                return 2;
            }
            cov = std::make_unique<LiveCoverage>(size, o.grid_cols, o.grid_rows);
        } else if (grey[0].size() != size || grey[1].size() != size) {
            status("pair skipped: its images are not the first pair's size", false);
            continue;
        }
        // Both eyes at once (one search is ~0.8 s of a core at 640x480).
        std::future<Detection> right_search =
            std::async(std::launch::async, [&] { return detect_board(grey[1], b); });
        Detection d[2] = {detect_board(grey[0], b), right_search.get()};
        if (!d[0].found || !d[1].found) {
            prev[0].clear(), prev[1].clear();
            status(std::string("board not in ") + (!d[0].found && !d[1].found ? "either eye"
                                                   : !d[0].found              ? "the left eye"
                                                                              : "the right eye"),
                   false);
            continue;
        }
        std::vector<cv::Point3f> obj;
        std::vector<cv::Point2f> pl, pr;
        common_points(b, d[0], d[1], &obj, &pl, &pr);
        std::vector<int> ids;
        {
            std::map<int, bool> right;
            for (int id : d[1].ids)
                right[id] = true;
            for (int id : d[0].ids)
                if (right.count(id))
                    ids.push_back(id);
        }
        double motion = std::max(max_motion(prev[0], ids, pl), max_motion(prev[1], ids, pr));
        prev[0] = by_id(ids, pl), prev[1] = by_id(ids, pr);
        if (obj.size() < 6) {
            status("too few corners common to both eyes", false);
            continue;
        }
        if (motion > o.steady_px) {
            status(motion > 1e8 ? "board found, hold it still" : "board moving", false);
            continue;
        }
        LiveCoverage::Gain g = cov->gain(b, ids, pl, pr);
        if (!g.any()) {
            status("steady, but no new coverage: move or tilt the board", false);
            continue;
        }
        cov->add(b, ids, pl, pr);
        LivePair p;
        p.grey[0] = grey[0], p.grey[1] = grey[1];
        kept->push_back(p);
        prev[0].clear(), prev[1].clear(); // the next view must be steady on its own
        char what[96];
        std::snprintf(what, sizeof what, "pair %d kept (+%d cells%s)", int(kept->size()), g.cells,
                      g.pose ? ", new pose" : "");
        status(what, true);
    }
    if (bad && pairs_seen == 0) {
        *err = "no TARS_STEREO pair could be decoded (" + std::to_string(bad) + "): " + last_bad;
        return 1;
    }
    return 0;
}

} // namespace tars::calib
