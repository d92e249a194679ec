// Benchmark of the finger labels: ms per 640 x 480 view (12 angles, all depths) for a
// 20-object scene built in code, against a bare primary-ray pass (CastPrimary) measured
// in the same run. Target (issue 6): <= 600 ms per view on 2 cores.
#include <CLI/CLI.hpp>
#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <string>
#include <vector>

#include "annotate/annotate.h"
#include "annotate/finger.h"
#include "annotate/test_scenes.h"
#include "formats/cli.h"
#include "formats/error.h"
#include "formats/mesh.h"
#include "formats/primitives.h"
#include "formats/random.h"

namespace bingrasp {
namespace {

using Clock = std::chrono::steady_clock;

double Ms(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// Writes a binary PPM of the first case: labels tinted (success green, failure red, push
// blue) under the preview's grasp lines, so a person can check the labels by eye.
void WritePreview(const ViewRecord& view, const std::string& path) {
  ViewRecord tinted = view;
  const int w = view.intrinsics.width, h = view.intrinsics.height;
  tinted.rgb = Raster<uint8_t>(w, h, 3, 0);
  const Raster<uint8_t>& label = view.labels_u8.at("finger");
  const Raster<uint8_t>& push = view.labels_u8.at("finger_push");
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      uint8_t rgb[3] = {60, 60, 60};
      if (label.at(u, v) == kLabelSuccess) rgb[0] = 0, rgb[1] = 140, rgb[2] = 0;
      if (label.at(u, v) == kLabelFailure) rgb[0] = 140, rgb[1] = 0, rgb[2] = 0;
      if (push.at(u, v) != 0) rgb[0] = 0, rgb[1] = 0, rgb[2] = 200;
      for (int c = 0; c < 3; ++c) tinted.rgb.at(u, v, c) = rgb[c];
    }
  }
  Raster<uint8_t> out;
  DrawFingerGraspPreview(tinted, 20, &out);
  FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) throw InputError("--preview-out: cannot write '" + path + "'");
  std::fprintf(f, "P6\n%d %d\n255\n", w, h);
  std::fwrite(out.data.data(), 1, out.data.size(), f);
  std::fclose(f);
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// 20 primitives (boxes, upright and lying cylinders, spheres) at seeded random places in
// the default bin; some overlap, which rays do not mind.
void BuildClutter(int objects, uint64_t seed, testing_scenes::TestScene* scene) {
  RandomStream rng(seed, 0, "finger bench clutter");
  for (int i = 0; i < objects; ++i) {
    const double x = rng.Uniform(-0.16, 0.16), y = rng.Uniform(-0.11, 0.11);
    const double yaw = rng.Uniform(-3.14159, 3.14159);
    const Eigen::Matrix3d r = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const std::string name = "object" + std::to_string(i);
    switch (rng.UniformInt(0, 3)) {
      case 0: {
        const Eigen::Vector3d size(rng.Uniform(0.03, 0.09), rng.Uniform(0.03, 0.14),
                                   rng.Uniform(0.02, 0.08));
        scene->Add(name, MakeBox(size, Eigen::Vector3d(0, 0, size.z() / 2)), 0.2,
                   testing_scenes::Pose(r, Eigen::Vector3d(x, y, 0)));
        break;
      }
      case 1:
        scene->Add(name, MakeCylinder(rng.Uniform(0.015, 0.04), rng.Uniform(0.03, 0.1)), 0.2,
                   testing_scenes::Pose(r, Eigen::Vector3d(x, y, 0)));
        break;
      case 2: {
        const double radius = rng.Uniform(0.015, 0.035), length = rng.Uniform(0.06, 0.15);
        const Eigen::Matrix4d lying = testing_scenes::LyingCylinderPose(0, 0, radius, length);
        scene->Add(name, MakeCylinder(radius, length), 0.2,
                   testing_scenes::Pose(r, Eigen::Vector3d(x, y, 0)) * lying);
        break;
      }
      default: {
        const double radius = rng.Uniform(0.02, 0.04);
        scene->Add(name, MakeSphere(radius), 0.2, testing_scenes::Translation(x, y, radius));
        break;
      }
    }
  }
}

// `objects` instances of the meshes (cycled), upright on the floor at seeded random places
// and yaws: real scanned shapes (16k triangles each for YCB) instead of primitives.
void BuildMeshClutter(const std::vector<std::string>& mesh_paths, int objects, uint64_t seed,
                      testing_scenes::TestScene* scene) {
  RandomStream rng(seed, 0, "finger bench meshes");
  std::vector<TriangleMesh> meshes;
  MeshLoadOptions load;
  load.load_textures = false;
  for (const std::string& path : mesh_paths) meshes.push_back(LoadMesh(path, load));
  for (int i = 0; i < objects; ++i) {
    const TriangleMesh& mesh = meshes[i % meshes.size()];
    const double x = rng.Uniform(-0.15, 0.15), y = rng.Uniform(-0.1, 0.1);
    const double yaw = rng.Uniform(-3.14159, 3.14159);
    const Eigen::Matrix3d r = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const double z = -mesh.bbox_min_m().z();
    scene->Add("mesh" + std::to_string(i), mesh, 0.2,
               testing_scenes::Pose(r, Eigen::Vector3d(x, y, z)));
  }
}

int Run(int argc, char** argv) {
  CLI::App app{"bingrasp-bench-finger: ms per view of the finger labels"};
  int threads = 2, repeats = 5, objects = 20;
  double cell_m = FingerLabelOptions().cell_m;
  double level_quantum_m = FingerLabelOptions().level_quantum_m;
  int refine_step = FingerLabelOptions().refine_step;
  app.add_option("--threads", threads, "worker threads (default 2)");
  app.add_option("--repeats", repeats, "timed runs per case (median reported)");
  app.add_option("--objects", objects, "objects in the scene");
  app.add_option("--cell-m", cell_m, "height-map cell (m)");
  app.add_option("--level-quantum-m", level_quantum_m, "tip level quantum (m)");
  app.add_option("--refine-step", refine_step, "lattice step of the refinement (1 = exact)");
  std::string preview_out;
  app.add_option("--preview-out", preview_out, "write a PPM of the first case's labels");
  std::vector<std::string> mesh_paths;
  app.add_option("--mesh", mesh_paths,
                 "mesh files (metres) to scatter instead of primitives, e.g. "
                 "../shared/data/meshes/ycb-mini/*/textured.obj");
  CLI11_PARSE(app, argc, argv);

  testing_scenes::TestScene scene;
  if (mesh_paths.empty()) {
    BuildClutter(objects, 7, &scene);
  } else {
    BuildMeshClutter(mesh_paths, objects, 7, &scene);
  }
  const SceneGeometry& geometry = scene.Build();
  GripperModel gripper;
  FingerLabelOptions finger_options;
  finger_options.cell_m = cell_m;
  finger_options.level_quantum_m = level_quantum_m;
  finger_options.refine_step = refine_step;

  struct Case {
    const char* name;
    ApproachReference approach;
    double tilt_rad;
  };
  const Case cases[] = {{"camera axis, straight down", ApproachReference::kCameraAxis, 0.0},
                        {"camera axis, tilted 20 deg", ApproachReference::kCameraAxis, 0.35},
                        {"world down, tilted 20 deg", ApproachReference::kWorldDown, 0.35}};
  std::printf("finger labels, %d objects (%s), 640x480, %d threads, cell %.2f mm, %d repeats\n",
              objects, mesh_paths.empty() ? "primitives" : "meshes", threads, cell_m * 1000,
              repeats);
  for (const Case& c : cases) {
    ViewRecord view = testing_scenes::TopDownView(Eigen::Vector3d(0, 0, 0.7), 640, 480, 600.0);
    const Eigen::Matrix3d tilt =
        Eigen::AngleAxisd(c.tilt_rad, Eigen::Vector3d::UnitX()).toRotationMatrix();
    const Eigen::Vector3d eye = view.world_from_cam.topRightCorner<3, 1>();
    view.world_from_cam.topLeftCorner<3, 3>() = tilt * view.world_from_cam.topLeftCorner<3, 3>();
    view.world_from_cam.topRightCorner<3, 1>() = tilt * eye;
    AnnotateOptions options;
    options.approach = c.approach;
    std::vector<double> primary_ms, finger_ms, finger_cpu_ms;
    FingerLabelStats stats;
    SurfaceMap surface;
    for (int r = 0; r < repeats; ++r) {
      auto t0 = Clock::now();
      surface = CastPrimary(geometry, view.intrinsics, view.world_from_cam, c.approach, threads);
      primary_ms.push_back(Ms(t0));
      stats = FingerLabelStats();
      t0 = Clock::now();
      const std::clock_t c0 = std::clock();
      LabelFinger(geometry, gripper, options, finger_options, surface, threads, &view, &stats);
      finger_cpu_ms.push_back(1000.0 * (std::clock() - c0) / CLOCKS_PER_SEC);
      finger_ms.push_back(Ms(t0));
    }
    int object_px = 0, success_px = 0, push_px = 0;
    const Raster<uint8_t>& label = view.labels_u8.at("finger");
    for (size_t i = 0; i < label.data.size(); ++i) {
      object_px += label.data[i] != kLabelBackground;
      success_px += label.data[i] == kLabelSuccess;
      push_px += view.labels_u8.at("finger_push").data[i];
    }
    if (!preview_out.empty() && &c == &cases[0]) {
      // depth_gt for the preview's line lengths, from the primary hits.
      view.depth_gt = Raster<float>(surface.width, surface.height, 1, 0.0f);
      view.instance = Raster<uint16_t>(surface.width, surface.height, 1, 0);
      const Eigen::Matrix4d cam_from_world = view.world_from_cam.inverse();
      for (int v = 0; v < surface.height; ++v) {
        for (int u = 0; u < surface.width; ++u) {
          const RayHit& hit = surface.at(u, v);
          if (!hit.hit()) continue;
          const size_t i = static_cast<size_t>(v) * surface.width + u;
          const Eigen::Vector3d p = surface.point_world[i].cast<double>();
          view.depth_gt.at(u, v) = static_cast<float>((cam_from_world * p.homogeneous()).z());
          if (hit.id <= geometry.objects.size()) view.instance.at(u, v) = hit.id;
        }
      }
      WritePreview(view, preview_out);
    }
    const double p = Median(primary_ms), f = Median(finger_ms);
    std::printf("\n%s\n", c.name);
    std::printf("  primary rays (baseline)   %8.1f ms/view\n", p);
    std::printf(
        "  finger labels             %8.1f ms/view   (%.1f x baseline; CPU %.1f ms, all "
        "threads)\n",
        f, f / p, Median(finger_cpu_ms));
    std::printf("  object px %d, success px %d, push px %d\n", object_px, success_px, push_px);
    std::printf(
        "  height map %.1f ms (%lld rays); rotate+filter %.1f ms, evaluate %.1f ms "
        "(thread-summed)\n",
        stats.height_map_ms, static_cast<long long>(stats.height_map_rays), stats.rotate_filter_ms,
        stats.evaluate_ms);
    std::printf(
        "  candidates %lld evaluated, %lld copied from the lattice (refine_step %d); clearance "
        "passed %lld, exact checks %lld (%lld rays; %lld failed on a contact normal), cache hits "
        "%lld; exact sweeps: clearance %lld, closing %lld\n",
        static_cast<long long>(stats.candidates), static_cast<long long>(stats.lattice_copies),
        finger_options.refine_step, static_cast<long long>(stats.clearance_passed),
        static_cast<long long>(stats.exact_checks), static_cast<long long>(stats.exact_rays),
        static_cast<long long>(stats.exact_normal_fails), static_cast<long long>(stats.cache_hits),
        static_cast<long long>(stats.clearance_sweeps),
        static_cast<long long>(stats.closing_sweeps));
    std::printf(
        "  push pass: %.1f of %.1f ms (%.0f %%), %lld of its %lld candidates with no wall under "
        "the reach, %lld exact checks\n",
        stats.push_ms, stats.total_ms,
        stats.total_ms > 0 ? 100.0 * stats.push_ms / stats.total_ms : 0.0,
        static_cast<long long>(stats.push_no_wall), static_cast<long long>(stats.push_candidates),
        static_cast<long long>(stats.push_exact_checks));
  }
  return 0;
}

}  // namespace
}  // namespace bingrasp

int main(int argc, char** argv) {
  return bingrasp::RunTool("bingrasp-bench-finger", [&] { return bingrasp::Run(argc, argv); });
}
