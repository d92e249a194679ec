// Label fidelity (issue 15): exact collision sweeps, the rule for what lies over the suction
// lip, refinement that never copies across a verdict change, whole-pad finger contacts, the
// jaws' exact footprint, the invalid-depth policy. Each case is analytic: its answer follows
// from the geometry alone.
#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "annotate/annotate.h"
#include "annotate/finger.h"
#include "annotate/suction.h"
#include "annotate/sweep.h"
#include "annotate/test_scenes.h"
#include "formats/config.h"
#include "formats/labels.h"
#include "formats/mesh.h"
#include "formats/primitives.h"
#include "formats/random.h"

namespace bingrasp {
namespace {

using testing_scenes::Pose;
using testing_scenes::TestScene;
using testing_scenes::TopDownView;
using testing_scenes::Translation;

// ---- exact sweep (item 1) ----

SweptPart UnitBoxPart() {
  SweptPart p;
  p.shape = SweptPart::Shape::kBox;
  p.min = Eigen::Vector2d(-1, -1);
  p.max = Eigen::Vector2d(1, 1);
  p.z0 = -1;
  p.z1 = 1;
  return p;
}

TEST(SweepExact, TriangleAgainstABoxPrism) {
  const SweptPart box = UnitBoxPart();
  // Crossing the prism with every vertex outside it (no vertex test could see this).
  EXPECT_TRUE(TriangleMeetsPart({-5, 0.5, 0}, {5, 0.5, 0}, {0, 9, 0}, box));
  // Beside it, parallel to a side face, 1e-6 away.
  EXPECT_FALSE(TriangleMeetsPart({1 + 1e-6, -5, -5}, {1 + 1e-6, 5, -5}, {1 + 1e-6, 0, 5}, box));
  // Touching a side face counts.
  EXPECT_TRUE(TriangleMeetsPart({1, -5, -5}, {1, 5, -5}, {1, 0, 5}, box));
  // Above the slab, over the cross-section.
  EXPECT_FALSE(TriangleMeetsPart({-5, -5, 1.01}, {5, -5, 1.01}, {0, 5, 1.5}, box));
  // Slanted: the part of the triangle inside the slab misses the square, the rest is above.
  EXPECT_FALSE(TriangleMeetsPart({3, 0, 0}, {4, 0, 0}, {0, 0, 3}, box));
  // The same slant crossing lower: its slab part reaches x = 1 - 0.5.
  EXPECT_TRUE(TriangleMeetsPart({1.5, 0, -1}, {4, 0, -1}, {0, 0, 2}, box));
  // Diagonal corner cut: the segment x + y = 2.01 misses the square's corner (1, 1).
  EXPECT_FALSE(TriangleMeetsPart({2.01, 0, -3}, {0, 2.01, -3}, {1.005, 1.005, 3}, box));
  EXPECT_TRUE(TriangleMeetsPart({1.99, 0, -3}, {0, 1.99, -3}, {0.995, 0.995, 3}, box));
}

TEST(SweepExact, TriangleAgainstADiscPrism) {
  SweptPart disc;
  disc.shape = SweptPart::Shape::kDisc;
  disc.radius = 1.0;
  disc.z0 = 0;
  disc.z1 = 1;
  // The square's corner region: a segment at distance 1.01 from the axis misses the disc
  // although it crosses the disc's bounding square.
  const double d = 1.01 * std::sqrt(2.0);
  EXPECT_FALSE(TriangleMeetsPart({d, 0, 0.5}, {0, d, 0.5}, {d, d, 0.5}, disc));
  const double e = 0.99 * std::sqrt(2.0);
  EXPECT_TRUE(TriangleMeetsPart({e, 0, 0.5}, {0, e, 0.5}, {e, e, 0.5}, disc));
  // A large triangle around the axis (no edge near it): inside.
  EXPECT_TRUE(TriangleMeetsPart({-9, -9, 0.5}, {9, -9, 0.5}, {0, 9, 0.5}, disc));
}

// A flat box whose top centre is the contact (x = 0, y = 0, z = top), an upright post of
// `side` x `side` on it inside a finger's swept volume (plain configuration: fingers along
// bin x at 42.5..50.5 mm from the cup axis, y within +-10 mm), between the 10 mm-spaced
// rays of the old ray sweep.
SuctionResult SuctionNextToAPost(double side_m) {
  TestScene scene;
  const double top = 0.05;
  scene.Add("target", MakeBox({0.2, 0.2, top}), 0.05, Translation(0, 0, top / 2));
  scene.Add("post", MakeBox({side_m, side_m, 0.08}), 0.01, Translation(0.0465, 0.004, top + 0.04));
  const SceneGeometry& g = scene.Build();
  AnnotateOptions options;
  const SuctionEvaluator evaluator(g, GripperModel(), options);
  SuctionEvaluator::Scratch scratch;
  return evaluator.Evaluate({0, 0, top}, {0, 0, 1}, 1, -Eigen::Vector3d::UnitZ(), &scratch);
}

TEST(SweepExact, PostsThinnerThanAnyRaySpacingInsideAFingerSweepCollide) {
  for (double side : {0.004, 0.0005}) {
    const SuctionResult r = SuctionNextToAPost(side);
    EXPECT_FALSE(r.plain_collision_free) << side * 1000 << " mm post";
    EXPECT_FALSE(r.label == kLabelSuccess && r.mode == kSuctionModePlain) << side * 1000 << " mm";
  }
}

// The suction sweep's parts keep 0.1 mm from every face: front faces of finger, rod and
// housing too (the cup's always did). An obstacle intruding 0.05 mm past the front face of
// the finger is flush contact, 0.2 mm is a collision.
TEST(SweepExact, FrontFacesAreInsetLikeTheCup) {
  const GripperModel gripper;
  for (double intrusion : {0.00005, 0.0002}) {
    TestScene scene;
    const double top = 0.05;
    scene.Add("target", MakeBox({0.2, 0.2, top}), 0.05, Translation(0, 0, top / 2));
    // Under the +x finger: its front face is stroke_m above the contact plane.
    const double h = gripper.suction.stroke_m + intrusion;
    scene.Add("block", MakeBox({0.004, 0.01, h}), 0.01, Translation(0.0465, 0, top + h / 2));
    const SceneGeometry& g = scene.Build();
    const SuctionEvaluator evaluator(g, gripper, AnnotateOptions());
    SuctionEvaluator::Scratch scratch;
    const SuctionResult r =
        evaluator.Evaluate({0, 0, top}, {0, 0, 1}, 1, -Eigen::Vector3d::UnitZ(), &scratch);
    EXPECT_EQ(r.plain_collision_free, intrusion < 1e-4) << intrusion * 1000 << " mm";
  }
}

// Collides() culls with bounds in three frames (world, mesh, gripper) and tries the caller's hint
// first; its answer must be the brute-force one (every triangle of the scene against every part),
// whatever the objects' turns and whatever (stale, skipped) hint it is given.
TEST(SweepExact, CollidesAgreesWithEveryTriangleTestedWhateverTheHint) {
  TestScene scene;
  RandomStream rng(7, 0, "sweep-test");
  auto random_rotation = [&] {
    const Eigen::Vector3d axis(rng.Normal(), rng.Normal(), rng.Normal());
    return Eigen::AngleAxisd(rng.Uniform(0, 6.283185307179586), axis.normalized())
        .toRotationMatrix();
  };
  for (int i = 0; i < 6; ++i) {
    const Eigen::Vector3d at(rng.Uniform(-0.12, 0.12), rng.Uniform(-0.08, 0.08),
                             rng.Uniform(0.03, 0.12));
    const TriangleMesh mesh =
        i % 2 == 0 ? MakeBox({0.08, 0.03, 0.05}) : MakeCylinder(0.025, 0.1, 24);
    scene.Add("object" + std::to_string(i), mesh, 0.1, Pose(random_rotation(), at));
  }
  const SceneGeometry& g = scene.Build();
  const SweepIndex index(g);
  // Every triangle in world coordinates, with its owner (0: bin and table).
  std::vector<std::array<Eigen::Vector3d, 3>> triangles;
  std::vector<uint32_t> owner;
  auto add = [&](const TriangleMesh& mesh, const Eigen::Matrix4d& world_from_mesh, uint32_t id) {
    for (const Eigen::Vector3i& t : mesh.triangles) {
      std::array<Eigen::Vector3d, 3> w;
      for (int k = 0; k < 3; ++k) {
        w[k] = (world_from_mesh * mesh.positions_m[t[k]].cast<double>().homogeneous()).head<3>();
      }
      triangles.push_back(w);
      owner.push_back(id);
    }
  };
  for (const ObjectGeometry& o : g.objects) add(o.asset->mesh, o.world_from_mesh, o.instance_id);
  add(BinMesh(g.bin), Eigen::Matrix4d::Identity(), 0);
  add(TableMesh(g.bin), Eigen::Matrix4d::Identity(), 0);
  SweepHint hint;  // carried from query to query, as the labelers do
  int collisions = 0, hinted_answers = 0;
  for (int q = 0; q < 400; ++q) {
    const Eigen::Matrix3d rot = random_rotation();
    const Eigen::Vector3d origin(rng.Uniform(-0.2, 0.2), rng.Uniform(-0.15, 0.15),
                                 rng.Uniform(0.0, 0.25));
    std::vector<SweptPart> parts(2);
    parts[0].shape = SweptPart::Shape::kBox;
    parts[0].min = Eigen::Vector2d(rng.Uniform(-0.03, 0), rng.Uniform(-0.03, 0));
    parts[0].max =
        parts[0].min + Eigen::Vector2d(rng.Uniform(0.001, 0.03), rng.Uniform(0.001, 0.03));
    parts[0].z0 = rng.Uniform(-0.1, 0.0);
    parts[0].z1 = parts[0].z0 + rng.Uniform(0.001, 0.1);
    parts[1].shape = SweptPart::Shape::kDisc;
    parts[1].radius = rng.Uniform(0.001, 0.02);
    parts[1].z0 = rng.Uniform(-0.05, 0.0);
    parts[1].z1 = parts[1].z0 + rng.Uniform(0.001, 0.05);
    const uint32_t skip = static_cast<uint32_t>(rng.UniformInt(0, 6));  // 0: none
    bool expected = false;
    for (size_t i = 0; i < triangles.size() && !expected; ++i) {
      if (skip != 0 && owner[i] == skip) continue;
      std::array<Eigen::Vector3d, 3> local;
      for (int k = 0; k < 3; ++k) local[k] = rot.transpose() * (triangles[i][k] - origin);
      for (const SweptPart& part : parts) {
        expected = expected || TriangleMeetsPart(local[0], local[1], local[2], part);
      }
    }
    const SweepHint before = hint;
    EXPECT_EQ(index.Collides(rot, origin, parts, skip), expected) << "query " << q;
    EXPECT_EQ(index.Collides(rot, origin, parts, skip, &hint), expected) << "query " << q;
    if (expected) {
      ++collisions;
      EXPECT_GE(hint.instance, 0);
      if (hint.instance == before.instance && hint.triangle == before.triangle) ++hinted_answers;
    }
  }
  // Both kinds of answer, and hints that were right again, occur.
  EXPECT_GT(collisions, 40);
  EXPECT_LT(collisions, 360);
  EXPECT_GT(hinted_answers, 0);
}

// Triangles whose gaps shrink geometrically make the surface-area split peel them off a few
// at a time; the tree stays within the traversal's stack anyway (a deeper one would drop
// nodes, and collisions with them), and Collides still finds each triangle.
TEST(SweepExact, TreesStayWithinTheTraversalStackOnGeometricallySpacedTriangles) {
  TriangleMesh mesh;
  const int n = 160;
  for (int k = 0; k < n; ++k) {
    const float x = 0.2f * std::pow(0.6f, static_cast<float>(k));
    const int v = static_cast<int>(mesh.positions_m.size());
    mesh.positions_m.push_back({x, 0.0f, 0.0f});
    mesh.positions_m.push_back({x * 1.01f, 0.0f, 0.0f});
    mesh.positions_m.push_back({x, 0.01f * x, 0.01f * x});
    mesh.triangles.push_back({v, v + 1, v + 2});
  }
  TestScene scene;
  scene.Add("comb", mesh, 0.1, Translation(0, 0, 0.05));
  const SceneGeometry& g = scene.Build();
  const SweepIndex index(g);
  EXPECT_LT(index.MaxTreeDepth(), SweepIndex::TraversalStackDepth());
  EXPECT_GT(index.MaxTreeDepth(), 20);  // a median split would stop at 6
  // A disc part around each triangle in turn (gripper frame = world, origin at it): only the
  // bin-free slab around z = 0.05 is swept, so a hit is the triangle's.
  SweptPart disc;
  disc.shape = SweptPart::Shape::kDisc;
  disc.radius = 2e-6;
  disc.z0 = -1e-6;
  disc.z1 = 1e-6;
  int found = 0;
  for (int k = 0; k < n; k += 7) {
    const double x = 0.2 * std::pow(0.6, k);
    found += index.Collides(Eigen::Matrix3d::Identity(), {x + 2e-6, 1e-6, 0.05 + 1e-6}, {disc});
  }
  EXPECT_EQ(found, (n + 6) / 7);
}

// Which probes go to Embree as coherent packets follows the target mesh's triangle size
// at its world scale (scene_geometry.h): a 10 cm cube's 12 triangles are coarse; the same
// cube scaled to 2 mm has triangles of 2 mm^2, like a scan's.
TEST(ProbePackets, CoherentOnCoarseMeshesIncoherentOnFineOnes) {
  for (const double scale : {1.0, 0.02}) {
    TestScene scene;
    scene.Add("cube", MakeBox({0.1, 0.1, 0.1}), 0.1, Translation(0, 0, 0.05));
    scene.record().objects[0].scale = scale;
    const SceneGeometry& g = scene.Build();
    const double area = 0.06 * scale * scale / 12;
    EXPECT_NEAR(g.objects[0].mean_triangle_area_m2, area, 1e-6 * area);
    EXPECT_EQ(CoherentPackets(g.objects[0]), scale == 1.0);
  }
}

// ---- one rule over the lip (item 4) ----

// A neighbour box hanging over part of the lip ring (x from 8 mm, ring radius 10 mm) with
// its underside `gap_m` above the target's top, `thickness_m` thick.
SuctionResult SuctionUnderANeighbour(double gap_m, double thickness_m) {
  TestScene scene;
  const double top = 0.05;
  scene.Add("target", MakeBox({0.2, 0.2, top}), 0.05, Translation(0, 0, top / 2));
  scene.Add("neighbour", MakeBox({0.03, 0.04, thickness_m}), 0.05,
            Translation(0.008 + 0.015, 0, top + gap_m + thickness_m / 2));
  const SceneGeometry& g = scene.Build();
  const SuctionEvaluator evaluator(g, GripperModel(), AnnotateOptions());
  SuctionEvaluator::Scratch scratch;
  return evaluator.Evaluate({0, 0, top}, {0, 0, 1}, 1, -Eigen::Vector3d::UnitZ(), &scratch);
}

TEST(SuctionLipRule, ANeighbourAboveTheSealSlabIsACollisionAtAnyHeight) {
  // 5 mm and 12 mm above the ring: the cup body would be there (seal slab: 3 mm).
  for (double gap : {0.005, 0.012}) {
    const SuctionResult r = SuctionUnderANeighbour(gap, 0.01);
    EXPECT_EQ(r.label, kLabelFailure) << gap;
    EXPECT_EQ(static_cast<int>(r.failure), static_cast<int>(SuctionFailure::kCollision))
        << "neighbour " << gap * 1000 << " mm above the ring";
  }
  // A plate within the slab (0.5-2.5 mm above the ring): the lip lands on it, the seal fails.
  const SuctionResult r = SuctionUnderANeighbour(0.0005, 0.002);
  EXPECT_EQ(static_cast<int>(r.failure), static_cast<int>(SuctionFailure::kSeal));
}

// ---- invalid depth policy (item 12) ----

TEST(InvalidDepth, IgnoreMakesObjectPixelsWithoutSensorDepth255AndKeepLeavesThem) {
  TestScene scene;
  scene.Add("box", MakeBox({0.06, 0.03, 0.03}), 0.05, Translation(0, 0, 0.015));
  const SceneGeometry& g = scene.Build();
  ViewRecord view = TopDownView({0, 0, 0.45}, 161, 121, 200.0);
  view.depth = Raster<float>(161, 121, 1, 0.42f);
  for (int v = 0; v < 121; ++v) {
    for (int u = 0; u < 80; ++u) view.depth.at(u, v) = 0.0f;  // left half: no sensor depth
  }
  AnnotateOptions keep, ignore;
  ignore.invalid_depth = AnnotateOptions::InvalidDepth::kIgnore;
  ViewRecord kept = view, ignored = view;
  AnnotateView(g, GripperModel(), keep, 2, &kept);
  AnnotateView(g, GripperModel(), ignore, 2, &ignored);
  int holes = 0, valid = 0;
  for (int v = 0; v < 121; ++v) {
    for (int u = 0; u < 161; ++u) {
      for (const char* name : {"suction", "finger"}) {
        const uint8_t k = kept.labels_u8.at(name).at(u, v);
        const uint8_t i = ignored.labels_u8.at(name).at(u, v);
        const bool object = k == kLabelSuccess || k == kLabelFailure;
        if (u < 80 && object) {
          ++holes;
          EXPECT_EQ(i, kLabelIgnore);
        } else {
          valid += object;
          EXPECT_EQ(i, k);
        }
      }
      if (u < 80) {
        EXPECT_EQ(ignored.labels_u16.at("finger_angles").at(u, v), 0);
        if (kept.labels_u8.at("suction").at(u, v) != kLabelBackground) {
          EXPECT_EQ(ignored.labels_u8.at("suction_mode").at(u, v), kSuctionModeNone);
        }
      }
    }
  }
  EXPECT_GT(holes, 200);
  EXPECT_GT(valid, 200);
  // The policy is part of the recorded options.
  ConfigWriter writer;
  ignore.Write(&writer);
  EXPECT_NE(writer.Text().find("invalid_depth: ignore"), std::string::npos) << writer.Text();
}

// ---- whole-pad finger contacts from the tip (items 6, 8) ----

// Appends `b` (moved by world_from_b) to `a`.
void Append(const TriangleMesh& b, const Eigen::Matrix4d& a_from_b, TriangleMesh* a) {
  const int offset = static_cast<int>(a->positions_m.size());
  for (const Eigen::Vector3f& p : b.positions_m) {
    a->positions_m.push_back((a_from_b * p.cast<double>().homogeneous()).head<3>().cast<float>());
  }
  for (const Eigen::Vector3i& t : b.triangles) {
    a->triangles.push_back(t + Eigen::Vector3i::Constant(offset));
  }
}

// A 20 mm cube on a 0.4 mm thick square foot turned by 45 deg (a diamond reaching 19.8 mm from
// the centre), one mesh. Grasped 20.25 mm deep the tips are 0.15 mm above the floor: the
// foot's faces (normals at 45 deg to the closing direction of bins 5-7) are the first
// contacts, 0.25 mm above the tips, so those bins must fail (outside the 26.6 deg cone).
TEST(FingerPad, ContactsJustAboveTheTipCountABlockOnAThinTurnedFootFails) {
  const double foot = 0.0004, cube = 0.02;
  TriangleMesh mesh = MakeBox({cube, cube, cube}, {0, 0, foot + cube / 2});
  Eigen::Matrix4d turn = Eigen::Matrix4d::Identity();
  turn.topLeftCorner<3, 3>() =
      Eigen::AngleAxisd(M_PI / 4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  Append(MakeBox({0.028, 0.028, foot}, {0, 0, foot / 2}), turn, &mesh);
  TestScene scene;
  scene.Add("footed", mesh, 0.1, Translation(0, 0, 0));
  const SceneGeometry& g = scene.Build();
  ViewRecord view = TopDownView({0, 0, 0.45}, 161, 121, 400.0);
  GripperModel gripper;
  gripper.finger.grasp_depths_m = {foot + cube - 0.00015};
  FingerLabelOptions finger_options;
  finger_options.level_quantum_m = 1e-6;
  AnnotateOptions options;
  const SurfaceMap surface =
      CastPrimary(g, view.intrinsics, view.world_from_cam, options.approach, 2);
  LabelFinger(g, gripper, options, finger_options, surface, 2, &view);
  int top_pixels = 0, near_x_bins = 0;
  const uint16_t bins_5_to_7 = (1u << 5) | (1u << 6) | (1u << 7);
  for (int v = 0; v < surface.height; ++v) {
    for (int u = 0; u < surface.width; ++u) {
      const RayHit& hit = surface.at(u, v);
      if (hit.id != 1) continue;
      const Eigen::Vector3f p = surface.point_world[static_cast<size_t>(v) * surface.width + u];
      if (std::abs(p.z() - (foot + cube)) > 1e-5) continue;  // the cube's top only
      ++top_pixels;
      near_x_bins += (view.labels_u16.at("finger_angles").at(u, v) & bins_5_to_7) != 0;
    }
  }
  EXPECT_GT(top_pixels, 200);
  EXPECT_EQ(near_x_bins, 0) << "bins 5-7 pass on " << near_x_bins << " of " << top_pixels
                            << " pixels: the foot's faces under the pad were not probed";
}

// ---- the jaws' exact footprint (item 7) ----

// The angle bin closing along +x (image angle 0, top-down camera) at the pixel over the centre of a
// 30 x 30 x 40 mm box, with a 2 x 2 x 60 mm post beside one jaw: `along_m` from the grasp
// axis along x, its near face `gap_m` outside the jaw's 20 mm width (negative: inside).
bool AlongXSucceedsWithPost(double along_m, double gap_m) {
  const GripperModel gripper;
  TestScene scene;
  scene.Add("target", MakeBox({0.03, 0.03, 0.04}, {0, 0, 0.02}), 0.1, Translation(0, 0, 0));
  ViewRecord view = TopDownView({0, 0, 0.45}, 161, 121, 400.0);
  AnnotateOptions options;
  FingerLabelOptions finger_options;
  finger_options.level_quantum_m = 1e-6;
  GripperModel one_depth = gripper;
  one_depth.finger.grasp_depths_m = {0.02};
  // The pixel nearest the box centre and its surface point (the post does not hide it).
  const SceneGeometry& alone = scene.Build();
  const SurfaceMap probe =
      CastPrimary(alone, view.intrinsics, view.world_from_cam, options.approach, 2);
  const int u0 = 80, v0 = 60;
  const Eigen::Vector3d p = probe.point_world[v0 * probe.width + u0].cast<double>();
  TestScene with_post;
  with_post.Add("target", MakeBox({0.03, 0.03, 0.04}, {0, 0, 0.02}), 0.1, Translation(0, 0, 0));
  if (std::isfinite(gap_m)) {
    const double post = 0.002, y = gripper.finger.width_m / 2 + gap_m + post / 2;
    with_post.Add("post", MakeBox({post, post, 0.06}, {0, 0, 0.03}), 0.01,
                  Translation(p.x() + along_m, p.y() + y, 0));
  }
  const SceneGeometry& g = with_post.Build();
  const SurfaceMap surface =
      CastPrimary(g, view.intrinsics, view.world_from_cam, options.approach, 2);
  EXPECT_EQ(surface.at(u0, v0).id, 1u);
  LabelFinger(g, one_depth, options, finger_options, surface, 2, &view);
  int along_u = 0;  // the bin whose image angle is 0: closing along +u, world +x
  for (int k = 0; k < kNumAngleBins; ++k) {
    if (std::abs(AngleBinCentreRad(k)) < std::abs(AngleBinCentreRad(along_u))) along_u = k;
  }
  EXPECT_NEAR(AngleBinCentreRad(along_u), 0.0, 1e-12);
  return (view.labels_u16.at("finger_angles").at(u0, v0) & (1u << along_u)) != 0;
}

TEST(FingerFootprint, APostJustOutsideAJawIsNoCollisionJustInsideItIs) {
  const GripperModel gripper;
  const double inner = gripper.finger.max_opening_m / 2;
  const double in_finger = inner + gripper.finger.thickness_m / 2;  // under the open finger
  const double in_opening = (0.015 + inner) / 2;  // between the box side and the open jaw
  ASSERT_TRUE(AlongXSucceedsWithPost(0, std::nan(""))) << "the box alone is graspable";
  // 0.3 mm either side of the jaw's edge: the 21-cell window and nearest-cell resampling
  // counted objects up to 1.25 mm outside as collisions and missed intrusions up to 1 mm.
  for (const double along : {in_finger, -in_finger}) {
    SCOPED_TRACE(along);
    EXPECT_TRUE(AlongXSucceedsWithPost(along, 0.0003)) << "post beside the descending finger";
    EXPECT_FALSE(AlongXSucceedsWithPost(along, -0.0003)) << "post under the finger's edge";
  }
  for (const double along : {in_opening, -in_opening}) {
    SCOPED_TRACE(along);
    EXPECT_TRUE(AlongXSucceedsWithPost(along, 0.0003)) << "post beside the closing pad";
    EXPECT_FALSE(AlongXSucceedsWithPost(along, -0.0003)) << "post the pad meets first";
  }
}

// ---- format-independent labels (item 10) ----

// A minimal glTF 2.0 (positions and indices in a .bin beside it).
void WriteGltf(const std::string& path, const TriangleMesh& mesh) {
  const std::string bin_name = std::filesystem::path(path).stem().string() + ".bin";
  std::ofstream bin(std::filesystem::path(path).parent_path() / bin_name, std::ios::binary);
  Eigen::Vector3f lo = mesh.bbox_min_m(), hi = mesh.bbox_max_m();
  for (const Eigen::Vector3f& p : mesh.positions_m)
    bin.write(reinterpret_cast<const char*>(p.data()), 12);
  for (const Eigen::Vector3i& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      const uint32_t i = static_cast<uint32_t>(t[k]);
      bin.write(reinterpret_cast<const char*>(&i), 4);
    }
  }
  const size_t pos_bytes = 12 * mesh.positions_m.size(), idx_bytes = 12 * mesh.triangles.size();
  std::ofstream out(path);
  out.precision(9);
  out << "{\"asset\":{\"version\":\"2.0\"},\"scene\":0,\"scenes\":[{\"nodes\":[0]}],"
      << "\"nodes\":[{\"mesh\":0}],\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0},"
      << "\"indices\":1}]}],\"buffers\":[{\"byteLength\":" << pos_bytes + idx_bytes << ",\"uri\":\""
      << bin_name << "\"}],\"bufferViews\":[{\"buffer\":0,\"byteOffset\":0,"
      << "\"byteLength\":" << pos_bytes
      << ",\"target\":34962},{\"buffer\":0,\"byteOffset\":" << pos_bytes
      << ",\"byteLength\":" << idx_bytes << ",\"target\":34963}],\"accessors\":["
      << "{\"bufferView\":0,\"componentType\":5126,\"count\":" << mesh.positions_m.size()
      << ",\"type\":\"VEC3\",\"min\":[" << lo.x() << "," << lo.y() << "," << lo.z() << "],\"max\":["
      << hi.x() << "," << hi.y() << "," << hi.z() << "]},{\"bufferView\":1,"
      << "\"componentType\":5125,\"count\":" << 3 * mesh.triangles.size()
      << ",\"type\":\"SCALAR\"}]}";
}

TEST(FormatIndependence, ObjStlPlyAndGltfCopiesOfAMeshLabelIdentically) {
  const char* dir = std::getenv("BINGRASP_SOURCE_DIR");
  const std::string source = std::string(dir != nullptr ? dir : ".") + "/samples/meshes/";
  const std::filesystem::path tmp =
      std::filesystem::temp_directory_path() / ("bingrasp_formats_" + std::to_string(getpid()));
  std::filesystem::create_directories(tmp);
  MeshLoadOptions load;
  const TriangleMesh stl = LoadMesh(source + "tennis_ball.stl", load);
  const TriangleMesh bowl = LoadMesh(source + "cereal_bowl.obj", load);
  MeshWriteOptions write;
  write.digits = 9;  // float32 coordinates round-trip exactly
  std::vector<std::pair<std::string, std::string>> copies;  // (ball, bowl) files per format
  for (const std::string ext : {"obj", "stl", "ply", "gltf"}) {
    const std::string ball = (tmp / ("ball." + ext)).string(),
                      cup = (tmp / ("bowl." + ext)).string();
    for (const auto& [path, mesh] : {std::make_pair(ball, &stl), std::make_pair(cup, &bowl)}) {
      if (ext == "obj") WriteMeshObj(path, *mesh, write, false);
      if (ext == "stl") WriteMeshStl(path, *mesh, write);
      if (ext == "ply") WriteMeshPly(path, *mesh, write);
      if (ext == "gltf") WriteGltf(path, *mesh);
    }
    copies.emplace_back(ball, cup);
  }
  std::vector<ViewRecord> labelled;
  for (const auto& [ball_path, bowl_path] : copies) {
    const TriangleMesh ball = LoadMesh(ball_path, load), cup = LoadMesh(bowl_path, load);
    // Welded by position whatever the format: the STL's per-face corners are one vertex.
    EXPECT_LT(ball.positions_m.size(), 2 * ball.triangles.size()) << ball_path;
    TestScene scene;
    scene.Add("ball", ball, 0.06, Translation(-0.03, 0, -ball.bbox_min_m().z()));
    scene.Add("bowl", cup, 0.2, Translation(0.06, 0.01, -cup.bbox_min_m().z()));
    const SceneGeometry& g = scene.Build();
    ViewRecord view = TopDownView({0, 0, 0.4}, 160, 120, 240.0);
    AnnotateView(g, GripperModel(), AnnotateOptions(), 2, &view);
    labelled.push_back(std::move(view));
  }
  for (size_t k = 1; k < labelled.size(); ++k) {
    for (const char* name : {"suction", "suction_mode", "finger"}) {
      EXPECT_EQ(labelled[k].labels_u8.at(name).data, labelled[0].labels_u8.at(name).data)
          << name << ": " << copies[k].first << " vs " << copies[0].first;
    }
    EXPECT_EQ(labelled[k].labels_u16.at("finger_angles").data,
              labelled[0].labels_u16.at("finger_angles").data)
        << copies[k].first;
    EXPECT_EQ(labelled[k].normals.data, labelled[0].normals.data) << copies[k].first;
  }
  std::filesystem::remove_all(tmp);
}

}  // namespace
}  // namespace bingrasp
