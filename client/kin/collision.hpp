// Distances between the arm's body shapes and the scene, and between
// non-adjacent links of the arm (self-collision), for highlighting the links
// of a phantom or a plan ghost that would hit something. Pure geometry, base
// frame, metres; nothing here draws.
//
//   tars::kin::CollisionChecker cc(robot);            // samples poses once
//   auto r = cc.check(arm_geometry(robot, q, g), scene);
//   if (r.hit[3]) ...                                 // link 3 (mask id) collides
//
// Shapes: spheres are exact. Cylinders are treated as CAPSULES (the segment
// between the cap centres, swept by the radius): conservative (a capsule
// contains its cylinder, so a real contact is never missed; near a flat end
// it reports up to r too close), and the arm's cylinders end in joint
// spheres of the same radius anyway.
// Boxes are exact against spheres and capsules; box against box is the
// separating-axis bound (below). Distances are signed: < 0 means
// overlapping. Never NaN: a non-finite shape gives -infinity (in collision),
// which is what a bad joint reading should look like.
#pragma once

#include "kin/robot_model.hpp"
#include "scene/primitives.hpp"

#include <array>
#include <vector>

namespace tars::kin
{

struct CollisionShape {
    enum Kind { kSphere, kCapsule, kBox } kind = kSphere;
    Eigen::Vector3d a = Eigen::Vector3d::Zero();         // sphere centre / capsule end
    Eigen::Vector3d b = Eigen::Vector3d::Zero();         // capsule end
    double r = 0;                                        // sphere / capsule radius
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity(); // box: box -> base
    Eigen::Vector3d half = Eigen::Vector3d::Zero();      // box half extents
    uint8_t id = 0;                                      // mask id
};

// The primitives of g, in its order: cylinders, then boxes, then spheres.
std::vector<CollisionShape> collision_shapes(const SceneGeometry &g);

// Closest distance between segments [p0, p1] and [q0, q1] (either may be a
// point; parallel segments handled).
double segment_segment_distance(const Eigen::Vector3d &p0, const Eigen::Vector3d &p1,
                                const Eigen::Vector3d &q0, const Eigen::Vector3d &q1);
// Signed distance from p to the box (negative inside: minus the depth).
double point_box_signed_distance(const Eigen::Vector3d &p, const Eigen::Isometry3d &T_base_box,
                                 const Eigen::Vector3d &half);

// Signed distance between two shapes (surface to surface; < 0 overlapping).
// Exact for sphere/capsule pairs and for sphere or capsule against a box.
// Box against box: the largest separation over the 15 separating axes, a
// LOWER bound on the distance when positive (they are disjoint iff it is
// > 0), so a margin test on it errs towards "too close", never the other way.
double shape_distance(const CollisionShape &x, const CollisionShape &y);

struct CollisionOptions {
    double margin = 0.005;      // m: closer than this counts as a collision
    bool self_collision = true; // also test non-adjacent links of the arm
};

struct CollisionResult {
    std::array<bool, 8> hit{};            // by mask id: [1..6] links, [7] gripper
    double min_scene_distance = INFINITY; // arm to scene, closest pair
    double min_self_distance = INFINITY;  // non-adjacent links, closest checked pair
};

class CollisionChecker
{
  public:
    // Link pairs always within the margin in every one of a fixed set of
    // poses (zero and 24 deterministic pseudo-random poses inside the
    // limits) are structural contacts, not collisions (the PUMA's wrist
    // spheres 4, 5, 6 share one centre), and are not tested: MoveIt's
    // "always in collision" rule for its allowed-collision matrix.
    explicit CollisionChecker(const RobotModel &robot, CollisionOptions opt = {});

    // arm: arm_geometry() of this robot (link ids 1..7); scene: objects.
    CollisionResult check(const SceneGeometry &arm, const SceneGeometry &scene) const;

    const CollisionOptions &options() const
    {
        return opt_;
    }
    // Number of arm primitive pairs skipped as structural contacts.
    size_t ignored_pairs() const;

  private:
    bool self_pair_tested(size_t i, size_t j, uint8_t id_i, uint8_t id_j) const;
    CollisionOptions opt_;
    size_t n_ = 0;             // arm primitives the matrix was built for
    std::vector<char> ignore_; // n_ x n_
};

} // namespace tars::kin
