// bingrasp-bench-physics: wall time to settle one scene on one core, for 10, 20 and 40
// objects, with convex hulls and with convex decompositions, and the share of scenes that
// settled; ratios against a single box dropped on the floor, measured in the same run.
//   bingrasp-bench-physics [--scenes K] [--objects MANIFEST] [--rss-loop N]
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>

#include "formats/cli.h"
#include "formats/config.h"
#include "formats/manifest.h"
#include "formats/primitives.h"
#include "gen/physics.h"
#include "testing/collision_fixtures.h"

namespace bingrasp {
namespace {

double NowS() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// CPU time of this thread: the machine may be shared, so wall time alone overstates cost.
double CpuS() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}


struct Figures {
  double ms_per_scene = 0;
  double cpu_ms_per_scene = 0;
  double settled_share = 0;
  double sim_s = 0;
  double max_penetration_mm = 0;
  double removed = 0;
};

Figures Run(const AssetLibrary& assets, const CollisionLibrary& lib, int count, int scenes,
            const PhysicsOptions& physics) {
  ObjectSamplingOptions objects;
  objects.count_min = objects.count_max = count;
  Figures f;
  double t0 = NowS(), c0 = CpuS();
  int settled = 0;
  for (int s = 0; s < scenes; ++s) {
    SettledScene scene = SimulateScene(assets, lib, BinOptions(), objects, physics, 1234, s);
    settled += scene.physics.settled ? 1 : 0;
    f.sim_s += scene.physics.simulated_time_s / scenes;
    f.max_penetration_mm = std::max(f.max_penetration_mm, scene.physics.max_penetration_m * 1e3);
    f.removed += static_cast<double>(scene.physics.removed_objects) / scenes;
  }
  f.ms_per_scene = 1e3 * (NowS() - t0) / scenes;
  f.cpu_ms_per_scene = 1e3 * (CpuS() - c0) / scenes;
  f.settled_share = static_cast<double>(settled) / scenes;
  return f;
}

AssetLibrary ForceShape(AssetLibrary lib, CollisionShape shape) {
  for (auto& a : lib.assets) a.spec.collision = shape;
  return lib;
}

int Main(int argc, char** argv) {
  CLI::App app{"bingrasp-bench-physics: settle time of one scene on one core"};
  int scenes = 5;
  int rss_loop = 0;
  std::string manifest_path;
  app.add_option("--scenes", scenes, "scenes per configuration (default 5)");
  app.add_option("--objects", manifest_path,
                 "also measure this manifest's objects with automatic shapes");
  app.add_option("--rss-loop", rss_loop, "then make N 20-object scenes and report RSS growth");
  CLI11_PARSE(app, argc, argv);

  PhysicsOptions physics;
  physics.cache_dir = (std::filesystem::temp_directory_path() /
                       ("bingrasp-bench-cache-" + std::to_string(getpid())))
                          .string();

  // Baseline: one box dropped onto the floor.
  AssetLibrary box;
  box.assets.push_back(MakeProceduralAsset("box", MakeBox({0.1, 0.07, 0.05}), 0.3));
  CollisionLibrary box_lib = CollisionLibrary::Build(box, physics, 1);
  Figures base = Run(box, box_lib, 1, scenes * 4, physics);
  std::printf("baseline: 1 box  %8.2f ms/scene wall, %.2f ms cpu  (%.2f s simulated)\n",
              base.ms_per_scene, base.cpu_ms_per_scene, base.sim_s);

  struct Set {
    std::string name;
    AssetLibrary assets;
  };
  std::vector<Set> sets;
  sets.push_back({"hulls", ForceShape(MixedProceduralAssets(), CollisionShape::kHull)});
  sets.push_back({"decomp", ForceShape(MixedProceduralAssets(), CollisionShape::kDecomposition)});
  if (!manifest_path.empty()) {
    sets.push_back({"manifest", LoadAssets(LoadManifest(manifest_path))});
  }
  std::printf("%-9s %5s %10s %9s %8s %8s %8s %9s %9s %7s\n", "shapes", "objs", "wall ms", "cpu ms",
              "x base", "settled", "sim s", "max pen", "removed", "parts");
  AssetLibrary* rss_assets = nullptr;
  CollisionLibrary rss_lib;
  for (auto& set : sets) {
    double t0 = NowS();
    CollisionLibrary lib = CollisionLibrary::Build(set.assets, physics, 1);
    double build_s = NowS() - t0;
    double parts = 0;
    for (const auto& m : lib.models) parts += m.parts_in_object_m.size();
    parts /= lib.models.size();
    for (int count : {10, 20, 40}) {
      Figures f = Run(set.assets, lib, count, scenes, physics);
      // Ratios of CPU time: the machine may be shared, wall time varies with its load.
      std::printf("%-9s %5d %10.1f %9.1f %8.1f %7.0f%% %8.2f %6.2f mm %9.2f %7.1f\n",
                  set.name.c_str(), count, f.ms_per_scene, f.cpu_ms_per_scene,
                  f.cpu_ms_per_scene / base.cpu_ms_per_scene, 100 * f.settled_share, f.sim_s,
                  f.max_penetration_mm, f.removed, parts);
    }
    std::printf("%-9s collision library built in %.2f s (%d decomposed)\n", set.name.c_str(),
                build_s, lib.num_decomposed);
    if (set.name == "decomp") {
      rss_assets = &set.assets;
      rss_lib = lib;
    }
  }
  if (rss_loop > 0 && rss_assets) {
    ObjectSamplingOptions objects;
    objects.count_min = objects.count_max = 20;
    double rss0 = 0;
    for (int s = 0; s < rss_loop; ++s) {
      SimulateScene(*rss_assets, rss_lib, BinOptions(), objects, physics, 99, s);
      if (s == 9) rss0 = ResidentMiB();
    }
    std::printf("RSS after 10 scenes %.1f MB, after %d scenes %.1f MB (growth %.2f MB)\n", rss0,
                rss_loop, ResidentMiB(), ResidentMiB() - rss0);
  }
  std::error_code ec;
  std::filesystem::remove_all(physics.cache_dir, ec);
  return 0;
}

}  // namespace
}  // namespace bingrasp

int main(int argc, char** argv) { return bingrasp::Main(argc, argv); }
