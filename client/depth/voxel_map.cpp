// The stereo voxel map (voxel_map.hpp).
#include "depth/voxel_map.hpp"

#include "depth/raycast.hpp"
#include "kin/collision.hpp"

#include <opencv2/imgproc.hpp>

#include <cmath>

namespace tars::depth
{

namespace
{

// Bounding box of a shape in the base frame.
void shape_aabb(const tars::kin::CollisionShape &s, Eigen::Vector3d *lo, Eigen::Vector3d *hi)
{
    using K = tars::kin::CollisionShape;
    if (s.kind == K::kSphere) {
        *lo = s.a.array() - s.r;
        *hi = s.a.array() + s.r;
    } else if (s.kind == K::kCapsule) {
        *lo = s.a.cwiseMin(s.b).array() - s.r;
        *hi = s.a.cwiseMax(s.b).array() + s.r;
    } else {
        const Eigen::Vector3d e = s.T.linear().cwiseAbs() * s.half;
        *lo = s.T.translation() - e;
        *hi = s.T.translation() + e;
    }
}

} // namespace

double distance_to_geometry(const tars::SceneGeometry &g, const Eigen::Vector3d &p)
{
    tars::kin::CollisionShape pt;
    pt.kind = tars::kin::CollisionShape::kSphere;
    pt.a = pt.b = p; // a sphere is a capsule with a == b
    pt.r = 0;
    double best = INFINITY;
    for (const auto &s : tars::kin::collision_shapes(g))
        best = std::min(best, tars::kin::shape_distance(pt, s));
    return best;
}

int64_t VoxelMap::key(int x, int y, int z) const
{
    return (static_cast<int64_t>(x) & 0x1FFFFF) | ((static_cast<int64_t>(y) & 0x1FFFFF) << 21) |
           ((static_cast<int64_t>(z) & 0x1FFFFF) << 42);
}

bool VoxelMap::occupied(int x, int y, int z) const
{
    auto it = counts_.find(key(x, y, z));
    return it != counts_.end() && occupied(it->second);
}

long VoxelMap::add(const StereoRectification &rect, const DepthFrame &f,
                   const tars::SceneGeometry *arm)
{
    const int frame = frames_++;
    std::vector<tars::kin::CollisionShape> shapes;
    if (arm)
        shapes = tars::kin::collision_shapes(*arm);
    std::vector<Eigen::Vector3d> box_lo(shapes.size()), box_hi(shapes.size());
    for (size_t k = 0; k < shapes.size(); k++) {
        shape_aabb(shapes[k], &box_lo[k], &box_hi[k]);
        box_lo[k].array() -= opt_.robot_margin;
        box_hi[k].array() += opt_.robot_margin;
    }
    // Rays of the raw work grid of the left eye: its depth is on that grid.
    const cv::Mat1f &z = f.z[0];
    const auto &cam = rect.cam[0];
    const double sx = static_cast<double>(rect.work.width) / rect.full.width;
    const Eigen::Matrix3d Kinv = cam.K.inverse();
    // The arm's own outline in this view (ray cast at its capture pose,
    // grown by 3 px): its stereo is poor (smooth grey metal) and is the
    // robot anyway, so none of it goes into the map.
    cv::Mat1b own = cv::Mat1b::zeros(z.size());
    if (arm) {
        PixelRays rays;
        std::string why;
        if (make_pixel_rays(cam, z.cols, z.rows, &rays, &why)) {
            ModelDepth md;
            md.set(*arm, cam.T_camera_base);
            cv::Mat1f az;
            md.render(rays, &az);
            own = az < 1e6f;
            cv::dilate(own, own, cv::getStructuringElement(cv::MORPH_RECT, {7, 7}));
        }
    }
    std::vector<cv::Point2d> pts, und;
    std::vector<cv::Point> where;
    for (int j = 0; j < z.rows; j++)
        for (int i = 0; i < z.cols; i++)
            if (z(j, i) > 0 && !own(j, i)) {
                Eigen::Vector3d p =
                    Kinv * Eigen::Vector3d((i + 0.5) / sx - 0.5, (j + 0.5) / sx - 0.5, 1.0);
                pts.emplace_back(p.x() / p.z(), p.y() / p.z());
                where.emplace_back(i, j);
            }
    if (pts.empty())
        return 0;
    cv::Mat D(1, 5, CV_64F);
    for (int k = 0; k < 5; k++)
        D.at<double>(k) = cam.dist[k];
    cv::undistortPoints(pts, und, cv::Matx33d::eye(), D);
    const Eigen::Isometry3d &T = rect.T_base_camera[0];
    long added = 0;
    tars::kin::CollisionShape pt;
    pt.kind = tars::kin::CollisionShape::kSphere;
    for (size_t k = 0; k < und.size(); k++) {
        const double zz = z(where[k].y, where[k].x);
        const Eigen::Vector3d p = T * Eigen::Vector3d(und[k].x * zz, und[k].y * zz, zz);
        if ((p.array() < opt_.lo.array()).any() || (p.array() > opt_.hi.array()).any())
            continue;
        pt.a = pt.b = p; // a sphere is a capsule with a == b
        bool robot = false;
        for (size_t k2 = 0; k2 < shapes.size(); k2++) {
            const auto &s = shapes[k2];
            // Most points are far from every shape: its box first.
            if ((p.array() < box_lo[k2].array()).any() || (p.array() > box_hi[k2].array()).any())
                continue;
            if (tars::kin::shape_distance(pt, s) < opt_.robot_margin) {
                robot = true;
                break;
            }
        }
        if (robot)
            continue;
        const int x = static_cast<int>(std::floor(p.x() / opt_.voxel));
        const int y = static_cast<int>(std::floor(p.y() / opt_.voxel));
        const int zc = static_cast<int>(std::floor(p.z() / opt_.voxel));
        Cell &c = counts_[key(x, y, zc)];
        c.points++;
        if (c.last_frame != frame) {
            c.last_frame = frame;
            c.frames++;
        }
        added++;
    }
    return added;
}

void VoxelMap::merge(const VoxelMap &other)
{
    for (const auto &kv : other.counts_) {
        Cell &c = counts_[kv.first];
        c.points += kv.second.points;
        c.frames += kv.second.frames;
        c.last_frame = -1;
    }
    frames_ += other.frames_;
}

void VoxelWindow::add(const StereoRectification &rect, const DepthFrame &f,
                      const tars::SceneGeometry *arm)
{
    VoxelOptions one = opt_;
    one.min_frames = 1;
    window_.emplace_back(one);
    window_.back().add(rect, f, arm);
    while (window_.size() > static_cast<size_t>(frames_))
        window_.pop_front();
    if (window_.size() < static_cast<size_t>(frames_))
        return;
    auto all = std::make_shared<VoxelMap>(opt_);
    for (const VoxelMap &m : window_)
        all->merge(m);
    map_ = std::move(all);
}

size_t VoxelMap::occupied() const
{
    size_t n = 0;
    for (const auto &kv : counts_)
        n += occupied(kv.second);
    return n;
}

std::vector<Eigen::Vector3d> VoxelMap::occupied_centres() const
{
    std::vector<Eigen::Vector3d> out;
    auto unpack = [](int64_t v) {
        v &= 0x1FFFFF;
        return static_cast<int>(v >= 0x100000 ? v - 0x200000 : v);
    };
    for (const auto &kv : counts_)
        if (occupied(kv.second))
            out.push_back(
                (Eigen::Vector3d(unpack(kv.first), unpack(kv.first >> 21), unpack(kv.first >> 42)) +
                 Eigen::Vector3d::Constant(0.5)) *
                opt_.voxel);
    return out;
}

uint8_t VoxelMap::collides(const tars::SceneGeometry &g, double margin, Eigen::Vector3d *at) const
{
    if (counts_.empty())
        return 0;
    tars::kin::CollisionShape cell;
    cell.kind = tars::kin::CollisionShape::kBox;
    cell.half = Eigen::Vector3d::Constant(0.5 * opt_.voxel);
    for (const auto &s : tars::kin::collision_shapes(g)) {
        Eigen::Vector3d lo, hi;
        shape_aabb(s, &lo, &hi);
        lo.array() -= margin;
        hi.array() += margin;
        const int x0 = static_cast<int>(std::floor(lo.x() / opt_.voxel)),
                  x1 = static_cast<int>(std::floor(hi.x() / opt_.voxel));
        const int y0 = static_cast<int>(std::floor(lo.y() / opt_.voxel)),
                  y1 = static_cast<int>(std::floor(hi.y() / opt_.voxel));
        const int z0 = static_cast<int>(std::floor(lo.z() / opt_.voxel)),
                  z1 = static_cast<int>(std::floor(hi.z() / opt_.voxel));
        for (int x = x0; x <= x1; x++)
            for (int y = y0; y <= y1; y++)
                for (int z = z0; z <= z1; z++) {
                    if (!occupied(x, y, z))
                        continue;
                    cell.T = Eigen::Translation3d((Eigen::Vector3d(x, y, z).array() + 0.5) *
                                                  opt_.voxel) *
                             Eigen::Isometry3d::Identity();
                    if (tars::kin::shape_distance(s, cell) < margin) {
                        if (at)
                            *at = cell.T.translation();
                        return s.id;
                    }
                }
    }
    return 0;
}

} // namespace tars::depth
