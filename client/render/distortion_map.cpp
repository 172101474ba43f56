#include "render/distortion_map.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <limits>
#include <vector>

namespace tars::render {

void distort_normalized(const std::array<double, 5> &d, double x, double y, double *xd,
                        double *yd)
{
    const double k1 = d[0], k2 = d[1], p1 = d[2], p2 = d[3], k3 = d[4];
    double r2 = x * x + y * y;
    double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
    *xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
    *yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
}

namespace {

// Pinhole boxes read by each output tile. mapx/mapy: CV_32F pinhole
// coordinates per output pixel, negative = invalid (reads nothing).
void build_tiles(const cv::Mat &mapx, const cv::Mat &mapy, int pw, int ph, DistortionMap *m)
{
    const int T = DistortionMap::kTile;
    m->tiles_x = (mapx.cols + T - 1) / T;
    m->tiles_y = (mapx.rows + T - 1) / T;
    m->tile_src.assign(static_cast<size_t>(m->tiles_x) * m->tiles_y, cv::Rect());
    const cv::Rect pin(0, 0, pw, ph);
    for (int ty = 0; ty < m->tiles_y; ++ty) {
        for (int tx = 0; tx < m->tiles_x; ++tx) {
            float x0 = INFINITY, y0 = INFINITY, x1 = -INFINITY, y1 = -INFINITY;
            for (int v = ty * T; v < std::min(mapx.rows, (ty + 1) * T); ++v) {
                const float *px = mapx.ptr<float>(v), *py = mapy.ptr<float>(v);
                for (int u = tx * T; u < std::min(mapx.cols, (tx + 1) * T); ++u) {
                    if (px[u] < 0.0f || py[u] < 0.0f)
                        continue;
                    x0 = std::min(x0, px[u]);
                    x1 = std::max(x1, px[u]);
                    y0 = std::min(y0, py[u]);
                    y1 = std::max(y1, py[u]);
                }
            }
            if (!(x0 <= x1))
                continue;
            // floor(min)..floor(max)+1 are the bilinear taps; one more pixel
            // of slack for the fixed-point rounding of the maps.
            cv::Rect r(static_cast<int>(std::floor(x0)) - 1, static_cast<int>(std::floor(y0)) - 1,
                       static_cast<int>(std::floor(x1) - std::floor(x0)) + 4,
                       static_cast<int>(std::floor(y1) - std::floor(y0)) + 4);
            m->tile_src[static_cast<size_t>(ty) * m->tiles_x + tx] = r & pin;
        }
    }
}

} // namespace

bool build_distortion_map(const CameraModel &cam, DistortionMap *out, std::string *err)
{
    DistortionMap m;
    m.out_width = cam.width;
    m.out_height = cam.height;
    m.K_pinhole = cam.K;
    if (!cam.has_distortion()) {
        m.pinhole_width = cam.width;
        m.pinhole_height = cam.height;
        m.identity = true;
        cv::Mat mx(cam.height, cam.width, CV_32F), my(cam.height, cam.width, CV_32F);
        for (int v = 0; v < cam.height; ++v)
            for (int u = 0; u < cam.width; ++u) {
                mx.at<float>(v, u) = static_cast<float>(u);
                my.at<float>(v, u) = static_cast<float>(v);
            }
        build_tiles(mx, my, cam.width, cam.height, &m);
        *out = std::move(m);
        return true;
    }
    m.identity = false;

    const double fx = cam.K(0, 0), s = cam.K(0, 1), cx = cam.K(0, 2);
    const double fy = cam.K(1, 1), cy = cam.K(1, 2);
    const int W = cam.width, H = cam.height;
    const size_t n = static_cast<size_t>(W) * H;

    // Every output pixel centre to distorted normalized coordinates through
    // K^-1 (skew included: cv::undistortPoints ignores K[0][1], so we give it
    // an identity camera matrix and do K ourselves).
    std::vector<cv::Point2d> dist_pts(n), ideal(n);
    for (int v = 0; v < H; ++v) {
        for (int u = 0; u < W; ++u) {
            double yd = (v - cy) / fy;
            double xd = (u - cx - s * yd) / fx;
            dist_pts[static_cast<size_t>(v) * W + u] = {xd, yd};
        }
    }
    cv::Mat dcoef(1, 5, CV_64F);
    for (int i = 0; i < 5; ++i)
        dcoef.at<double>(i) = cam.dist[i];
    // Default undistortPoints stops after 5 iterations, which leaves ~1 px
    // of error in the corners for k1 ~ -0.3; iterate to convergence.
    cv::undistortPoints(dist_pts, ideal, cv::Matx33d::eye(), dcoef, cv::noArray(),
                        cv::noArray(),
                        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 200,
                                         1e-12));

    // Pinhole pixel coordinates (without margin yet); flag points whose
    // round trip does not come back (the fixed-point iteration can diverge
    // far out in strongly distorted corners).
    std::vector<cv::Point2d> pin(n);
    std::vector<uint8_t> ok(n, 0);
    double minx = 0, miny = 0, maxx = W - 1, maxy = H - 1;
    const double limx = kMaxPinholeScale * W, limy = kMaxPinholeScale * H;
    for (size_t i = 0; i < n; ++i) {
        double x = ideal[i].x, y = ideal[i].y, xd, yd;
        if (!std::isfinite(x) || !std::isfinite(y))
            continue;
        distort_normalized(cam.dist, x, y, &xd, &yd);
        // 1e-3 px tolerance, expressed in normalized units.
        if (std::hypot((xd - dist_pts[i].x) * fx, (yd - dist_pts[i].y) * fy) > 1e-3)
            continue;
        double pu = fx * x + s * y + cx, pv = fy * y + cy;
        if (std::fabs(pu - W / 2.0) > limx / 2 || std::fabs(pv - H / 2.0) > limy / 2)
            continue;
        pin[i] = {pu, pv};
        ok[i] = 1;
        minx = std::min(minx, pu);
        maxx = std::max(maxx, pu);
        miny = std::min(miny, pv);
        maxy = std::max(maxy, pv);
    }

    // Margin: two spare pixels so bilinear taps at the extreme stay inside.
    const int mx = static_cast<int>(std::ceil(-minx)) + 2;
    const int my = static_cast<int>(std::ceil(-miny)) + 2;
    m.pinhole_width = static_cast<int>(std::ceil(maxx)) + mx + 3;
    m.pinhole_height = static_cast<int>(std::ceil(maxy)) + my + 3;
    m.K_pinhole(0, 2) += mx;
    m.K_pinhole(1, 2) += my;

    cv::Mat mapx(H, W, CV_32F), mapy(H, W, CV_32F);
    int invalid = 0;
    for (int v = 0; v < H; ++v) {
        float *px = mapx.ptr<float>(v), *py = mapy.ptr<float>(v);
        for (int u = 0; u < W; ++u) {
            size_t i = static_cast<size_t>(v) * W + u;
            if (ok[i]) {
                px[u] = static_cast<float>(pin[i].x + mx);
                py[u] = static_cast<float>(pin[i].y + my);
            } else {
                // Far outside the render: remap's constant border (transparent).
                px[u] = py[u] = -100.0f;
                ++invalid;
            }
        }
    }
    m.invalid_pixels = invalid;
    build_tiles(mapx, mapy, m.pinhole_width, m.pinhole_height, &m);
    if (invalid == static_cast<int>(n)) {
        if (err)
            *err = cam.info_path + ": distortion_coefficients: undistortion fails for every pixel";
        return false;
    }
    try {
        cv::convertMaps(mapx, mapy, m.linear1, m.linear2, CV_16SC2, false);
        cv::Mat unused;
        cv::convertMaps(mapx, mapy, m.nearest, unused, CV_16SC2, true);
    } catch (const cv::Exception &e) {
        if (err)
            *err = cam.info_path + ": building the distortion map: " + e.what();
        return false;
    }
    *out = std::move(m);
    return true;
}

} // namespace tars::render
