#include "annotate/suction.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "annotate/annotate.h"
#include "annotate/gripper.h"
#include "annotate/test_scenes.h"
#include "formats/config.h"
#include "formats/error.h"
#include "formats/primitives.h"

namespace bingrasp {
namespace {

using testing_scenes::LyingCylinderPose;
using testing_scenes::TestScene;
using testing_scenes::TopDownView;
using testing_scenes::Translation;

std::string SourceDir() {
  const char* dir = std::getenv("BINGRASP_SOURCE_DIR");
  return dir != nullptr ? dir : ".";
}

// Pixel (rounded) of a world point in a view.
Eigen::Vector2i PixelOf(const ViewRecord& view, const Eigen::Vector3d& p_in_world) {
  const Eigen::Matrix4d cam_from_world = view.world_from_cam.inverse();
  const Eigen::Vector3d p_in_cam = (cam_from_world * p_in_world.homogeneous()).head<3>();
  const Eigen::Vector2d uv = view.intrinsics.Project(p_in_cam);
  return Eigen::Vector2i(static_cast<int>(std::lround(uv.x())),
                         static_cast<int>(std::lround(uv.y())));
}

struct Labelled {
  SurfaceMap surface;
  ViewRecord view;
};

Labelled Label(const SceneGeometry& geometry, ViewRecord view,
               const GripperModel& gripper = GripperModel(), int threads = 2,
               AnnotateOptions options = AnnotateOptions()) {
  options.labelers = {"suction", "region"};
  Labelled out;
  out.surface =
      CastPrimary(geometry, view.intrinsics, view.world_from_cam, options.approach, threads);
  AnnotateView(geometry, gripper, options, threads, &view);
  out.view = std::move(view);
  return out;
}

// Calls fn(point, outward normal, hit) for every object pixel of a 320x240 top-down view of
// `g` from 0.6 m, in row order, as LabelSuction sees them.
template <typename Fn>
void ForEachObjectPixel(const SceneGeometry& g, const AnnotateOptions& options, Fn fn) {
  const ViewRecord view = TopDownView({0, 0, 0.6}, 320, 240, 300.0);
  const SurfaceMap surface =
      CastPrimary(g, view.intrinsics, view.world_from_cam, options.approach, 1);
  const Eigen::Vector3d cam = view.world_from_cam.topRightCorner<3, 1>();
  for (int v = 0; v < surface.height; ++v) {
    for (int u = 0; u < surface.width; ++u) {
      const RayHit& hit = surface.at(u, v);
      if (hit.id == kHitNone || hit.id > g.objects.size()) continue;
      const Eigen::Vector3d p = surface.point_world[v * surface.width + u].cast<double>();
      fn(p, SurfaceNormalAt(g, options, hit, (p - cam).normalized()), hit,
         surface.reference_approach_world);
    }
  }
}

TEST(Suction, FlatBoxSucceedsFartherThanTheCupRadiusFromItsEdges) {
  TestScene scene;
  const double hx = 0.12, hy = 0.08, top = 0.03;
  scene.Add("box", MakeBox({2 * hx, 2 * hy, top}), 0.05, Translation(0, 0, top / 2));
  const SceneGeometry& g = scene.Build();
  const Labelled l = Label(g, TopDownView({0, 0, top + 0.6}, 480, 360, 600.0));  // 1 mm/px
  const GripperModel gripper;
  const double r = gripper.suction.cup_radius_m, px = 0.001;
  const Raster<uint8_t>& suction = l.view.labels_u8.at("suction");
  const Raster<uint8_t>& mode = l.view.labels_u8.at("suction_mode");
  int inside = 0, near_edge = 0, floor = 0, wrong = 0;
  for (int v = 0; v < l.surface.height; ++v) {
    for (int u = 0; u < l.surface.width; ++u) {
      const RayHit& hit = l.surface.at(u, v);
      const Eigen::Vector3f p = l.surface.point_world[v * l.surface.width + u];
      if (hit.id == kHitBin) {
        ++floor;
        wrong += suction.at(u, v) != kLabelBackground;
        continue;
      }
      if (hit.id != 1 || std::abs(p.z() - top) > 1e-4) continue;
      const double d_edge = std::min(hx - std::abs(p.x()), hy - std::abs(p.y()));
      if (d_edge > r + px) {
        ++inside;
        wrong += suction.at(u, v) != kLabelSuccess || mode.at(u, v) != kSuctionModePlain;
      } else if (d_edge < r - px) {
        ++near_edge;
        wrong += suction.at(u, v) != kLabelFailure;
      }
    }
  }
  EXPECT_GT(inside, 20000);
  EXPECT_GT(near_edge, 3000);
  EXPECT_GT(floor, 10000);
  EXPECT_EQ(wrong, 0);
}

TEST(Suction, SphereSmallerThanTheCupFails) {
  TestScene scene;
  scene.Add("sphere", MakeSphere(0.008), 0.01, Translation(0, 0, 0.008));
  const SceneGeometry& g = scene.Build();
  const Labelled l = Label(g, TopDownView({0, 0, 0.5}, 160, 120, 1000.0));
  int object = 0, success = 0;
  for (int v = 0; v < l.surface.height; ++v) {
    for (int u = 0; u < l.surface.width; ++u) {
      if (l.surface.at(u, v).id != 1) continue;
      ++object;
      success += l.view.labels_u8.at("suction").at(u, v) != kLabelFailure;
    }
  }
  EXPECT_GT(object, 200);
  EXPECT_EQ(success, 0);
}

// Sagitta of a chord of half-length r on a circle of radius R: how far a normal-aligned cup's
// ring drops off a cylinder across its axis (along the axis it stays on the surface).
double Sagitta(double radius_m, double half_chord_m) {
  return radius_m - std::sqrt(radius_m * radius_m - half_chord_m * half_chord_m);
}

TEST(Suction, LyingCylinderSucceedsInTheBandTheApproachLimitAllows) {
  // R = 25 mm: sagitta 2.09 mm < 3 mm tolerance, so the seal holds at every angle around
  // the cylinder (the deviation does not depend on it), and the band is |alpha| <= 60 deg of
  // the reachability limit (camera axis straight down).
  const double radius = 0.025, length = 0.2;
  const GripperModel gripper;
  ASSERT_LT(Sagitta(radius, gripper.suction.cup_radius_m), gripper.suction.seal_tolerance_m);
  TestScene scene;
  // A wide bin: tilted near the band edge, the gripper reaches ~0.3 m sideways (standoff +
  // housing) and would hit the walls of the default 0.4 x 0.3 m bin.
  scene.record().bin.inner_size_m = Eigen::Vector3d(1.2, 1.2, 0.25);
  scene.Add("cylinder", MakeCylinder(radius, length, 128), 0.1,
            LyingCylinderPose(0, 0, radius, length));
  const SceneGeometry& g = scene.Build();
  const Labelled l = Label(g, TopDownView({0, 0, 0.6}, 320, 240, 600.0));
  const double limit_rad = gripper.suction.max_approach_angle_deg * M_PI / 180;
  const double margin_rad = 5.0 * M_PI / 180;  // one pixel spans < 5 deg near the band edge
  int in_band = 0, outside = 0, wrong = 0;
  std::ostringstream first_wrong;
  for (int v = 0; v < l.surface.height; ++v) {
    for (int u = 0; u < l.surface.width; ++u) {
      if (l.surface.at(u, v).id != 1) continue;
      const Eigen::Vector3f p = l.surface.point_world[v * l.surface.width + u];
      if (std::abs(p.x()) > length / 2 - gripper.suction.cup_radius_m - 0.003) continue;
      const double alpha = std::atan2(std::abs(p.y()), p.z() - radius);
      const uint8_t s = l.view.labels_u8.at("suction").at(u, v);
      const bool expect_success = alpha < limit_rad - margin_rad;
      if (!expect_success && alpha <= limit_rad + margin_rad) continue;
      (expect_success ? in_band : outside)++;
      if (s != (expect_success ? kLabelSuccess : kLabelFailure)) {
        if (wrong++ == 0) {
          first_wrong << "pixel (" << u << ", " << v << ") at x " << p.x() << " m, alpha "
                      << alpha * 180 / M_PI << " deg: label " << int(s) << " seal "
                      << l.view.scores.at("suction_seal").at(u, v) << " wrench "
                      << l.view.scores.at("suction_wrench").at(u, v);
        }
      }
    }
  }
  EXPECT_GT(in_band, 1000);
  EXPECT_GT(outside, 100);
  EXPECT_EQ(wrong, 0) << "first: " << first_wrong.str();
}

TEST(Suction, LyingCylinderBelowTheCurvatureBoundFailsEverywhere) {
  // The seal needs sagitta(R, r) <= tol, i.e. R >= (r^2 + tol^2) / (2 tol) = 18.2 mm for the
  // default 10 mm cup and 3 mm tolerance; R = 15 mm is below it.
  const GripperModel gripper;
  const double r = gripper.suction.cup_radius_m, tol = gripper.suction.seal_tolerance_m;
  const double bound = (r * r + tol * tol) / (2 * tol);
  const double radius = 0.015;
  ASSERT_LT(radius, bound);
  TestScene scene;
  scene.Add("cylinder", MakeCylinder(radius, 0.2, 128), 0.1, LyingCylinderPose(0, 0, radius, 0.2));
  const SceneGeometry& g = scene.Build();
  const Labelled l = Label(g, TopDownView({0, 0, 0.6}, 320, 240, 600.0));
  int object = 0, success = 0;
  for (size_t i = 0; i < l.surface.hits.size(); ++i) {
    if (l.surface.hits[i].id != 1) continue;
    ++object;
    success += l.view.labels_u8.at("suction").data[i] == kLabelSuccess;
  }
  EXPECT_GT(object, 1000);
  EXPECT_EQ(success, 0);
}

TEST(Suction, CylinderSealFlipsAtTheSagittaOfTheRing) {
  const double radius = 0.025;
  TestScene scene;
  scene.Add("cylinder", MakeCylinder(radius, 0.2, 256), 0.1, LyingCylinderPose(0, 0, radius, 0.2));
  const SceneGeometry& g = scene.Build();
  const Eigen::Vector3d p(0, 0, 2 * radius);
  for (double cup_radius : {0.008, 0.010, 0.014}) {
    const double s = Sagitta(radius, cup_radius);
    for (double delta : {-0.0002, 0.0002}) {
      GripperModel gripper;
      gripper.suction.cup_radius_m = cup_radius;
      gripper.suction.seal_tolerance_m = s + delta;
      const SuctionEvaluator evaluator(g, gripper, AnnotateOptions());
      bool ok = false;
      const double score = evaluator.SealScore(p, -Eigen::Vector3d::UnitZ(), 1, &ok);
      EXPECT_EQ(ok, delta > 0) << "cup " << cup_radius << " tol " << s + delta;
      EXPECT_NEAR(score, 1 - s / (2 * (s + delta)), 0.01);
    }
  }
}

TEST(Suction, FlushAgainstAWallPlainCollidesWhereAvoidanceSucceeds) {
  // Box against the +x wall (inner face at x = 0.2). Plain: the housing reaches 55 mm along
  // x, so it hits the wall for x > 0.145; avoidance: the flat side is 20 mm from the cup axis,
  // so it works up to x = 0.18 (and the seal up to 0.19).
  TestScene scene;
  const double top = 0.05;
  scene.Add("box", MakeBox({0.1, 0.1, top}), 0.05, Translation(0.15, 0, top / 2));
  const SceneGeometry& g = scene.Build();
  const Labelled l = Label(g, TopDownView({0.15, 0, top + 0.6}, 320, 240, 600.0));
  const GripperModel gripper;
  const double housing_reach = gripper.housing.size_x_m / 2;
  const double flat = gripper.housing.flat_side_offset_m, margin = 0.002;
  const double wall_x = 0.2;
  int plain = 0, avoidance = 0, fail = 0, wrong = 0;
  for (int v = 0; v < l.surface.height; ++v) {
    for (int u = 0; u < l.surface.width; ++u) {
      if (l.surface.at(u, v).id != 1) continue;
      const Eigen::Vector3f p = l.surface.point_world[v * l.surface.width + u];
      if (std::abs(p.z() - top) > 1e-4 || std::abs(p.y()) > 0.03 || p.x() < 0.1 + 0.012) continue;
      const double x = p.x();
      const uint8_t s = l.view.labels_u8.at("suction").at(u, v);
      const uint8_t m = l.view.labels_u8.at("suction_mode").at(u, v);
      if (x < wall_x - housing_reach - margin) {
        ++plain;
        wrong += s != kLabelSuccess || m != kSuctionModePlain;
      } else if (x > wall_x - housing_reach + margin && x < wall_x - flat - margin) {
        ++avoidance;
        wrong += s != kLabelSuccess || m != kSuctionModeAvoidance;
      } else if (x > wall_x - flat + margin) {
        ++fail;
        wrong += s != kLabelFailure || m != kSuctionModeNone;
      }
    }
  }
  EXPECT_GT(plain, 500);
  EXPECT_GT(avoidance, 1000);
  EXPECT_GT(fail, 500);
  EXPECT_EQ(wrong, 0);
}

TEST(Suction, FailsWhateverTheSealOnlyWhereEvaluateFails) {
  // The refinement copies a collision cell's failure where FailsWhateverTheSeal proves it
  // for the pixel: it must never say so where Evaluate() finds a success, and it must prove
  // most of the failures by collision (a box against the wall, a tall one beside a low one).
  TestScene scene;
  scene.Add("wall_box", MakeBox({0.1, 0.1, 0.05}), 0.05, Translation(0.15, 0, 0.025));
  scene.Add("low", MakeBox({0.08, 0.08, 0.03}), 0.05, Translation(-0.05, 0, 0.015));
  scene.Add("tall", MakeBox({0.04, 0.08, 0.12}), 0.05, Translation(-0.115, 0, 0.06));
  const SceneGeometry& g = scene.Build();
  const AnnotateOptions options;
  const SuctionEvaluator evaluator(g, GripperModel(), options);
  SuctionEvaluator::Scratch scratch;
  int collisions = 0, proven = 0, successes = 0, wrong = 0;
  ForEachObjectPixel(
      g, options,
      [&](const Eigen::Vector3d& p, const Eigen::Vector3d& n, const RayHit& hit,
          const Eigen::Vector3d& reference) {
        const SuctionResult r = evaluator.Evaluate(p, n, hit.id, reference, &scratch);
        const bool fails = evaluator.FailsWhateverTheSeal(p, n, hit.id, reference, &scratch);
        successes += r.label == kLabelSuccess;
        wrong += fails && (r.label != kLabelFailure || r.mode != kSuctionModeNone);
        collisions += r.failure == SuctionFailure::kCollision;
        proven += fails && r.failure == SuctionFailure::kCollision;
      });
  EXPECT_GT(successes, 1000);
  EXPECT_GT(collisions, 300);
  EXPECT_EQ(wrong, 0);
  EXPECT_GT(proven, collisions * 9 / 10) << proven << " of " << collisions;
}

TEST(Suction, SealHintChangesTheOrderOfTheProbesNotTheScore) {
  // Pixel after pixel, the seal tries the spot that broke the previous one first: every
  // score and verdict must be those of the scan without a hint, over many seals that follow
  // a broken one (edges, a lying cylinder and a small sphere break them).
  TestScene scene;
  scene.Add("box", MakeBox({0.1, 0.1, 0.05}), 0.05, Translation(0.1, 0, 0.025));
  scene.Add("cylinder", MakeCylinder(0.025, 0.2), 0.1, LyingCylinderPose(-0.08, 0.0, 0.025, 0.2));
  scene.Add("sphere", MakeSphere(0.008), 0.01, Translation(0.1, 0.1, 0.008));
  const SceneGeometry& g = scene.Build();
  const AnnotateOptions options;
  const SuctionEvaluator evaluator(g, GripperModel(), options);
  SuctionEvaluator::SealHint hint;
  int seals = 0, broken = 0, hinted = 0, hinted_broken = 0, differ = 0;
  ForEachObjectPixel(g, options,
                     [&](const Eigen::Vector3d& p, const Eigen::Vector3d& n, const RayHit& hit,
                         const Eigen::Vector3d&) {
                       bool ok_plain = false, ok_hinted = false;
                       const double plain = evaluator.SealScore(p, -n, hit.id, &ok_plain);
                       const bool had_hint = hint.kind != SuctionEvaluator::SealHint::kNone;
                       const double with_hint =
                           evaluator.SealScore(p, -n, hit.id, &ok_hinted, &hint);
                       ++seals;
                       broken += plain == 0.0;
                       hinted += had_hint;
                       hinted_broken += had_hint && with_hint == 0.0;
                       differ += plain != with_hint || ok_plain != ok_hinted;
                     });
  EXPECT_EQ(differ, 0) << "of " << seals;
  EXPECT_GT(broken, 1000);
  EXPECT_GT(hinted, 1000);
  EXPECT_GT(hinted_broken, 500);
}

TEST(Suction, HeavyObjectFarFromItsCentreOfMassFailsOnWrench) {
  TestScene scene;
  const double top = 0.04;
  scene.Add("heavy", MakeBox({0.3, 0.08, top}), 1.0, Translation(0, -0.07, top / 2));
  scene.Add("light", MakeBox({0.3, 0.08, top}), 0.05, Translation(0, 0.07, top / 2));
  const SceneGeometry& g = scene.Build();
  const ViewRecord view = TopDownView({0, 0, top + 0.6}, 480, 360, 600.0);
  const Labelled l = Label(g, view);
  auto at = [&](const std::string& name, double x, double y) {
    const Eigen::Vector2i px = PixelOf(view, {x, y, top});
    return std::make_tuple(l.view.labels_u8.at(name).at(px.x(), px.y()),
                           l.view.scores.at("suction_seal").at(px.x(), px.y()),
                           l.view.scores.at("suction_wrench").at(px.x(), px.y()));
  };
  // 10 cm from the centre of mass: gravity torque 0.98 N m (heavy) vs 0.049 N m (light);
  // the cup's peel limit r (V - m g) is 0.090 N m (heavy) and 0.184 N m (light).
  const auto [heavy_far, heavy_far_seal, heavy_far_wrench] = at("suction", 0.1, -0.07);
  const auto [light_far, light_far_seal, light_far_wrench] = at("suction", 0.1, 0.07);
  const auto [heavy_com, heavy_com_seal, heavy_com_wrench] = at("suction", 0.0, -0.07);
  EXPECT_EQ(heavy_far, kLabelFailure);
  EXPECT_GE(heavy_far_seal, 0.5f);
  EXPECT_LT(heavy_far_wrench, 0.5f);
  EXPECT_EQ(light_far, kLabelSuccess);
  EXPECT_GE(light_far_wrench, 0.5f);
  EXPECT_EQ(heavy_com, kLabelSuccess);  // right above the centre of mass: pull only
  // Pull only: u = m g / (p pi r^2) = 9.81 / 18.85, score = 1 - u / 2.
  const GripperModel gripper;
  const double vacuum =
      gripper.suction.vacuum_pressure_pa * M_PI * std::pow(gripper.suction.cup_radius_m, 2);
  EXPECT_NEAR(heavy_com_wrench, 1 - 9.81 / vacuum / 2, 2e-3);
  (void)light_far_seal;
  (void)heavy_com_seal;
}

TEST(Suction, LabelsDoNotDependOnThreadsAndStrideSamplesMatch) {
  TestScene scene;
  scene.Add("box", MakeBox({0.1, 0.1, 0.05}), 0.05, Translation(0.15, 0, 0.025));
  scene.Add("cylinder", MakeCylinder(0.025, 0.2), 0.1, LyingCylinderPose(-0.05, 0.05, 0.025, 0.2));
  const SceneGeometry& g = scene.Build();
  const ViewRecord view = TopDownView({0, 0, 0.6}, 200, 150, 250.0);
  const Labelled one = Label(g, view, GripperModel(), 1);
  const Labelled two = Label(g, view, GripperModel(), 2);
  for (const char* name : {"suction", "suction_mode", "region"}) {
    EXPECT_EQ(one.view.labels_u8.at(name).data, two.view.labels_u8.at(name).data) << name;
  }
  EXPECT_EQ(one.view.scores.at("suction_seal").data, two.view.scores.at("suction_seal").data);
  AnnotateOptions refined;
  refined.refine_step = 3;
  const Labelled r = Label(g, view, GripperModel(), 2, refined);
  int objects = 0, differ = 0;
  for (size_t i = 0; i < r.surface.hits.size(); ++i) {
    objects += r.surface.hits[i].id == 1 || r.surface.hits[i].id == 2;
    differ += r.view.labels_u8.at("suction").data[i] != one.view.labels_u8.at("suction").data[i];
  }
  EXPECT_GT(objects, 1000);
  EXPECT_EQ(differ, 0) << "refinement changed " << differ << " of " << objects;
  AnnotateOptions strided;
  strided.stride = 3;
  const Labelled s = Label(g, view, GripperModel(), 2, strided);
  const Raster<uint8_t>& full = one.view.labels_u8.at("suction");
  const Raster<uint8_t>& coarse = s.view.labels_u8.at("suction");
  for (int v = 0; v < full.height; v += 3) {
    for (int u = 0; u < full.width; u += 3) ASSERT_EQ(full.at(u, v), coarse.at(u, v));
  }
}

TEST(Suction, RefinementProvesFailuresOfMixedReasonsPixelByPixel) {
  // Boxes against the wall and beside a tall one, a lying cylinder: cells whose corners fail
  // for different reasons (seal at the edges, collision by the walls, reach on the cylinder's
  // flanks). Their pixels' labels are the exact ones (refine_step 1); where a pixel's own
  // proof decides, its wrench score is computed there (exact) and its seal score is the
  // corners' bilinear one, on the side of 0.5 every corner is on.
  TestScene scene;
  scene.Add("wall_box", MakeBox({0.1, 0.1, 0.05}), 0.05, Translation(0.15, 0, 0.025));
  scene.Add("low", MakeBox({0.08, 0.08, 0.03}), 0.05, Translation(-0.05, 0, 0.015));
  scene.Add("tall", MakeBox({0.04, 0.08, 0.12}), 0.05, Translation(-0.115, 0, 0.06));
  scene.Add("cylinder", MakeCylinder(0.025, 0.2), 0.1, LyingCylinderPose(0.0, -0.12, 0.025, 0.2));
  scene.Add("ball", MakeSphere(0.04), 1.2, Translation(0.1, 0.1, 0.04));
  scene.Add("heavy", MakeBox({0.06, 0.06, 0.04}), 2.5, Translation(-0.02, 0.11, 0.02));
  const SceneGeometry& g = scene.Build();
  const ViewRecord view = TopDownView({0, -0.02, 0.6}, 480, 360, 450.0);
  AnnotateOptions exact_options;
  exact_options.refine_step = 1;
  const Labelled exact = Label(g, view, GripperModel(), 2, exact_options);
  const Labelled refined = Label(g, view);  // refine_step 2
  for (const char* name : {"suction", "suction_mode"}) {
    EXPECT_EQ(exact.view.labels_u8.at(name).data, refined.view.labels_u8.at(name).data) << name;
  }
  const Raster<float>& seal = refined.view.scores.at("suction_seal");
  const Raster<float>& wrench = refined.view.scores.at("suction_wrench");
  const Raster<float>& exact_seal = exact.view.scores.at("suction_seal");
  const Raster<float>& exact_wrench = exact.view.scores.at("suction_wrench");
  // Each lattice point's failure reason, from the evaluator itself.
  const AnnotateOptions options;
  const SuctionEvaluator evaluator(g, GripperModel(), options);
  SuctionEvaluator::Scratch scratch;
  const SurfaceMap& surface = refined.surface;
  const Eigen::Vector3d cam = view.world_from_cam.topRightCorner<3, 1>();
  auto reason = [&](int u, int v) {
    const RayHit& hit = surface.at(u, v);
    if (hit.id == kHitNone || hit.id > g.objects.size()) return -1;
    const Eigen::Vector3d p = surface.point_world[v * surface.width + u].cast<double>();
    const Eigen::Vector3d n = SurfaceNormalAt(g, options, hit, (p - cam).normalized());
    const SuctionResult r =
        evaluator.Evaluate(p, n, hit.id, surface.reference_approach_world, &scratch);
    return r.label == kLabelFailure ? static_cast<int>(r.failure) : -1;
  };
  int mixed = 0, interpolated = 0, inconsistent = 0;
  for (int v = 0; v + 2 < seal.height; ++v) {
    for (int u = 0; u + 2 < seal.width; ++u) {
      if ((u % 2 == 0 && v % 2 == 0) || surface.at(u, v).id == kHitNone ||
          surface.at(u, v).id > g.objects.size()) {
        continue;
      }
      const int u0 = u - u % 2, v0 = v - v % 2;
      const int r[4] = {reason(u0, v0), reason(u0 + 2, v0), reason(u0, v0 + 2),
                        reason(u0 + 2, v0 + 2)};
      if (*std::min_element(r, r + 4) < 0 ||
          *std::min_element(r, r + 4) == *std::max_element(r, r + 4)) {
        continue;  // not four failures of different reasons
      }
      ++mixed;
      if (seal.at(u, v) == exact_seal.at(u, v)) continue;  // evaluated exactly
      ++interpolated;
      inconsistent += refined.view.labels_u8.at("suction").at(u, v) != kLabelFailure;
      inconsistent += wrench.at(u, v) != exact_wrench.at(u, v);
      const bool holds = seal.at(u, v) >= 0.5f;
      for (int k = 0; k < 4; ++k) {
        const int cu = u0 + 2 * (k % 2), cv = v0 + 2 * (k / 2);
        inconsistent += (seal.at(cu, cv) >= 0.5f) != holds;
      }
    }
  }
  // Measured: 1,416 pixels in such cells, 321 of them proven and interpolated (0 before).
  EXPECT_GT(mixed, 300);
  EXPECT_GT(interpolated, 100);
  EXPECT_EQ(inconsistent, 0);
}

// ---- golden label maps of a small fixed scene (regenerate with scripts/regen-golden) ----

SceneRecord* GoldenScene(TestScene* scene) {
  scene->Add("box", MakeBox({0.12, 0.08, 0.03}), 0.08, Translation(-0.08, -0.06, 0.015));
  scene->Add("wall_box", MakeBox({0.08, 0.1, 0.06}), 0.3, Translation(0.16, 0.08, 0.03));
  scene->Add("sphere", MakeSphere(0.008), 0.01, Translation(0.05, -0.08, 0.008));
  scene->Add("cylinder", MakeCylinder(0.03, 0.18), 0.4, LyingCylinderPose(-0.05, 0.08, 0.03, 0.18));
  scene->Add("ball", MakeSphere(0.04), 1.2, Translation(0.08, -0.05, 0.04 + 0.0));
  return &scene->record();
}

void WritePgm(const std::string& path, const Raster<uint8_t>& image) {
  std::ofstream out(path, std::ios::binary);
  out << "P5\n" << image.width << " " << image.height << "\n255\n";
  out.write(reinterpret_cast<const char*>(image.data.data()), image.data.size());
  ASSERT_TRUE(out.good()) << path;
}

Raster<uint8_t> ReadPgm(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string magic;
  int w = 0, h = 0, maxval = 0;
  in >> magic >> w >> h >> maxval;
  in.get();
  Raster<uint8_t> image(w, h);
  in.read(reinterpret_cast<char*>(image.data.data()), image.data.size());
  if (magic != "P5" || !in) return Raster<uint8_t>();
  return image;
}

TEST(SuctionGolden, SmallSceneLabelMapsMatchTheGoldenFiles) {
  TestScene scene;
  GoldenScene(&scene);
  const SceneGeometry& g = scene.Build();
  // Tilted camera so that walls, floor and table all show.
  ViewRecord view = TopDownView({0.0, -0.25, 0.75}, 200, 150, 220.0);
  const Eigen::Matrix3d tilt = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()).toRotationMatrix();
  view.world_from_cam.topLeftCorner<3, 3>() = tilt * view.world_from_cam.topLeftCorner<3, 3>();
  const Labelled l = Label(g, view);
  const bool regen = std::getenv("BINGRASP_REGEN_GOLDEN") != nullptr;
  for (const char* name : {"suction", "suction_mode", "region"}) {
    const std::string path = SourceDir() + "/tests/golden/suction_small_scene_" + name + ".pgm";
    const Raster<uint8_t>& labels = l.view.labels_u8.at(name);
    if (regen) {
      WritePgm(path, labels);
      continue;
    }
    const Raster<uint8_t> golden = ReadPgm(path);
    ASSERT_FALSE(golden.empty()) << "missing or unreadable golden file " << path
                                 << " (scripts/regen-golden writes it)";
    ASSERT_EQ(golden.width, labels.width) << path;
    ASSERT_EQ(golden.height, labels.height) << path;
    int differing = 0;
    for (size_t i = 0; i < labels.data.size(); ++i) differing += labels.data[i] != golden.data[i];
    EXPECT_EQ(differing, 0) << name << ": " << differing << " pixels differ from " << path;
  }
  // The scene must exercise every class, or the golden file proves little.
  const Raster<uint8_t>& s = l.view.labels_u8.at("suction");
  const Raster<uint8_t>& m = l.view.labels_u8.at("suction_mode");
  EXPECT_GT(std::count(s.data.begin(), s.data.end(), kLabelSuccess), 100);
  EXPECT_GT(std::count(s.data.begin(), s.data.end(), kLabelFailure), 100);
  EXPECT_GT(std::count(m.data.begin(), m.data.end(), kSuctionModeAvoidance), 10);
}

// ---- gripper file ----

TEST(Gripper, WriteThenLoadRoundTripsEveryField) {
  GripperModel g;
  g.name = "test";
  g.suction.cup_radius_m = 0.015;
  g.suction.ring_points = 96;
  g.finger.grasp_depths_m = {0.004, 0.012};
  g.housing.flat_side_offset_m = 0.025;
  ConfigWriter writer;
  g.Write(&writer);
  const GripperModel back = GripperFromConfig(ConfigMap::LoadString(writer.Text(), "round-trip"));
  ConfigWriter again;
  back.Write(&again);
  EXPECT_EQ(writer.Text(), again.Text());
  EXPECT_EQ(back.suction.cup_radius_m, 0.015);
  EXPECT_EQ(back.suction.ring_points, 96);
  EXPECT_EQ(back.finger.grasp_depths_m, g.finger.grasp_depths_m);
}

TEST(Gripper, UnknownKeyAndOutOfRangeValueAreErrorsNamingTheKey) {
  try {
    GripperFromConfig(ConfigMap::LoadString("suction:\n  cup_radius: 0.01\n", "g.yaml"));
    FAIL() << "unknown key accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cup_radius"), std::string::npos) << e.what();
  }
  try {
    GripperFromConfig(ConfigMap::LoadString("suction:\n  cup_radius_m: -0.01\n", "g.yaml"));
    FAIL() << "negative radius accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cup_radius_m"), std::string::npos) << e.what();
  }
}

TEST(Gripper, SampleFilesLoadAndTheDefaultMatchesTheStructDefaults) {
  const GripperModel sample = LoadGripper(SourceDir() + "/samples/gripper.yaml");
  ConfigWriter a, b;
  sample.Write(&a);
  GripperModel().Write(&b);
  EXPECT_EQ(a.Text(), b.Text());
  const GripperModel big = LoadGripper(SourceDir() + "/samples/gripper-15mm-cup.yaml");
  EXPECT_DOUBLE_EQ(big.suction.cup_radius_m, 0.015);
}

}  // namespace
}  // namespace bingrasp
