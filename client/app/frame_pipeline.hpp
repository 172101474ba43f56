// The client's frame pipeline: one stereo pair through
//   receive -> decode -> (rectify) -> overlay -> HUD -> layout -> sink
// with one method per stage. tars-client --headless (PngSink: PNG files and
// pairs.csv) and the operator's window (ui/TextureSink) are two sinks of this
// one path; what the operator changes while it runs (phantom, plan ghosts,
// registration, layout) is set between pairs.
//
//   auto p = FramePipeline::create(setup, &err);
//   p->set_phantom(q, gripper, &err);
//   switch (p->process(std::move(input.latest), &input.last_joints, sink, &err)) ...
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>

#include "depth/depth_worker.hpp"
#include "depth/occlusion.hpp"
#include "depth/pointer.hpp"
#include "depth/pointer_tool.hpp"
#include "depth/voxel_map.hpp"
#include "calib/registration_error.hpp"
#include "registration_worker.hpp"
#include "latency_stats.hpp"
#include "rectify.hpp"
#include "render/hud.hpp"
#include "render/layout.hpp"
#include "stage_stamps.hpp"
#include "stereo_overlay.hpp"
#include "tars/joint_state_t.hpp"
#include "tars/stereo_frame_t.hpp"

namespace tars::client
{

// Stereo depth in the pipeline (docs/stereo.md): the disparity thread runs
// when occlusion or a pointer needs it.
struct DepthSetup {
    bool occlusion = false; // real objects hide the phantom (switchable while running)
    bool always = false;    // run the depth thread even with occlusion off (the window)
    bool obstacles = false; // unknown obstacles (the stereo voxel map) in the plan check
    tars::depth::DepthOptions options;
    std::vector<cv::Point2d> points; // --point: left pixels to point each pair (at most 2)
};

struct PipelineSetup {
    tars::kin::RobotModel robot = tars::kin::RobotModel::puma560();
    tars::render::CameraModel cam[2]; // as calibrated (raw lenses)
    OverlayOptions overlay;
    bool rectify = false;
    tars::render::Layout layout = tars::render::Layout::Separate;
    bool hud = true;
    DepthSetup depth;
    // The flange marker the live registration error looks for
    // (client/calib/registration_error.hpp); none: not measured.
    std::optional<tars::calib::FlangeMarker> marker;
    // Measure it on a thread of its own, at most every 200 ms, and show the
    // newest (the window: registration_worker.hpp); false: every pair, in
    // line (headless: pairs.csv has a value per pair).
    bool registration_async = false;
};

// One pair on its way through the stages.
struct PairWork {
    std::unique_ptr<tars::stereo_frame_t> msg;
    std::optional<tars::joint_state_t> js; // the state drawn (the pair's, else the newest)
    bool js_newest = false;                // js is the newest TARS_JOINT_STATE, not the pair's own
    cv::Mat img[2];                        // BGR, decoded, then rectified and composited in place
    cv::Mat raw[2];                        // the decoded video, kept when the sink wants_raw()
    cv::Mat packed;                        // after layout(); empty for Layout::Separate
    tars::render::Layout layout = tars::render::Layout::Separate; // of `packed`
    int64_t composited_us = 0;
    double age_ms = 0; // composition time minus the older image's capture time
    long index = 0;    // 0-based count of pairs rendered so far
    // The live registration error of this pair (measured before the overlay
    // is drawn); eye[e].seen false = not measured in that eye.
    tars::calib::RegistrationError reg;
};

class FrameSink
{
  public:
    virtual ~FrameSink() = default;
    // Whether pair `index` needs its HUD and layout (false: only logged).
    virtual bool wants_pixels(long index) const = 0;
    virtual bool wants_raw() const
    {
        return false;
    }
    // pixels: HUD and layout were done for this pair. False + *err stops the client.
    virtual bool consume(const PairWork &w, bool pixels, std::string *err) = 0;
};

enum class PairOutcome {
    kConsumed, // the sink took it
    kDropped,  // undecodable or unrectifiable: counted, the next pair may be fine
    kFatal,    // rendering or the sink failed: *err says why
};

class FramePipeline
{
  public:
    // Null + *err when rectification or the overlay cannot be set up.
    static std::unique_ptr<FramePipeline> create(const PipelineSetup &setup, std::string *err);

    // The stages, in order. Each false sets *err naming the pair and eye.
    bool decode(PairWork &w, bool keep_raw, std::string *err);
    bool rectify(PairWork &w, std::string *err);
    // Hands the pair to the depth thread and takes the newest depth, which
    // is this pair's or the one before (never older, waiting if need be).
    void depth(PairWork &w);
    bool overlay(PairWork &w, std::string *err); // no joint state: video only
    // --point markers in both eyes (and the first results printed).
    void points(PairWork &w);
    bool hud(PairWork &w, std::string *err);
    bool layout(PairWork &w, std::string *err);

    // All stages and the sink for one received pair; `newest_joints` (may
    // be null) stands in when the pair carries no joint state.
    PairOutcome process(std::unique_ptr<tars::stereo_frame_t> f,
                        const tars::joint_state_t *newest_joints, FrameSink &sink,
                        std::string *err);

    // Set between pairs. set_phantom(nullopt, ...) makes the phantom follow
    // the actual arm (the only arm drawn).
    bool set_phantom(const std::optional<tars::kin::JointVector> &q, std::optional<double> gripper,
                     std::string *err);
    void set_plan(tars::SceneGeometry ghosts, tars::SceneGeometry ghosts_hot,
                  tars::SceneGeometry trail, tars::SceneGeometry trail_hot = {});
    // T_camera_base = calibration * T_offset (T_offset in the robot base
    // frame: the registration nudge, both eyes alike).
    void set_registration(const Eigen::Isometry3d &T_offset);
    void set_layout(tars::render::Layout l)
    {
        setup_.layout = l;
    }
    // The eyes the sink shows (OverlayOptions::eyes; the window's one-eye
    // views show one): the others are still decoded (the registration error
    // and depth use both) but get no overlay and no HUD.
    void set_eyes(const std::array<bool, 2> &eyes)
    {
        setup_.overlay.eyes = eyes;
        if (overlay_)
            overlay_->set_eyes(eyes);
    }
    tars::render::Layout layout_mode() const
    {
        return setup_.layout;
    }
    void set_hud(bool on)
    {
        setup_.hud = on;
    }
    // The occlusion switch (the window's checkbox, --occlusion on|off). The
    // depth thread starts with the first need of it (false + *err when the
    // calibration cannot give depth) and stops when nothing needs it.
    bool set_occlusion(bool on, std::string *err);
    // Depth kept running for the pointer (the window's Depth panel).
    bool set_depth_always(bool on, std::string *err);
    // Unknown obstacles in the plan check (--obstacles, the Depth panel):
    // the depth thread runs, and at most every kObstacleEveryUs one new
    // depth pair is mapped into voxels (the arm at its capture removed);
    // obstacles() is the map of the newest kObstacleFrames of them, a voxel
    // counted only when it was seen in at least kObstacleMinFrames.
    static constexpr int kObstacleFrames = 3, kObstacleMinFrames = 2;
    static constexpr int64_t kObstacleEveryUs = 200000;
    // PipelineSetup::registration_async: at most one measurement this often.
    static constexpr int64_t kRegistrationEveryUs = 200000;
    static tars::depth::VoxelOptions obstacle_options()
    {
        tars::depth::VoxelOptions o;
        o.min_frames = kObstacleMinFrames;
        return o;
    }
    bool set_obstacles(bool on, std::string *err);
    bool obstacles_on() const
    {
        return setup_.depth.obstacles;
    }
    // Null while off, and until kObstacleFrames pairs are mapped: a plan
    // must not look clear before stereo has had a look.
    std::shared_ptr<const tars::depth::VoxelMap> obstacles() const
    {
        return obstacles_.map();
    }
    int obstacle_pairs() const // pairs in the map now (0..kObstacleFrames)
    {
        return obstacles_.size();
    }

    bool occlusion() const
    {
        return setup_.depth.occlusion;
    }
    // The newest depth pair (null before the first) and its rectification.
    std::shared_ptr<const tars::depth::DepthFrame> last_depth() const
    {
        return last_depth_;
    }
    const tars::depth::StereoRectification &stereo() const
    {
        return stereo_;
    }
    // The window's pointer: a click on raw pixel px of eye 0/1 of the newest
    // depth pair; its points are marked in both eyes from the next pair on.
    bool point_click(int eye, cv::Point2d px, std::string *why);
    tars::depth::PointerTool &pointer()
    {
        return pointer_;
    }
    long depth_computed() const
    {
        return depth_ ? depth_->computed() : 0;
    }
    long depth_skipped() const
    {
        return depth_ ? depth_->skipped() : 0;
    }
    // Pairs whose occlusion used the depth of the pair before (not their own).
    long depth_one_behind() const
    {
        return depth_behind_;
    }
    // What the receive stage dropped (FrameReceiver): bad datagrams since the
    // newest good pair (the HUD then says STALE) and in all, for the HUD.
    void set_input_health(long skipped_bad, long bad_frames)
    {
        skipped_bad_ = skipped_bad;
        bad_frames_ = bad_frames;
    }
    // Stage timestamps for tars-latency (docs/latency.md): begin at process(),
    // decoded, rendered, composited, then published at once, or, with
    // publish_when_displayed, by the caller after it stamped displayed().
    void set_stamps(tars::latency::StageReporter *s, bool publish_when_displayed)
    {
        stamps_ = s;
        defer_publish_ = publish_when_displayed;
    }
    tars::latency::StageReporter *stamps() const
    {
        return stamps_;
    }
    // The next pair's CLOCK_MONOTONIC receive time (LCM's, for its stamps).
    void set_received_us(int64_t us)
    {
        received_us_ = us;
    }
    // From a log (--log): the logger's receive time of the next pair, so
    // the HUD shows the age the data had when it was recorded; 0 = live.
    void set_logged_us(int64_t us)
    {
        logged_us_ = us;
    }
    // The calibrated cameras the overlay draws with (rectified if asked).
    const tars::render::CameraModel &camera(int eye) const
    {
        return cam_[eye];
    }
    const tars::kin::RobotModel &robot() const
    {
        return setup_.robot;
    }

    long rendered() const
    {
        return rendered_;
    }
    // Pairs whose overlay was the previous pair's, blended again
    // (StereoOverlay::reused: the arm at rest, nothing else changed).
    long overlays_reused() const
    {
        return overlay_ ? overlay_->reused() : 0;
    }
    long dropped() const
    {
        return dropped_;
    }
    long without_joints() const
    {
        return no_joints_;
    }
    long size_mismatches() const
    {
        return bad_size_;
    } // of dropped(): the calibration did not fit
    const LatencyStats &capture_to_composited() const
    {
        return latency_;
    }

  private:
    FramePipeline() = default;
    tars::render::HudState hud_state(const PairWork &w) const;
    // Images of another size than the calibration: the same aspect ratio
    // scales it (as image_proc does, said once), another one is a mismatch.
    bool fit_size(PairWork &w, std::string *err);
    // (Re)builds the rectification, the occlusion state and the depth
    // thread for cam_ (false + *err: a calibration stereo cannot use).
    bool setup_depth(std::string *err);
    bool depth_wanted() const
    {
        return setup_.depth.occlusion || setup_.depth.always || setup_.depth.obstacles ||
               !setup_.depth.points.empty();
    }
    // The newest depth pair into the obstacle map (rate-limited).
    void map_obstacles();
    // The registration monitor for the cameras the overlay draws with now
    // (scaled, rectified, nudged by T_offset_).
    void remake_monitor();

    PipelineSetup setup_;
    tars::render::CameraModel cam_[2]; // what the overlay draws with
    Rectifier rect_[2];
    std::unique_ptr<StereoOverlay> overlay_;
    std::shared_ptr<const tars::calib::RegistrationMonitor> monitor_;
    std::unique_ptr<RegistrationWorker> reg_worker_; // registration_async only
    std::optional<tars::kin::JointVector> phantom_;
    long rendered_ = 0, dropped_ = 0, no_joints_ = 0, bad_size_ = 0;
    long skipped_bad_ = 0, bad_frames_ = 0;
    cv::Size fitted_[2]; // image sizes the overlay is set up for
    // Kept so the overlay can be made again for a scaled calibration.
    std::optional<double> phantom_gripper_;
    tars::SceneGeometry ghosts_, ghosts_hot_, trail_, trail_hot_;
    Eigen::Isometry3d T_offset_ = Eigen::Isometry3d::Identity();
    LatencyStats latency_;
    tars::latency::StageReporter *stamps_ = nullptr;
    bool defer_publish_ = false;
    int64_t received_us_ = 0, logged_us_ = 0;
    tars::depth::StereoRectification stereo_;
    tars::depth::Occlusion occ_;
    std::unique_ptr<tars::depth::DepthWorker> depth_;
    std::shared_ptr<const tars::depth::DepthFrame> last_depth_;
    long depth_behind_ = 0;
    std::vector<bool> point_said_;
    bool tape_said_ = false;
    tars::depth::PointerTool pointer_;
    tars::depth::VoxelWindow obstacles_{kObstacleFrames, obstacle_options()};
    long obstacle_index_ = -1; // the depth pair mapped last
    int64_t obstacle_mapped_us_ = 0, depth_submitted_us_ = 0;
};

} // namespace tars::client
