// HUD text layout and drawing. Hershey fonts via cv::putText: no font files
// to ship, and the same pixels on every machine.
#include "render/hud.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace tars::render
{
namespace
{

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr double kScale = 0.42;
constexpr int kThickness = 1;
constexpr int kMargin = 6;    // box from the image corner
constexpr int kPad = 5;       // text from the box edge
constexpr int kLeading = 4;   // between lines
constexpr double kDim = 0.35; // what is left of the video under the box

const cv::Scalar kWhite(235, 235, 235);
const cv::Scalar kRed(60, 60, 255);
const cv::Scalar kAmber(0, 190, 255);

const char *link_text(HudLink l)
{
    switch (l) {
    case HudLink::Connecting:
        return "CONNECTING";
    case HudLink::Ok:
        return "OK";
    case HudLink::Fault:
        return "FAULT";
    case HudLink::Unknown:
        break;
    }
    return "?";
}

// "actual   12.3  -45.0 ... deg  LIMIT J3 J5": degrees, one decimal, so a
// 0.1 deg change is visible and a wide angle still fits in the column.
HudLine joints_line(const char *label, const std::array<double, 6> &q,
                    const std::array<bool, 6> &out)
{
    char buf[160];
    int n = std::snprintf(buf, sizeof buf, "%-7s", label);
    for (int i = 0; i < 6; i++)
        n += std::snprintf(buf + n, sizeof buf - static_cast<size_t>(n), " %6.1f",
                           q[static_cast<size_t>(i)] * 180.0 / M_PI);
    std::string text = std::string(buf) + " deg";
    bool any = false;
    for (int i = 0; i < 6; i++) {
        if (out[static_cast<size_t>(i)]) {
            text += any ? " J" : "  LIMIT J";
            text += std::to_string(i + 1);
            any = true;
        }
    }
    return {text, any ? kRed : kWhite};
}

cv::Size text_size(const std::string &t, int *baseline)
{
    return cv::getTextSize(t, kFont, kScale, kThickness, baseline);
}

} // namespace

std::vector<HudLine> hud_lines(const HudState &s)
{
    std::vector<HudLine> lines;
    char buf[160];
    std::string age = std::isfinite(s.age_ms) ? [&] {
        std::snprintf(buf, sizeof buf, "%.1f ms", s.age_ms);
        return std::string(buf);
    }() : std::string("?");
    std::snprintf(buf, sizeof buf, "%s  pair %lld  age %s  link %s%s%s",
                  s.phantom_fixed ? "PHANTOM" : "ACTUAL", static_cast<long long>(s.pair_id),
                  age.c_str(), link_text(s.link), s.enabled ? "  ENABLED" : "",
                  s.estop ? "  E-STOP" : "");
    bool link_bad = s.link != HudLink::Ok || s.estop;
    lines.push_back({buf, link_bad ? kAmber : kWhite});
    if (s.have_joints)
        lines.push_back(joints_line("actual", s.actual_q, s.actual_out));
    else
        lines.push_back({"actual  no joint state", kAmber});
    if (s.phantom_fixed)
        lines.push_back(joints_line("phantom", s.phantom_q, s.phantom_out));
    if (s.skipped_bad > 0 || s.joints_stale || s.bad_total > 0) {
        std::snprintf(buf, sizeof buf, "%s%sbad frames skipped: %ld",
                      s.skipped_bad > 0 ? "STALE  " : "", s.joints_stale ? "joints STALE  " : "",
                      s.bad_total);
        lines.push_back({buf, s.skipped_bad > 0 || s.joints_stale ? kAmber : kWhite});
    }
    if (s.reg_measured[0] || s.reg_measured[1]) {
        std::string eyes;
        for (int e = 0; e < 2; ++e) {
            if (s.reg_measured[e])
                std::snprintf(buf, sizeof buf, "  %s %.2f px", e ? "R" : "L", s.reg_px[e]);
            else
                std::snprintf(buf, sizeof buf, "  %s -", e ? "R" : "L");
            eyes += buf;
        }
        lines.push_back({"registration" + eyes + (s.reg_untrusted ? "  OVERLAY NOT TRUSTED" : ""),
                         s.reg_untrusted ? kRed : kWhite});
    }
    return lines;
}

cv::Rect hud_box(const HudState &s, cv::Size frame)
{
    int w = 0, h = 0;
    for (const auto &l : hud_lines(s)) {
        int base = 0;
        cv::Size t = text_size(l.text, &base);
        w = std::max(w, t.width);
        h += t.height + base + kLeading;
    }
    cv::Rect box(kMargin, kMargin, w + 2 * kPad, h - kLeading + 2 * kPad);
    return box & cv::Rect(0, 0, frame.width, frame.height);
}

bool draw_hud(cv::Mat &frame_bgr, const HudState &s, cv::Rect *box_out, std::string *err)
{
    if (frame_bgr.empty() || frame_bgr.type() != CV_8UC3) {
        *err = "hud: frame is " + std::to_string(frame_bgr.cols) + "x" +
               std::to_string(frame_bgr.rows) + " " + cv::typeToString(frame_bgr.type()) +
               ", want a non-empty CV_8UC3 (BGR) image";
        return false;
    }
    cv::Rect box = hud_box(s, frame_bgr.size());
    if (box_out)
        *box_out = box;
    if (box.empty())
        return true;
    // Everything happens in this view: putText clips to it, so nothing
    // outside the box can change whatever the text length.
    cv::Mat roi = frame_bgr(box);
    roi.convertTo(roi, -1, kDim, 0);
    int y = kPad;
    for (const auto &l : hud_lines(s)) {
        int base = 0;
        cv::Size t = text_size(l.text, &base);
        y += t.height;
        cv::putText(roi, l.text, cv::Point(kPad, y), kFont, kScale, l.bgr, kThickness, cv::LINE_AA);
        y += base + kLeading;
    }
    return true;
}

} // namespace tars::render
