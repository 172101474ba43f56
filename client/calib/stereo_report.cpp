#include "calib/stereo_report.hpp"

#include "calib/calib_files.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace tars::calib
{

namespace
{

std::string num(double v)
{
    char b[40];
    std::snprintf(b, sizeof b, "%.6g", v);
    return b;
}

std::string mat_json(const cv::Mat &m)
{
    std::string s = "[";
    for (int i = 0; i < int(m.total()); ++i)
        s += (i ? ", " : "") + num(m.at<double>(i));
    return s + "]";
}

bool is_in(const std::vector<int> &v, int x)
{
    return std::find(v.begin(), v.end(), x) != v.end();
}

const cv::Scalar kInk(40, 40, 40), kLeft(200, 120, 30), kRight(40, 140, 230), kBad(40, 40, 220);

void text(cv::Mat &m, const std::string &s, cv::Point p, double scale = 0.45, cv::Scalar c = kInk)
{
    cv::putText(m, s, p, cv::FONT_HERSHEY_SIMPLEX, scale, c, 1, cv::LINE_AA);
}

void draw_bars(cv::Mat &img, const StereoResult &r, cv::Rect box)
{
    text(img, "per-view RMS (px): left | right", {box.x, box.y - 8}, 0.5);
    double vmax = 0.1;
    for (const ViewError &e : r.view_error)
        vmax = std::max({vmax, e.left, e.right});
    cv::rectangle(img, box, kInk);
    const int n = int(r.used.size());
    const double bw = double(box.width) / std::max(1, n);
    for (int i = 0; i < n; ++i) {
        const ViewError &e = r.view_error[i];
        bool bad = is_in(r.outliers, r.used[i]);
        double x = box.x + i * bw;
        for (int s = 0; s < 2; ++s) {
            double v = s ? e.right : e.left;
            int h = int(v / vmax * (box.height - 20));
            cv::Rect b(int(x + bw * (0.1 + 0.4 * s)), box.y + box.height - h,
                       std::max(1, int(bw * 0.38)), h);
            cv::rectangle(img, b, bad ? kBad : (s ? kRight : kLeft), cv::FILLED);
        }
        if (n <= 40)
            text(img, r.left[r.used[i]].name.substr(0, 10), {int(x + 2), box.y + box.height + 14},
                 0.3);
    }
    text(img, "max " + num(vmax), {box.x + box.width - 80, box.y + 14}, 0.4);
}

void draw_scatter(cv::Mat &img, const StereoResult &r, cv::Rect box)
{
    text(img, "residuals (px), left blue, right orange", {box.x, box.y - 8}, 0.5);
    cv::rectangle(img, box, kInk);
    double m = 0.05;
    for (auto *res : {&r.residual_left, &r.residual_right})
        for (const cv::Point2f &p : *res)
            m = std::max({m, double(std::abs(p.x)), double(std::abs(p.y))});
    const cv::Point c(box.x + box.width / 2, box.y + box.height / 2);
    const double k = (std::min(box.width, box.height) / 2 - 6) / m;
    cv::line(img, {box.x, c.y}, {box.x + box.width, c.y}, cv::Scalar(180, 180, 180));
    cv::line(img, {c.x, box.y}, {c.x, box.y + box.height}, cv::Scalar(180, 180, 180));
    for (int s = 0; s < 2; ++s)
        for (const cv::Point2f &p : s ? r.residual_right : r.residual_left)
            cv::circle(img, {int(c.x + p.x * k), int(c.y + p.y * k)}, 1, s ? kRight : kLeft,
                       cv::FILLED);
    text(img, "+-" + num(m) + " px", {box.x + 4, box.y + 14}, 0.4);
}

void draw_coverage(cv::Mat &img, const StereoResult &r, int s, cv::Rect box)
{
    const double k = std::min(double(box.width) / r.size.width, double(box.height) / r.size.height);
    cv::Rect area(box.x, box.y, int(r.size.width * k), int(r.size.height * k));
    text(img, std::string(s ? "right" : "left") + " coverage: board outline per view",
         {box.x, box.y - 8}, 0.5);
    cv::rectangle(img, area, cv::Scalar(235, 235, 235), cv::FILLED);
    cv::rectangle(img, area, kInk);
    for (int p : r.pairs) {
        const Detection &d = s ? r.right[p].det : r.left[p].det;
        std::vector<cv::Point> pts;
        for (const cv::Point2f &q : d.corners)
            pts.emplace_back(int(area.x + q.x * k), int(area.y + q.y * k));
        std::vector<cv::Point> hull;
        cv::convexHull(pts, hull);
        bool bad = is_in(r.outliers, p), used = is_in(r.used, p);
        cv::Scalar c = bad ? kBad : (s ? kRight : kLeft);
        cv::polylines(img, hull, true, c, 1, cv::LINE_AA);
        for (const cv::Point &q : pts)
            cv::circle(img, q, 1, used ? c : cv::Scalar(150, 150, 150), cv::FILLED);
    }
}

} // namespace

std::string stereo_report_json(const StereoResult &r)
{
    std::string j = "{\n";
    j += "  \"board\": {\"kind\": " +
         json_str(r.board.kind == Board::Kind::charuco ? "charuco" : "chessboard") +
         ", \"cols\": " + std::to_string(r.board.cols) +
         ", \"rows\": " + std::to_string(r.board.rows) + ", \"square_m\": " + num(r.board.square) +
         (r.board.kind == Board::Kind::charuco ? ", \"marker_m\": " + num(r.board.marker) : "") +
         "},\n";
    j += "  \"image_size\": [" + std::to_string(r.size.width) + ", " +
         std::to_string(r.size.height) + "],\n";
    j += "  \"pairs_total\": " + std::to_string(r.left.size()) + ",\n";
    j += "  \"pairs_with_board\": " + std::to_string(r.pairs.size()) + ",\n";
    j += "  \"views_used\": " + std::to_string(r.used.size()) + ",\n";
    j += "  \"outliers\": [";
    for (size_t i = 0; i < r.outliers.size(); ++i)
        j += (i ? ", " : "") +
             json_str(r.left[r.outliers[i]].name + "/" + r.right[r.outliers[i]].name);
    j +=
        "],\n  \"outliers_dropped\": " + std::string(r.outliers_dropped ? "true" : "false") + ",\n";
    const char *side[2] = {"left", "right"};
    for (int s = 0; s < 2; ++s) {
        const CameraResult &c = r.cam[s];
        j += "  \"" + std::string(side[s]) + "\": {\"rms_px\": " + num(c.rms) +
             ", \"K\": " + mat_json(c.K) + ", \"D\": " + mat_json(c.D) +
             ", \"std_dev\": " + (c.std_dev.empty() ? std::string("null") : mat_json(c.std_dev)) +
             "},\n";
    }
    j += "  \"stereo\": {\"rms_px\": " + num(r.rms_stereo) +
         ", \"intrinsics\": " + json_str(r.fixed_written ? "fixed" : "refined") +
         ", \"rms_fixed_px\": " + num(r.rms_fixed) + ", \"rms_refined_px\": " + num(r.rms_refined) +
         ", \"baseline_m\": " + num(r.baseline_m) + ", \"R\": " + mat_json(r.R) +
         ", \"T\": " + mat_json(r.T) + "},\n";
    j += "  \"views\": [\n";
    for (size_t i = 0; i < r.used.size(); ++i) {
        int p = r.used[i];
        const ViewError &e = r.view_error[i];
        j += "    {\"left\": " + json_str(r.left[p].name) +
             ", \"right\": " + json_str(r.right[p].name) + ", \"detector\": [" +
             json_str(r.left[p].det.method) + ", " + json_str(r.right[p].det.method) +
             "], \"rms_left_px\": " + num(e.left) + ", \"rms_right_px\": " + num(e.right) +
             ", \"rms_stereo_px\": " + num(e.stereo) + ", \"tilt_deg\": " + num(e.tilt_deg) +
             ", \"outlier\": " + (is_in(r.outliers, p) ? "true" : "false") + "}" +
             (i + 1 < r.used.size() ? "," : "") + "\n";
    }
    j += "  ],\n  \"notes\": [";
    for (size_t i = 0; i < r.notes.size(); ++i)
        j += (i ? ", " : "") + json_str(r.notes[i]);
    j += "],\n  \"not_used\": [";
    bool first = true;
    for (size_t p = 0; p < r.left.size(); ++p)
        if (!is_in(r.used, int(p))) {
            j += (first ? "" : ", ") + json_str(r.left[p].name + "/" + r.right[p].name);
            first = false;
        }
    j += "]\n}\n";
    return j;
}

cv::Mat stereo_report_image(const StereoResult &r)
{
    cv::Mat img(900, 1280, CV_8UC3, cv::Scalar(255, 255, 255));
    char head[256];
    std::snprintf(head, sizeof head,
                  "%s   %zu/%zu pairs used   RMS left %.3f  right %.3f  stereo %.3f px (%s)   "
                  "baseline %.1f mm",
                  r.board.describe().c_str(), r.used.size(), r.left.size(), r.cam[0].rms,
                  r.cam[1].rms, r.rms_stereo, r.fixed_written ? "fixed" : "refined",
                  r.baseline_m * 1e3);
    text(img, head, {20, 28}, 0.55);
    std::string out = r.outliers.empty()
                          ? "no outlier views"
                          : std::to_string(r.outliers.size()) + " outlier view(s), " +
                                (r.outliers_dropped ? "dropped" : "kept") + " (red)";
    text(img, out, {20, 50}, 0.5, r.outliers.empty() ? kInk : kBad);
    draw_bars(img, r, cv::Rect(20, 90, 780, 300));
    draw_scatter(img, r, cv::Rect(880, 90, 300, 300));
    draw_coverage(img, r, 0, cv::Rect(20, 460, 600, 430));
    draw_coverage(img, r, 1, cv::Rect(660, 460, 600, 430));
    return img;
}

bool write_stereo_outputs(const std::string &out_dir, const StereoResult &r, std::string *err,
                          const std::vector<std::pair<std::string, std::string>> &extra)
{
    OutputDir out(out_dir);
    if (!out.ok(err))
        return false;
    const char *side[2] = {"left", "right"};
    for (int s = 0; s < 2; ++s) {
        CameraInfo ci;
        ci.name = std::string("tars_") + side[s];
        ci.width = r.size.width;
        ci.height = r.size.height;
        ci.K = r.cam[s].K, ci.D = r.cam[s].D, ci.R = r.cam[s].R_rect, ci.P = r.cam[s].P;
        char c[256];
        std::snprintf(c, sizeof c,
                      "tars-calib stereo: %s camera, RMS %.4f px over %zu views (%s).\n"
                      "rectification/projection: stereoRectify of the pair (stereo.yaml).",
                      side[s], r.cam[s].rms, r.used.size(), r.board.describe().c_str());
        if (!out.add(std::string(side[s]) + ".yaml", camera_info_yaml(ci, c), err))
            return false;
    }
    char c[256];
    std::snprintf(c, sizeof c,
                  "tars-calib stereo: X_right = T_right_left * X_left (metres, OpenCV camera\n"
                  "axes), stereoCalibrate's R and T; stereo RMS %.4f px, baseline %.2f mm.",
                  r.rms_stereo, r.baseline_m * 1e3);
    if (!out.add("stereo.yaml", transform_yaml("T_right_left", to_isometry(r.R, r.T), c), err) ||
        !out.add("report.json", stereo_report_json(r), err))
        return false;
    std::vector<uchar> png;
    if (!cv::imencode(".png", stereo_report_image(r), png) ||
        !out.add("report.png", std::string(png.begin(), png.end()), err))
        return false;
    for (const auto &f : extra)
        if (!out.add(f.first, f.second, err))
            return false;
    return out.commit(err);
}

} // namespace tars::calib
