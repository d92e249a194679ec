// Procedural object libraries for gen's tests and benchmarks (see collision_fixtures.h).
#include "testing/collision_fixtures.h"

#include <cmath>
#include <cstdio>

#include "formats/mass_properties.h"
#include "formats/primitives.h"
#include "formats/random.h"

namespace bingrasp {

namespace {
constexpr double kPi = 3.14159265358979323846;

TriangleMesh Mug() {
  // Outside up, inside down: a 4 mm wall, 6 mm bottom; 80 mm wide, 95 mm tall.
  TriangleMesh mesh = MakeLathe(
      {{0.0, 0.0}, {0.040, 0.0}, {0.040, 0.095}, {0.036, 0.095}, {0.036, 0.006}, {0.0, 0.006}}, 48);
  std::vector<Eigen::Vector3d> path;
  for (int i = 0; i <= 12; ++i) {
    double a = -kPi / 2 + kPi * i / 12.0;
    path.emplace_back(0.038 + 0.028 * std::cos(a), 0.0, 0.0475 + 0.030 * std::sin(a));
  }
  AppendMesh(&mesh, MakeSweptTube(path, std::vector<double>(path.size(), 0.006), 16));
  return mesh;
}

TriangleMesh Bowl() {
  return MakeLathe(
      {{0.0, 0.0}, {0.045, 0.0}, {0.075, 0.05}, {0.070, 0.05}, {0.041, 0.005}, {0.0, 0.005}}, 48);
}

TriangleMesh Banana() {
  std::vector<Eigen::Vector3d> path;
  std::vector<double> radius;
  for (int i = 0; i <= 12; ++i) {
    double a = -0.6 + 1.2 * i / 12.0;
    path.emplace_back(0.12 * std::sin(a), 0.12 * (1 - std::cos(a)), 0.0);
    radius.push_back(0.008 + 0.010 * std::sin(kPi * i / 12.0));
  }
  return MakeSweptTube(path, radius, 16);
}

TriangleMesh Bottle() {
  return MakeLathe(
      {{0.0, 0.0}, {0.032, 0.0}, {0.032, 0.13}, {0.014, 0.17}, {0.014, 0.19}, {0.0, 0.19}}, 32);
}
}  // namespace

Asset MakeProceduralAsset(const std::string& name, const TriangleMesh& mesh, double mass_kg,
                          double friction, CollisionShape collision) {
  Asset asset;
  asset.spec.name = name;
  asset.spec.mesh_path = name + ".procedural";
  asset.spec.mesh_abspath = "/procedural/" + name;
  asset.spec.mass_kg = mass_kg;
  asset.spec.friction = friction;
  asset.spec.collision = collision;
  asset.mesh = mesh;
  asset.report.num_triangles = mesh.num_triangles();
  asset.mass_properties = ComputeMassProperties(asset.mesh);
  asset.mass_kg = mass_kg;
  std::string key = name;
  for (const auto& p : mesh.positions_m) {
    char buf[64];
    std::snprintf(buf, sizeof(buf), "%a,%a,%a;", p.x(), p.y(), p.z());
    key += buf;
  }
  char hash[40];
  std::snprintf(hash, sizeof(hash), "procedural%016llx",
                static_cast<unsigned long long>(StableHash64(key)));
  asset.sha256 = hash;
  return asset;
}

AssetLibrary ConvexProceduralAssets() {
  AssetLibrary lib;
  lib.assets.push_back(MakeProceduralAsset("box", MakeBox({0.10, 0.07, 0.05}), 0.25));
  lib.assets.push_back(MakeProceduralAsset("can", MakeCylinder(0.033, 0.10, 32), 0.35, 0.4));
  lib.assets.push_back(MakeProceduralAsset("bottle", Bottle(), 0.30, 0.4));
  lib.assets.push_back(MakeProceduralAsset("ball", MakeSphere(0.035, 12, 24), 0.10, 0.6));
  lib.assets.push_back(MakeProceduralAsset("plate", MakeBox({0.12, 0.09, 0.006}), 0.08));
  lib.assets.push_back(MakeProceduralAsset("cracker_box", MakeBox({0.16, 0.06, 0.21}), 0.41, 0.5));
  for (auto& a : lib.assets) lib.manifest.objects.push_back(a.spec);
  return lib;
}

AssetLibrary ConcaveProceduralAssets() {
  AssetLibrary lib;
  lib.assets.push_back(MakeProceduralAsset("mug", Mug(), 0.30));
  lib.assets.push_back(MakeProceduralAsset("bowl", Bowl(), 0.20));
  lib.assets.push_back(MakeProceduralAsset("banana", Banana(), 0.12));
  lib.assets.push_back(MakeProceduralAsset("torus", MakeTorus(0.035, 0.010, 32, 12), 0.05));
  for (auto& a : lib.assets) lib.manifest.objects.push_back(a.spec);
  return lib;
}

AssetLibrary MixedProceduralAssets() {
  AssetLibrary lib = ConvexProceduralAssets();
  AssetLibrary concave = ConcaveProceduralAssets();
  for (auto& a : concave.assets) {
    lib.assets.push_back(a);
    lib.manifest.objects.push_back(a.spec);
  }
  return lib;
}

AssetLibrary MugProceduralAssets() {
  AssetLibrary lib;
  lib.assets.push_back(MakeProceduralAsset("mug", Mug(), 0.30));
  lib.manifest.objects.push_back(lib.assets[0].spec);
  return lib;
}

}  // namespace bingrasp
