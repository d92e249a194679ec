// Analytic test scenes for the render tests (planes and boxes built in code).
#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <vector>

#include "formats/assets.h"
#include "gen/render.h"
#include "geometry/scene_geometry.h"

namespace bingrasp {
namespace testing_util {

// A box with flat faces (24 vertices, outward normals), centred at the origin.
inline TriangleMesh FlatBox(const Eigen::Vector3d& size_m) {
  TriangleMesh m;
  const Eigen::Vector3f h = (size_m / 2).cast<float>();
  for (int axis = 0; axis < 3; ++axis) {
    for (int sign = -1; sign <= 1; sign += 2) {
      const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
      Eigen::Vector3f n = Eigen::Vector3f::Zero();
      n[axis] = static_cast<float>(sign);
      const int base = static_cast<int>(m.positions_m.size());
      const float s1[4] = {-1, 1, 1, -1}, s2[4] = {-1, -1, 1, 1};
      for (int k = 0; k < 4; ++k) {
        Eigen::Vector3f p;
        p[axis] = sign * h[axis];
        p[a1] = s1[k] * h[a1];
        p[a2] = s2[k] * h[a2];
        m.positions_m.push_back(p);
        m.normals.push_back(n);
      }
      if (sign > 0) {
        m.triangles.emplace_back(base, base + 1, base + 2);
        m.triangles.emplace_back(base, base + 2, base + 3);
      } else {
        m.triangles.emplace_back(base, base + 2, base + 1);
        m.triangles.emplace_back(base, base + 3, base + 2);
      }
    }
  }
  m.triangle_material.assign(m.triangles.size(), 0);
  m.materials.resize(1);
  return m;
}

inline Eigen::Matrix4d Translation(double x, double y, double z, double yaw_rad = 0.0) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  m.topRightCorner<3, 1>() = Eigen::Vector3d(x, y, z);
  return m;
}

// A scene built through BuildSceneGeometry from in-memory assets.
struct TestScene {
  RaycastDevice device;
  AssetLibrary library;
  RaycastAssets meshes;
  SceneRecord record;
  std::vector<int> asset_of_object;
  std::unique_ptr<SceneGeometry> geometry;

  int AddAsset(const TriangleMesh& mesh, const Eigen::Vector3f& colour_srgb) {
    Asset asset;
    asset.spec.name = "asset" + std::to_string(library.assets.size());
    asset.mesh = mesh;
    asset.mesh.materials[0].base_color_srgb = colour_srgb;
    asset.mass_kg = 0.1;
    library.assets.push_back(asset);
    return static_cast<int>(library.assets.size()) - 1;
  }
  void AddObject(int asset, const Eigen::Matrix4d& world_from_object,
                 MaterialClass material = MaterialClass::kOther) {
    SceneObject o;
    o.name = library.assets[asset].spec.name;
    o.world_from_object = world_from_object;
    o.material = material;
    o.mass_kg = 0.1;
    record.objects.push_back(o);
    asset_of_object.push_back(asset);
  }
  void Build() {
    meshes = BuildRaycastAssets(device, library);
    geometry = BuildSceneGeometry(device, library, meshes, record, asset_of_object);
  }
};

// Camera straight down (optical axis -z world) from `eye`, 640 x 480, f = 615.
inline ViewPose DownView(const Eigen::Vector3d& eye, double cx = 319.5, double cy = 239.5) {
  ViewPose pose;
  pose.intrinsics.K << 615, 0, cx, 0, 615, cy, 0, 0, 1;
  pose.world_from_cam = LookAt(eye, eye - Eigen::Vector3d(0, 0, 1), 0.0);
  return pose;
}

// Render options without per-view noise, blur or exposure changes (for exact checks).
inline RenderOptions QuietOptions() {
  RenderOptions o;
  o.exposure_min_ev = o.exposure_max_ev = 0;
  o.rgb_noise_min = o.rgb_noise_max = 0;
  o.blur_min_px = o.blur_max_px = 0;
  return o;
}

}  // namespace testing_util
}  // namespace bingrasp
