// Draws SceneGeometry (robot base frame) as seen by a calibrated, distorted
// camera into an overlay image and a label mask of the camera's size.
//
//   auto ctx = tars::render::make_osmesa_context(640, 480, &err);
//   tars::render::Renderer r(std::move(ctx));
//   tars::render::Overlay ov;
//   std::vector<tars::render::DrawItem> items = {
//       {&actual_geometry, tars::render::DrawStyle::actual()},
//       {&phantom_geometry, tars::render::DrawStyle::phantom()}};
//   if (!r.draw(cam, items, &ov, &err)) ...
//   if (!tars::render::composite(frame_bgr, ov, &err)) ...
//
// Per pixel the nearest surface wins (depth test across all items), in the
// mask and in the overlay; the winner's item gives colour and alpha. So a
// translucent phantom in front of the actual arm hides it in the overlay,
// while the video shows through both.
//
// A Renderer keeps its GL state, its unit meshes and one distortion
// map per camera intrinsics it has seen (a small cache, so one Renderer can
// serve both eyes); nothing is reallocated per frame once warm. Not
// thread-safe: one thread per Renderer.
#pragma once

#include "render/camera_model.hpp"
#include "render/distortion_map.hpp"
#include "render/gl_context.hpp"
#include "render/mesh.hpp"
#include "scene/primitives.hpp"

#include <opencv2/core.hpp>

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace tars::render
{

enum class DrawMode { Solid, Wire };

struct DrawStyle {
    DrawMode mode = DrawMode::Solid;
    uint8_t r = 200, g = 200, b = 200; // RGB, 0..255
    double alpha = 1.0;                // 0 transparent .. 1 opaque
    int segments = 50;                 // facets per cylinder / sphere slices (at most)
    // Cylinders get only as many of the `segments` facets as keep their
    // silhouette within this many pixels of the true circle at their size
    // on screen (multiples of 4, at least 8); 0 = exactly `segments`, as the
    // thesis's Table 5.2 measured. Spheres always follow the 0.25 px rule.
    double facet_tol_px = 0.25;
    float line_width = 1.0f; // wire mode, in pixels

    // Role colours used by the client (docs/rendering.md).
    static DrawStyle actual();  // the real arm at image time: opaque-ish blue
    static DrawStyle phantom(); // the rehearsed plan: translucent orange
    static DrawStyle scene();   // obstacles/objects: translucent green
    static DrawStyle ghost();   // a plan's waypoints: faint grey-cyan wireframe
    static DrawStyle trail();   // a plan's flange path: opaque-ish magenta
};

struct DrawItem {
    const SceneGeometry *geometry = nullptr;
    DrawStyle style;
};

// The renderer's output, both of the camera image size.
//   bgra: CV_8UC4, OpenCV channel order B, G, R, A, alpha PREMULTIPLIED
//         (colour channels already multiplied by alpha), which is what makes
//         the bilinear distortion warp correct at edges. 0 = nothing drawn.
//   mask: CV_8U, 0 background, else the primitive's id (nearest surface).
//   roi:  every pixel outside it is 0 in both images (the renderer sets it
//         to the tiles it touched; composite() only visits it). Leave the
//         default (everything) for an Overlay made by other means.
struct Overlay {
    cv::Mat bgra;
    cv::Mat mask;
    cv::Rect roi{0, 0, 1 << 30, 1 << 30};
};

// Where the last draw() spent its time (wall clock, ms) and how much it
// touched; for benchmarks and diagnostics. Zero when nothing was drawn.
struct FrameStats {
    cv::Rect roi;        // output pixels written (Overlay::roi)
    cv::Rect src;        // pinhole pixels cleared, drawn and read back
    double clear_ms = 0; // zeroing the previous overlay's ROI
    double gl_ms = 0;    // placing primitives + issuing GL commands
    double read_ms = 0;  // waiting for the rasterizer + glReadPixels
    double warp_ms = 0;  // record decode + distortion warp (one pass)
    // Per-primitive vertex reuse (thesis Table 5.4): vertices transformed
    // into the camera frame this draw, and those copied from the cache
    // because the primitive's unit-mesh -> camera transform (and mesh) was
    // bit-identical to the previous draw with the same camera pose.
    long vertices_recomputed = 0;
    long vertices_reused = 0;
};

class Renderer
{
  public:
    explicit Renderer(std::unique_ptr<GlContext> ctx);
    ~Renderer();
    Renderer(const Renderer &) = delete;
    Renderer &operator=(const Renderer &) = delete;

    // Draws all items into one overlay (cleared first). False + *err on bad
    // input (null geometry, non-finite primitive, too many items) or GL
    // failure; *out is then unspecified.
    bool draw(const CameraModel &cam, const std::vector<DrawItem> &items, Overlay *out,
              std::string *err);
    bool draw(const CameraModel &cam, const SceneGeometry &geometry, const DrawStyle &style,
              Overlay *out, std::string *err);

    // The map used for `cam` (built on first use); null + *err on failure.
    const DistortionMap *distortion_map(const CameraModel &cam, std::string *err);
    GlContext &context()
    {
        return *ctx_;
    }
    const FrameStats &last_stats() const
    {
        return stats_;
    }

  private:
    struct MeshKey {
        int kind; // 0 cylinder, 1 box, 2 sphere
        int segments;
        bool wire;
        bool operator<(const MeshKey &o) const;
    };
    // One primitive placed for this frame: unit mesh -> base frame, plus its
    // bounding sphere (for near/far and the region of interest).
    struct Job {
        Eigen::Matrix4d M_base;
        Eigen::Vector3d centre_base;
        double bound_radius;
        int kind;
        uint8_t id;
        size_t item;
    };
    const IndexedMesh &mesh(const MeshKey &key);
    // One primitive's transformed vertices from the last draw with a given
    // camera pose, keyed by everything they depend on: the mesh and the
    // unit-mesh -> camera transform MV, compared bit for bit (an unmoved
    // link gives the very same doubles, so equal bits <=> equal output).
    struct VertexCacheEntry {
        MeshKey key{-1, 0, false};
        Eigen::Matrix4d MV = Eigen::Matrix4d::Zero();
        std::vector<float> xyz, normal;
    };
    // Per camera pose (both eyes share one Renderer): one entry per
    // primitive, indexed by (item, n-th primitive of that item).
    struct VertexCache {
        Eigen::Matrix4d T_cb;
        std::vector<std::vector<VertexCacheEntry>> items;
    };
    VertexCache &vertex_cache(const Eigen::Matrix4d &T_cb);
    // Appends job j's mesh, transformed into the camera frame, to the batch,
    // reusing `slot`'s vertices when they are still valid.
    void append_job(const Job &j, const Eigen::Matrix4d &T_cb, size_t item, bool wire, int segments,
                    VertexCacheEntry &slot);
    bool render_pinhole(const CameraModel &cam, const DistortionMap &map,
                        const std::vector<DrawItem> &items, const cv::Rect &region, double znear,
                        double zfar, std::string *err);

    FrameStats stats_;
    std::vector<Job> jobs_; // reused every frame
    std::unique_ptr<GlContext> ctx_;
    bool gl_ready_ = false;
    std::map<MeshKey, IndexedMesh> meshes_; // unit meshes, built on first use
    // One item's primitives, camera frame, drawn with one glDrawElements;
    // reused every frame (no per-frame allocation once warm).
    std::vector<float> batch_xyz_, batch_normal_;
    std::vector<uint8_t> batch_rgba_;
    std::vector<unsigned> batch_index_;
    std::vector<std::pair<CameraModel, DistortionMap>> maps_;
    std::vector<uint32_t> luts_;      // per item: premultiplied BGRA per intensity
    std::vector<VertexCache> vcache_; // at most kMaxCachedMaps camera poses
};

// Alpha-blends the overlay onto a video frame in place. The frame is
// CV_8UC3 in OpenCV's BGR order (as cv::imread / the client's decoder give
// it). False + *err when the type or the size differs from the overlay.
bool composite(cv::Mat &frame_bgr, const Overlay &ov, std::string *err);

} // namespace tars::render
