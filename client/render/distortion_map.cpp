#include "render/distortion_map.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

namespace tars::render
{

void distort_normalized(const std::array<double, 5> &d, double x, double y, double *xd, double *yd)
{
    const double k1 = d[0], k2 = d[1], p1 = d[2], p2 = d[3], k3 = d[4];
    double r2 = x * x + y * y;
    double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
    *xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
    *yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
}

namespace
{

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

// OpenCV's fixed-point bilinear weights (imgproc: INTER_TAB_SIZE = 32 steps
// per pixel, weights summing to 1 << INTER_REMAP_COEF_BITS = 32768). With
// fx, fy in 0..31 each weight is (32-fx or fx) * (32-fy or fy) * 32, exact,
// so (sum w*v + 16384) >> 15 == (sum w'*v + 512) >> 10 with w' = w / 32.
inline uint32_t blend(uint32_t c00, uint32_t c01, uint32_t c10, uint32_t c11, uint32_t w00,
                      uint32_t w01, uint32_t w10, uint32_t w11)
{
    uint32_t out = 0;
    for (int sh = 0; sh < 32; sh += 8) {
        uint32_t v = ((c00 >> sh) & 255u) * w00 + ((c01 >> sh) & 255u) * w01 +
                     ((c10 >> sh) & 255u) * w10 + ((c11 >> sh) & 255u) * w11;
        out |= ((v + 512u) >> 10) << sh;
    }
    return out;
}

} // namespace

namespace
{

// The per-pixel part of warp_record() for the output box `box`.
void warp_box(const DistortionMap &m, const uint8_t *rec, size_t row, const cv::Rect &src,
              const uint32_t *luts, const cv::Rect &box, cv::Mat *bgra, cv::Mat *mask)
{
    // A record pixel -> premultiplied BGRA (0 when uncovered or outside src).
    auto colour = [&](int x, int y) -> uint32_t {
        if (static_cast<unsigned>(x) >= static_cast<unsigned>(src.width) ||
            static_cast<unsigned>(y) >= static_cast<unsigned>(src.height))
            return 0;
        const uint8_t *p = rec + y * row + static_cast<size_t>(x) * 4;
        return p[3] ? luts[static_cast<size_t>(p[2]) * 256 + p[1]] : 0;
    };
    // All four taps inside src: the common case, no bounds checks.
    const unsigned inner_w = static_cast<unsigned>(std::max(0, src.width - 1));
    const unsigned inner_h = static_cast<unsigned>(std::max(0, src.height - 1));
    for (int v = box.y; v < box.y + box.height; ++v) {
        const int16_t *m1 = m.linear1.ptr<int16_t>(v);
        const uint16_t *m2 = m.linear2.ptr<uint16_t>(v);
        uint32_t *dst = bgra->ptr<uint32_t>(v);
        uint8_t *dm = mask->ptr<uint8_t>(v);
        for (int u = box.x; u < box.x + box.width; ++u) {
            const int x = m1[2 * u] - src.x, y = m1[2 * u + 1] - src.y;
            uint32_t c00, c01, c10, c11;
            if (static_cast<unsigned>(x) < inner_w && static_cast<unsigned>(y) < inner_h) {
                const uint8_t *p = rec + y * row + static_cast<size_t>(x) * 4, *q = p + row;
                // No tap covered: stays transparent. The nearest tap is one
                // of these four, so the label stays 0 too.
                if ((p[3] | p[7] | q[3] | q[7]) == 0)
                    continue;
                c00 = p[3] ? luts[static_cast<size_t>(p[2]) * 256 + p[1]] : 0;
                c01 = p[7] ? luts[static_cast<size_t>(p[6]) * 256 + p[5]] : 0;
                c10 = q[3] ? luts[static_cast<size_t>(q[2]) * 256 + q[1]] : 0;
                c11 = q[7] ? luts[static_cast<size_t>(q[6]) * 256 + q[5]] : 0;
            } else {
                c00 = colour(x, y);
                c01 = colour(x + 1, y);
                c10 = colour(x, y + 1);
                c11 = colour(x + 1, y + 1);
            }
            const uint32_t fx = m2[u] & 31u, fy = (m2[u] >> 5) & 31u;
            dst[u] = blend(c00, c01, c10, c11, (32 - fx) * (32 - fy), fx * (32 - fy),
                           (32 - fx) * fy, fx * fy);
            // The label of the nearer tap: what `nearest` holds (see
            // build_distortion_map), without reading a third map.
            const int nx = x + (fx >= 16), ny = y + (fy >= 16);
            uint8_t id = 0;
            if (static_cast<unsigned>(nx) < static_cast<unsigned>(src.width) &&
                static_cast<unsigned>(ny) < static_cast<unsigned>(src.height)) {
                const uint8_t *p = rec + ny * row + static_cast<size_t>(nx) * 4;
                id = p[3] ? p[0] : 0;
            }
            dm[u] = id;
        }
    }
}

} // namespace

void warp_record(const DistortionMap &m, const uint8_t *rec, int stride_px, const cv::Rect &src,
                 const uint32_t *luts, const cv::Rect &roi, cv::Mat *bgra, cv::Mat *mask)
{
    if (src.empty() || roi.empty())
        return;
    const size_t row = static_cast<size_t>(stride_px) * 4;
    // Coverage of the record in kBlock x kBlock blocks: the arm covers a
    // small part of its bounding box, and output tiles whose source box
    // holds no covered block are skipped whole (they stay zero).
    constexpr int kBlock = 8;
    const int bw = (src.width + kBlock - 1) / kBlock, bh = (src.height + kBlock - 1) / kBlock;
    std::vector<uint8_t> covered(static_cast<size_t>(bw) * bh, 0);
    for (int y = 0; y < src.height; ++y) {
        const uint8_t *p = rec + y * row;
        uint8_t *b = &covered[static_cast<size_t>(y / kBlock) * bw];
        for (int bx = 0; bx < bw; ++bx) {
            // OR the block's pixels as words, test the alpha byte once.
            const int x0 = bx * kBlock, x1 = std::min(src.width, x0 + kBlock);
            uint32_t acc = 0;
            for (int x = x0; x < x1; ++x) {
                uint32_t w;
                std::memcpy(&w, p + 4 * x, 4);
                acc |= w;
            }
            uint8_t a[4];
            std::memcpy(a, &acc, 4);
            b[bx] |= a[3];
        }
    }
    const int T = DistortionMap::kTile;
    for (int ty = roi.y / T; ty * T < roi.y + roi.height; ++ty) {
        for (int tx = roi.x / T; tx * T < roi.x + roi.width; ++tx) {
            const cv::Rect box = cv::Rect(tx * T, ty * T, T, T) & roi;
            // Blocks the tile's taps can read, in record coordinates.
            const cv::Rect reads =
                (m.tile_src[static_cast<size_t>(ty) * m.tiles_x + tx] & src) - src.tl();
            if (box.empty() || reads.empty())
                continue;
            bool any = false;
            for (int by = reads.y / kBlock; !any && by <= (reads.br().y - 1) / kBlock; ++by)
                for (int bx = reads.x / kBlock; bx <= (reads.br().x - 1) / kBlock; ++bx)
                    if (covered[static_cast<size_t>(by) * bw + bx]) {
                        any = true;
                        break;
                    }
            if (any)
                warp_box(m, rec, row, src, luts, box, bgra, mask);
        }
    }
}

bool undistort_normalized(const CameraModel &cam, const std::vector<cv::Point2d> &distorted,
                          int max_iterations, std::vector<cv::Point2d> *ideal, std::string *err)
{
    cv::Mat dcoef(1, 5, CV_64F);
    for (int i = 0; i < 5; ++i)
        dcoef.at<double>(i) = cam.dist[i];
    try {
        cv::undistortPoints(distorted, *ideal, cv::Matx33d::eye(), dcoef, cv::noArray(),
                            cv::noArray(),
                            cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS,
                                             max_iterations, 1e-12));
    } catch (const cv::Exception &e) {
        *err = cam.info_path + ": distortion_coefficients: cannot undistort: " + e.what();
        return false;
    }
    return true;
}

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
    if (!undistort_normalized(cam, dist_pts, 200, &ideal, err))
        return false;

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
    } catch (const cv::Exception &e) {
        if (err)
            *err = cam.info_path + ": building the distortion map: " + e.what();
        return false;
    }
    // Labels take the nearer of the bilinear taps (fraction >= 1/2 in
    // 1/32 steps), so the label and colour warps agree on every pixel and
    // the per-frame warp derives it without a third map read.
    m.nearest.create(H, W, CV_16SC2);
    for (int v = 0; v < H; ++v) {
        const int16_t *l1 = m.linear1.ptr<int16_t>(v);
        const uint16_t *l2 = m.linear2.ptr<uint16_t>(v);
        int16_t *nn = m.nearest.ptr<int16_t>(v);
        for (int u = 0; u < W; ++u) {
            nn[2 * u] = static_cast<int16_t>(l1[2 * u] + ((l2[u] & 31) >= 16));
            nn[2 * u + 1] = static_cast<int16_t>(l1[2 * u + 1] + (((l2[u] >> 5) & 31) >= 16));
        }
    }
    *out = std::move(m);
    return true;
}

} // namespace tars::render
