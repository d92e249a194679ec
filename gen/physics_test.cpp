// Tests of the bin physics: analytic rest pose, settling without penetration, determinism,
// decomposition and its cache.
#include "gen/physics.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <thread>

#include "formats/cli.h"
#include "formats/error.h"
#include "formats/manifest.h"
#include "formats/primitives.h"
#include "testing/collision_fixtures.h"
#include "testing/mesh_check.h"

namespace bingrasp {
namespace {

namespace fs = std::filesystem;

std::string SourceDir() {
  const char* dir = std::getenv("BINGRASP_SOURCE_DIR");
  return dir ? dir : ".";
}

// A fresh temporary folder, removed at the end of the test.
class TempDir {
 public:
  explicit TempDir(const std::string& name) {
    path_ = fs::temp_directory_path() /
            ("bingrasp-physics-test-" + name + "-" + std::to_string(::getpid()));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  std::string str() const { return path_.string(); }
  fs::path path() const { return path_; }

 private:
  fs::path path_;
};

// A collision cache shared by the tests of this process (the mug test uses its own).
const std::string& SharedCacheDir() {
  static TempDir dir("shared-cache");  // removed at exit
  static std::string path = dir.str();
  return path;
}

PhysicsOptions TestPhysics(const std::string& cache_dir) {
  PhysicsOptions o;
  o.cache_dir = cache_dir;
  return o;
}

// The sample manifest's objects when samples/objects.yaml exists, else procedural ones.
AssetLibrary SampleAssets() {
  const std::string path = SourceDir() + "/samples/objects.yaml";
  if (fs::exists(path)) return LoadAssets(LoadManifest(path));
  std::fprintf(stderr, "note: %s missing; using procedural objects\n", path.c_str());
  return MixedProceduralAssets();
}

// Centre of mass of object i in the bin frame.
Eigen::Vector3d CentreInBin(const SettledScene& scene, int i, const AssetLibrary& assets,
                            const CollisionLibrary& lib) {
  const Eigen::Matrix4d& w_o = scene.objects[i].world_from_object;
  const int asset = scene.asset_of_object[i];
  const CollisionModel& model = lib.models[asset];
  const double jitter = scene.objects[i].scale / assets.assets[asset].spec.metres_per_unit;
  Eigen::Vector4d com_in_object;
  com_in_object << model.object_from_body.topRightCorner<3, 1>() * jitter, 1.0;
  Eigen::Matrix4d bin_from_world = scene.bin.world_from_bin.inverse();
  return (bin_from_world * w_o * com_in_object).head<3>();
}

// One procedural box with its collision library (cache in its own folder).
struct OneBox {
  OneBox(const std::string& name, const Eigen::Vector3d& size_m, double mass_kg)
      : cache(name), physics(TestPhysics(cache.str())) {
    assets.assets.push_back(MakeProceduralAsset(name, MakeBox(size_m), mass_kg));
    lib = CollisionLibrary::Build(assets, physics, 1);
  }
  TempDir cache;
  PhysicsOptions physics;
  AssetLibrary assets;
  CollisionLibrary lib;
};

TEST(PhysicsTest, BoxRestsFlatOnTheFloorAtHalfItsHeight) {
  const Eigen::Vector3d size_m(0.10, 0.07, 0.05);
  OneBox box("box", size_m, 0.3);
  const AssetLibrary& assets = box.assets;
  const PhysicsOptions& physics = box.physics;
  const CollisionLibrary& lib = box.lib;
  ASSERT_EQ(lib.models[0].kind, CollisionShape::kHull);
  ObjectSamplingOptions objects;
  objects.count_min = objects.count_max = 1;
  // 16 drops: with rolling friction 0.01 on boxes, 8 of 40 stayed balanced on an edge.
  for (int64_t scene_index = 0; scene_index < 16; ++scene_index) {
    SettledScene scene = SimulateScene(assets, lib, BinOptions(), objects, physics, 7, scene_index);
    ASSERT_TRUE(scene.physics.settled);
    ASSERT_EQ(scene.objects.size(), 1u);
    const Eigen::Matrix4d& w_o = scene.objects[0].world_from_object;
    // The box axis closest to world z must be vertical (within 1 degree), and the box
    // centre (its mesh origin) at half that side above the floor (z = 0).
    int up = 0;
    for (int a = 1; a < 3; ++a) {
      if (std::abs(w_o(2, a)) > std::abs(w_o(2, up))) up = a;
    }
    EXPECT_GT(std::abs(w_o(2, up)), std::cos(1.0 * M_PI / 180.0)) << "scene " << scene_index;
    EXPECT_NEAR(w_o(2, 3), size_m[up] / 2, 1e-3) << "scene " << scene_index;
    EXPECT_EQ(scene.physics.removed_objects, 0);
  }
}

TEST(PhysicsTest, TwentySampleObjectsRestInsideTheBinAndMeshContactsAreMeasured) {
  AssetLibrary assets = SampleAssets();
  PhysicsOptions physics = TestPhysics(SharedCacheDir());
  CollisionLibrary lib = CollisionLibrary::Build(assets, physics, 0);
  ObjectSamplingOptions objects;
  objects.count_min = objects.count_max = 20;
  // First without the render-mesh rest: the meshes where Bullet's proxies left them.
  PhysicsOptions no_rest = physics;
  no_rest.mesh_separation_m = 0.0;
  no_rest.settle_mesh_tolerance_m = 0.0;
  SettledScene scene = SimulateScene(assets, lib, BinOptions(), objects, no_rest, 11, 0);
  EXPECT_EQ(scene.physics.spawned_objects, 20);
  EXPECT_EQ(static_cast<int>(scene.objects.size()) + scene.physics.removed_objects, 20);
  EXPECT_LE(scene.physics.removed_objects, 1);
  const Eigen::Vector3d inner = scene.bin.inner_size_m;
  for (size_t i = 0; i < scene.objects.size(); ++i) {
    Eigen::Vector3d com = CentreInBin(scene, static_cast<int>(i), assets, lib);
    EXPECT_LE(std::abs(com.x()), inner.x() / 2) << scene.objects[i].name;
    EXPECT_LE(std::abs(com.y()), inner.y() / 2) << scene.objects[i].name;
    EXPECT_GE(com.z(), 0.0) << scene.objects[i].name;
  }
  // The reported penetration and float are those of the render meshes. An independent check
  // (vertical-ray winding numbers, grid-searched distances up to 4 mm) looks at vertices
  // only; gen also samples the triangles, so it finds at least that penetration and at most
  // that float (to 0.1 mm).
  const meshcheck::Result check = meshcheck::Check(scene.objects, scene.bin, assets);
  const double check_penetration = std::max({check.overlap_m, check.floor_m, check.wall_m});
  EXPECT_GE(std::min(scene.physics.max_penetration_m, 0.004) + 1e-4,
            std::min(check_penetration, 0.004))
      << "independent check: " << check.worst_overlap;
  EXPECT_LE(std::min(scene.physics.max_float_m, 0.004), check.gap_m + 1e-4) << check.worst_gap;
  // The proxies alone (hulls within hull_tolerance_m of the meshes, Bullet in centimetres)
  // keep the render meshes within 1 mm of each other, the floor and the walls.
  EXPECT_LE(check_penetration, 0.001) << check.worst_overlap;
  double deepest = 0.0;
  for (const SceneObject& o : scene.objects) deepest = std::max(deepest, o.penetration_m);
  EXPECT_DOUBLE_EQ(deepest, scene.physics.max_penetration_m);
  // Without the tolerance as a criterion settled is Bullet's rest; the render-mesh figures are
  // reported.
  EXPECT_EQ(scene.physics.settled, scene.static_rest);
  EXPECT_TRUE(scene.physics.settled);
  EXPECT_EQ(scene.separation.passes, 0);

  // By default the render-mesh rest is on and the tolerance a criterion: settled also means
  // the render meshes are within it, and the independent check agrees with those figures.
  ASSERT_GT(physics.mesh_separation_m, 0.0);
  ASSERT_GT(physics.settle_mesh_tolerance_m, 0.0);
  scene = SimulateScene(assets, lib, BinOptions(), objects, physics, 11, 0);
  EXPECT_TRUE(scene.static_rest);
  const double tol = physics.settle_mesh_tolerance_m;
  EXPECT_EQ(scene.physics.settled, scene.static_rest && scene.physics.max_penetration_m <= tol &&
                                       scene.physics.max_float_m <= tol);
  EXPECT_TRUE(scene.physics.settled);
  const meshcheck::Result after = meshcheck::Check(scene.objects, scene.bin, assets);
  EXPECT_LE(std::max({after.overlap_m, after.floor_m, after.wall_m}), tol + 1e-4)
      << after.worst_overlap;
  // (The independent check measures floats between vertices only: an upper bound.)
  EXPECT_LE(scene.physics.max_float_m, after.gap_m + 1e-4) << after.worst_gap;
  EXPECT_GT(scene.separation.moved_objects, 0);
  EXPECT_LE(scene.separation.max_shift_m, 0.02 + 1e-6);
}

// Each hull keeps its mesh within hull_tolerance_m of the simulated surface (its shrunk hull
// grown by its margin) with the fewest vertices that do: a sphere needs hundreds, a box 8.
// Where the margin would round sharp edges off by more than the tolerance (a box's right
// angles: 0.41x the margin) the part gets half of it or a quarter.
TEST(PhysicsTest, HullsKeepTheMeshWithinTheToleranceOfTheSimulatedSurface) {
  TempDir cache("hull-tolerance");
  PhysicsOptions physics = TestPhysics(cache.str());
  ASSERT_GT(0.41 * physics.collision_margin_m, physics.hull_tolerance_m);
  AssetLibrary assets;
  assets.assets.push_back(MakeProceduralAsset("sphere", MakeSphere(0.04, 48, 96), 0.2));
  assets.assets.push_back(MakeProceduralAsset("box", MakeBox({0.1, 0.07, 0.05}), 0.3));
  assets.assets.push_back(MakeProceduralAsset("cylinder", MakeCylinder(0.03, 0.1, 96), 0.3));
  const CollisionLibrary lib = CollisionLibrary::Build(assets, physics, 1);
  for (size_t a = 0; a < assets.assets.size(); ++a) {
    const CollisionModel& m = lib.models[a];
    ASSERT_EQ(m.parts_in_object_m.size(), 1u);
    ASSERT_EQ(m.part_margin_m.size(), 1u);
    EXPECT_LE(static_cast<int>(m.parts_in_object_m[0].size()), physics.hull_max_vertices);
    EXPECT_LE(MeshOutsideProxyM(m, assets.assets[a].mesh), 1.25 * physics.hull_tolerance_m)
        << assets.assets[a].spec.name;
  }
  EXPECT_GT(lib.models[0].parts_in_object_m[0].size(), 128u);  // sphere
  EXPECT_EQ(lib.models[1].parts_in_object_m[0].size(), 8u);    // box
  EXPECT_LT(lib.models[1].part_margin_m[0], physics.collision_margin_m);
  EXPECT_GE(lib.models[1].part_margin_m[0], 0.25 * physics.collision_margin_m);
}

// Hulls are cached as decompositions are: a second build reads the same parts and margins,
// and a changed tolerance is another entry.
TEST(PhysicsTest, HullsComeFromTheCacheOnTheSecondBuild) {
  TempDir cache("hull-cache");
  PhysicsOptions physics = TestPhysics(cache.str());
  AssetLibrary assets;
  assets.assets.push_back(MakeProceduralAsset("sphere", MakeSphere(0.04, 48, 96), 0.2));
  const CollisionLibrary first = CollisionLibrary::Build(assets, physics, 1);
  ASSERT_EQ(first.models[0].kind, CollisionShape::kHull);
  EXPECT_FALSE(first.models[0].from_cache);
  const CollisionLibrary second = CollisionLibrary::Build(assets, physics, 1);
  EXPECT_TRUE(second.models[0].from_cache);
  EXPECT_EQ(second.models[0].parts_in_object_m, first.models[0].parts_in_object_m);
  EXPECT_EQ(second.models[0].part_margin_m, first.models[0].part_margin_m);
  physics.hull_tolerance_m *= 2;
  const CollisionLibrary looser = CollisionLibrary::Build(assets, physics, 1);
  EXPECT_FALSE(looser.models[0].from_cache);
  EXPECT_LT(looser.models[0].parts_in_object_m[0].size(),
            first.models[0].parts_in_object_m[0].size());
}

// A cup 40 mm across and 40 mm tall, 3 mm walls and floor: a 34 ml cavity 37 mm deep.
Asset SmallCupAsset(int segments) {
  return MakeProceduralAsset(
      "cup",
      MakeLathe(
          {{0.0, 0.0}, {0.02, 0.0}, {0.02, 0.04}, {0.017, 0.04}, {0.017, 0.003}, {0.0, 0.003}},
          segments),
      0.03);
}

// A small cup (34 ml cavity, under concave_min_missing_volume_m3) is still decomposed: a hull
// over its 37 mm deep cavity would leave whatever rests in its mouth floating that far above
// the mesh. A box stays one hull.
TEST(PhysicsTest, SmallCupWithADeepCavityIsDecomposed) {
  TempDir cache("small-cup");
  PhysicsOptions physics = TestPhysics(cache.str());
  AssetLibrary assets;
  assets.assets.push_back(SmallCupAsset(64));
  assets.assets.push_back(MakeProceduralAsset("box", MakeBox({0.05, 0.04, 0.03}), 0.1));
  const double cavity_m3 = 3.14159265 * 0.017 * 0.017 * 0.037;
  ASSERT_LT(cavity_m3, physics.concave_min_missing_volume_m3);
  const CollisionLibrary lib = CollisionLibrary::Build(assets, physics, 1);
  EXPECT_LT(lib.models[0].volume_ratio, physics.concave_volume_ratio);
  EXPECT_EQ(lib.models[0].kind, CollisionShape::kDecomposition);
  EXPECT_EQ(lib.models[1].kind, CollisionShape::kHull);
  // With the gap rule off the cup is one hull, as before it.
  physics.concave_min_gap_m = 1.0;
  const CollisionLibrary no_gap_rule = CollisionLibrary::Build(assets, physics, 1);
  EXPECT_EQ(no_gap_rule.models[0].kind, CollisionShape::kHull);
}

// Whether p lies inside the convex hull of `points` grown by `grow_m`: no plane through
// three of the points that has them all on one side has p more than grow_m beyond it (enough
// for the few hundred vertices of a part).
bool InsideGrownHull(const std::vector<Eigen::Vector3f>& points, const Eigen::Vector3f& p,
                     float grow_m) {
  const size_t n = points.size();
  for (size_t a = 0; a < n; ++a) {
    for (size_t b = a + 1; b < n; ++b) {
      for (size_t c = b + 1; c < n; ++c) {
        Eigen::Vector3f normal = (points[b] - points[a]).cross(points[c] - points[a]);
        if (normal.norm() < 1e-9f) continue;
        normal.normalize();
        float lo = 0, hi = 0;
        for (const Eigen::Vector3f& q : points) {
          const float d = normal.dot(q - points[a]);
          lo = std::min(lo, d);
          hi = std::max(hi, d);
        }
        if (lo < -1e-6f && hi > 1e-6f) continue;         // not a supporting plane
        const float inward = hi > 1e-6f ? 1.0f : -1.0f;  // towards the points
        if (inward * normal.dot(p - points[a]) < -grow_m) return false;
      }
    }
  }
  return true;
}

// A cup's outer wall is one convex surface patch, and HACD's part for it (the patch's hull)
// is the whole cup: whatever lands in its mouth rests on that part, up to the cavity's depth
// above the mesh (a half-size YCB mug: 20 mm). Parts that fill concave_min_gap_m of a cavity
// are cut until none does (up to decomposition_cavity_parts): the cavity's axis is then free.
TEST(PhysicsTest, CupDecompositionLeavesItsCavityOpen) {
  TempDir cache("cup-cavity");
  PhysicsOptions physics = TestPhysics(cache.str());
  AssetLibrary assets;
  assets.assets.push_back(SmallCupAsset(32));
  // Points on the cavity's axis, from 5 mm above its floor to 5 mm below the rim: all air.
  auto filled = [&](const CollisionModel& m) {
    int n = 0;
    for (int i = 0; i < 10; ++i) {
      const Eigen::Vector3f p(0.0f, 0.0f, 0.008f + 0.003f * i);
      for (size_t k = 0; k < m.parts_in_object_m.size(); ++k) {
        // The proxy is each part's hull grown by its margin.
        if (InsideGrownHull(m.parts_in_object_m[k], p, static_cast<float>(m.part_margin_m[k]))) {
          ++n;
          break;
        }
      }
    }
    return n;
  };
  physics.decomposition_cavity_parts = 0;  // no cuts
  const CollisionLibrary uncut = CollisionLibrary::Build(assets, physics, 1);
  ASSERT_EQ(uncut.models[0].kind, CollisionShape::kDecomposition);
  EXPECT_LE(uncut.models[0].parts_in_object_m.size(), 8u);
  EXPECT_EQ(filled(uncut.models[0]), 10) << "HACD's parts alone should fill the cavity";
  physics.decomposition_cavity_parts = 16;
  const CollisionLibrary cut = CollisionLibrary::Build(assets, physics, 1);
  ASSERT_EQ(cut.models[0].kind, CollisionShape::kDecomposition);
  EXPECT_GT(cut.models[0].parts_in_object_m.size(), uncut.models[0].parts_in_object_m.size());
  EXPECT_LE(cut.models[0].parts_in_object_m.size(), 16u);
  EXPECT_EQ(filled(cut.models[0]), 0) << "the cavity's axis should be free";
  // The cut parts still hold the mesh: thin wall parts (3 mm here) keep a smaller margin,
  // and what sticks out of them stays within the tolerance plus one margin.
  EXPECT_LE(MeshOutsideProxyM(cut.models[0], assets.assets[0].mesh),
            physics.hull_tolerance_m + physics.collision_margin_m);
}

// Resting proxies do not pass into each other: smooth convex objects (spheres and cylinders,
// hulls of at most hull_max_vertices) settled in a pile overlap on their render meshes by no
// more than what the two meshes stick out of their proxies, and sink into the floor by no
// more than one mesh does. With Bullet in metres its GJK misread hull distances by
// millimetres and these piles overlapped by 2-4 mm beyond that bound.
TEST(PhysicsTest, RestingProxiesDoNotPassIntoEachOther) {
  TempDir cache("smooth");
  PhysicsOptions physics = TestPhysics(cache.str());
  AssetLibrary assets;
  assets.assets.push_back(MakeProceduralAsset("sphere", MakeSphere(0.03), 0.2));
  assets.assets.push_back(MakeProceduralAsset("cylinder", MakeCylinder(0.025, 0.09), 0.3));
  assets.assets.push_back(MakeProceduralAsset("flat_cylinder", MakeCylinder(0.04, 0.03), 0.4));
  const CollisionLibrary lib = CollisionLibrary::Build(assets, physics, 1);
  double outside_m = 0.0;
  for (size_t a = 0; a < assets.assets.size(); ++a) {
    ASSERT_EQ(lib.models[a].kind, CollisionShape::kHull);
    outside_m = std::max(outside_m, MeshOutsideProxyM(lib.models[a], assets.assets[a].mesh));
  }
  ObjectSamplingOptions objects;
  objects.count_min = objects.count_max = 16;
  for (int s = 0; s < 3; ++s) {
    const SettledScene scene = SimulateScene(assets, lib, BinOptions(), objects, physics, 21, s);
    EXPECT_TRUE(scene.static_rest) << "scene " << s;
    const meshcheck::Result check = meshcheck::Check(scene.objects, scene.bin, assets);
    EXPECT_LE(check.overlap_m, 2 * outside_m + 2e-4)
        << "scene " << s << ": " << check.worst_overlap;
    EXPECT_LE(check.floor_m, outside_m + 2e-4) << "scene " << s;
    EXPECT_LE(scene.contacts.max_overlap_m, 2 * outside_m + 2e-4) << "scene " << s;
  }
}

// "Settled" also means still: nothing moved more than settle_still_m within
// settle_duration_s, whatever the speeds (a 6 g sponge jittering in place between 0.4 kg
// boxes, at 16 mm/s but 0.5 mm net, never passed the speed test in YCB piles). Speed
// thresholds no body can meet isolate the rule: without it a dropped box never settles; with
// it, the box settles where it rests, not in mid-air. Light objects are simulated at
// min_sim_mass_kg, and the scene keeps their own mass.
TEST(PhysicsTest, StillMeansSettledWhateverTheSpeedsAndLightObjectsKeepTheirMass) {
  const Eigen::Vector3d size_m(0.09, 0.06, 0.02);
  OneBox box("sponge", size_m, 0.006);
  ObjectSamplingOptions objects;
  objects.count_min = objects.count_max = 1;
  PhysicsOptions physics = box.physics;
  physics.settle_linear_speed_m_s = 1e-6;  // also the sleep threshold: nothing sleeps
  physics.settle_angular_speed_rad_s = 1e-6;
  physics.max_sim_time_s = 4.0;
  ASSERT_GT(physics.min_sim_mass_kg, 0.006);
  ASSERT_GT(physics.settle_still_m, 0.0);
  PhysicsOptions speeds_only = physics;
  speeds_only.settle_still_m = 0.0;
  const SettledScene held =
      SimulateScene(box.assets, box.lib, BinOptions(), objects, speeds_only, 7, 0);
  EXPECT_FALSE(held.physics.settled);
  const SettledScene still =
      SimulateScene(box.assets, box.lib, BinOptions(), objects, physics, 7, 0);
  ASSERT_TRUE(still.physics.settled);
  EXPECT_LT(still.physics.simulated_time_s, 3.0);
  ASSERT_EQ(still.objects.size(), 1u);
  EXPECT_EQ(still.objects[0].mass_kg, 0.006);
  const Eigen::Matrix4d& w_o = still.objects[0].world_from_object;
  int up = 0;  // resting on a face: one box axis vertical, the centre half that side up
  for (int a = 1; a < 3; ++a) {
    if (std::abs(w_o(2, a)) > std::abs(w_o(2, up))) up = a;
  }
  EXPECT_GT(std::abs(w_o(2, up)), std::cos(1.0 * M_PI / 180.0));
  EXPECT_NEAR(w_o(2, 3), size_m[up] / 2, 1e-3);
}

// A long 160 x 30 x 30 mm box set down on one edge, with the default options. Tilted 43 deg
// (faces at 43 and 47 deg) its centre is 0.74 mm off the edge: a rolling-friction lever of
// 0.001 m held it there, settled (flat_rolling_friction 0 now). Tilted 44.999 deg it tips so
// slowly that it is calm for settle_duration_s on its edge: the static check (damping off,
// nothing asleep) makes it fall; without the check it is reported settled on its edge.
// A static rest is flat on a 160 x 30 mm face, the centre 15 mm above the floor.
namespace {
SettledScene DropOnEdge(const OneBox& box, const PhysicsOptions& physics, double tilt_deg) {
  const double tilt = tilt_deg * M_PI / 180.0;
  const double lowest = 0.015 * (std::cos(tilt) + std::sin(tilt));  // edge below the centre
  Eigen::Matrix4d start = Eigen::Matrix4d::Identity();
  start.block<3, 3>(0, 0) = Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitX()).toRotationMatrix();
  start(2, 3) = lowest + 0.002;
  BinOptions bin;
  bin.position_jitter_m = 0;
  bin.yaw_jitter_rad = 0;
  const std::vector<Eigen::Matrix4d> starts = {start};
  return SimulateScene(box.assets, box.lib, bin, ObjectSamplingOptions(), physics, 3, 0, &starts);
}
// Largest |z| of the box's two 30 mm axes: 1 when a 160 x 30 mm face is down.
double ThirtyMmAxisUp(const SettledScene& scene) {
  const Eigen::Matrix4d& w_o = scene.objects[0].world_from_object;
  return std::max(std::abs(w_o(2, 1)), std::abs(w_o(2, 2)));
}
}  // namespace

TEST(PhysicsTest, BoxDroppedOnItsEdgeSettlesFlat) {
  OneBox box("long_box", Eigen::Vector3d(0.16, 0.03, 0.03), 0.4);
  ASSERT_GT(box.physics.static_check_s, 0.0) << "the static check is on by default";
  for (double tilt_deg : {42.0, 43.0, 44.999}) {
    SCOPED_TRACE(testing::Message() << "tilted " << tilt_deg << " deg");
    const SettledScene scene = DropOnEdge(box, box.physics, tilt_deg);
    ASSERT_EQ(scene.objects.size(), 1u);
    EXPECT_TRUE(scene.physics.settled);
    EXPECT_TRUE(scene.static_rest);
    EXPECT_GT(ThirtyMmAxisUp(scene), std::cos(1.0 * M_PI / 180.0));
    EXPECT_NEAR(scene.objects[0].world_from_object(2, 3), 0.015, 5e-4);
    const meshcheck::Result check = meshcheck::Check(scene.objects, scene.bin, box.assets);
    EXPECT_LT(check.floor_m, 5e-4);
    EXPECT_LT(check.gap_m, 5e-4);
  }
  // The check is what tips the nearly balanced box: without it, "settled" on its edge.
  PhysicsOptions no_check = box.physics;
  no_check.static_check_s = 0.0;
  const SettledScene held = DropOnEdge(box, no_check, 44.999);
  ASSERT_EQ(held.objects.size(), 1u);
  EXPECT_TRUE(held.physics.settled);
  EXPECT_LT(ThirtyMmAxisUp(held), std::cos(30.0 * M_PI / 180.0)) << "expected still on its edge";
}

TEST(PhysicsTest, SameSeedGivesIdenticalPosesInAnyThreadOtherIndexDiffers) {
  AssetLibrary assets = MixedProceduralAssets();
  PhysicsOptions physics = TestPhysics(SharedCacheDir());
  CollisionLibrary lib = CollisionLibrary::Build(assets, physics, 0);
  ObjectSamplingOptions objects;
  objects.count_min = 8;
  objects.count_max = 12;
  BinOptions bin;
  SettledScene a = SimulateScene(assets, lib, bin, objects, physics, 5, 3);
  SettledScene b;
  std::thread other([&]() { b = SimulateScene(assets, lib, bin, objects, physics, 5, 3); });
  other.join();
  ASSERT_EQ(a.objects.size(), b.objects.size());
  ASSERT_GT(a.objects.size(), 0u);
  for (size_t i = 0; i < a.objects.size(); ++i) {
    EXPECT_EQ(a.objects[i].name, b.objects[i].name);
    EXPECT_EQ(0, std::memcmp(a.objects[i].world_from_object.data(),
                             b.objects[i].world_from_object.data(), sizeof(double) * 16))
        << "object " << i;
  }
  EXPECT_EQ(0, std::memcmp(a.bin.world_from_bin.data(), b.bin.world_from_bin.data(),
                           sizeof(double) * 16));
  EXPECT_EQ(a.physics.simulated_time_s, b.physics.simulated_time_s);

  SettledScene c = SimulateScene(assets, lib, bin, objects, physics, 5, 4);
  // The count the scheduler orders scenes by (gen_run.cpp) is the one they drop.
  for (const SettledScene* s : {&a, &c}) {
    EXPECT_EQ(static_cast<int>(s->objects.size()) + s->physics.removed_objects,
              SceneObjectCount(objects, 5, s == &a ? 3 : 4));
  }
  EXPECT_NE(SceneObjectCount(objects, 5, 3), SceneObjectCount(objects, 5, 4));
  bool differs = c.objects.size() != a.objects.size() || c.bin.inner_size_m != a.bin.inner_size_m;
  for (size_t i = 0; !differs && i < a.objects.size(); ++i) {
    differs = !c.objects[i].world_from_object.isApprox(a.objects[i].world_from_object, 1e-6);
  }
  EXPECT_TRUE(differs);
}

TEST(PhysicsTest, MugIsDecomposedAndTheCacheIsReused) {
  TempDir cache("mug");
  AssetLibrary assets;
  const std::string samples = SourceDir() + "/samples/objects.yaml";
  if (fs::exists(samples)) {
    AssetLibrary all = LoadAssets(LoadManifest(samples));
    for (const auto& a : all.assets) {
      if (a.spec.name.find("mug") != std::string::npos) assets.assets.push_back(a);
    }
    ASSERT_EQ(assets.assets.size(), 1u) << "samples/objects.yaml should hold one mug";
  } else {
    assets = MugProceduralAssets();
  }
  PhysicsOptions physics = TestPhysics(cache.str());
  CollisionLibrary first = CollisionLibrary::Build(assets, physics, 1);
  const CollisionModel& m = first.models[0];
  EXPECT_LT(m.volume_ratio, physics.concave_volume_ratio);
  ASSERT_EQ(m.kind, CollisionShape::kDecomposition);
  EXPECT_GT(m.parts_in_object_m.size(), 1u);
  EXPECT_LE(static_cast<int>(m.parts_in_object_m.size()),
            std::max(physics.decomposition_max_parts, physics.decomposition_cavity_parts));
  for (const auto& part : m.parts_in_object_m) {
    EXPECT_LE(static_cast<int>(part.size()), physics.hull_max_vertices);
  }
  EXPECT_FALSE(m.from_cache);
  EXPECT_EQ(first.num_decomposed, 1);

  CollisionLibrary second = CollisionLibrary::Build(assets, physics, 1);
  EXPECT_TRUE(second.models[0].from_cache);
  EXPECT_EQ(second.num_from_cache, 1);
  EXPECT_EQ(second.num_decomposed, 0);
  ASSERT_EQ(second.models[0].parts_in_object_m.size(), m.parts_in_object_m.size());
  for (size_t p = 0; p < m.parts_in_object_m.size(); ++p) {
    EXPECT_EQ(second.models[0].parts_in_object_m[p], m.parts_in_object_m[p]);
  }

  // A corrupt entry is recomputed, with a warning naming it.
  int entries = 0;
  for (const auto& e : fs::directory_iterator(cache.path())) {
    std::ofstream(e.path()) << "bingrasp-collision-cache 1\ngarbage\n";
    ++entries;
  }
  EXPECT_EQ(entries, 1);
  std::vector<std::string> warnings;
  CollisionLibrary third = CollisionLibrary::Build(assets, physics, 1, &warnings);
  EXPECT_FALSE(third.models[0].from_cache);
  EXPECT_EQ(third.models[0].parts_in_object_m.size(), m.parts_in_object_m.size());
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("corrupt"), std::string::npos) << warnings[0];
}

// HACD's clusters are surface patches; a part that is only a patch's hull is a thin lens, and
// a neighbour's part slips deep into the object past it with a small push (YCB scans: render
// meshes 10 mm into each other while Bullet saw no part deeper than 2 mm in another). The
// banana scan's parts must reach through it (no part thinner than a third of its 36 mm),
// fill its inside (every interior grid point within the proxy) and cover its surface.
TEST(PhysicsTest, DecomposedPartsFillTheObjectNotJustItsSurface) {
  const std::string manifest = SourceDir() + "/tests/ycb-mini.yaml";
  const std::string banana =
      SourceDir() + "/../shared/data/meshes/ycb-mini/011_banana/textured.obj";
  if (!fs::exists(manifest) || !fs::exists(banana)) {
    GTEST_SKIP() << "needs " << banana << " (../shared/data is missing)";
  }
  AssetLibrary assets;
  for (auto& a : LoadAssets(LoadManifest(manifest)).assets) {
    if (a.spec.name == "011_banana") assets.assets.push_back(a);
  }
  ASSERT_EQ(assets.assets.size(), 1u);
  assets.assets[0].spec.collision = CollisionShape::kDecomposition;
  TempDir cache("banana");
  PhysicsOptions physics = TestPhysics(cache.str());
  CollisionLibrary lib = CollisionLibrary::Build(assets, physics, 1);
  ASSERT_EQ(lib.models[0].kind, CollisionShape::kDecomposition);
  double thinnest_m = 1e30;  // width of a part across its thinnest direction (of 2,000)
  for (const auto& part : lib.models[0].parts_in_object_m) {
    for (int k = 0; k < 2000; ++k) {  // Fibonacci sphere directions
      const double z = 1.0 - (k + 0.5) / 1000.0, r = std::sqrt(std::max(0.0, 1.0 - z * z));
      const double phi = k * 2.399963229728653;
      const Eigen::Vector3f d(r * std::cos(phi), r * std::sin(phi), z);
      float lo_d = 1e30f, hi_d = -1e30f;
      for (const auto& v : part) {
        lo_d = std::min(lo_d, v.dot(d));
        hi_d = std::max(hi_d, v.dot(d));
      }
      thinnest_m = std::min<double>(thinnest_m, hi_d - lo_d);
    }
  }
  EXPECT_GE(thinnest_m, 0.012);
  const TriangleMesh& mesh = assets.assets[0].mesh;
  const SurfaceQuery& surface = *lib.surfaces[0];
  TriangleMesh inside;  // interior grid points (positions only)
  const Eigen::Vector3f lo = mesh.bbox_min_m(), hi = mesh.bbox_max_m();
  for (float x = lo.x(); x < hi.x(); x += 0.004f) {
    for (float y = lo.y(); y < hi.y(); y += 0.004f) {
      for (float z = lo.z(); z < hi.z(); z += 0.004f) {
        const Eigen::Vector3f p(x, y, z);
        if (surface.Inside(p) && surface.Distance(p, 1.0f) > 0.002f)
          inside.positions_m.push_back(p);
      }
    }
  }
  ASSERT_GT(inside.positions_m.size(), 500u);
  EXPECT_LE(MeshOutsideProxyM(lib.models[0], inside), 0.0005);
  // And its surface: no vertex more than 1.5 mm outside (measured 1.09 mm).
  EXPECT_LE(MeshOutsideProxyM(lib.models[0], mesh), 0.0015);
}

}  // namespace
}  // namespace bingrasp
