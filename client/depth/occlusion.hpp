// Real objects hide the phantom: where the video's depth (stereo) is nearer
// than the phantom's surface, the phantom is drawn faintly instead of fully.
//
//   Occlusion occ;
//   occ.init(cam_left, cam_right, rect.work, OcclusionOptions{}, &err);
//   occ.update(e, cam[e], phantom, actual_or_null, &depth->z[e], arm_at_depth_or_null);
//   occ.apply(e, &overlay[e]);       // fades the phantom's hidden pixels
//
// Per eye, on the depth's reduced grid:
//  - the phantom's depth and the actual arm's are ray cast from the model
//    (raycast.hpp): exact. Where the actual arm's model is nearer than the
//    phantom, the renderer's own depth test already lets it hide the
//    phantom, so stereo is not asked there;
//  - the stereo depth loses the robot's own pixels: wherever the arm's
//    model at the depth pair's capture time lies within a few pixels, stereo
//    values not 15 cm in front of it are dropped, so a noisy or stale
//    view of the arm never hides the phantom;
//  - a pixel becomes hidden when stereo is nearer than the phantom by more
//    than on_m + on_rel * z, and visible again only when that gap falls
//    below off_m + off_rel * z (hysteresis over time: a static scene's
//    sensor noise does not make it flicker), and no depth keeps the state;
//  - the 0/1 state is scaled to the full image; near its edges each pixel
//    goes with the side (hidden or visible) whose colour in the video it
//    is nearer, so the edge sits on the object's edge, not on the
//    matcher's blurred one; then it is blurred (soft edges) and fades the
//    overlay's arm pixels (ids 1..7).
#pragma once

#include "depth/raycast.hpp"
#include "render/renderer.hpp"

#include <opencv2/core.hpp>

#include <string>

namespace tars::depth
{

struct OcclusionOptions {
    double faint = 0.25; // hidden phantom pixels keep this share of their alpha
    double on_m = 0.03, on_rel = 0.01;
    double off_m = 0.01, off_rel = 0.004;
    // Stereo within this of the arm's nearest model surface is the arm (the
    // arm is smooth grey metal: its stereo depth is poor), near it too.
    double robot_margin_m = 0.15;
    int robot_dilate_px = 3; // at the reduced size
    // Edges at full resolution (video given to update()): within this many
    // pixels of the hidden/visible boundary, a pixel goes with the side
    // whose nearby colour it is nearer (the stereo edge is blurred by the
    // matcher's window and the reduced size; the video's edge is sharp).
    // 0: off.
    int edge_px = 8;
};

class Occlusion
{
  public:
    bool init(const tars::render::CameraModel &left, const tars::render::CameraModel &right,
              cv::Size work, const OcclusionOptions &opt, std::string *err);
    // phantom: the phantom arm (base frame); actual: the actual arm when it
    // is drawn apart from the phantom (else null); stereo_z: this eye's
    // depth (DepthFrame::z, null: none this time, the state is kept);
    // arm_at_depth: the arm at the depth pair's capture (null: use actual,
    // else the phantom, which then is the actual arm); it may be `actual`
    // itself when the arm stood still, and is then cast once for both.
    // video (optional): this eye's full-size BGR image being composited,
    // for the edges (OcclusionOptions::edge_px).
    void update(int eye, const tars::render::CameraModel &cam, const tars::SceneGeometry &phantom,
                const tars::SceneGeometry *actual, const cv::Mat1f *stereo_z,
                const tars::SceneGeometry *arm_at_depth, const cv::Mat *video = nullptr);
    // Fades the overlay's arm pixels by the hidden weight (in place).
    void apply(int eye, tars::render::Overlay *ov) const;
    // Full-size hidden weight of the last update (0 visible .. 1 hidden).
    const cv::Mat1f &weight(int eye) const
    {
        return weight_[eye];
    }
    // Reduced-size: where the phantom is the model surface in front (its
    // depth there in phantom_z, +inf elsewhere).
    const cv::Mat1f &phantom_z(int eye) const
    {
        return phantom_z_[eye];
    }
    void reset(); // forget the hysteresis state (the phantom jumped)

  private:
    void refine_edges(int eye, const cv::Mat &video);
    OcclusionOptions opt_;
    PixelRays rays_[2];
    cv::Size full_[2];
    cv::Mat1b state_[2];
    cv::Mat1b side_[2]; // full size: the refined hidden side of the last frame
    cv::Mat1f phantom_z_[2], actual_z_[2], arm_z_[2], weight_small_[2], weight_[2];
    ModelDepth md_[2]; // per eye: update() and apply() of the two eyes may run at once
};

} // namespace tars::depth
