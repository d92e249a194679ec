#include "geometry/raycast.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "formats/error.h"
#include "geometry/scene_geometry.h"

namespace bingrasp {
namespace {

// A square in the z = 0 plane of half size s (two triangles).
TriangleMesh Square(float s) {
  TriangleMesh m;
  m.positions_m = {{-s, -s, 0}, {s, -s, 0}, {s, s, 0}, {-s, s, 0}};
  m.normals.assign(4, Eigen::Vector3f::UnitZ());
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  m.triangle_material = {0, 0};
  m.materials.resize(1);
  return m;
}

// A box of the given size centred at the origin, from the bin builder's box code.
TriangleMesh Box(const Eigen::Vector3d& size_m) {
  TriangleMesh m;
  const Eigen::Vector3f h = (size_m / 2).cast<float>();
  for (int i = 0; i < 8; ++i) {
    m.positions_m.emplace_back((i & 1) ? h.x() : -h.x(), (i & 2) ? h.y() : -h.y(),
                               (i & 4) ? h.z() : -h.z());
    m.normals.push_back(m.positions_m.back().normalized());
  }
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    m.triangles.emplace_back(q[0], q[1], q[2]);
    m.triangles.emplace_back(q[0], q[2], q[3]);
  }
  m.triangle_material.assign(12, 0);
  m.materials.resize(1);
  return m;
}

Eigen::Matrix4d Pose(const Eigen::Vector3d& axis, double angle_rad, const Eigen::Vector3d& t,
                     double scale = 1.0) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() =
      Eigen::AngleAxisd(angle_rad, axis.normalized()).toRotationMatrix() * scale;
  m.topRightCorner<3, 1>() = t;
  return m;
}

// RayHit::back_face tells which side of the counter-clockwise (outward) winding a ray met,
// in the instance's turned and scaled frame; normal_world faces the ray either way.
TEST(RaycastTest, BackFaceTellsARayThatStartedInsideAClosedMesh) {
  RaycastDevice device;
  RaycastMesh box(device, Box({0.1, 0.2, 0.3}));
  RaycastScene scene(device);
  const Eigen::Matrix4d pose = Pose({1, 2, 3}, 0.7, {0.5, -0.2, 0.3}, 1.5);
  scene.AddInstance(box, pose, 3);
  scene.Commit();
  const Eigen::Vector3f centre = pose.topRightCorner<3, 1>().cast<float>();
  for (const Eigen::Vector3f dir : {Eigen::Vector3f(0, 0, -1), Eigen::Vector3f(0.6f, 0.0f, 0.8f),
                                    Eigen::Vector3f(-0.48f, 0.6f, -0.64f)}) {
    Ray inside;
    inside.origin = centre;
    inside.dir = dir;
    const RayHit from_inside = scene.Intersect(inside);
    ASSERT_TRUE(from_inside.hit());
    EXPECT_TRUE(from_inside.back_face);
    EXPECT_LT(from_inside.normal_world.dot(dir), 0.0f);
    Ray outside;
    outside.origin = centre - dir;  // 1 m away: outside the 0.56 m-diagonal box
    outside.dir = dir;
    const RayHit from_outside = scene.Intersect(outside);
    ASSERT_TRUE(from_outside.hit());
    EXPECT_FALSE(from_outside.back_face);
    EXPECT_LT(from_outside.normal_world.dot(dir), 0.0f);
  }
}

TEST(RaycastTest, PlaneZDepthIsExactAtEveryPixel) {
  RaycastDevice device;
  RaycastMesh plane(device, Square(2.0f));
  RaycastScene scene(device);
  scene.AddInstance(plane, Eigen::Matrix4d::Identity(), 7);
  scene.Commit();
  // Camera 0.6 m above the plane looking straight down (cam z = -world z).
  const double fx = 615, fy = 615, cx = 319.5, cy = 239.5, height_m = 0.6;
  std::vector<Ray> rays;
  std::vector<Eigen::Vector3f> dirs_in_cam;
  for (int v = 0; v < 480; ++v) {
    for (int u = 0; u < 640; ++u) {
      const Eigen::Vector3f d_cam(static_cast<float>((u - cx) / fx),
                                  static_cast<float>((v - cy) / fy), 1.0f);
      Ray r;
      r.origin = {0, 0, static_cast<float>(height_m)};
      r.dir = Eigen::Vector3f(d_cam.x(), -d_cam.y(), -d_cam.z()).normalized();
      rays.push_back(r);
      dirs_in_cam.push_back(d_cam.normalized());
    }
  }
  std::vector<RayHit> hits;
  scene.IntersectMany(rays, &hits);
  double worst = 0;
  for (size_t i = 0; i < rays.size(); ++i) {
    ASSERT_EQ(hits[i].id, 7u) << "pixel " << i;
    const double z = hits[i].t * dirs_in_cam[i].z();
    worst = std::max(worst, std::abs(z - height_m));
    EXPECT_NEAR(hits[i].normal_world.z(), 1.0f, 1e-6f);
  }
  EXPECT_LT(worst, 1e-4);
}

TEST(RaycastTest, RotatedScaledBoxHitAndWorldNormal) {
  RaycastDevice device;
  RaycastMesh box(device, Box({0.1, 0.2, 0.05}));
  RaycastScene scene(device);
  // Rotated 90 deg about z and scaled x2: world extents x 0.4, y 0.2, z 0.1; centre z 0.3.
  scene.AddInstance(box, Pose({0, 0, 1}, M_PI / 2, {0.5, 0, 0.3}, 2.0), 3);
  scene.Commit();
  Ray down;
  down.origin = {0.5f, 0.0f, 1.0f};
  down.dir = {0, 0, -1};
  RayHit hit = scene.Intersect(down);
  ASSERT_EQ(hit.id, 3u);
  EXPECT_NEAR(hit.t, 1.0 - 0.35, 1e-5);
  EXPECT_NEAR(hit.normal_world.z(), 1.0f, 1e-5f);
  // From +x side: the face at x = 0.5 + 0.2 (the box's y side, scaled and rotated).
  Ray side;
  side.origin = {1.5f, 0.01f, 0.3f};
  side.dir = {-1, 0, 0};
  hit = scene.Intersect(side);
  ASSERT_EQ(hit.id, 3u);
  EXPECT_NEAR(hit.t, 1.5 - 0.7, 1e-5);
  EXPECT_NEAR(hit.normal_world.x(), 1.0f, 1e-5f);
  EXPECT_NEAR(hit.normal_world.norm(), 1.0f, 1e-5f);
  // Misses beside it, and the normal faces against the ray from inside too.
  side.origin = {1.5f, 0.15f, 0.3f};
  EXPECT_FALSE(scene.Intersect(side).hit());
  Ray inside;
  inside.origin = {0.5f, 0.0f, 0.3f};
  inside.dir = {0, 0, 1};
  hit = scene.Intersect(inside);
  ASSERT_EQ(hit.id, 3u);
  EXPECT_NEAR(hit.t, 0.05, 1e-5);
  EXPECT_NEAR(hit.normal_world.z(), -1.0f, 1e-5f);
  // Occlusion within and beyond tmax.
  down.tmax = 0.6f;
  EXPECT_FALSE(scene.Occluded(down));
  down.tmax = 0.7f;
  EXPECT_TRUE(scene.Occluded(down));
}

TEST(RaycastTest, PacketEqualsSingleRay) {
  RaycastDevice device;
  RaycastMesh box(device, Box({0.08, 0.05, 0.12}));
  RaycastMesh square(device, Square(0.05f));
  RaycastScene scene(device);
  for (int i = 0; i < 12; ++i) {
    const double a = 0.5 * i;
    scene.AddInstance(
        i % 3 ? box : square,
        Pose({std::sin(a), std::cos(a), 1.0}, a,
             {0.15 * std::cos(a), 0.1 * std::sin(2 * a), 0.013 + 0.02 * i}, 0.8 + 0.05 * i),
        static_cast<uint32_t>(i + 1));
  }
  BinRecord bin;
  scene.AddTriangles(BinMesh(bin), kHitBin);
  scene.AddTriangles(TableMesh(bin), kHitTable);
  scene.Commit();
  std::vector<Ray> rays;
  for (int v = 0; v < 60; ++v) {
    for (int u = 0; u < 83; ++u) {  // 4980 rays: not a multiple of 16
      Ray r;
      r.origin = {0.05f, -0.02f, 0.7f};
      r.dir = Eigen::Vector3f((u - 41) * 0.008f, (v - 30) * 0.008f, -1.0f).normalized();
      if (u % 7 == 0) r.tmax = 0.68f;
      rays.push_back(r);
    }
  }
  std::vector<uint8_t> occluded;
  scene.OccludedMany(rays, &occluded);
  for (const bool coherent : {true, false}) {
    std::vector<RayHit> hits;
    scene.IntersectMany(rays, &hits, coherent);
    ASSERT_EQ(hits.size(), rays.size());
    int object_hits = 0, bin_hits = 0;
    for (size_t i = 0; i < rays.size(); ++i) {
      const RayHit single = scene.Intersect(rays[i]);
      ASSERT_EQ(hits[i].id, single.id) << "ray " << i << ", coherent " << coherent;
      ASSERT_EQ(hits[i].t, single.t) << "ray " << i << ", coherent " << coherent;
      ASSERT_EQ(hits[i].prim, single.prim) << "ray " << i << ", coherent " << coherent;
      ASSERT_EQ(hits[i].barycentric, single.barycentric) << "ray " << i;
      ASSERT_EQ(hits[i].normal_world, single.normal_world) << "ray " << i;
      ASSERT_EQ(hits[i].back_face, single.back_face) << "ray " << i;
      ASSERT_EQ(occluded[i] != 0, scene.Occluded(rays[i])) << "ray " << i;
      ASSERT_EQ(occluded[i] != 0, single.hit()) << "ray " << i;
      object_hits += single.id >= 1 && single.id <= 12;
      bin_hits += single.id == kHitBin;
    }
    EXPECT_GT(object_hits, 200);  // the test means something only if both kinds are hit
    EXPECT_GT(bin_hits, 200);
  }
}

// IntersectProbes (the suction seal's and finger contacts' packets): for the same rays, 16 to a
// packet, the t, id and side IntersectMany (or IntersectManyOnly) reports, and with Full() the
// whole hit, bit for bit, on instanced, scaled and mirrored meshes, from outside and from
// inside them, on full and partial packets.
TEST(RaycastTest, ProbesEqualIntersectMany) {
  RaycastDevice device;
  RaycastMesh box(device, Box({0.06, 0.05, 0.04}));
  RaycastScene scene(device);
  for (int i = 0; i < 9; ++i) {
    const double a = 0.7 * i;
    Eigen::Matrix4d pose =
        Pose({std::cos(a), 1.0, std::sin(a)}, a,
             {0.07 * (i % 3 - 1), 0.07 * (i / 3 - 1), 0.03 + 0.004 * i}, 0.9 + 0.05 * i);
    if (i % 4 == 3) pose.col(0) = -pose.col(0);  // mirrored: its winding turns inside out
    scene.AddInstance(box, pose, static_cast<uint32_t>(i + 1));
  }
  BinRecord bin;
  scene.AddTriangles(BinMesh(bin), kHitBin);
  scene.Commit();
  int hits_seen = 0, back_faces = 0;
  for (const bool coherent : {true, false}) {
    for (int centre = 0; centre < 40; ++centre) {
      // A disc of parallel probes, as a seal casts: some start inside a box.
      const Eigen::Vector3f c(-0.1f + 0.005f * centre, 0.08f - 0.004f * centre,
                              0.02f + 0.001f * (centre % 30));
      const Eigen::Vector3f dir = Eigen::Vector3f(0.1f, -0.2f, -1.0f).normalized();
      const int count = centre % 5 == 0 ? 5 : 16;
      std::vector<Ray> rays;
      ProbePacket packet;
      packet.count = count;
      for (int k = 0; k < count; ++k) {
        Ray ray;
        ray.origin = c + 0.01f * Eigen::Vector3f(std::cos(0.4f * k), std::sin(0.4f * k), 0.0f);
        ray.dir = dir;
        ray.tmin = 0.0f;
        ray.tmax = 0.05f;
        rays.push_back(ray);
        packet.x[k] = ray.origin.x();
        packet.y[k] = ray.origin.y();
        packet.z[k] = ray.origin.z();
      }
      std::vector<RayHit> expected;
      scene.IntersectMany(rays, &expected, coherent);
      ProbeHits got;
      scene.IntersectProbes(packet, dir, 0.0f, 0.05f, coherent, &got);
      const uint32_t only_id = 1 + centre % 9;
      std::vector<RayHit> expected_only;
      scene.IntersectManyOnly(only_id, rays, &expected_only, coherent);
      ProbeHits got_only;
      scene.IntersectProbes(packet, dir, 0.0f, 0.05f, coherent, &got_only, only_id);
      for (int k = 0; k < count; ++k) {
        for (const auto& [probe, ray_hit] :
             {std::pair<const ProbeHits*, const RayHit*>{&got, &expected[k]},
              std::pair<const ProbeHits*, const RayHit*>{&got_only, &expected_only[k]}}) {
          ASSERT_EQ(probe->id[k], ray_hit->id) << "centre " << centre << " ray " << k;
          ASSERT_EQ(probe->t[k], ray_hit->t) << "centre " << centre << " ray " << k;
          ASSERT_EQ(probe->back_face[k], ray_hit->back_face) << "centre " << centre;
          const RayHit full = probe->Full(k, dir);
          ASSERT_EQ(full.id, ray_hit->id);
          ASSERT_EQ(full.t, ray_hit->t);
          ASSERT_EQ(full.prim, ray_hit->prim);
          ASSERT_EQ(full.barycentric, ray_hit->barycentric);
          ASSERT_EQ(full.normal_world, ray_hit->normal_world);
          ASSERT_EQ(full.back_face, ray_hit->back_face);
        }
        hits_seen += expected[k].hit();
        back_faces += expected[k].hit() && expected[k].back_face;
      }
    }
  }
  EXPECT_GT(hits_seen, 400);  // meaningful only if probes hit, from both sides
  EXPECT_GT(back_faces, 20);
  ProbePacket too_many;
  too_many.count = 17;
  ProbeHits unused;
  EXPECT_THROW(scene.IntersectProbes(too_many, {0, 0, -1}, 0.0f, 1.0f, true, &unused), WorkError);
  ProbePacket one;
  one.count = 1;
  one.x[0] = one.y[0] = 0.0f;
  one.z[0] = 0.5f;
  scene.IntersectProbes(one, {0, 0, -1}, 0.0f, 1.0f, true, &unused, 99);  // no such instance
  EXPECT_EQ(unused.id[0], kHitNone);
  EXPECT_FALSE(unused.Full(0, {0, 0, -1}).hit());
}

// IntersectManyOnly (the finger contacts' "first hit on the target, whatever is in front"):
// through a stack of 12 foreign squares it still finds the target below (the loop it
// replaced stepped through at most 7 other surfaces), and where nothing else is in front
// its hit is the scene's own, bit for bit.
TEST(RaycastTest, IntersectOnlyPassesEverythingElse) {
  RaycastDevice device;
  RaycastMesh square(device, Square(0.1f));
  RaycastMesh box(device, Box({0.04, 0.05, 0.03}));
  RaycastScene scene(device);
  for (int i = 0; i < 12; ++i) {
    scene.AddInstance(square, Pose({0, 0, 1}, 0.1 * i, {0.0, 0.0, 0.2 + 0.01 * i}),
                      static_cast<uint32_t>(i + 1));
  }
  const uint32_t target = 20;
  const Eigen::Matrix4d pose = Pose({1, 1, 0}, 0.4, {0.01, -0.01, 0.05});
  scene.AddInstance(box, pose, target);
  scene.Commit();
  std::vector<Ray> down, up;
  for (int i = 0; i < 37; ++i) {  // not a multiple of 16
    Ray r;
    r.origin = {-0.012f + 0.0007f * i, 0.008f - 0.0004f * i, 0.5f};
    r.dir = {0, 0, -1};
    down.push_back(r);
    r.origin.z() = -0.2f;  // from below: nothing but the target on the way
    r.dir = {0, 0, 1};
    r.tmax = 0.5f;
    up.push_back(r);
  }
  std::vector<RayHit> all, only;
  scene.IntersectMany(down, &all);
  scene.IntersectManyOnly(target, down, &only);
  for (size_t i = 0; i < down.size(); ++i) {
    ASSERT_EQ(all[i].id, 12u) << "ray " << i;  // the top square stops the plain query
    ASSERT_EQ(only[i].id, target) << "ray " << i;
    // The box top near z = 0.05 + its half extent along the ray (under 0.04 m).
    EXPECT_NEAR(only[i].t, 0.45f, 0.04f) << "ray " << i;
  }
  for (const bool coherent : {true, false}) {
    scene.IntersectMany(up, &all, coherent);
    scene.IntersectManyOnly(target, up, &only, coherent);
    for (size_t i = 0; i < up.size(); ++i) {
      ASSERT_EQ(all[i].id, target) << "ray " << i;
      EXPECT_EQ(only[i].id, all[i].id);
      EXPECT_EQ(only[i].t, all[i].t);
      EXPECT_EQ(only[i].prim, all[i].prim);
      EXPECT_EQ(only[i].barycentric, all[i].barycentric);
      EXPECT_EQ(only[i].normal_world, all[i].normal_world);
      EXPECT_EQ(only[i].back_face, all[i].back_face);
    }
  }
  // A short ray that ends before the target meets nothing; an id no instance has, nothing.
  std::vector<Ray> short_rays = {down[0]};
  short_rays[0].tmax = 0.3f;
  scene.IntersectManyOnly(target, short_rays, &only);
  EXPECT_FALSE(only[0].hit());
  scene.IntersectManyOnly(99, down, &only);
  ASSERT_EQ(only.size(), down.size());
  for (const RayHit& h : only) EXPECT_FALSE(h.hit());
}

TEST(RaycastTest, MisuseThrowsWorkError) {
  RaycastDevice device;
  RaycastScene scene(device);
  Ray r;
  EXPECT_THROW(scene.Intersect(r), WorkError);
  EXPECT_THROW(scene.AddTriangles(TriangleMesh(), 1), WorkError);
  RaycastMesh square(device, Square(1.0f));
  Eigen::Matrix4d zero = Eigen::Matrix4d::Identity();
  zero(0, 0) = 0;
  EXPECT_THROW(scene.AddInstance(square, zero, 1), WorkError);
  scene.Commit();
  EXPECT_THROW(scene.AddInstance(square, Eigen::Matrix4d::Identity(), 1), WorkError);
}

}  // namespace
}  // namespace bingrasp
