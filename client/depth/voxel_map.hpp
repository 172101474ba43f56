// Unknown obstacles: the stereo point cloud of the workspace as a voxel map
// in the robot base frame, with the robot's own pixels removed using its
// model, for the client's own plan check (a warning to the operator; the
// server never sees it).
//
//   VoxelMap vm(VoxelOptions{});
//   vm.add(rect, depth, arm_at_capture);          // one or more depth frames
//   vm.collides(arm_geometry(robot, q, g), margin) // -> the first link id hit, or 0
//
// A voxel is occupied when at least min_points stereo points fell in it
// (a lone wrong match does not make an obstacle). Only the workspace box is
// mapped, above the floor (floor_z): the floor and the far walls are not
// what a plan check is for, and the arm's pedestal stands on the floor.
#pragma once

#include "depth/rectification.hpp"
#include "depth/stereo_depth.hpp"
#include "scene/primitives.hpp"

#include <cstdint>
#include <deque>
#include <memory>
#include <unordered_map>
#include <vector>

namespace tars::depth
{

struct VoxelOptions {
    double voxel = 0.04; // m, edge
    int min_points = 3;  // per voxel, summed over the frames added
    // ... and seen in at least this many of the frames added: a wrong match
    // lands somewhere else in the next pair, a real object stays put.
    int min_frames = 1;
    Eigen::Vector3d lo{-1.5, -1.5, 0.03}, hi{1.5, 1.5, 2.0}; // the mapped box (base), m
    double robot_margin = 0.12; // m: points this close to the arm's model are the arm
};

class VoxelMap
{
  public:
    explicit VoxelMap(const VoxelOptions &opt = {}) : opt_(opt) {}
    // The left eye's depth into the map; arm: the arm at the frame's capture
    // time (null: nothing removed). Returns the points added.
    long add(const StereoRectification &rect, const DepthFrame &f, const tars::SceneGeometry *arm);
    // The counts of another map (of the same options) added to this one, as
    // if its frames had been added here.
    void merge(const VoxelMap &other);
    void clear()
    {
        counts_.clear();
        frames_ = 0;
    }
    int frames() const
    {
        return frames_;
    }
    size_t occupied() const;
    // Centres of the occupied voxels (base frame).
    std::vector<Eigen::Vector3d> occupied_centres() const;
    // The first primitive of g (cylinders, boxes, spheres, in order) that
    // comes within margin of an occupied voxel: its mask id, else 0.
    // at (optional): the centre of the voxel it meets.
    uint8_t collides(const tars::SceneGeometry &g, double margin,
                     Eigen::Vector3d *at = nullptr) const;
    const VoxelOptions &options() const
    {
        return opt_;
    }

  private:
    struct Cell {
        int points = 0, frames = 0;
        int last_frame = -1; // the frame that last counted into frames
    };
    int64_t key(int x, int y, int z) const;
    bool occupied(int x, int y, int z) const;
    bool occupied(const Cell &c) const
    {
        return c.points >= opt_.min_points && c.frames >= opt_.min_frames;
    }
    VoxelOptions opt_;
    std::unordered_map<int64_t, Cell> counts_;
    int frames_ = 0;
};

// The live map: one VoxelMap per depth pair for the newest `frames` pairs,
// combined into one with `combined`'s rules (min_frames: seen in that many
// of them). map() is null until `frames` pairs were added: a plan must not
// look clear before stereo has had a look.
class VoxelWindow
{
  public:
    VoxelWindow(int frames, const VoxelOptions &combined) : frames_(frames), opt_(combined) {}
    // One pair (its left depth), arm: the arm at its capture (see VoxelMap::add).
    void add(const StereoRectification &rect, const DepthFrame &f, const tars::SceneGeometry *arm);
    std::shared_ptr<const VoxelMap> map() const
    {
        return map_;
    }
    int size() const
    {
        return static_cast<int>(window_.size());
    }
    int frames() const
    {
        return frames_;
    }
    void clear()
    {
        window_.clear();
        map_.reset();
    }

  private:
    int frames_;
    VoxelOptions opt_;
    std::deque<VoxelMap> window_; // newest last
    std::shared_ptr<const VoxelMap> map_;
};

// Distance from p to the nearest primitive of g (negative inside).
double distance_to_geometry(const tars::SceneGeometry &g, const Eigen::Vector3d &p);

} // namespace tars::depth
