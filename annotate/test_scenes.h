// Scenes built in code for annotate's analytic tests and benchmark (header-only, test use):
// primitive meshes wrapped as assets, a SceneRecord, its SceneGeometry and a pinhole view.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <vector>

#include "formats/assets.h"
#include "formats/mass_properties.h"
#include "formats/primitives.h"
#include "formats/random.h"
#include "formats/scene.h"
#include "geometry/scene_geometry.h"

namespace bingrasp {
namespace testing_scenes {

inline Eigen::Matrix4d Translation(double x, double y, double z) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topRightCorner<3, 1>() = Eigen::Vector3d(x, y, z);
  return m;
}

inline Eigen::Matrix4d Pose(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& t) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = rotation;
  m.topRightCorner<3, 1>() = t;
  return m;
}

// A camera at world point `eye` looking straight down (x right = world +x, y down = world
// -y); fx = fy = focal_px, principal point at the image centre.
inline ViewRecord TopDownView(const Eigen::Vector3d& eye, int width, int height, double focal_px) {
  ViewRecord view;
  view.intrinsics.width = width;
  view.intrinsics.height = height;
  view.intrinsics.K << focal_px, 0, (width - 1) / 2.0, 0, focal_px, (height - 1) / 2.0, 0, 0, 1;
  Eigen::Matrix3d r;
  r.col(0) = Eigen::Vector3d(1, 0, 0);
  r.col(1) = Eigen::Vector3d(0, -1, 0);
  r.col(2) = Eigen::Vector3d(0, 0, -1);
  view.world_from_cam = Pose(r, eye);
  return view;
}

// Owns everything a SceneGeometry points into. Add objects, then Build().
class TestScene {
 public:
  TestScene() {
    record_.bin.inner_size_m = Eigen::Vector3d(0.4, 0.3, 0.25);
    record_.bin.wall_thickness_m = 0.01;
  }
  SceneRecord& record() { return record_; }
  void Add(const std::string& name, const TriangleMesh& mesh, double mass_kg,
           const Eigen::Matrix4d& world_from_object) {
    Asset asset;
    asset.spec.name = name;
    asset.spec.mesh_path = name + ".obj";
    asset.spec.mass_kg = mass_kg;
    asset.mesh = mesh;
    asset.mass_properties = ComputeMassProperties(mesh);
    asset.mass_kg = mass_kg;
    asset.sha256 = std::string(64, '0');
    library_.assets.push_back(asset);
    SceneObject object;
    object.name = name;
    object.mesh_path = asset.spec.mesh_path;
    object.mesh_sha256 = asset.sha256;
    object.mass_kg = mass_kg;
    object.world_from_object = world_from_object;
    record_.objects.push_back(object);
  }
  // An already loaded asset (e.g. from a manifest): the scene refers to its mesh file.
  void AddAsset(const Asset& asset, const Eigen::Matrix4d& world_from_object) {
    library_.assets.push_back(asset);
    SceneObject object;
    object.name = asset.spec.name;
    object.mesh_path = asset.spec.mesh_path;
    object.mesh_sha256 = asset.sha256;
    object.material = asset.spec.material;
    object.mass_kg = asset.mass_kg;
    object.scale = asset.spec.metres_per_unit;  // no scale jitter
    object.world_from_object = world_from_object;
    record_.objects.push_back(object);
  }
  const SceneGeometry& Build() {
    meshes_ = std::make_unique<RaycastAssets>(BuildRaycastAssets(device_, library_));
    std::vector<int> asset_of_object;
    for (size_t i = 0; i < record_.objects.size(); ++i)
      asset_of_object.push_back(static_cast<int>(i));
    geometry_ = BuildSceneGeometry(device_, library_, *meshes_, record_, asset_of_object);
    return *geometry_;
  }
  const SceneGeometry& geometry() const { return *geometry_; }

 private:
  RaycastDevice device_;
  AssetLibrary library_;
  std::unique_ptr<RaycastAssets> meshes_;
  SceneRecord record_;
  std::unique_ptr<SceneGeometry> geometry_;
};

// 20 objects of a manifest, upright on the floor and on a second layer above it (not
// physically settled: a benchmark and test scene, not training data).
inline void FillFromManifest(const AssetLibrary& library, TestScene* scene) {
  RandomStream rng(7, 0, "bench-suction-manifest");
  for (int i = 0; i < 20; ++i) {
    const Asset& asset = library.assets[i % library.assets.size()];
    const double yaw = rng.Uniform(-3.14159, 3.14159);
    const Eigen::Matrix3d r = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const int cell = i % 10;
    const double x = -0.15 + 0.1 * (cell % 4) + rng.Uniform(-0.01, 0.01);
    const double y = -0.1 + 0.1 * (cell / 4) + rng.Uniform(-0.01, 0.01);
    const double base = -asset.mesh.bbox_min_m().z() + (i < 10 ? 0.0 : 0.12);
    scene->AddAsset(asset, Pose(r, {x, y, base}));
  }
}

// A cylinder of radius r and length len lying along world x, axis at height r, centred at
// (x, y).
inline Eigen::Matrix4d LyingCylinderPose(double x, double y, double radius_m, double length_m) {
  // MakeCylinder runs along +z from 0 to length: turn z onto x and centre it.
  const Eigen::Matrix3d r =
      Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  return Pose(r, Eigen::Vector3d(x - length_m / 2, y, radius_m));
}

}  // namespace testing_scenes
}  // namespace bingrasp
