// The exact geometry of one scene (objects at their poses, bin, table) for rendering and
// for analytic labels. Built per scene from shared, immutable asset meshes.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "formats/assets.h"
#include "formats/scene.h"
#include "geometry/raycast.h"

namespace bingrasp {

// Raycast meshes of every asset of a library, built once and shared by all scenes.
struct RaycastAssets {
  std::vector<std::unique_ptr<RaycastMesh>> meshes;  // same order as AssetLibrary::assets
};
RaycastAssets BuildRaycastAssets(const RaycastDevice& device, const AssetLibrary& library);

// One object of a scene, as annotate needs it.
struct ObjectGeometry {
  uint32_t instance_id = 0;                                       // object row + 1
  const Asset* asset = nullptr;                                   // mesh, mass properties, spec
  Eigen::Matrix4d world_from_mesh = Eigen::Matrix4d::Identity();  // includes scale jitter
  // Normals from mesh to world: the inverse transpose of world_from_mesh's linear part.
  Eigen::Matrix3d normal_world_from_mesh = Eigen::Matrix3d::Identity();
  double mass_kg = 0.0;
  Eigen::Vector3d com_in_world = Eigen::Vector3d::Zero();
  MaterialClass material = MaterialClass::kOther;
  double mean_triangle_area_m2 = 0.0;  // of the mesh at its world scale
};

// Whether 16-ray packets of the labels' probes (a suction cup's ring, a finger pad's grid:
// rays a few millimetres apart) that land on `object` are traced as one coherent packet
// (Embree's packet traversal) or with the incoherent flag. Packets pay off where a packet's
// rays share the hierarchy's leaves: on meshes whose triangles average at least
// kCoherentPacketTriangleArea_m2 (CAD-like models); on finer meshes (scans) the rays part in
// the hierarchy. The two can differ on rare rays through shared edges (raycast.h,
// IntersectMany).
constexpr double kCoherentPacketTriangleArea_m2 = 16e-6;  // a 4 x 4 mm square
inline bool CoherentPackets(const ObjectGeometry& object) {
  return object.mean_triangle_area_m2 >= kCoherentPacketTriangleArea_m2;
}

struct SceneGeometry {
  RaycastScene raycast;
  std::vector<ObjectGeometry> objects;  // objects[i].instance_id == i + 1
  BinRecord bin;
  double table_z_m = 0.0;  // world z of the table top (the bin's underside)
  explicit SceneGeometry(const RaycastDevice& device) : raycast(device) {}
};

// The bin as closed boxes in world coordinates (floor and four walls, outer surfaces too).
TriangleMesh BinMesh(const BinRecord& bin);
// A large table plane under the bin (world coordinates).
TriangleMesh TableMesh(const BinRecord& bin, double half_size_m = 2.0);

// Builds the scene from its record. `asset_of_object[i]` is the library index of object i
// (matched by name when building from a file). The scene's object scale is applied as
// scale / spec.metres_per_unit on top of the asset mesh (which is already in metres).
std::unique_ptr<SceneGeometry> BuildSceneGeometry(const RaycastDevice& device,
                                                  const AssetLibrary& library,
                                                  const RaycastAssets& meshes,
                                                  const SceneRecord& scene,
                                                  const std::vector<int>& asset_of_object);

}  // namespace bingrasp
