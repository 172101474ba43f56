// Ray casting of the scene primitives (raycast.hpp).
#include "depth/raycast.hpp"

#include "render/distortion_map.hpp"

#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>

namespace tars::depth
{

bool make_pixel_rays(const tars::render::CameraModel &cam, int width, int height, PixelRays *out,
                     std::string *err)
{
    if (cam.width <= 0 || cam.height <= 0 || width <= 0 || height <= 0) {
        *err = cam.info_path + ": image size: not positive";
        return false;
    }
    const double sx = static_cast<double>(width) / cam.width;
    const double sy = static_cast<double>(height) / cam.height;
    const Eigen::Matrix3d Kinv = cam.K.inverse();
    std::vector<cv::Point2d> pts(static_cast<size_t>(width) * height);
    for (int j = 0; j < height; j++)
        for (int i = 0; i < width; i++) {
            Eigen::Vector3d p =
                Kinv * Eigen::Vector3d((i + 0.5) / sx - 0.5, (j + 0.5) / sy - 0.5, 1);
            pts[static_cast<size_t>(j) * width + i] = {p.x() / p.z(), p.y() / p.z()};
        }
    std::vector<cv::Point2d> und;
    if (!tars::render::undistort_normalized(cam, pts, 50, &und, err))
        return false;
    out->width = width;
    out->height = height;
    out->sx = sx;
    out->sy = sy;
    out->xy.resize(und.size());
    for (size_t k = 0; k < und.size(); k++)
        out->xy[k] = cv::Point2f(static_cast<float>(und[k].x), static_cast<float>(und[k].y));
    return true;
}

bool ray_sphere(const tars::Sphere &s, const Eigen::Vector3d &o, const Eigen::Vector3d &d,
                double *t, Eigen::Vector3d *n)
{
    const Eigen::Vector3d oc = o - s.centre_base;
    const double a = d.squaredNorm(), b = oc.dot(d), c = oc.squaredNorm() - s.radius * s.radius;
    const double disc = b * b - a * c;
    if (!(disc >= 0) || !(s.radius > 0))
        return false;
    const double sq = std::sqrt(disc);
    double tt = (-b - sq) / a;
    if (tt <= 0)
        tt = (-b + sq) / a; // the camera is inside: the far side
    if (!(tt > 0))
        return false;
    *t = tt;
    *n = (o + tt * d - s.centre_base) / s.radius;
    return true;
}

bool ray_box(const tars::Box &b, const Eigen::Vector3d &o, const Eigen::Vector3d &d, double *t,
             Eigen::Vector3d *n)
{
    const Eigen::Isometry3d inv = b.T_base_box.inverse();
    const Eigen::Vector3d ol = inv * o, dl = inv.linear() * d, h = 0.5 * b.size;
    double t0 = -INFINITY, t1 = INFINITY;
    int axis0 = -1;
    double sign0 = 0;
    for (int k = 0; k < 3; k++) {
        if (std::fabs(dl[k]) < 1e-15) {
            if (std::fabs(ol[k]) > h[k])
                return false;
            continue;
        }
        double a = (-h[k] - ol[k]) / dl[k], c = (h[k] - ol[k]) / dl[k];
        double s = -1;
        if (a > c) {
            std::swap(a, c);
            s = 1;
        }
        if (a > t0) {
            t0 = a;
            axis0 = k;
            sign0 = s;
        }
        t1 = std::min(t1, c);
        if (t0 > t1)
            return false;
    }
    if (!(t0 > 0) || axis0 < 0)
        return false; // behind, or the camera is inside the box
    *t = t0;
    Eigen::Vector3d nl = Eigen::Vector3d::Zero();
    nl[axis0] = sign0;
    *n = b.T_base_box.linear() * nl;
    return true;
}

bool ray_cylinder(const tars::Cylinder &c, const Eigen::Vector3d &o, const Eigen::Vector3d &d,
                  double *t, Eigen::Vector3d *n)
{
    const Eigen::Vector3d axis = c.p1_base - c.p0_base;
    const double len = axis.norm();
    if (!(len > 1e-12) || !(c.radius > 0))
        return false;
    const Eigen::Vector3d w = axis / len;
    const Eigen::Vector3d m = o - c.p0_base;
    const double dw = d.dot(w), mw = m.dot(w);
    const Eigen::Vector3d dp = d - dw * w, mp = m - mw * w; // across the axis
    double best = INFINITY;
    Eigen::Vector3d bn = Eigen::Vector3d::Zero();
    const double a = dp.squaredNorm();
    if (a > 1e-18) {
        const double b = mp.dot(dp), cc = mp.squaredNorm() - c.radius * c.radius;
        const double disc = b * b - a * cc;
        if (disc >= 0) {
            const double sq = std::sqrt(disc);
            for (double tt : {(-b - sq) / a, (-b + sq) / a}) {
                const double s = mw + tt * dw;
                if (tt > 0 && s >= 0 && s <= len && tt < best) {
                    best = tt;
                    bn = (mp + tt * dp) / c.radius;
                    break;
                }
            }
        }
    }
    if (std::fabs(dw) > 1e-15) {
        for (int cap = 0; cap < 2; cap++) {
            const double tt = ((cap ? len : 0.0) - mw) / dw;
            if (tt > 0 && tt < best && (mp + tt * dp).squaredNorm() <= c.radius * c.radius) {
                best = tt;
                bn = cap ? w : -w;
            }
        }
    }
    if (!std::isfinite(best))
        return false;
    *t = best;
    *n = bn;
    return true;
}

RayHit ray_scene(const tars::SceneGeometry &g, const Eigen::Vector3d &o, const Eigen::Vector3d &d)
{
    RayHit h;
    double t = 0;
    Eigen::Vector3d n = Eigen::Vector3d::Zero();
    for (const auto &c : g.cylinders)
        if (ray_cylinder(c, o, d, &t, &n) && t < h.t)
            h = {t, n, c.id};
    for (const auto &b : g.boxes)
        if (ray_box(b, o, d, &t, &n) && t < h.t)
            h = {t, n, b.id};
    for (const auto &s : g.spheres)
        if (ray_sphere(s, o, d, &t, &n) && t < h.t)
            h = {t, n, s.id};
    return h;
}

namespace
{

// The normalized-image box of a bounding sphere (centre c, radius r, camera
// frame): the projections of its bounding cube's corners.
void cull_box(const Eigen::Vector3d &c, double r, float *x0, float *y0, float *x1, float *y1,
              bool *all)
{
    double a = INFINITY, b = INFINITY, e = -INFINITY, f = -INFINITY;
    for (int k = 0; k < 8; k++) {
        Eigen::Vector3d p =
            c + r * Eigen::Vector3d((k & 1) ? 1 : -1, (k & 2) ? 1 : -1, (k & 4) ? 1 : -1);
        if (p.z() <= 1e-6) {
            *all = true;
            return;
        }
        a = std::min(a, p.x() / p.z());
        e = std::max(e, p.x() / p.z());
        b = std::min(b, p.y() / p.z());
        f = std::max(f, p.y() / p.z());
    }
    *all = false;
    *x0 = static_cast<float>(a);
    *y0 = static_cast<float>(b);
    *x1 = static_cast<float>(e);
    *y1 = static_cast<float>(f);
}

} // namespace

void ModelDepth::set(const tars::SceneGeometry &g, const Eigen::Isometry3d &T)
{
    geom_ = g;
    cull_.clear();
    auto add = [&](const Eigen::Vector3d &c, double r) {
        Cull k{};
        cull_box(c, r, &k.x0, &k.y0, &k.x1, &k.y1, &k.all);
        cull_.push_back(k);
    };
    for (auto &c : geom_.cylinders) {
        c.p0_base = T * c.p0_base;
        c.p1_base = T * c.p1_base;
        add(0.5 * (c.p0_base + c.p1_base),
            std::hypot(0.5 * (c.p1_base - c.p0_base).norm(), c.radius));
    }
    for (auto &b : geom_.boxes) {
        b.T_base_box = T * b.T_base_box;
        add(b.T_base_box.translation(), 0.5 * b.size.norm());
    }
    for (auto &s : geom_.spheres) {
        s.centre_base = T * s.centre_base;
        add(s.centre_base, s.radius);
    }
    all_ = Cull{INFINITY, INFINITY, -INFINITY, -INFINITY, false};
    for (const Cull &k : cull_) {
        all_.all = all_.all || k.all;
        all_.x0 = std::min(all_.x0, k.x0);
        all_.y0 = std::min(all_.y0, k.y0);
        all_.x1 = std::max(all_.x1, k.x1);
        all_.y1 = std::max(all_.y1, k.y1);
    }
}

float ModelDepth::depth(float x, float y, uint8_t *id) const
{
    if (id)
        *id = 0;
    if (!all_.all && (x < all_.x0 || x > all_.x1 || y < all_.y0 || y > all_.y1))
        return INFINITY;
    const Eigen::Vector3d o = Eigen::Vector3d::Zero(), d(x, y, 1.0);
    double best = INFINITY, t = 0;
    uint8_t best_id = 0;
    Eigen::Vector3d n = Eigen::Vector3d::Zero();
    size_t k = 0;
    auto in = [&](size_t i) {
        const Cull &c = cull_[i];
        return c.all || (x >= c.x0 && x <= c.x1 && y >= c.y0 && y <= c.y1);
    };
    for (const auto &c : geom_.cylinders)
        if (in(k++) && ray_cylinder(c, o, d, &t, &n) && t < best)
            best = t, best_id = c.id;
    for (const auto &b : geom_.boxes)
        if (in(k++) && ray_box(b, o, d, &t, &n) && t < best)
            best = t, best_id = b.id;
    for (const auto &s : geom_.spheres)
        if (in(k++) && ray_sphere(s, o, d, &t, &n) && t < best)
            best = t, best_id = s.id;
    if (id)
        *id = best_id;
    return static_cast<float>(best); // d.z == 1: t is the camera z
}

void ModelDepth::render(const PixelRays &rays, cv::Mat1f *z, cv::Mat1b *ids,
                        const cv::Rect *within) const
{
    z->create(rays.height, rays.width);
    if (ids)
        ids->create(rays.height, rays.width);
    const cv::Rect all(0, 0, rays.width, rays.height);
    const cv::Rect roi = within ? *within & all : all;
    if (roi != all) {
        z->setTo(INFINITY);
        if (ids)
            ids->setTo(0);
    }
    for (int j = roi.y; j < roi.y + roi.height; j++) {
        float *zr = z->ptr<float>(j);
        uint8_t *ir = ids ? ids->ptr<uint8_t>(j) : nullptr;
        const cv::Point2f *p = &rays.xy[static_cast<size_t>(j) * rays.width];
        for (int i = roi.x; i < roi.x + roi.width; i++) {
            uint8_t id;
            zr[i] = depth(p[i].x, p[i].y, &id);
            if (ir)
                ir[i] = id;
        }
    }
}

} // namespace tars::depth
