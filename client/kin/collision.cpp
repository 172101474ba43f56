// Collision geometry: closed forms where they are short (segments: Ericson,
// Real-Time Collision Detection §5.1.9; point-box), a 1-D convex
// minimisation for capsule-box, the separating-axis test for box-box.
#include "kin/collision.hpp"

#include "kin/arm_geometry.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace tars::kin
{

namespace
{

bool finite(const CollisionShape &s)
{
    return s.a.allFinite() && s.b.allFinite() && std::isfinite(s.r) && s.T.matrix().allFinite() &&
           s.half.allFinite();
}

// Mask id -> link number for adjacency (the gripper is link 7, on link 6).
int link_of(uint8_t id)
{
    return id;
}

// min over t in [0, 1] of f(a + t (b - a)) for a convex f: golden section.
// 80 steps shrink the bracket by 0.618^80 ~ 2e-17, below double precision
// of t, so the result is the minimum to rounding.
template <typename F>
double convex_min_on_segment(const Eigen::Vector3d &a, const Eigen::Vector3d &b, F f)
{
    const double g = 0.5 * (std::sqrt(5.0) - 1.0);
    double lo = 0, hi = 1;
    double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo);
    double f1 = f(a + x1 * (b - a)), f2 = f(a + x2 * (b - a));
    for (int k = 0; k < 80; ++k) {
        if (f1 < f2) {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - g * (hi - lo);
            f1 = f(a + x1 * (b - a));
        } else {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + g * (hi - lo);
            f2 = f(a + x2 * (b - a));
        }
    }
    // The ends too: a bracket converges to an end only in the limit.
    return std::min({f1, f2, f(a), f(b)});
}

double box_box_separation(const CollisionShape &A, const CollisionShape &B)
{
    const Eigen::Matrix3d Ra = A.T.linear(), Rb = B.T.linear();
    const Eigen::Vector3d d = B.T.translation() - A.T.translation();
    double best = -INFINITY;
    auto axis = [&](Eigen::Vector3d L) {
        const double n = L.norm();
        if (!(n > 1e-9))
            return; // parallel edges: their cross product is no axis
        L /= n;
        double ra = 0, rb = 0;
        for (int i = 0; i < 3; ++i) {
            ra += A.half[i] * std::fabs(Ra.col(i).dot(L));
            rb += B.half[i] * std::fabs(Rb.col(i).dot(L));
        }
        best = std::max(best, std::fabs(d.dot(L)) - ra - rb);
    };
    for (int i = 0; i < 3; ++i) {
        axis(Ra.col(i));
        axis(Rb.col(i));
    }
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            axis(Ra.col(i).cross(Rb.col(j)));
    return best;
}

} // namespace

std::vector<CollisionShape> collision_shapes(const SceneGeometry &g)
{
    std::vector<CollisionShape> out;
    out.reserve(g.cylinders.size() + g.boxes.size() + g.spheres.size());
    for (const Cylinder &c : g.cylinders) {
        CollisionShape s;
        s.kind = CollisionShape::kCapsule;
        s.a = c.p0_base;
        s.b = c.p1_base;
        s.r = c.radius;
        s.id = c.id;
        out.push_back(s);
    }
    for (const Box &b : g.boxes) {
        CollisionShape s;
        s.kind = CollisionShape::kBox;
        s.T = b.T_base_box;
        s.half = 0.5 * b.size;
        s.id = b.id;
        out.push_back(s);
    }
    for (const Sphere &sp : g.spheres) {
        CollisionShape s;
        s.a = s.b = sp.centre_base;
        s.r = sp.radius;
        s.id = sp.id;
        out.push_back(s);
    }
    return out;
}

double segment_segment_distance(const Eigen::Vector3d &p0, const Eigen::Vector3d &p1,
                                const Eigen::Vector3d &q0, const Eigen::Vector3d &q1)
{
    const Eigen::Vector3d d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
    const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
    constexpr double eps = 1e-18; // squared lengths: below this a segment is a point
    double s = 0, t = 0;
    if (a <= eps && e <= eps)
        return r.norm();
    if (a <= eps) {
        t = std::clamp(f / e, 0.0, 1.0);
    } else {
        const double c = d1.dot(r);
        if (e <= eps) {
            s = std::clamp(-c / a, 0.0, 1.0);
        } else {
            const double b = d1.dot(d2), den = a * e - b * b;
            // Parallel (den ~ 0): any s works; take 0 and let t follow.
            s = den > 1e-12 * a * e ? std::clamp((b * f - c * e) / den, 0.0, 1.0) : 0.0;
            t = (b * s + f) / e;
            if (t < 0) {
                t = 0;
                s = std::clamp(-c / a, 0.0, 1.0);
            } else if (t > 1) {
                t = 1;
                s = std::clamp((b - c) / a, 0.0, 1.0);
            }
        }
    }
    return (p0 + s * d1 - (q0 + t * d2)).norm();
}

double point_box_signed_distance(const Eigen::Vector3d &p, const Eigen::Isometry3d &T_base_box,
                                 const Eigen::Vector3d &half)
{
    // Box frame: T is rigid, so its inverse is R^T (p - t).
    const Eigen::Vector3d l = T_base_box.linear().transpose() * (p - T_base_box.translation());
    const Eigen::Vector3d q = l.cwiseAbs() - half;
    const double outside = q.cwiseMax(0.0).norm();
    const double inside = std::min(q.maxCoeff(), 0.0);
    return outside + inside;
}

double shape_distance(const CollisionShape &x, const CollisionShape &y)
{
    if (!finite(x) || !finite(y))
        return -INFINITY;
    using K = CollisionShape;
    const CollisionShape &p = x.kind <= y.kind ? x : y; // p.kind <= q.kind
    const CollisionShape &q = x.kind <= y.kind ? y : x;
    double d;
    if (q.kind != K::kBox) {
        // Sphere = capsule with a == b: one formula for all four pairs.
        d = segment_segment_distance(p.a, p.b, q.a, q.b) - p.r - q.r;
    } else if (p.kind != K::kBox) {
        // The signed distance to a convex set is convex, so its minimum
        // along the capsule's axis is found by a 1-D convex search.
        d = convex_min_on_segment(p.a, p.kind == K::kSphere ? p.a : p.b,
                                  [&](const Eigen::Vector3d &c) {
                                      return point_box_signed_distance(c, q.T, q.half);
                                  }) -
            p.r;
    } else {
        d = box_box_separation(p, q);
    }
    return std::isnan(d) ? -INFINITY : d;
}

CollisionChecker::CollisionChecker(const RobotModel &robot, CollisionOptions opt) : opt_(opt)
{
    // Fixed poses: q = 0 and 24 from a fixed LCG, uniformly inside the
    // limits (clamped to +-pi where the limits are wider or infinite).
    std::vector<JointVector> poses(1, JointVector::Zero());
    uint64_t s = 0x9e3779b97f4a7c15ull;
    for (int k = 0; k < 24; ++k) {
        JointVector q;
        for (int i = 0; i < kJoints; ++i) {
            s = s * 6364136223846793005ull + 1442695040888963407ull;
            const double u = static_cast<double>(s >> 11) / 9007199254740992.0;
            const double lo = std::max(robot.limits(i).min, -M_PI);
            const double hi = std::min(robot.limits(i).max, M_PI);
            q[i] = lo <= hi ? lo + u * (hi - lo) : 0.0;
        }
        poses.push_back(q);
    }
    std::vector<std::vector<CollisionShape>> shapes;
    for (const JointVector &q : poses)
        shapes.push_back(collision_shapes(arm_geometry(robot, q, 0.5)));
    n_ = shapes[0].size();
    ignore_.assign(n_ * n_, 0);
    for (size_t i = 0; i < n_; ++i)
        for (size_t j = i + 1; j < n_; ++j) {
            if (std::abs(link_of(shapes[0][i].id) - link_of(shapes[0][j].id)) < 2)
                continue; // adjacent pairs are never tested anyway
            bool always = true;
            for (const auto &sh : shapes)
                always = always && sh.size() == n_ && shape_distance(sh[i], sh[j]) < opt_.margin;
            ignore_[i * n_ + j] = ignore_[j * n_ + i] = always;
        }
}

size_t CollisionChecker::ignored_pairs() const
{
    return static_cast<size_t>(std::count(ignore_.begin(), ignore_.end(), 1)) / 2;
}

bool CollisionChecker::self_pair_tested(size_t i, size_t j, uint8_t id_i, uint8_t id_j) const
{
    if (std::abs(link_of(id_i) - link_of(id_j)) < 2)
        return false; // same or adjacent links touch at their joint by design
    return !(i < n_ && j < n_ && ignore_[i * n_ + j]);
}

CollisionResult CollisionChecker::check(const SceneGeometry &arm, const SceneGeometry &scene) const
{
    CollisionResult r;
    const std::vector<CollisionShape> a = collision_shapes(arm), o = collision_shapes(scene);
    auto mark = [&](uint8_t id) {
        if (id >= 1 && id < r.hit.size())
            r.hit[id] = true;
    };
    for (const CollisionShape &x : a)
        for (const CollisionShape &y : o) {
            const double d = shape_distance(x, y);
            r.min_scene_distance = std::min(r.min_scene_distance, d);
            if (d < opt_.margin)
                mark(x.id);
        }
    if (!opt_.self_collision)
        return r;
    // The ignore matrix indexes this robot's arm_geometry order; another
    // geometry (a different primitive count) gets the adjacency rule only.
    const bool same = a.size() == n_;
    for (size_t i = 0; i < a.size(); ++i)
        for (size_t j = i + 1; j < a.size(); ++j) {
            if (!self_pair_tested(same ? i : n_, same ? j : n_, a[i].id, a[j].id))
                continue;
            const double d = shape_distance(a[i], a[j]);
            r.min_self_distance = std::min(r.min_self_distance, d);
            if (d < opt_.margin) {
                mark(a[i].id);
                mark(a[j].id);
            }
        }
    return r;
}

} // namespace tars::kin
