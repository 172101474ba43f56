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

constexpr int kHalf = 12;  // window 25 x 25
constexpr int kSearch = 3; // whole pixels either side of the coarse disparity
constexpr double kMinScore = 0.7;
constexpr double kSmooth = 0.8;
constexpr double kSigma = 6.0; // px: the weights' Gaussian (the window is 2 kHalf + 1) // Gaussian
                               // sigma (px) on the raw images before sampling

cv::Mat1f gray_f(const cv::Mat &img)
{
    cv::Mat g;
    if (img.channels() == 3)
        cv::cvtColor(img, g, cv::COLOR_BGR2GRAY);
    else
        g = img;
    cv::Mat1f f;
    g.convertTo(f, CV_32F);
    // A little smoothing: the sensor's noise in the gradients and bilinear
    // interpolation's bias towards whole pixels both shrink.
    cv::GaussianBlur(f, f, cv::Size(5, 5), kSmooth);
    return f;
}

// One eye's rectified full-size image, sampled through the raw lens
// (bilinear on the raw image; -1 outside it).
class RectSampler
{
  public:
    RectSampler(const StereoRectification &r, int eye, const cv::Mat1f &raw)
        : r_(r), e_(eye), raw_(raw)
    {
        for (int a = 0; a < 3; a++)
            for (int b = 0; b < 3; b++)
                K_(a, b) = r.cam[eye].K(a, b);
        D_ = cv::Mat(1, 5, CV_64F);
        for (int k = 0; k < 5; k++)
            D_.at<double>(k) = r.cam[eye].dist[k];
    }
    // The values at rectified positions pts (full size).
    void sample(const std::vector<cv::Point2d> &pts, std::vector<float> *out) const
    {
        std::vector<cv::Point3d> rays;
        rays.reserve(pts.size());
        const cv::Matx33d Rt = r_.R[e_].t();
        for (const cv::Point2d &p : pts) {
            const cv::Vec3d c = Rt * cv::Vec3d((p.x - r_.cx_full[e_]) / r_.f_full,
                                               (p.y - r_.cy_full) / r_.f_full, 1.0);
            rays.emplace_back(c[0] / c[2], c[1] / c[2], 1.0);
        }
        std::vector<cv::Point2d> px;
        cv::projectPoints(rays, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K_, D_, px);
        out->resize(pts.size());
        for (size_t k = 0; k < px.size(); k++)
            (*out)[k] = bilinear(px[k].x, px[k].y);
    }

  private:
    float bilinear(double x, double y) const
    {
        if (!(x >= 0 && y >= 0 && x <= raw_.cols - 1 && y <= raw_.rows - 1))
            return -1;
        const int x0 = std::min(static_cast<int>(x), raw_.cols - 2),
                  y0 = std::min(static_cast<int>(y), raw_.rows - 2);
        const float fx = static_cast<float>(x - x0), fy = static_cast<float>(y - y0);
        const float *a = raw_.ptr<float>(y0), *b = raw_.ptr<float>(y0 + 1);
        return (1 - fy) * ((1 - fx) * a[x0] + fx * a[x0 + 1]) +
               fy * ((1 - fx) * b[x0] + fx * b[x0 + 1]);
    }
    const StereoRectification &r_;
    int e_;
    const cv::Mat1f &raw_;
    cv::Matx33d K_;
    cv::Mat D_;
};

// Weighted zero mean, unit norm (each value times the square root of its
// weight, so that dot products are weighted correlations); false when the
// window is flat or leaves the image. *mean_out, *norm_out: for gradients.
bool normalize(std::vector<float> *v, const std::vector<float> &sw, double *mean_out = nullptr,
               double *norm_out = nullptr)
{
    double s = 0, ws = 0;
    for (size_t k = 0; k < v->size(); k++) {
        if ((*v)[k] < 0)
            return false; // outside the raw image
        const double w = static_cast<double>(sw[k]) * sw[k];
        s += w * (*v)[k];
        ws += w;
    }
    const double mean = s / ws;
    double ss = 0;
    for (size_t k = 0; k < v->size(); k++) {
        const double w = static_cast<double>(sw[k]) * sw[k], x = (*v)[k] - mean;
        ss += w * x * x;
    }
    if (!(ss / ws >= 1.0))
        return false; // no texture
    const double norm = std::sqrt(ss);
    for (size_t k = 0; k < v->size(); k++)
        (*v)[k] = static_cast<float>(sw[k] * ((*v)[k] - mean) / norm);
    if (mean_out)
        *mean_out = mean;
    if (norm_out)
        *norm_out = norm;
    return true;
}

double dot(const std::vector<float> &a, const std::vector<float> &b)
{
    double s = 0;
    for (size_t k = 0; k < a.size(); k++)
        s += static_cast<double>(a[k]) * b[k];
    return s;
}

// The disparity as a plane over the window: d + a i + b j at offset (i, j)
// from the clicked pixel. A slanted surface (the floor seen at a grazing
// angle) changes its disparity by a pixel or more across the window; a pure
// shift then matches the window's texture-weighted mean, not the centre.
struct Warp {
    double d = 0, a = 0, b = 0;
};

// Least squares plane through the depth map's valid disparities around
// (xw, yw) (reduced size), in full-size units; false with too few.
bool disparity_plane(const cv::Mat1f &disp, int xw, int yw, double sx, Warp *w)
{
    constexpr int kR = 5;
    Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
    Eigen::Vector3d y = Eigen::Vector3d::Zero();
    int n = 0;
    for (int j = yw - kR; j <= yw + kR; j++)
        for (int i = xw - kR; i <= xw + kR; i++) {
            if (i < 0 || j < 0 || i >= disp.cols || j >= disp.rows || !(disp(j, i) > 0))
                continue;
            if (std::fabs(disp(j, i) - w->d * sx) > 2.0)
                continue; // another surface
            const Eigen::Vector3d g(1, (i - xw) / sx, (j - yw) / sx);
            A += g * g.transpose();
            y += g * (disp(j, i) / sx);
            n++;
        }
    if (n < 20)
        return false;
    const Eigen::Vector3d p = A.ldlt().solve(y);
    if (!p.allFinite() || std::fabs(p[1]) > 0.5 || std::fabs(p[2]) > 0.5)
        return false;
    w->a = p[1];
    w->b = p[2];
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
    const RectSampler ref_s(r, eye, raw[eye]), oth_s(r, other, raw[other]);
    const int n = 2 * kHalf + 1;
    std::vector<cv::Point2d> pts(static_cast<size_t>(n) * n);
    for (int j = 0; j < n; j++)
        for (int i = 0; i < n; i++)
            pts[static_cast<size_t>(j) * n + i] = cv::Point2d(rp.x + i - kHalf, rp.y + j - kHalf);
    // Weights: a Gaussian over the window, so that the match is the
    // clicked spot's and a curved surface (the post) or a crease (the box's
    // corner) a few pixels away biases it less.
    std::vector<float> sw(pts.size());
    for (int j = 0; j < n; j++)
        for (int i = 0; i < n; i++)
            sw[static_cast<size_t>(j) * n + i] = static_cast<float>(
                std::exp(-((i - kHalf) * (i - kHalf) + (j - kHalf) * (j - kHalf)) /
                         (4.0 * kSigma * kSigma)));
    std::vector<float> ref;
    ref_s.sample(pts, &ref);
    if (!normalize(&ref, sw)) {
        *why = "no texture (or the image edge) around the pixel: cannot refine the match";
        return false;
    }
    Warp w;
    w.d = d0;
    disparity_plane(disp, xw, yw, sx, &w); // slopes stay 0 when it cannot tell
    // The other eye's window under warp w, shifted by dx (px).
    std::vector<cv::Point2d> q(pts.size());
    auto other_window = [&](const Warp &wp, double dx, std::vector<float> *v) {
        for (int j = 0; j < n; j++)
            for (int i = 0; i < n; i++) {
                const size_t k = static_cast<size_t>(j) * n + i;
                const double di = wp.d + wp.a * (i - kHalf) + wp.b * (j - kHalf);
                q[k] = cv::Point2d(pts[k].x + sgn * di + dx, pts[k].y);
            }
        oth_s.sample(q, v);
    };
    // Whole-pixel search around the map's disparity, with its slopes.
    double best = -2;
    Warp wb = w;
    std::vector<double> scores;
    std::vector<float> o, op, om;
    for (int k = -kSearch; k <= kSearch; k++) {
        Warp t = w;
        t.d = std::round(d0) + k;
        other_window(t, 0, &o);
        const double sc = normalize(&o, sw) ? dot(ref, o) : -2;
        scores.push_back(sc);
        if (sc > best)
            best = sc, wb = t;
    }
    const int kb = static_cast<int>(std::lround(wb.d - std::round(d0))) + kSearch;
    if (kb > 0 && kb < static_cast<int>(scores.size()) - 1 && scores[kb - 1] > -2 &&
        scores[kb + 1] > -2) {
        const double a = scores[kb - 1], b = scores[kb], c = scores[kb + 1];
        const double den = a - 2 * b + c;
        if (den < 0)
            wb.d += 0.5 * (a - c) / den;
    }
    // Gauss-Newton on (d, a, b): other(x + sgn (d + a i + b j)) matches
    // ref(x), both normalized (ZNCC's gain and offset invariance: the two
    // lenses' vignetting differs).
    double score = best;
    bool ok = false;
    for (int it = 0; it < 12; it++) {
        other_window(wb, 0, &o);
        other_window(wb, 0.5, &op);
        other_window(wb, -0.5, &om);
        double mean, norm;
        if (!normalize(&o, sw, &mean, &norm))
            break;
        score = dot(ref, o);
        ok = true;
        // d(normalized other)/d(shift): the gradient over the norm, its
        // weighted mean removed (the mean is subtracted before normalizing).
        std::vector<double> g(o.size());
        double gm = 0, ws = 0;
        for (size_t k = 0; k < o.size(); k++) {
            if (op[k] < 0 || om[k] < 0) {
                ok = false;
                break;
            }
            const double wk = static_cast<double>(sw[k]) * sw[k];
            g[k] = (op[k] - om[k]) / norm;
            gm += wk * g[k];
            ws += wk;
        }
        if (!ok)
            break;
        gm /= ws;
        Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
        Eigen::Vector3d jb = Eigen::Vector3d::Zero();
        for (int j = 0; j < n; j++)
            for (int i = 0; i < n; i++) {
                const size_t k = static_cast<size_t>(j) * n + i;
                const double gk = sgn * sw[k] * (g[k] - gm);
                const Eigen::Vector3d J(gk, gk * (i - kHalf), gk * (j - kHalf));
                H += J * J.transpose();
                jb += J * (o[k] - ref[k]);
            }
        const Eigen::Vector3d step = -H.ldlt().solve(jb);
        if (!step.allFinite())
            break;
        wb.d += std::clamp(step[0], -0.5, 0.5);
        wb.a += std::clamp(step[1], -0.05, 0.05);
        wb.b += std::clamp(step[2], -0.05, 0.05);
        if (std::fabs(step[0]) < 0.001 && std::fabs(step[1]) < 1e-4 && std::fabs(step[2]) < 1e-4)
            break;
    }
    if (ok) {
        other_window(wb, 0, &o);
        ok = normalize(&o, sw);
        if (ok)
            score = dot(ref, o);
    }
    const double d = wb.d;
    if (!ok || !(score >= kMinScore) || !(d > 0)) {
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
