// Geometry shared by kinematics (which produces it) and rendering (which
// draws it). Everything is expressed in the robot base frame, in metres.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

namespace tars
{

// Mask labels (tars-render --mask): 0 background, 1..6 links, 7 gripper,
// scene objects use their own id (>= 8).
constexpr uint8_t kMaskBackground = 0;
constexpr uint8_t kMaskGripper = 7;

// A solid cylinder between the centres of its two end caps.
struct Cylinder {
    Eigen::Vector3d p0_base;
    Eigen::Vector3d p1_base;
    double radius;
    uint8_t id;
};

// A box of full edge lengths `size`, centred on the origin of its frame.
struct Box {
    Eigen::Isometry3d T_base_box;
    Eigen::Vector3d size;
    uint8_t id;
};

struct Sphere {
    Eigen::Vector3d centre_base;
    double radius;
    uint8_t id;
};

struct SceneGeometry {
    std::vector<Cylinder> cylinders;
    std::vector<Box> boxes;
    std::vector<Sphere> spheres;
};

} // namespace tars
