#include "stage_plot.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "stage_stats.hpp"

namespace tars::latency
{

namespace
{

constexpr int kRowH = 150, kPanelW = 520, kMargin = 40, kTitleH = 22;

void axis_label(cv::Mat &img, const std::string &s, cv::Point at, double scale = 0.4)
{
    cv::putText(img, s, at, cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(40, 40, 40), 1,
                cv::LINE_AA);
}

// One stage: histogram (left) and CDF (right) over [0, x_max] ms.
void draw_row(cv::Mat &img, int y0, const std::string &name, const std::vector<double> &v)
{
    Summary s = summarize(v);
    char title[200];
    std::snprintf(title, sizeof title, "%s  n=%ld  p50 %.2f  p90 %.2f  p99 %.2f  max %.2f ms",
                  name.c_str(), s.n, s.p50, s.p90, s.p99, s.max);
    axis_label(img, title, {kMargin, y0 + 15}, 0.45);
    double lo = std::min(0.0, s.min), hi = std::max(s.p99 * 1.2, lo + 0.1);
    int plot_h = kRowH - kTitleH - 22;
    int top = y0 + kTitleH, bottom = top + plot_h;
    const int bins = 60;
    std::vector<int> hist(bins, 0);
    for (double x : v) {
        int b = static_cast<int>((x - lo) / (hi - lo) * bins);
        hist[static_cast<size_t>(std::clamp(b, 0, bins - 1))]++;
    }
    int peak = std::max(1, *std::max_element(hist.begin(), hist.end()));
    int x0 = kMargin, w = kPanelW - kMargin;
    cv::rectangle(img, {x0, top}, {x0 + w, bottom}, cv::Scalar(200, 200, 200));
    for (int b = 0; b < bins; b++) {
        int bx0 = x0 + b * w / bins, bx1 = x0 + (b + 1) * w / bins - 1;
        int bh = hist[static_cast<size_t>(b)] * plot_h / peak;
        cv::rectangle(img, {bx0, bottom - bh}, {bx1, bottom}, cv::Scalar(180, 110, 40), cv::FILLED);
    }
    // CDF over the same axis, p99 marked.
    int cx0 = kPanelW + kMargin;
    cv::rectangle(img, {cx0, top}, {cx0 + w, bottom}, cv::Scalar(200, 200, 200));
    std::vector<double> sorted = v;
    std::sort(sorted.begin(), sorted.end());
    cv::Point prev(cx0, bottom);
    for (size_t i = 0; i < sorted.size(); i++) {
        double fx = std::clamp((sorted[i] - lo) / (hi - lo), 0.0, 1.0);
        cv::Point p(cx0 + static_cast<int>(fx * w),
                    bottom - static_cast<int>((i + 1.0) / sorted.size() * plot_h));
        cv::line(img, prev, p, cv::Scalar(40, 140, 40), 1, cv::LINE_AA);
        prev = p;
    }
    int p99x = cx0 + static_cast<int>(std::clamp((s.p99 - lo) / (hi - lo), 0.0, 1.0) * w);
    cv::line(img, {p99x, top}, {p99x, bottom}, cv::Scalar(40, 40, 200), 1);
    char buf[64];
    for (int k = 0; k <= 4; k++) {
        std::snprintf(buf, sizeof buf, "%.3g", lo + (hi - lo) * k / 4);
        axis_label(img, buf, {x0 + k * w / 4 - 8, bottom + 14});
        axis_label(img, buf, {cx0 + k * w / 4 - 8, bottom + 14});
    }
    axis_label(img, "ms", {x0 + w + 4, bottom + 14});
    axis_label(img, "1.0", {cx0 - 26, top + 8});
}

} // namespace

bool write_stage_plot(const std::string &path,
                      const std::map<std::string, std::vector<double>> &stages, std::string *err)
{
    int rows = std::max<int>(1, static_cast<int>(stages.size()));
    cv::Mat img(rows * kRowH + 10, 2 * kPanelW + kMargin, CV_8UC3, cv::Scalar(255, 255, 255));
    int r = 0;
    for (const auto &[name, v] : stages)
        draw_row(img, 5 + kRowH * r++, name, v);
    if (stages.empty())
        axis_label(img, "no stage has data", {kMargin, 60}, 0.6);
    bool ok = false;
    try {
        ok = cv::imwrite(path, img);
    } catch (const cv::Exception &e) {
        *err = path + ": " + e.what();
        return false;
    }
    if (!ok)
        *err = path + ": cannot write the PNG";
    return ok;
}

} // namespace tars::latency
