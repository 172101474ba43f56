// Exact depth of the model's primitives by ray casting (no GL): what the
// phantom and the actual arm occupy along each pixel's ray, for the
// occlusion test (the actual arm hides the phantom by its model's exact
// depth, not by stereo), for removing the robot's own pixels from the
// stereo point cloud, and for the filmed lab's ground-truth depth.
//
//   PixelRays rays;
//   make_pixel_rays(cam, 320, 240, &rays, &err);      // once per camera
//   ModelDepth md;
//   md.set(arm_geometry(robot, q, g), cam.T_camera_base);
//   cv::Mat1f z; md.render(rays, &z);                  // camera z, m; +inf: no hit
//
// Depth is the camera-frame z (OpenCV axes), not the distance along the ray,
// because that is what stereo measures. Cylinders are solid with flat caps,
// boxes oriented, spheres exact: the shapes of scene/primitives.hpp.
#pragma once

#include "render/camera_model.hpp"
#include "scene/primitives.hpp"

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace tars::depth
{

// Where each pixel of a (possibly reduced) grid over a camera's raw,
// distorted image looks: its normalized undistorted coordinates (x, y), the
// ray (x, y, 1) in the camera frame. Grid pixel (i, j) is the image point
// ((i + 0.5) / sx - 0.5, (j + 0.5) / sy - 0.5), sx = width / cam.width:
// pixel centres stay centres under scaling.
struct PixelRays {
    int width = 0, height = 0;
    double sx = 1, sy = 1;
    std::vector<cv::Point2f> xy; // row-major, width * height
};

// False + *err when the lens map cannot be inverted or the size is bad.
bool make_pixel_rays(const tars::render::CameraModel &cam, int width, int height, PixelRays *out,
                     std::string *err);

// The nearest intersection of the ray o + t d (t > 0) with one primitive:
// t, and the outward unit normal there. False when it misses.
bool ray_cylinder(const tars::Cylinder &c, const Eigen::Vector3d &o, const Eigen::Vector3d &d,
                  double *t, Eigen::Vector3d *n);
bool ray_box(const tars::Box &b, const Eigen::Vector3d &o, const Eigen::Vector3d &d, double *t,
             Eigen::Vector3d *n);
bool ray_sphere(const tars::Sphere &s, const Eigen::Vector3d &o, const Eigen::Vector3d &d,
                double *t, Eigen::Vector3d *n);

struct RayHit {
    double t = INFINITY;
    Eigen::Vector3d normal = Eigen::Vector3d::Zero();
    uint8_t id = 0; // primitive's mask id; 0 when nothing was hit
};
// The nearest hit of o + t d over all of g (same frame as o, d).
RayHit ray_scene(const tars::SceneGeometry &g, const Eigen::Vector3d &o, const Eigen::Vector3d &d);

// Geometry placed in one camera's frame once, then cast against many rays.
class ModelDepth
{
  public:
    void set(const tars::SceneGeometry &g_base, const Eigen::Isometry3d &T_camera_base);
    bool empty() const
    {
        return geom_.cylinders.empty() && geom_.boxes.empty() && geom_.spheres.empty();
    }
    // The camera z of the nearest surface on the ray (x, y, 1); +inf when it
    // misses. *id (optional) gets the primitive's mask id (0: none).
    float depth(float x, float y, uint8_t *id = nullptr) const;
    // Every grid pixel: *z (CV_32F) and, optionally, *ids (CV_8U). With
    // roi, only the pixels in it are cast (none for an empty one); the rest
    // get +inf / 0.
    void render(const PixelRays &rays, cv::Mat1f *z, cv::Mat1b *ids = nullptr,
                const cv::Rect *roi = nullptr) const;

  private:
    tars::SceneGeometry geom_; // camera frame
    // Per primitive (cylinders, boxes, spheres in order): its bounding box in
    // normalized image coordinates; a ray outside it cannot hit.
    struct Cull {
        float x0, y0, x1, y1;
        bool all; // reaches behind the camera: test every ray
    };
    std::vector<Cull> cull_;
    Cull all_{0, 0, 0, 0, false}; // the union
};

} // namespace tars::depth
