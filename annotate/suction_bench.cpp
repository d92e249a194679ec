// bingrasp-bench-suction: ms per 640x480 view of suction (+ region) labelling for a
// 20-object bin, and labelled object pixels per second, against a baseline measured in the
// same run: the bare primary cast (CastPrimary) every labelling pass starts with.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>

#include "annotate/annotate.h"
#include "annotate/region.h"
#include "annotate/suction.h"
#include "annotate/test_scenes.h"
#include "formats/assets.h"
#include "formats/manifest.h"
#include "formats/primitives.h"
#include "formats/random.h"
#include "formats/scene_io.h"

namespace bingrasp {
namespace {

using testing_scenes::Pose;
using testing_scenes::TestScene;
using testing_scenes::TopDownView;

double NowMs() {
  return std::chrono::duration<double, std::milli>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// 20 boxes, cylinders and spheres in two loose layers, placed by a fixed seed (no physics:
// only the ray load matters here).
void Fill(TestScene* scene) {
  RandomStream rng(7, 0, "bench-suction");
  for (int i = 0; i < 20; ++i) {
    const int kind = i % 4;
    const double x = rng.Uniform(-0.15, 0.15), y = rng.Uniform(-0.1, 0.1);
    const double layer = (i < 10) ? 0.0 : 0.05;
    Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
    const double yaw = rng.Uniform(-3.14159, 3.14159);
    r = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const std::string name = "object_" + std::to_string(i);
    if (kind == 0 || kind == 3) {
      const Eigen::Vector3d size(rng.Uniform(0.04, 0.12), rng.Uniform(0.03, 0.08),
                                 rng.Uniform(0.02, 0.06));
      scene->Add(name, MakeBox(size), 0.2, Pose(r, {x, y, layer + size.z() / 2}));
    } else if (kind == 1) {
      const double radius = rng.Uniform(0.015, 0.035), length = rng.Uniform(0.06, 0.15);
      const Eigen::Matrix3d lie =
          r * Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
      const Eigen::Vector3d start =
          Eigen::Vector3d(x, y, layer + radius) - lie.col(2) * (length / 2);
      scene->Add(name, MakeCylinder(radius, length, 64), 0.15, Pose(lie, start));
    } else {
      const double radius = rng.Uniform(0.02, 0.04);
      scene->Add(name, MakeSphere(radius, 24, 48), 0.1, Pose(r, {x, y, layer + radius}));
    }
  }
}

// The view's image layers from exact geometry (grey Lambert shading for rgb), so the
// scene file is complete for ReadScene and --preview.
void FillImages(const SceneGeometry& geometry, ViewRecord* view) {
  const SurfaceMap surface = CastPrimary(geometry, view->intrinsics, view->world_from_cam,
                                         ApproachReference::kCameraAxis, 0);
  const int w = surface.width, h = surface.height;
  view->rgb = Raster<uint8_t>(w, h, 3, 0);
  view->depth = Raster<float>(w, h, 1, 0.0f);
  view->depth_gt = Raster<float>(w, h, 1, 0.0f);
  view->instance = Raster<uint16_t>(w, h, 1, 0);
  view->normals = Raster<float>(w, h, 3, 0.0f);
  view->material = Raster<uint8_t>(w, h, 1, kMaterialNone);
  const Eigen::Matrix4d cam_from_world = view->world_from_cam.inverse();
  const Eigen::Matrix3d cam_from_world_rot = cam_from_world.topLeftCorner<3, 3>();
  const Eigen::Vector3d light = Eigen::Vector3d(0.3, -0.4, 1.0).normalized();
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const RayHit& hit = surface.at(u, v);
      if (!hit.hit()) continue;
      const Eigen::Vector3d p = surface.point_world[static_cast<size_t>(v) * w + u].cast<double>();
      const double z = (cam_from_world * p.homogeneous()).z();
      view->depth_gt.at(u, v) = static_cast<float>(z);
      view->depth.at(u, v) = static_cast<float>(z);
      const Eigen::Vector3d n = hit.normal_world.cast<double>();
      const Eigen::Vector3d n_cam = cam_from_world_rot * n;
      for (int c = 0; c < 3; ++c) view->normals.at(u, v, c) = static_cast<float>(n_cam[c]);
      const bool object = hit.id <= geometry.objects.size();
      if (object) {
        view->instance.at(u, v) = static_cast<uint16_t>(hit.id);
        view->material.at(u, v) = static_cast<uint8_t>(geometry.objects[hit.id - 1].material);
      }
      const double shade = 0.25 + 0.75 * std::max(0.0, n.dot(light));
      const double tint[3] = {object ? 0.9 : 0.6, object ? 0.85 : 0.6, object ? 0.7 : 0.65};
      for (int c = 0; c < 3; ++c) {
        view->rgb.at(u, v, c) = static_cast<uint8_t>(std::min(255.0, 255.0 * shade * tint[c]));
      }
    }
  }
}

}  // namespace
}  // namespace bingrasp

int main(int argc, char** argv) {
  using namespace bingrasp;
  int threads = 2, repeats = 3, stride = 1;
  CLI::App app{"Suction labelling speed on a 20-object bin (640x480 view)."};
  app.add_option("--threads", threads, "worker threads (0 = all cores)");
  app.add_option("--repeats", repeats, "timed passes (the best is reported)");
  app.add_option("--stride", stride, "label every N-th pixel");
  GripperModel gripper;
  AnnotateOptions options;
  app.add_option("--ring-points", gripper.suction.ring_points, "lip ring samples");
  app.add_option("--inner-rings", gripper.suction.inner_rings, "inner rings (holes, bumps)");
  app.add_option("--refine-step", options.refine_step,
                 "lattice step of the refinement (1 = exact)");
  std::string objects_path, write_scene_path;
  app.add_option("--objects", objects_path,
                 "object manifest: bench on 20 of its objects instead of primitives");
  app.add_option("--write-scene", write_scene_path,
                 "also write the bench scene (unlabelled, 2 views) as an HDF5 scene file for "
                 "bingrasp-annotate (needs --objects)");
  CLI11_PARSE(app, argc, argv);

  TestScene scene;
  AssetLibrary library;
  if (!objects_path.empty()) {
    library = LoadAssets(LoadManifest(objects_path));
    testing_scenes::FillFromManifest(library, &scene);
  } else {
    Fill(&scene);
  }
  const SceneGeometry& geometry = scene.Build();
  if (!write_scene_path.empty()) {
    if (objects_path.empty()) {
      std::fprintf(stderr, "bingrasp-bench-suction: --write-scene needs --objects\n");
      return 2;
    }
    SceneRecord record = scene.record();
    record.manifest_path = std::filesystem::absolute(objects_path).string();
    record.generator_version = BingraspVersion();
    record.git_sha = BingraspGitSha();
    record.seed = 7;
    ViewRecord top = TopDownView({0.0, 0.0, 0.6}, 640, 480, 615.0);
    ViewRecord tilted = TopDownView({0.0, -0.3, 0.55}, 640, 480, 615.0);
    tilted.world_from_cam.topLeftCorner<3, 3>() =
        Eigen::AngleAxisd(0.45, Eigen::Vector3d::UnitX()).toRotationMatrix() *
        tilted.world_from_cam.topLeftCorner<3, 3>();
    for (ViewRecord* v : {&top, &tilted}) {
      FillImages(geometry, v);
      record.views.push_back(*v);
    }
    WriteScene(write_scene_path, record);
    std::printf("wrote %s (%zu objects, 2 views, no labels)\n", write_scene_path.c_str(),
                record.objects.size());
  }
  ViewRecord view =
      TopDownView({0.0, 0.0, 0.6}, 640, 480, 615.0);  // ~ D435 at 0.6 m: the bin fills the view
  options.labelers = {"suction", "region"};
  options.stride = stride;

  double best_cast = 1e300, best_label = 1e300;
  long long object_px = 0, success_px = 0;
  for (int k = 0; k < std::max(1, repeats); ++k) {
    const double t0 = NowMs();
    const SurfaceMap surface =
        CastPrimary(geometry, view.intrinsics, view.world_from_cam, options.approach, threads);
    const double t1 = NowMs();
    LabelSuction(geometry, gripper, options, surface, threads, &view);
    LabelRegion(geometry, options, surface, &view);
    const double t2 = NowMs();
    best_cast = std::min(best_cast, t1 - t0);
    best_label = std::min(best_label, t2 - t0);
    object_px = success_px = 0;
    for (size_t i = 0; i < surface.hits.size(); ++i) {
      const uint32_t id = surface.hits[i].id;
      object_px += id != kHitNone && id <= geometry.objects.size();
      success_px += view.labels_u8.at("suction").data[i] == kLabelSuccess;
    }
  }
  std::printf("scene: 20 objects, 640x480 view, %d threads, stride %d, refine step %d\n", threads,
              stride, options.refine_step);
  std::printf("baseline CastPrimary:      %8.1f ms/view\n", best_cast);
  std::printf("suction + region labels:   %8.1f ms/view (%.1fx the primary cast; target 200)\n",
              best_label, best_label / best_cast);
  std::printf("object pixels:             %8lld (%.1f%% success)\n", object_px,
              object_px > 0 ? 100.0 * success_px / object_px : 0.0);
  std::printf("labelled object pixels/s:  %8.3g\n", object_px / (best_label / 1000.0));
  if (options.refine_step > 1 && stride == 1) {
    AnnotateOptions exact = options;
    exact.refine_step = 1;
    ViewRecord reference = view;
    const SurfaceMap surface =
        CastPrimary(geometry, view.intrinsics, view.world_from_cam, options.approach, threads);
    const double t0 = NowMs();
    LabelSuction(geometry, gripper, exact, surface, threads, &reference);
    const double exact_ms = NowMs() - t0 + best_cast;
    long long differ = 0;
    const auto& a = view.labels_u8.at("suction").data;
    const auto& b = reference.labels_u8.at("suction").data;
    for (size_t i = 0; i < a.size(); ++i) differ += a[i] != b[i];
    std::printf(
        "exact (refine step 1):     %8.1f ms/view; refined labels differ at %lld px "
        "(%.3f%% of object pixels)\n",
        exact_ms, differ, object_px > 0 ? 100.0 * differ / object_px : 0.0);
  }
  return 0;
}
