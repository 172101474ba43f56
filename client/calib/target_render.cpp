#include "calib/target_render.hpp"

#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace tars::calib
{

namespace
{
constexpr double kTexPx = 40; // ChArUco texture pixels per square
}

RayMap make_ray_map(const Eigen::Matrix3d &K, const std::array<double, 5> &dist, int width,
                    int height, int ss)
{
    RayMap m;
    m.width = width;
    m.height = height;
    m.ss = ss;
    const size_t n = size_t(width) * height * ss * ss;
    std::vector<cv::Point2d> px(n);
    size_t i = 0;
    for (int v = 0; v < height; ++v)
        for (int u = 0; u < width; ++u)
            for (int sy = 0; sy < ss; ++sy)
                for (int sx = 0; sx < ss; ++sx)
                    px[i++] = cv::Point2d(u + (sx + 0.5) / ss - 0.5, v + (sy + 0.5) / ss - 0.5);
    // K^-1 with skew, then undistort with identity K (iterated far past
    // OpenCV's default 5 steps, which leave ~1 px in the corners).
    const double fx = K(0, 0), s = K(0, 1), cx = K(0, 2), fy = K(1, 1), cy = K(1, 2);
    for (auto &p : px) {
        double y = (p.y - cy) / fy;
        double x = (p.x - cx - s * y) / fx;
        p = cv::Point2d(x, y);
    }
    cv::Mat D(1, 5, CV_64F);
    for (int k = 0; k < 5; ++k)
        D.at<double>(k) = dist[k];
    std::vector<cv::Point2d> und;
    cv::undistortPoints(
        px, und, cv::Mat::eye(3, 3, CV_64F), D, cv::noArray(), cv::noArray(),
        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-12));
    m.xy.resize(n);
    for (size_t k = 0; k < n; ++k)
        m.xy[k] = cv::Point2f(float(und[k].x), float(und[k].y));
    return m;
}

TargetFace::TargetFace(const Board &b, double margin) : board_(b)
{
    const double s = b.square;
    plate_ = cv::Rect2d(-(1 + margin) * s, -(1 + margin) * s, (b.cols + 1 + 2 * margin) * s,
                        (b.rows + 1 + 2 * margin) * s);
    if (b.kind == Board::Kind::charuco) {
        auto dict = cv::aruco::getPredefinedDictionary(b.dictionary);
        auto cb = cv::aruco::CharucoBoard::create(b.cols + 1, b.rows + 1, float(b.square),
                                                  float(b.marker), dict);
        cb->draw(cv::Size(int((b.cols + 1) * kTexPx), int((b.rows + 1) * kTexPx)), texture_, 0, 1);
        tex_px_ = kTexPx;
    }
}

bool TargetFace::on_plate(double x, double y) const
{
    return x >= plate_.x && y >= plate_.y && x < plate_.x + plate_.width &&
           y < plate_.y + plate_.height;
}

double TargetFace::reflectance(double x, double y) const
{
    const double s = board_.square;
    // Squares run from -s (one square before the first inner corner) to
    // cols * s; the square at the board's first corner is black.
    double gx = x / s + 1, gy = y / s + 1;
    if (gx < 0 || gy < 0 || gx >= board_.cols + 1 || gy >= board_.rows + 1)
        return 1.0; // white margin
    if (board_.kind == Board::Kind::charuco) {
        // ChArUco's drawn board: its top-left square is black as well.
        // Texel k covers [k, k+1) texture pixels: nearest-neighbour lookup
        // is floor(gx * tex_px_), without the -0.5 of a centre-sampled
        // filter (that shifted every edge by half a texel, 0.4 mm).
        double tx = gx * tex_px_, ty = gy * tex_px_;
        int x0 = std::clamp(int(std::floor(tx)), 0, texture_.cols - 1);
        int y0 = std::clamp(int(std::floor(ty)), 0, texture_.rows - 1);
        return texture_.at<uint8_t>(y0, x0) / 255.0;
    }
    int ix = int(std::floor(gx)), iy = int(std::floor(gy));
    return ((ix + iy) % 2 == 0) ? 0.0 : 1.0;
}

bool sample_target(const RayMap &rays, const TargetFace &face, const Eigen::Isometry3d &T,
                   const cv::Rect &roi_in, std::vector<TargetSample> *out)
{
    const Eigen::Matrix3d R = T.linear();
    const Eigen::Vector3d t = T.translation();
    const Eigen::Vector3d n = R.col(2); // board z, away from the printed side
    out->assign(size_t(rays.width) * rays.height, TargetSample{});
    // Seen from the front: the camera centre (origin) is on the -z side.
    if (n.dot(-t) >= 0)
        return false;
    cv::Rect roi = roi_in & cv::Rect(0, 0, rays.width, rays.height);
    const int ss2 = rays.ss * rays.ss;
    const double nt = n.dot(t);
    for (int v = roi.y; v < roi.y + roi.height; ++v) {
        for (int u = roi.x; u < roi.x + roi.width; ++u) {
            const cv::Point2f *r = &rays.xy[(size_t(v) * rays.width + u) * ss2];
            int hit = 0;
            double sum = 0;
            for (int k = 0; k < ss2; ++k) {
                Eigen::Vector3d d(r[k].x, r[k].y, 1.0);
                double den = n.dot(d);
                if (std::abs(den) < 1e-12)
                    continue;
                double lam = nt / den;
                if (lam <= 0)
                    continue;
                Eigen::Vector3d pb = R.transpose() * (lam * d - t);
                if (!face.on_plate(pb.x(), pb.y()))
                    continue;
                ++hit;
                sum += face.reflectance(pb.x(), pb.y());
            }
            if (hit) {
                TargetSample &o = (*out)[size_t(v) * rays.width + u];
                o.coverage = float(hit) / ss2;
                o.reflectance = float(sum / hit);
            }
        }
    }
    return true;
}

cv::Mat render_target_image(const RayMap &rays, const TargetFace &face, const Eigen::Isometry3d &T,
                            uint8_t bg, uint8_t black, uint8_t white)
{
    cv::Mat img(rays.height, rays.width, CV_8U, cv::Scalar(bg));
    std::vector<TargetSample> s;
    if (!sample_target(rays, face, T, cv::Rect(0, 0, rays.width, rays.height), &s))
        return img;
    for (int v = 0; v < rays.height; ++v)
        for (int u = 0; u < rays.width; ++u) {
            const TargetSample &o = s[size_t(v) * rays.width + u];
            double lit = black + (white - black) * o.reflectance;
            double val = o.coverage * lit + (1 - o.coverage) * bg;
            img.at<uint8_t>(v, u) = uint8_t(std::lround(std::clamp(val, 0.0, 255.0)));
        }
    return img;
}

} // namespace tars::calib
