// Exact collision test of the gripper's swept solids against a scene's triangles.
//
// Every gripper part (cup, rod, fingers, housing) moves along the approach axis, so the
// volume it sweeps from the standoff to the contact is a prism along the gripper's z: a box
// or a disc cross-section extruded over [z0, z1] (gripper.h frame). A scene triangle meets a
// prism exactly when its part inside the slab z0 <= z <= z1, projected onto the xy plane,
// meets the cross-section: both are convex, so the test is exact (no rays, no spacing; a
// post of any thickness inside a swept volume is found). Candidates come from a bounding
// volume hierarchy per mesh (in the mesh's own frame, so instances share it), culled with
// the prisms' bounds in the world (whole instances), in the gripper frame and in the mesh's
// own frame.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <unordered_map>
#include <vector>

#include "geometry/scene_geometry.h"

namespace bingrasp {

// One swept solid in the gripper frame.
struct SweptPart {
  enum class Shape { kBox, kDisc };
  Shape shape = Shape::kBox;
  Eigen::Vector2d min = Eigen::Vector2d::Zero();  // kBox: the rectangle [min, max]
  Eigen::Vector2d max = Eigen::Vector2d::Zero();
  double radius = 0.0;  // kDisc: centred on the gripper's z axis
  double z0 = 0.0, z1 = 0.0;
};

// The triangle that made a caller's last query collide. Neighbouring queries (the next
// pixel, the next angle) usually meet it again, so it is tried before the hierarchy is
// walked; the answer is the same either way. One per caller and kind of sweep (not shared
// between threads).
struct SweepHint {
  int instance = -1;
  int triangle = -1;
};

// Triangles of a scene indexed for SweptPart queries. Built once per scene (per distinct
// mesh, shared by its instances); Collides() is const and thread-safe.
class SweepIndex {
 public:
  explicit SweepIndex(const SceneGeometry& geometry);
  ~SweepIndex();
  SweepIndex(const SweepIndex&) = delete;
  SweepIndex& operator=(const SweepIndex&) = delete;

  // True when any triangle of the scene (objects, bin, table) meets any part, with the
  // gripper at world_from_gripper (rotation columns x, y, z; origin at the cup lip centre).
  // Object `skip_instance_id` (0: none) is left out. `hint` (optional) is tried first and
  // updated to the triangle found.
  bool Collides(const Eigen::Matrix3d& world_from_gripper_rot,
                const Eigen::Vector3d& gripper_origin_world, const std::vector<SweptPart>& parts,
                uint32_t skip_instance_id = 0, SweepHint* hint = nullptr) const;

  // The deepest leaf of the scene's trees, and how deep a tree the traversal's fixed stack
  // holds (tests: the split heuristic must not build deeper ones).
  int MaxTreeDepth() const;
  static int TraversalStackDepth();

  struct Tree;

 private:
  struct Instance;
  std::vector<std::unique_ptr<Tree>> trees_;
  std::vector<Instance> instances_;
};

// Exact test of one triangle (gripper frame) against one part; exposed for tests.
bool TriangleMeetsPart(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                       const SweptPart& part);

}  // namespace bingrasp
