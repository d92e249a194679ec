#include "geometry/scene_geometry.h"

#include <Eigen/Geometry>
#include <cmath>
#include <string>

#include "formats/error.h"
#include "formats/primitives.h"

namespace bingrasp {
namespace {

// Appends an axis-aligned box [lo, hi] (bin frame), transformed to world.
void AppendBox(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
               const Eigen::Matrix4d& world_from_bin, TriangleMesh* mesh) {
  TriangleMesh box = MakeBox(hi - lo, 0.5 * (lo + hi));
  TransformMesh(&box, world_from_bin);
  AppendMesh(mesh, box);
}

void CheckBin(const BinRecord& bin) {
  if (!(bin.inner_size_m.minCoeff() > 0.0) || !(bin.wall_thickness_m > 0.0) ||
      !bin.world_from_bin.allFinite()) {
    throw InputError(
        "bin: inner_size_m must be positive, wall_thickness_m > 0 and "
        "world_from_bin finite");
  }
}

}  // namespace

RaycastAssets BuildRaycastAssets(const RaycastDevice& device, const AssetLibrary& library) {
  RaycastAssets out;
  out.meshes.reserve(library.assets.size());
  for (const Asset& asset : library.assets) {
    out.meshes.push_back(std::make_unique<RaycastMesh>(device, asset.mesh));
  }
  return out;
}

TriangleMesh BinMesh(const BinRecord& bin) {
  CheckBin(bin);
  const double sx = bin.inner_size_m.x() / 2, sy = bin.inner_size_m.y() / 2;
  const double h = bin.inner_size_m.z(), t = bin.wall_thickness_m;
  const Eigen::Matrix4d& w = bin.world_from_bin;
  TriangleMesh mesh;
  AppendBox({-sx - t, -sy - t, -t}, {sx + t, sy + t, 0.0}, w, &mesh);  // floor
  AppendBox({sx, -sy - t, 0.0}, {sx + t, sy + t, h}, w, &mesh);        // +x wall
  AppendBox({-sx - t, -sy - t, 0.0}, {-sx, sy + t, h}, w, &mesh);      // -x wall
  AppendBox({-sx, sy, 0.0}, {sx, sy + t, h}, w, &mesh);                // +y wall
  AppendBox({-sx, -sy - t, 0.0}, {sx, -sy, h}, w, &mesh);              // -y wall
  Material material;
  material.name = "bin";
  material.base_color_srgb = {0.25f, 0.35f, 0.55f};
  mesh.materials = {material};
  mesh.triangle_material.assign(mesh.triangles.size(), 0);
  return mesh;
}

TriangleMesh TableMesh(const BinRecord& bin, double half_size_m) {
  CheckBin(bin);
  const double t = bin.wall_thickness_m, s = half_size_m;
  TriangleMesh mesh;
  const Eigen::Vector3d corners[4] = {{-s, -s, -t}, {s, -s, -t}, {s, s, -t}, {-s, s, -t}};
  const Eigen::Vector3f up = (bin.world_from_bin.topLeftCorner<3, 3>() * Eigen::Vector3d::UnitZ())
                                 .normalized()
                                 .cast<float>();
  for (const auto& c : corners) {
    mesh.positions_m.push_back((bin.world_from_bin * c.homogeneous()).head<3>().cast<float>());
    mesh.normals.push_back(up);
    mesh.uvs.emplace_back(static_cast<float>((c.x() + s) / (2 * s)),
                          static_cast<float>((c.y() + s) / (2 * s)));
  }
  mesh.triangles = {{0, 1, 2}, {0, 2, 3}};
  mesh.triangle_material = {0, 0};
  Material material;
  material.name = "table";
  material.base_color_srgb = {0.6f, 0.55f, 0.45f};
  mesh.materials.push_back(material);
  return mesh;
}

std::unique_ptr<SceneGeometry> BuildSceneGeometry(const RaycastDevice& device,
                                                  const AssetLibrary& library,
                                                  const RaycastAssets& meshes,
                                                  const SceneRecord& scene,
                                                  const std::vector<int>& asset_of_object) {
  if (asset_of_object.size() != scene.objects.size()) {
    throw InputError("scene " + std::to_string(scene.scene_index) + ": " +
                     std::to_string(scene.objects.size()) + " objects but " +
                     std::to_string(asset_of_object.size()) + " asset indices");
  }
  if (meshes.meshes.size() != library.assets.size()) {
    throw WorkError("raycast assets were built from another library (" +
                    std::to_string(meshes.meshes.size()) + " meshes, " +
                    std::to_string(library.assets.size()) + " assets)");
  }
  auto geometry = std::make_unique<SceneGeometry>(device);
  geometry->bin = scene.bin;
  for (size_t i = 0; i < scene.objects.size(); ++i) {
    const SceneObject& object = scene.objects[i];
    const int a = asset_of_object[i];
    if (a < 0 || a >= static_cast<int>(library.assets.size())) {
      throw InputError("scene object " + std::to_string(i) + " ('" + object.name +
                       "') refers to asset " + std::to_string(a) + ", but the library has " +
                       std::to_string(library.assets.size()));
    }
    const Asset& asset = library.assets[a];
    if (!(object.scale > 0.0) || !(asset.spec.metres_per_unit > 0.0)) {
      throw InputError("scene object " + std::to_string(i) + " ('" + object.name +
                       "'): scale must be > 0");
    }
    // The asset mesh is already in metres: only the jitter part of the scale remains.
    const double s = object.scale / asset.spec.metres_per_unit;
    Eigen::Matrix4d world_from_mesh = object.world_from_object;
    world_from_mesh.topLeftCorner<3, 3>() *= s;
    ObjectGeometry g;
    g.instance_id = static_cast<uint32_t>(i + 1);
    g.asset = &asset;
    g.world_from_mesh = world_from_mesh;
    g.normal_world_from_mesh = world_from_mesh.topLeftCorner<3, 3>().inverse().transpose();
    g.mass_kg = object.mass_kg;
    g.com_in_world =
        (world_from_mesh * asset.mass_properties.com_in_object.homogeneous()).head<3>();
    g.material = object.material;
    if (!asset.mesh.triangles.empty()) {
      const double linear_scale =
          std::cbrt(std::abs(world_from_mesh.topLeftCorner<3, 3>().determinant()));
      g.mean_triangle_area_m2 = asset.mass_properties.surface_area_m2 * linear_scale *
                                linear_scale / static_cast<double>(asset.mesh.triangles.size());
    }
    geometry->raycast.AddInstance(*meshes.meshes[a], world_from_mesh, g.instance_id);
    geometry->objects.push_back(g);
  }
  CheckBin(scene.bin);
  geometry->raycast.AddTriangles(BinMesh(scene.bin), kHitBin);
  geometry->raycast.AddTriangles(TableMesh(scene.bin), kHitTable);
  geometry->raycast.Commit();
  const Eigen::Vector4d underside(0, 0, -scene.bin.wall_thickness_m, 1);
  geometry->table_z_m = (scene.bin.world_from_bin * underside).z();
  return geometry;
}

}  // namespace bingrasp
