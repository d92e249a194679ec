// Analytic tests of the finger labels on scenes built in code (camera straight down unless
// a test says otherwise; gripper defaults: 85 mm opening, mu = 0.5 -> friction cone 26.6 deg).
#include "annotate/finger.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include "annotate/annotate.h"
#include "annotate/test_scenes.h"
#include "formats/error.h"
#include "formats/labels.h"
#include "formats/primitives.h"

namespace bingrasp {
namespace {

using testing_scenes::Pose;
using testing_scenes::TestScene;
using testing_scenes::TopDownView;
using testing_scenes::Translation;

constexpr double kTestPi = 3.14159265358979323846;
constexpr uint16_t kAllBins = (1u << kNumAngleBins) - 1;

// Bins k-1, k, k+1 (mod 12).
uint16_t BinsAround(int k) {
  uint16_t bits = 0;
  for (int d = -1; d <= 1; ++d) bits |= 1u << (((k + d) % kNumAngleBins + kNumAngleBins) % 12);
  return bits;
}

Eigen::Matrix3d Yaw(double rad) {
  return Eigen::AngleAxisd(rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

// A camera 0.4 m above point (x, y, 0), odd image size so that (x, y) lands on a pixel
// centre: 161 x 121 px, f = 200 px (2 mm per pixel at the box tops).
ViewRecord ViewAbove(double x, double y) {
  return TopDownView(Eigen::Vector3d(x, y, 0.45), 161, 121, 200.0);
}

struct Labelled {
  ViewRecord view;
  SurfaceMap surface;
};

// `refine_step` -1: the default (annotate_options.h); 1: every pixel exactly.
Labelled Label(const SceneGeometry& geometry, ViewRecord view, int threads = 2,
               ApproachReference approach = ApproachReference::kCameraAxis,
               const GripperModel& gripper = GripperModel(), int refine_step = -1, int stride = 1) {
  AnnotateOptions options;
  options.approach = approach;
  options.stride = stride;
  if (refine_step > 0) options.finger_label.refine_step = refine_step;
  Labelled out;
  out.surface = CastPrimary(geometry, view.intrinsics, view.world_from_cam, approach, threads);
  LabelFinger(geometry, gripper, options, out.surface, threads, &view);
  out.view = std::move(view);
  return out;
}

// The pixel under world point p.
Eigen::Vector2i PixelOf(const ViewRecord& view, const Eigen::Vector3d& p_in_world) {
  const Eigen::Vector3d p_in_cam =
      (view.world_from_cam.inverse() * p_in_world.homogeneous()).head<3>();
  const Eigen::Vector2d uv = view.intrinsics.Project(p_in_cam);
  return {static_cast<int>(std::lround(uv.x())), static_cast<int>(std::lround(uv.y()))};
}

uint16_t AnglesAt(const Labelled& l, const Eigen::Vector2i& px) {
  return l.view.labels_u16.at("finger_angles").at(px.x(), px.y());
}
uint8_t U8At(const Labelled& l, const char* name, const Eigen::Vector2i& px) {
  return l.view.labels_u8.at(name).at(px.x(), px.y());
}
float ScoreAt(const Labelled& l, const char* name, const Eigen::Vector2i& px) {
  return l.view.scores.at(name).at(px.x(), px.y());
}

// Counts pixels of instance `id` and of those with label `value` in map `name`.
int CountInstance(const Labelled& l, uint16_t id, const char* name, uint8_t value, int* total) {
  int n = 0;
  *total = 0;
  const Raster<uint8_t>& map = l.view.labels_u8.at(name);
  for (int v = 0; v < l.surface.height; ++v) {
    for (int u = 0; u < l.surface.width; ++u) {
      if (l.surface.at(u, v).id != id) continue;
      ++*total;
      if (map.at(u, v) == value) ++n;
    }
  }
  return n;
}

std::string Bits(uint16_t b) {
  std::string s;
  for (int k = 0; k < kNumAngleBins; ++k) s += (b >> k) & 1 ? '1' : '0';
  return s + " (bit 0 first)";
}

TEST(FingerDirection, ImageAnglesMapToWorldDirectionsOfATopDownCamera) {
  const ViewRecord view = ViewAbove(0.0, 0.0);
  const Eigen::Vector3d down(0, 0, -1);
  const Eigen::Vector3d p_in_cam(0.03, -0.02, 0.4);
  // theta = 0 closes along +u = world +x; theta = 90 deg along +v = world -y.
  const Eigen::Vector3d c0 =
      FingerClosingDirection(view.intrinsics, view.world_from_cam, p_in_cam, 0.0, down);
  EXPECT_NEAR(c0.x(), 1.0, 1e-12);
  const Eigen::Vector3d c90 =
      FingerClosingDirection(view.intrinsics, view.world_from_cam, p_in_cam, kTestPi / 2, down);
  EXPECT_NEAR(c90.y(), -1.0, 1e-12);
  const Eigen::Vector3d c30 =
      FingerClosingDirection(view.intrinsics, view.world_from_cam, p_in_cam, kTestPi / 6, down);
  EXPECT_NEAR(c30.x(), std::cos(kTestPi / 6), 1e-12);
  EXPECT_NEAR(c30.y(), -std::sin(kTestPi / 6), 1e-12);
}

TEST(FingerDirection, TiltedCameraDirectionProjectsOntoTheImageAngle) {
  ViewRecord view = ViewAbove(0.0, 0.0);
  const Eigen::Matrix3d tilt =
      Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 0.3, 0).normalized()).toRotationMatrix();
  view.world_from_cam.topLeftCorner<3, 3>() = tilt * view.world_from_cam.topLeftCorner<3, 3>();
  const Eigen::Vector3d down(0, 0, -1);
  const Eigen::Vector3d p_in_cam(0.05, 0.04, 0.5);
  const Eigen::Matrix3d cam_from_world = view.world_from_cam.topLeftCorner<3, 3>().transpose();
  for (int k = 0; k < kNumAngleBins; ++k) {
    const double theta = AngleBinCentreRad(k);
    const Eigen::Vector3d c =
        FingerClosingDirection(view.intrinsics, view.world_from_cam, p_in_cam, theta, down);
    EXPECT_NEAR(c.dot(down), 0.0, 1e-12);
    const Eigen::Vector2d uv0 = view.intrinsics.Project(p_in_cam);
    const Eigen::Vector2d uv1 = view.intrinsics.Project(p_in_cam + 1e-4 * cam_from_world * c);
    const double image_angle = std::atan2(uv1.y() - uv0.y(), uv1.x() - uv0.x());
    EXPECT_NEAR(WrapGraspAngleRad(image_angle - theta), 0.0, 1e-5) << "bin " << k;
  }
}

TEST(FingerLabels, UprightCylinderSucceedsAtEveryAngleAroundItsTopCentre) {
  TestScene scene;
  scene.Add("cylinder", MakeCylinder(0.025, 0.08), 0.2, Translation(0.0, 0.0, 0.0));
  const SceneGeometry& geometry = scene.Build();
  const Labelled l = Label(geometry, ViewAbove(0.0, 0.0));
  const Eigen::Vector2i centre = PixelOf(l.view, Eigen::Vector3d(0, 0, 0.08));
  EXPECT_EQ(AnglesAt(l, centre), kAllBins) << Bits(AnglesAt(l, centre));
  EXPECT_EQ(U8At(l, "finger", centre), kLabelSuccess);
  EXPECT_EQ(U8At(l, "finger_push", centre), 0);
  EXPECT_NEAR(ScoreAt(l, "finger_width", centre), 0.050, 0.001);
  EXPECT_FLOAT_EQ(ScoreAt(l, "finger_depth", centre), 0.030f);  // deepest default depth
  // Background stays background.
  EXPECT_EQ(U8At(l, "finger", Eigen::Vector2i(2, 2)), kLabelBackground);
  EXPECT_EQ(l.view.labels_u16.at("finger_angles").at(2, 2), 0);
}

TEST(FingerLabels, NarrowBoxSucceedsOnlyAcrossItsShortSide) {
  TestScene scene;  // 40 mm along world x (image u), 120 mm along y
  scene.Add("box", MakeBox(Eigen::Vector3d(0.04, 0.12, 0.05), Eigen::Vector3d(0, 0, 0.025)), 0.2,
            Eigen::Matrix4d::Identity());
  const Labelled l = Label(scene.Build(), ViewAbove(0.0, 0.0));
  const Eigen::Vector2i centre = PixelOf(l.view, Eigen::Vector3d(0, 0, 0.05));
  // Across the 40 mm side is theta = 0 (bin 6); +-15 deg stays inside the 26.6 deg cone,
  // +-30 deg does not; across the 120 mm side (bin 0) is wider than the opening.
  EXPECT_EQ(AnglesAt(l, centre), BinsAround(6)) << Bits(AnglesAt(l, centre));
  EXPECT_NEAR(ScoreAt(l, "finger_width", centre), 0.040, 0.001);
  EXPECT_NEAR(ScoreAt(l, "finger_angle", centre), 0.0, 1e-6);
  EXPECT_EQ(U8At(l, "finger_push", centre), 0);
  // Every box pixel labelled succeeds only within those bins.
  const Raster<uint16_t>& angles = l.view.labels_u16.at("finger_angles");
  for (int v = 0; v < l.surface.height; ++v) {
    for (int u = 0; u < l.surface.width; ++u) {
      if (l.surface.at(u, v).id != 1) continue;
      EXPECT_EQ(angles.at(u, v) & ~BinsAround(6), 0) << "pixel " << u << "," << v;
    }
  }
}

TEST(FingerLabels, BoxWiderThanTheOpeningFailsEverywhere) {
  TestScene scene;
  scene.Add("wide", MakeBox(Eigen::Vector3d(0.1, 0.1, 0.05), Eigen::Vector3d(0, 0, 0.025)), 0.2,
            Eigen::Matrix4d::Identity());
  const Labelled l = Label(scene.Build(), ViewAbove(0.0, 0.0));
  int total = 0;
  EXPECT_EQ(CountInstance(l, 1, "finger", kLabelFailure, &total), total);
  EXPECT_GT(total, 1000);
  EXPECT_EQ(CountInstance(l, 1, "finger_push", 0, &total), total);  // not a wall's fault
}

TEST(FingerLabels, BoxAgainstAWallFailsAndIsMarkedPush) {
  // The same 40 mm box, 2 mm from the +x wall (inner face at x = 0.2 m): the +x finger
  // of every grasp across the short side would enter the wall.
  const double x = 0.2 - 0.02 - 0.002;
  TestScene scene;
  scene.Add("box", MakeBox(Eigen::Vector3d(0.04, 0.12, 0.05), Eigen::Vector3d(0, 0, 0.025)), 0.2,
            Translation(x, 0.0, 0.0));
  const Labelled l = Label(scene.Build(), ViewAbove(x, 0.0));
  const Eigen::Vector2i centre = PixelOf(l.view, Eigen::Vector3d(x, 0, 0.05));
  EXPECT_EQ(AnglesAt(l, centre), 0) << Bits(AnglesAt(l, centre));
  EXPECT_EQ(U8At(l, "finger", centre), kLabelFailure);
  EXPECT_EQ(U8At(l, "finger_push", centre), 1);
  int total = 0;
  const int pushed = CountInstance(l, 1, "finger_push", 1, &total);
  EXPECT_GT(pushed, total / 2);
  // Wall pixels themselves are background, never push.
  const Eigen::Vector2i wall_top = PixelOf(l.view, Eigen::Vector3d(0.205, 0.0, 0.25));
  EXPECT_EQ(U8At(l, "finger", wall_top), kLabelBackground);
  EXPECT_EQ(U8At(l, "finger_push", wall_top), 0);
}

TEST(FingerLabels, SteepWedgeFailsOutsideTheFrictionCone) {
  // A prism along y (120 mm) whose ridge-up triangular section has 45 deg faces: contact
  // normals are 45 deg from any horizontal closing direction across it, > atan(0.5).
  const float hw = 0.03f, ht = 0.03f, hl = 0.06f;
  TriangleMesh wedge;
  wedge.positions_m = {{-hw, -hl, 0}, {hw, -hl, 0}, {0, -hl, ht},
                       {-hw, hl, 0},  {hw, hl, 0},  {0, hl, ht}};
  wedge.triangles = {{0, 2, 1}, {3, 4, 5}, {0, 1, 4}, {0, 4, 3},
                     {1, 2, 5}, {1, 5, 4}, {0, 3, 5}, {0, 5, 2}};
  wedge.triangle_material.assign(wedge.triangles.size(), 0);
  wedge.materials.resize(1);
  ComputeVertexNormals(&wedge);
  TestScene scene;
  scene.Add("wedge", wedge, 0.2, Eigen::Matrix4d::Identity());
  const Labelled l = Label(scene.Build(), ViewAbove(0.0, 0.0));
  int total = 0;
  EXPECT_EQ(CountInstance(l, 1, "finger", kLabelFailure, &total), total);
  EXPECT_GT(total, 1000);
  // Every exact check that ran met a 45 deg face first and failed there (the counters of
  // bingrasp-bench-finger): the jaws never fit along the wedge's 120 mm length.
  ViewRecord view = l.view;
  FingerLabelStats stats;
  LabelFinger(scene.Build(), GripperModel(), AnnotateOptions(), FingerLabelOptions(), l.surface, 2,
              &view, &stats);
  EXPECT_GT(stats.exact_checks, 100);
  EXPECT_EQ(stats.exact_normal_fails, stats.exact_checks);
}

TEST(FingerLabels, BoxRotatedBy30DegreesInTheImageShiftsItsBinsByTwo) {
  // World yaw -30 deg turns the short axis (world x) to image angle +30 deg (v = -y).
  TestScene scene;
  scene.Add("box", MakeBox(Eigen::Vector3d(0.04, 0.12, 0.05), Eigen::Vector3d(0, 0, 0.025)), 0.2,
            Pose(Yaw(-kTestPi / 6), Eigen::Vector3d::Zero()));
  const Labelled l = Label(scene.Build(), ViewAbove(0.0, 0.0));
  const Eigen::Vector2i centre = PixelOf(l.view, Eigen::Vector3d(0, 0, 0.05));
  EXPECT_EQ(AnglesAt(l, centre), BinsAround(8)) << Bits(AnglesAt(l, centre));
  EXPECT_NEAR(ScoreAt(l, "finger_angle", centre), AngleBinCentreRad(8), 1e-6);
}

TEST(FingerLabels, GripThatCannotHoldTheWeightFails) {
  // Two identical boxes side by side (4 cm across: graspable across their short side); only
  // the mass differs. The grip holds 2 mu F = 2 * 0.5 * 40 N = 40 N, i.e. 4.077 kg at
  // g = 9.81 m/s^2: 4.0 kg is held, 4.2 kg is not, so the weight check alone decides.
  const GripperModel gripper;
  const double limit_kg = 2 * gripper.finger.friction * gripper.finger.grip_force_n / 9.81;
  ASSERT_NEAR(limit_kg, 4.077, 1e-3);
  for (double heavy_kg : {4.2, 10.0}) {
    SCOPED_TRACE(heavy_kg);
    TestScene scene;
    const Eigen::Vector3d size(0.04, 0.12, 0.05), centre(0, 0, 0.025);
    scene.Add("light", MakeBox(size, centre), 4.0, Translation(-0.05, 0, 0));
    scene.Add("heavy", MakeBox(size, centre), heavy_kg, Translation(0.05, 0, 0));
    const Labelled l = Label(scene.Build(), ViewAbove(0.0, 0.0));
    int light_total = 0, heavy_total = 0;
    const int light_ok = CountInstance(l, 1, "finger", kLabelSuccess, &light_total);
    EXPECT_GT(light_ok, 100) << "the 4.0 kg box is graspable";
    EXPECT_EQ(CountInstance(l, 2, "finger", kLabelFailure, &heavy_total), heavy_total);
    // The same box seen the same way, up to a silhouette pixel of the half-pixel image grid.
    EXPECT_NEAR(heavy_total, light_total, 2);
  }
}

TEST(FingerLabels, TallNeighbourInsideTheJawsBlocksALowOneDoesNot) {
  // A second box 15 mm beside the narrow one along x: 50 mm tall, the +x finger lands on it;
  // 10 mm tall, every default depth keeps the fingertips above it.
  for (const double neighbour_height : {0.05, 0.01}) {
    TestScene scene;
    scene.Add("box", MakeBox(Eigen::Vector3d(0.04, 0.12, 0.05), Eigen::Vector3d(0, 0, 0.025)), 0.2,
              Eigen::Matrix4d::Identity());
    scene.Add("neighbour",
              MakeBox(Eigen::Vector3d(0.04, 0.12, neighbour_height),
                      Eigen::Vector3d(0, 0, neighbour_height / 2)),
              0.2, Translation(0.055, 0.0, 0.0));
    const Labelled l = Label(scene.Build(), ViewAbove(0.0, 0.0));
    const Eigen::Vector2i centre = PixelOf(l.view, Eigen::Vector3d(0, 0, 0.05));
    const uint16_t expected = neighbour_height > 0.03 ? 0 : BinsAround(6);
    EXPECT_EQ(AnglesAt(l, centre), expected)
        << "neighbour " << neighbour_height << " m: " << Bits(AnglesAt(l, centre));
    EXPECT_EQ(U8At(l, "finger_push", centre), 0);
  }
}

TEST(FingerLabels, WorldDownApproachWithATiltedCamera) {
  // The cylinder is round: every angle still succeeds at its top centre, although each
  // pixel's closing directions now differ (the per-pixel rotated grids path).
  TestScene scene;
  scene.Add("cylinder", MakeCylinder(0.025, 0.08), 0.2, Translation(0.0, 0.0, 0.0));
  const SceneGeometry& geometry = scene.Build();
  ViewRecord view = ViewAbove(0.0, 0.0);
  const Eigen::Matrix3d tilt = Eigen::AngleAxisd(0.35, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Vector3d target(0, 0, 0.08);
  const Eigen::Vector3d eye = view.world_from_cam.topRightCorner<3, 1>();
  view.world_from_cam.topLeftCorner<3, 3>() = tilt * view.world_from_cam.topLeftCorner<3, 3>();
  view.world_from_cam.topRightCorner<3, 1>() = target + tilt * (eye - target);
  const Labelled l = Label(geometry, view, 2, ApproachReference::kWorldDown);
  const Eigen::Vector2i centre = PixelOf(l.view, target);
  EXPECT_EQ(AnglesAt(l, centre), kAllBins) << Bits(AnglesAt(l, centre));
}

// A small fixed scene: five primitives, some touching, one at a wall, camera slightly
// tilted.
void BuildSmallScene(TestScene* scene) {
  scene->Add("cylinder", MakeCylinder(0.03, 0.07), 0.3, Translation(-0.08, 0.04, 0.0));
  scene->Add("box", MakeBox(Eigen::Vector3d(0.035, 0.1, 0.04), Eigen::Vector3d(0, 0, 0.02)), 0.2,
             Pose(Yaw(0.5), Eigen::Vector3d(0.02, -0.02, 0.0)));
  scene->Add("sphere", MakeSphere(0.025), 0.1, Translation(0.07, 0.06, 0.025));
  scene->Add("wide", MakeBox(Eigen::Vector3d(0.12, 0.09, 0.03), Eigen::Vector3d(0, 0, 0.015)), 0.5,
             Translation(-0.1, -0.08, 0.0));
  scene->Add("wallbox", MakeBox(Eigen::Vector3d(0.03, 0.08, 0.06), Eigen::Vector3d(0, 0, 0.03)),
             0.2, Translation(0.2 - 0.016, -0.05, 0.0));
}

ViewRecord SmallSceneView() {
  ViewRecord view = TopDownView(Eigen::Vector3d(0.0, 0.0, 0.55), 121, 91, 110.0);
  const Eigen::Matrix3d tilt =
      Eigen::AngleAxisd(0.12, Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix();
  view.world_from_cam.topLeftCorner<3, 3>() = tilt * view.world_from_cam.topLeftCorner<3, 3>();
  return view;
}

std::string DescribeLabels(const Labelled& l) {
  std::ostringstream out;
  out << "# finger labels of annotate/finger_test.cpp BuildSmallScene, " << l.surface.width << "x"
      << l.surface.height << "\n# per pixel: angle bits (hex), push, width mm, depth mm\n";
  const Raster<uint16_t>& angles = l.view.labels_u16.at("finger_angles");
  const Raster<uint8_t>& label = l.view.labels_u8.at("finger");
  const Raster<uint8_t>& push = l.view.labels_u8.at("finger_push");
  for (int v = 0; v < l.surface.height; ++v) {
    for (int u = 0; u < l.surface.width; ++u) {
      if (label.at(u, v) == kLabelBackground) continue;
      out << u << " " << v << " " << std::hex << angles.at(u, v) << std::dec << " "
          << int(push.at(u, v)) << " "
          << std::lround(l.view.scores.at("finger_width").at(u, v) * 1000) << " "
          << std::lround(l.view.scores.at("finger_depth").at(u, v) * 1000) << "\n";
    }
  }
  return out.str();
}

TEST(FingerLabels, SameLabelsWhateverTheThreadCount) {
  TestScene scene;
  BuildSmallScene(&scene);
  const SceneGeometry& geometry = scene.Build();
  const Labelled one = Label(geometry, SmallSceneView(), 1);
  const Labelled two = Label(geometry, SmallSceneView(), 2);
  EXPECT_EQ(one.view.labels_u16.at("finger_angles").data,
            two.view.labels_u16.at("finger_angles").data);
  EXPECT_EQ(one.view.labels_u8.at("finger_push").data, two.view.labels_u8.at("finger_push").data);
  EXPECT_EQ(one.view.scores.at("finger_width").data, two.view.scores.at("finger_width").data);
}

TEST(FingerGolden, SmallSceneMatchesTheGoldenFile) {
  const char* root = std::getenv("BINGRASP_SOURCE_DIR");
  const std::string path =
      std::string(root != nullptr ? root : ".") + "/tests/golden/finger_small_scene.txt";
  TestScene scene;
  BuildSmallScene(&scene);
  // The exact labels (every pixel evaluated); the refinement's own test is below.
  const Labelled l =
      Label(scene.Build(), SmallSceneView(), 2, ApproachReference::kCameraAxis, GripperModel(), 1);
  const std::string text = DescribeLabels(l);
  if (std::getenv("BINGRASP_REGEN_GOLDEN") != nullptr) {
    std::ofstream(path) << text;
    GTEST_SKIP() << "wrote " << path;
  }
  std::ifstream in(path);
  ASSERT_TRUE(in.good()) << "missing golden file " << path
                         << " (make it with scripts/regen-golden)";
  std::stringstream golden;
  golden << in.rdbuf();
  // Compare line by line so a failure names the first differing pixel.
  std::istringstream a(golden.str()), b(text);
  std::string la, lb;
  int line = 0;
  while (true) {
    const bool ga = static_cast<bool>(std::getline(a, la));
    const bool gb = static_cast<bool>(std::getline(b, lb));
    ++line;
    if (!ga || !gb) {
      EXPECT_EQ(ga, gb) << "line counts differ at line " << line;
      break;
    }
    ASSERT_EQ(la, lb) << "first difference at line " << line;
  }
  // The scene exercises every outcome.
  int success = 0, failure = 0, push = 0;
  const Raster<uint8_t>& label = l.view.labels_u8.at("finger");
  for (size_t i = 0; i < label.data.size(); ++i) {
    success += label.data[i] == kLabelSuccess;
    failure += label.data[i] == kLabelFailure;
    push += l.view.labels_u8.at("finger_push").data[i];
  }
  EXPECT_GT(success, 0);
  EXPECT_GT(failure, 0);
  EXPECT_GT(push, 0);
}

// The refinement (refine_step 2, the default) evaluates the even pixels first and copies
// every other pixel from its 2 x 2 cell where the cell and its neighbours agree in each bin.
// The grids are laid out over all object pixels whichever are evaluated, so an evaluated
// pixel's labels are exactly those of a full evaluation: the lattice pixels, and the corners of
// a stride-2 run, match refine_step 1 bit for bit. Copied pixels may differ only where a
// verdict changes between lattice pixels that all agree: rare, and the width stays within the
// corners' (interpolated).
// Golden change: the push pass used to lay its rotated grids over the failed pixels alone,
// so a pixel's push verdict moved with the set of pixels that failed. Since it takes the
// first pass's grids, 7 push pixels of tests/golden/finger_small_scene.txt changed, all on the
// rim of a push region: (106, 57) became push; (109, 72), (112, 73), (110, 74), (114, 74),
// (115, 74) and (117, 76) did not stay push. No angle bit, width or depth changed.
TEST(FingerLabels, RefinementAndStrideKeepTheExactLabelsOfEvaluatedPixels) {
  TestScene scene;
  BuildSmallScene(&scene);
  const SceneGeometry& geometry = scene.Build();
  const auto axis = ApproachReference::kCameraAxis;
  const Labelled exact = Label(geometry, SmallSceneView(), 2, axis, GripperModel(), 1);
  const Labelled refined = Label(geometry, SmallSceneView(), 2, axis, GripperModel(), 2);
  const Labelled strided = Label(geometry, SmallSceneView(), 2, axis, GripperModel(), 1, 2);
  const auto& ea = exact.view.labels_u16.at("finger_angles");
  const auto& ep = exact.view.labels_u8.at("finger_push");
  const auto& ew = exact.view.scores.at("finger_width");
  const auto& label = exact.view.labels_u8.at("finger");
  int objects = 0, lattice = 0, copied_differ = 0, successes = 0;
  for (int v = 0; v < ea.height; ++v) {
    for (int u = 0; u < ea.width; ++u) {
      if (label.at(u, v) != kLabelSuccess && label.at(u, v) != kLabelFailure) continue;
      ++objects;
      successes += label.at(u, v) == kLabelSuccess;
      const auto& l = u % 2 == 0 && v % 2 == 0 ? strided : refined;
      const bool same = l.view.labels_u16.at("finger_angles").at(u, v) == ea.at(u, v) &&
                        l.view.labels_u8.at("finger_push").at(u, v) == ep.at(u, v);
      if (u % 2 == 0 && v % 2 == 0) {
        ++lattice;
        for (const Labelled* r : {&refined, &strided}) {
          EXPECT_EQ(r->view.labels_u16.at("finger_angles").at(u, v), ea.at(u, v)) << u << " " << v;
          EXPECT_EQ(r->view.labels_u8.at("finger_push").at(u, v), ep.at(u, v)) << u << " " << v;
          EXPECT_EQ(r->view.scores.at("finger_width").at(u, v), ew.at(u, v)) << u << " " << v;
          EXPECT_EQ(r->view.scores.at("finger_depth").at(u, v),
                    exact.view.scores.at("finger_depth").at(u, v));
        }
        continue;
      }
      if (!same) {
        ++copied_differ;
        continue;
      }
      if (ea.at(u, v) != 0 && refined.view.scores.at("finger_angle").at(u, v) ==
                                  exact.view.scores.at("finger_angle").at(u, v)) {
        EXPECT_NEAR(refined.view.scores.at("finger_width").at(u, v), ew.at(u, v), 0.002)
            << u << " " << v;
      }
    }
  }
  ASSERT_GT(lattice, 200);
  ASSERT_GT(successes, 100);
  EXPECT_LE(copied_differ, objects / 500) << "of " << objects << " object pixels";
}

// Push means "succeeds once the bin's wall cells are removed", so it can only be set where
// a wall lies under the gripper's reach. The push pass used to re-run every failed pixel
// and, since it skips the pads' exact sweep, marked a pixel in the middle of the small scene
// (91 mm from the nearest wall) push; the golden file's one changed line (55 41) is that pixel.
TEST(FingerLabels, PushOnlyWhereAWallIsWithinTheGrippersReach) {
  TestScene scene;
  BuildSmallScene(&scene);
  const SceneGeometry& geometry = scene.Build();
  const Labelled l = Label(geometry, SmallSceneView());
  const FingerModel finger = GripperModel().finger;
  const double reach =
      std::hypot(finger.max_opening_m / 2 + finger.thickness_m, finger.width_m / 2);
  // The camera tilts 0.12 rad, so a wall's 250 mm face spans up to 250 tan(0.12) = 30 mm
  // laterally along the approach; cells and samples add a few mm.
  const double allowed = reach + 0.25 * std::tan(0.12) + 0.005;
  const Eigen::Vector3d half = geometry.bin.inner_size_m / 2;
  const Raster<uint8_t>& push = l.view.labels_u8.at("finger_push");
  int pushed = 0;
  for (int v = 0; v < l.surface.height; ++v) {
    for (int u = 0; u < l.surface.width; ++u) {
      if (push.at(u, v) == 0) continue;
      ++pushed;
      const Eigen::Vector3f& p =
          l.surface.point_world[static_cast<size_t>(v) * l.surface.width + u];
      const double to_wall = std::min(half.x() - std::abs(p.x()), half.y() - std::abs(p.y()));
      EXPECT_LE(to_wall, allowed) << "pixel " << u << "," << v << " is marked push "
                                  << to_wall * 1e3 << " mm from the nearest wall";
    }
  }
  EXPECT_GT(pushed, 20);  // the box at the +x wall
}

// The exact checks' cache (annotate.finger_label.exact_cache) is keyed by everything the
// check depends on, the target included: pixels of two objects on one closing line, with the
// same contact cells and tip level, once shared a check, so one object's contacts could pass or
// fail the other's grasp (15 finger_push pixels of the 32 views of 4 sample scenes). Cluttered
// piles of boxes and cans of two heights, side by side and against the walls, give the same
// labels with the cache as without it (bit for bit, scores too).
TEST(FingerLabels, CachedExactChecksGiveTheLabelsOfUncachedOnes) {
  std::uniform_real_distribution<double> jitter(-0.006, 0.006), yaw(0.0, kTestPi);
  int object_pixels = 0, pushed = 0;
  // Of 80 piles (seeds 1000-1079), these four had a pixel whose label or bins the shared
  // check changed.
  for (int pile : {52, 55, 60, 70}) {
    std::mt19937 rng(1000 + pile);
    TestScene scene;
    int n = 0;
    for (int ix = -3; ix <= 3; ++ix) {
      for (int iy = -2; iy <= 2; ++iy) {
        if ((ix + iy + pile) % 3 == 0) continue;
        const double h = (ix + 2 * iy + pile) % 2 == 0 ? 0.03 : 0.04;
        const Eigen::Vector3d at(0.052 * ix + jitter(rng), 0.052 * iy + jitter(rng), 0.0);
        const std::string name = "o" + std::to_string(n++);
        if ((ix * iy + pile) % 4 == 0) {
          scene.Add(name, MakeCylinder(0.02, h), 0.15, Translation(at.x(), at.y(), 0.0));
        } else {
          scene.Add(name, MakeBox(Eigen::Vector3d(0.045, 0.03, h), Eigen::Vector3d(0, 0, h / 2)),
                    0.15, Pose(Yaw(yaw(rng)), at));
        }
      }
    }
    const SceneGeometry& geometry = scene.Build();
    const ViewRecord view = TopDownView(Eigen::Vector3d(0.0, 0.0, 0.5), 201, 151, 190.0);
    const SurfaceMap surface = CastPrimary(geometry, view.intrinsics, view.world_from_cam,
                                           ApproachReference::kCameraAxis, 2);
    ViewRecord cached = view, uncached = view;
    AnnotateOptions options;
    LabelFinger(geometry, GripperModel(), options, surface, 2, &cached);
    options.finger_label.exact_cache = false;
    LabelFinger(geometry, GripperModel(), options, surface, 2, &uncached);
    auto differing = [](const auto& a, const auto& b) {
      int n = 0;
      for (size_t i = 0; i < a.data.size(); ++i) n += a.data[i] != b.data[i];
      return n;
    };
    for (const char* name : {"finger", "finger_push"}) {
      EXPECT_EQ(differing(cached.labels_u8.at(name), uncached.labels_u8.at(name)), 0)
          << name << " pixels, pile " << pile;
    }
    EXPECT_EQ(
        differing(cached.labels_u16.at("finger_angles"), uncached.labels_u16.at("finger_angles")),
        0)
        << "finger_angles pixels, pile " << pile;
    for (const char* name : {"finger_width", "finger_depth", "finger_angle"}) {
      EXPECT_EQ(differing(cached.scores.at(name), uncached.scores.at(name)), 0)
          << name << " pixels, pile " << pile;
    }
    for (uint8_t label : cached.labels_u8.at("finger").data) object_pixels += label != 0;
    for (uint8_t push : cached.labels_u8.at("finger_push").data) pushed += push;
  }
  EXPECT_GT(object_pixels, 20000);
  EXPECT_GT(pushed, 50);  // the walls are in reach of the outer objects
}

// annotate.finger_label.push false: no push pass and no labels/finger_push map (also none left
// from an earlier labelling of the view); every other finger map is the one with push.
TEST(FingerLabels, PushOffLeavesOutThePushMapOnly) {
  TestScene scene;
  BuildSmallScene(&scene);
  const SceneGeometry& geometry = scene.Build();
  const ViewRecord view = SmallSceneView();
  const SurfaceMap surface = CastPrimary(geometry, view.intrinsics, view.world_from_cam,
                                         ApproachReference::kCameraAxis, 2);
  ViewRecord with = view, without = view;
  AnnotateOptions options;
  LabelFinger(geometry, GripperModel(), options, surface, 2, &with);
  int pushed = 0;
  for (uint8_t push : with.labels_u8.at("finger_push").data) pushed += push;
  EXPECT_GT(pushed, 5);  // the box against the +x wall
  without.labels_u8["finger_push"] = with.labels_u8.at("finger_push");  // an earlier labelling
  options.finger_label.push = false;
  LabelFinger(geometry, GripperModel(), options, surface, 2, &without);
  EXPECT_EQ(without.labels_u8.count("finger_push"), 0u);
  // The push pass's share of the counters (bingrasp-bench-finger), and none without it.
  for (const bool push : {true, false}) {
    FingerLabelOptions finger = options.finger_label;
    finger.push = push;
    FingerLabelStats stats;
    ViewRecord again = view;
    LabelFinger(geometry, GripperModel(), options, finger, surface, 2, &again, &stats);
    if (push) {
      EXPECT_GT(stats.push_candidates, stats.push_no_wall);  // the box by the wall is tried
      EXPECT_GT(stats.push_exact_checks, 0);
      EXPECT_LT(stats.push_exact_checks, stats.exact_checks);
      EXPECT_GT(stats.push_ms, 0.0);
      EXPECT_LT(stats.push_ms, stats.total_ms);
    } else {
      EXPECT_EQ(stats.push_candidates, 0);
      EXPECT_EQ(stats.push_exact_checks, 0);
      EXPECT_EQ(stats.push_ms, 0.0);
    }
  }
  EXPECT_EQ(with.labels_u8.at("finger").data, without.labels_u8.at("finger").data);
  EXPECT_EQ(with.labels_u16.at("finger_angles").data, without.labels_u16.at("finger_angles").data);
  for (const char* name : {"finger_width", "finger_depth", "finger_angle"}) {
    EXPECT_EQ(with.scores.at(name).data, without.scores.at(name).data) << name;
  }
}

TEST(FingerLabels, StrideLabelsBlocksFromTheirCorner) {
  TestScene scene;
  scene.Add("cylinder", MakeCylinder(0.025, 0.08), 0.2, Translation(0.0, 0.0, 0.0));
  const SceneGeometry& geometry = scene.Build();
  ViewRecord view = ViewAbove(0.0, 0.0);
  AnnotateOptions options;
  options.stride = 2;
  const SurfaceMap surface =
      CastPrimary(geometry, view.intrinsics, view.world_from_cam, options.approach, 2);
  LabelFinger(geometry, GripperModel(), options, surface, 2, &view);
  const Raster<uint16_t>& angles = view.labels_u16.at("finger_angles");
  EXPECT_EQ(angles.at(80, 60), kAllBins);  // evaluated (even u, v): the top centre
  EXPECT_EQ(angles.at(81, 61), angles.at(80, 60));
  EXPECT_EQ(view.labels_u8.at("finger").at(81, 61), kLabelSuccess);
  EXPECT_EQ(view.labels_u8.at("finger").at(1, 1), kLabelBackground);
}

TEST(FingerLabelOptions, CheckNamesTheBadField) {
  FingerLabelOptions o;
  EXPECT_NO_THROW(o.Check());
  o.cell_m = 0.0;
  try {
    o.Check();
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cell_m"), std::string::npos) << e.what();
  }
}

TEST(FingerPreview, DrawsGraspLinesOverTheImage) {
  TestScene scene;
  scene.Add("box", MakeBox(Eigen::Vector3d(0.04, 0.12, 0.05), Eigen::Vector3d(0, 0, 0.025)), 0.2,
            Eigen::Matrix4d::Identity());
  const SceneGeometry& geometry = scene.Build();
  ViewRecord view = ViewAbove(0.0, 0.0);
  view.rgb = Raster<uint8_t>(view.intrinsics.width, view.intrinsics.height, 3, 0);
  Labelled l = Label(geometry, view);
  l.view.depth_gt = Raster<float>(l.surface.width, l.surface.height, 1, 0.0f);
  const Eigen::Matrix4d cam_from_world = l.view.world_from_cam.inverse();
  for (int v = 0; v < l.surface.height; ++v) {
    for (int u = 0; u < l.surface.width; ++u) {
      if (!l.surface.at(u, v).hit()) continue;
      const Eigen::Vector3d p =
          l.surface.point_world[static_cast<size_t>(v) * l.surface.width + u].cast<double>();
      l.view.depth_gt.at(u, v) = static_cast<float>((cam_from_world * p.homogeneous()).z());
    }
  }
  Raster<uint8_t> preview;
  DrawFingerGraspPreview(l.view, 3, &preview);
  ASSERT_EQ(preview.width, view.intrinsics.width);
  ASSERT_EQ(preview.channels, 3);
  int drawn = 0;
  for (uint8_t c : preview.data) drawn += c != 0;
  EXPECT_GT(drawn, 20);
  // The grasp line runs along u (bin 6) across the box centre: about 40 mm = 20 px long.
  const Eigen::Vector2i centre = PixelOf(l.view, Eigen::Vector3d(0, 0, 0.05));
  int on_row = 0;
  for (int u = 0; u < preview.width; ++u) {
    bool green = false;
    for (int dv = -1; dv <= 1; ++dv) green = green || preview.at(u, centre.y() + dv, 1) == 255;
    on_row += green;
  }
  EXPECT_GE(on_row, 15);
}

}  // namespace
}  // namespace bingrasp
