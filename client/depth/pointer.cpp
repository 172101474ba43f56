// The 3D pointer (pointer.hpp).
#include "depth/pointer.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <vector>

namespace tars::depth
{

namespace
{

constexpr int kHalf = 10;  // window 21 x 21
constexpr int kSearch = 3; // whole pixels either side of the coarse disparity
constexpr double kMinScore = 0.7;

cv::Mat1f gray_f(const cv::Mat &img)
{
    cv::Mat g;
    if (img.channels() == 3)
        cv::cvtColor(img, g, cv::COLOR_BGR2GRAY);
    else
        g = img;
    cv::Mat1f f;
    g.convertTo(f, CV_32F);
    return f;
}

// The rectified full-size image of `eye` sampled at rect positions
// (x0 + i + dx, y0 + j), i in [0, w), j in [0, h), through the raw lens.
cv::Mat1f sample_rect(const StereoRectification &r, int eye, const cv::Mat1f &raw, double x0,
                      double y0, int w, int h, double dx)
{
    cv::Mat1f mx(h, w), my(h, w);
    std::vector<cv::Point3d> rays;
    rays.reserve(static_cast<size_t>(w) * h);
    const cv::Matx33d Rt = r.R[eye].t();
    for (int j = 0; j < h; j++)
        for (int i = 0; i < w; i++) {
            cv::Vec3d ray((x0 + i + dx - r.cx_full[eye]) / r.f_full,
                          (y0 + j - r.cy_full) / r.f_full, 1.0);
            cv::Vec3d c = Rt * ray;
            rays.emplace_back(c[0] / c[2], c[1] / c[2], 1.0);
        }
    cv::Matx33d K;
    for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++)
            K(a, b) = r.cam[eye].K(a, b);
    cv::Mat D(1, 5, CV_64F);
    for (int k = 0; k < 5; k++)
        D.at<double>(k) = r.cam[eye].dist[k];
    std::vector<cv::Point2d> px;
    cv::projectPoints(rays, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D, px);
    for (int j = 0; j < h; j++)
        for (int i = 0; i < w; i++) {
            const cv::Point2d &p = px[static_cast<size_t>(j) * w + i];
            mx(j, i) = static_cast<float>(p.x);
            my(j, i) = static_cast<float>(p.y);
        }
    cv::Mat1f out;
    cv::remap(raw, out, mx, my, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(-1));
    return out;
}

// Zero mean, unit norm; false when the window is flat or leaves the image.
bool normalize(cv::Mat1f &p)
{
    double mn, mx;
    cv::minMaxLoc(p, &mn, &mx);
    if (mn < 0)
        return false; // outside the raw image
    cv::Scalar mean, sd;
    cv::meanStdDev(p, mean, sd);
    if (sd[0] < 1.0)
        return false; // no texture
    p = (p - mean[0]) / (sd[0] * std::sqrt(static_cast<double>(p.total())));
    return true;
}

} // namespace

bool parse_pixel(const std::string &s, cv::Point2d *px)
{
    const char *b = s.c_str();
    char *e = nullptr;
    double u = std::strtod(b, &e);
    if (e == b || *e != ',')
        return false;
    const char *b2 = e + 1;
    double v = std::strtod(b2, &e);
    if (e == b2 || *e != '\0' || !std::isfinite(u) || !std::isfinite(v))
        return false;
    *px = cv::Point2d(u, v);
    return true;
}

bool point_at(const StereoRectification &r, const DepthFrame &depth, const cv::Mat &left,
              const cv::Mat &right, int eye, cv::Point2d px, PointResult *out, std::string *why)
{
    if (px.x < 0 || px.y < 0 || px.x > r.full.width - 1 || px.y > r.full.height - 1) {
        *why = "pixel " + std::to_string(px.x) + "," + std::to_string(px.y) + " is outside the " +
               std::to_string(r.full.width) + "x" + std::to_string(r.full.height) + " image";
        return false;
    }
    const int other = 1 - eye;
    const cv::Point2d rp = r.rectify_point(eye, px);
    // The depth map's disparity around it: the median of the valid ones in
    // a 5x5 neighbourhood of the reduced rectified image.
    const double sx = static_cast<double>(r.work.width) / r.full.width;
    const int xw = static_cast<int>(std::lround((rp.x + 0.5) * sx - 0.5));
    const int yw = static_cast<int>(std::lround((rp.y + 0.5) * sx - 0.5));
    std::vector<float> ds;
    const cv::Mat1f &disp = depth.disp[eye];
    for (int j = yw - 2; j <= yw + 2; j++)
        for (int i = xw - 2; i <= xw + 2; i++)
            if (i >= 0 && j >= 0 && i < disp.cols && j < disp.rows && disp(j, i) > 0)
                ds.push_back(disp(j, i));
    if (ds.size() < 5) {
        *why = "no valid depth at pixel " + std::to_string(static_cast<int>(px.x)) + "," +
               std::to_string(static_cast<int>(px.y)) +
               " (no consistent stereo match there: untextured, occluded in the other eye, "
               "or outside the rectified view)";
        return false;
    }
    std::nth_element(ds.begin(), ds.begin() + ds.size() / 2, ds.end());
    const double d0 = ds[ds.size() / 2] / sx;
    out->coarse_disparity = d0;

    // Disparity is x_left - x_right: the other eye's x is rp.x -+ d.
    const double sgn = eye == 0 ? -1.0 : 1.0;
    const cv::Mat1f raw[2] = {gray_f(left), gray_f(right)};
    cv::Mat1f ref =
        sample_rect(r, eye, raw[eye], rp.x - kHalf, rp.y - kHalf, 2 * kHalf + 1, 2 * kHalf + 1, 0);
    if (!normalize(ref)) {
        *why = "no texture (or the image edge) around the pixel: cannot refine the match";
        return false;
    }
    // Whole-pixel search.
    double best = -2, best_d = d0;
    std::vector<double> scores;
    for (int k = -kSearch; k <= kSearch; k++) {
        const double d = std::round(d0) + k;
        cv::Mat1f o = sample_rect(r, other, raw[other], rp.x + sgn * d - kHalf, rp.y - kHalf,
                                  2 * kHalf + 1, 2 * kHalf + 1, 0);
        double s = normalize(o) ? ref.dot(o) : -2;
        scores.push_back(s);
        if (s > best)
            best = s, best_d = d;
    }
    const int kb = static_cast<int>(std::lround(best_d - std::round(d0))) + kSearch;
    double d = best_d;
    if (kb > 0 && kb < static_cast<int>(scores.size()) - 1 && scores[kb - 1] > -2 &&
        scores[kb + 1] > -2) {
        const double a = scores[kb - 1], b = scores[kb], c = scores[kb + 1];
        const double den = a - 2 * b + c;
        if (den < 0)
            d += 0.5 * (a - c) / den;
    }
    // Gauss-Newton on the shift: other(x + sgn d) matches ref(x).
    double score = best;
    for (int it = 0; it < 8; it++) {
        cv::Mat1f o = sample_rect(r, other, raw[other], rp.x + sgn * d - kHalf - 1, rp.y - kHalf,
                                  2 * kHalf + 3, 2 * kHalf + 1, 0);
        cv::Mat1f c = o(cv::Rect(1, 0, 2 * kHalf + 1, 2 * kHalf + 1)).clone();
        cv::Mat1f g = 0.5 * (o(cv::Rect(2, 0, 2 * kHalf + 1, 2 * kHalf + 1)) -
                             o(cv::Rect(0, 0, 2 * kHalf + 1, 2 * kHalf + 1)));
        cv::Scalar mean, sd;
        cv::meanStdDev(c, mean, sd);
        if (sd[0] < 1.0)
            break;
        const double norm = sd[0] * std::sqrt(static_cast<double>(c.total()));
        cv::Mat1f cn = (c - mean[0]) / norm;
        cv::Mat1f gn = g / norm;
        score = ref.dot(cn);
        // e(d) = cn - ref; d(cn)/dd = sgn * gn.
        const double gg = gn.dot(gn);
        if (gg < 1e-12)
            break;
        cv::Mat1f e = cn - ref;
        const double step = -e.dot(gn) / gg * sgn;
        d += std::clamp(step, -0.5, 0.5);
        if (std::fabs(step) < 0.002)
            break;
    }
    if (!(score >= kMinScore) || !(d > 0)) {
        *why = "no reliable match along the epipolar line (best correlation " +
               std::to_string(score) + ")";
        return false;
    }
    out->disparity = d;
    out->score = score;
    // The point in the clicked eye's frame, then the base frame.
    const Eigen::Vector3d pc = r.point_camera(eye, rp.x, rp.y, d);
    out->p_camera = pc;
    out->p_base = r.T_base_camera[eye] * pc;
    out->px[eye] = px;
    out->px[other] = r.unrectify_point(other, cv::Point2d(rp.x + sgn * d, rp.y));
    return true;
}

} // namespace tars::depth
