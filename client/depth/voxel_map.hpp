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
#include <unordered_map>
#include <vector>

namespace tars::depth
{

struct VoxelOptions {
    double voxel = 0.04; // m, edge
    int min_points = 3;  // per voxel, summed over the frames added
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
    void clear()
    {
        counts_.clear();
    }
    size_t occupied() const;
    // Centres of the occupied voxels (base frame).
    std::vector<Eigen::Vector3d> occupied_centres() const;
    // The first primitive of g (cylinders, boxes, spheres, in order) that
    // comes within margin of an occupied voxel: its mask id, else 0.
    uint8_t collides(const tars::SceneGeometry &g, double margin) const;
    const VoxelOptions &options() const
    {
        return opt_;
    }

  private:
    int64_t key(int x, int y, int z) const;
    bool occupied(int x, int y, int z) const;
    VoxelOptions opt_;
    std::unordered_map<int64_t, int> counts_;
};

// Distance from p to the nearest primitive of g (negative inside).
double distance_to_geometry(const tars::SceneGeometry &g, const Eigen::Vector3d &p);

} // namespace tars::depth
