// bingrasp-bench-physics: wall time to settle one scene on one core, for 10, 20 and 40
// objects, with convex hulls and with convex decompositions, and the share of scenes that
// settled; ratios against a single box dropped on the floor, measured in the same run.
// Sets: procedural hulls and decompositions, samples/objects.yaml and the YCB scans
// (tests/ycb-mini.yaml, run from the source folder). Penetration and gaps are measured on
// the render meshes after the render-mesh rest; "settled" includes their tolerance, "static"
// is the share whose Bullet bodies rested (through the undamped check when it is on), and
// "shift mm" the longest translation the render-mesh rest gave one object.
//   bingrasp-bench-physics [--scenes K] [--objects MANIFEST] [--only SET] [--counts N...]
//                          [--rss-loop N]
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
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
  double max_penetration_mm = 0;  // render meshes: objects, floor, walls
  double max_overlap_mm = 0;      // render meshes, object into object
  double max_float_mm = 0;        // render meshes, an object away from everything
  double static_share = 0;        // Bullet rested through the undamped check
  double removed = 0;
  double worst_scene_ms = 0;
  double max_shift_mm = 0;  // render-mesh rest: longest translation of one object
};

bool g_verbose = false;

Figures Run(const AssetLibrary& assets, const CollisionLibrary& lib, int count, int scenes,
            const PhysicsOptions& physics) {
  ObjectSamplingOptions objects;
  objects.count_min = objects.count_max = count;
  Figures f;
  double t0 = NowS(), c0 = CpuS();
  int settled = 0, rested = 0;
  for (int s = 0; s < scenes; ++s) {
    const double s0 = NowS();
    SettledScene scene = SimulateScene(assets, lib, BinOptions(), objects, physics, 1234, s);
    f.worst_scene_ms = std::max(f.worst_scene_ms, 1e3 * (NowS() - s0));
    settled += scene.physics.settled ? 1 : 0;
    rested += scene.static_rest ? 1 : 0;
    f.max_overlap_mm = std::max(f.max_overlap_mm, scene.contacts.max_overlap_m * 1e3);
    f.max_float_mm = std::max(f.max_float_mm, scene.physics.max_float_m * 1e3);
    f.max_shift_mm = std::max(f.max_shift_mm, scene.separation.max_shift_m * 1e3);
    if (g_verbose) {
      const MeshContacts& c = scene.contacts;
      auto name = [&](int i) { return i < 0 ? std::string("-") : scene.objects[i].name; };
      std::printf(
          "  scene %d: %s%s, %.2f s sim, %.0f ms; overlap %.2f floor %.2f wall %.2f mm "
          "(deepest %s %.2f), gap %.2f mm (%s); mesh rest moved %d by <= %.2f mm in %d passes\n",
          s, scene.physics.settled ? "settled" : "NOT settled",
          scene.static_rest ? "" : " (moving)", scene.physics.simulated_time_s, 1e3 * (NowS() - s0),
          1e3 * c.max_overlap_m, 1e3 * c.max_floor_m, 1e3 * c.max_wall_m,
          name(c.deepest_object).c_str(),
          c.deepest_object < 0 ? 0.0 : 1e3 * c.depth_m[c.deepest_object], 1e3 * c.max_float_m,
          name(c.widest_float_object).c_str(), scene.separation.moved_objects,
          1e3 * scene.separation.max_shift_m, scene.separation.passes);
    }
    f.sim_s += scene.physics.simulated_time_s / scenes;
    f.max_penetration_mm = std::max(f.max_penetration_mm, scene.physics.max_penetration_m * 1e3);
    f.removed += static_cast<double>(scene.physics.removed_objects) / scenes;
  }
  f.ms_per_scene = 1e3 * (NowS() - t0) / scenes;
  f.cpu_ms_per_scene = 1e3 * (CpuS() - c0) / scenes;
  f.settled_share = static_cast<double>(settled) / scenes;
  f.static_share = static_cast<double>(rested) / scenes;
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
  std::string only;
  app.add_option("--only", only, "measure one set: hulls, decomp, samples, ycb, manifest");
  std::vector<int> counts = {10, 20, 40};
  app.add_option("--counts", counts, "objects per scene (default 10 20 40)");
  std::string config_path;
  app.add_option("--config", config_path,
                 "physics options from this gen config (default: built-in)");
  app.add_flag("--verbose", g_verbose, "print every scene's figures");
  std::string cache_dir;
  app.add_option("--cache-dir", cache_dir, "keep decompositions here (default: a fresh folder)");
  CLI11_PARSE(app, argc, argv);

  PhysicsOptions physics;
  if (!config_path.empty()) {
    // Only the physics section: the rest of a gen config belongs to the pipeline layer.
    const ConfigMap root = ConfigMap::LoadFile(config_path);
    if (root.Has("physics")) physics = PhysicsOptions::FromConfig(root.GetMap("physics"));
  }
  // A fresh cache (decompositions are timed) unless --cache-dir keeps one across runs.
  const bool own_cache = cache_dir.empty();
  if (!own_cache) physics.cache_dir = cache_dir;
  if (own_cache)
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
  // The real workloads: the sample objects and the YCB scans of ../shared/data.
  for (const auto& [name, path] : std::vector<std::pair<std::string, std::string>>{
           {"samples", "samples/objects.yaml"}, {"ycb", "tests/ycb-mini.yaml"}}) {
    if (!only.empty() && only != name) continue;
    try {
      sets.push_back({name, LoadAssets(LoadManifest(path))});
    } catch (const std::exception& e) {
      std::printf("%-9s skipped: %s (run from the source folder; YCB scans in ../shared/data)\n",
                  name.c_str(), e.what());
    }
  }
  if (!manifest_path.empty()) {
    sets.push_back({"manifest", LoadAssets(LoadManifest(manifest_path))});
  }
  if (!only.empty()) {
    sets.erase(
        std::remove_if(sets.begin(), sets.end(), [&](const Set& set) { return set.name != only; }),
        sets.end());
  }
  // Penetration and gaps are measured on the render meshes (not Bullet's shapes).
  std::printf("%-9s %5s %9s %9s %9s %8s %8s %7s %8s %8s %8s %8s %7s %6s\n", "shapes", "objs",
              "wall ms", "worst ms", "cpu ms", "x base", "settled", "static", "sim s", "pen mm",
              "gap mm", "shift mm", "removed", "parts");
  AssetLibrary* rss_assets = nullptr;
  CollisionLibrary rss_lib;
  for (auto& set : sets) {
    double t0 = NowS();
    CollisionLibrary lib = CollisionLibrary::Build(set.assets, physics, 1);
    double build_s = NowS() - t0;
    double parts = 0;
    for (const auto& m : lib.models) parts += m.parts_in_object_m.size();
    parts /= lib.models.size();
    for (int count : counts) {
      Figures f = Run(set.assets, lib, count, scenes, physics);
      // Ratios of CPU time: the machine may be shared, wall time varies with its load.
      std::printf(
          "%-9s %5d %9.1f %9.1f %9.1f %8.1f %7.0f%% %6.0f%% %8.2f %8.2f %8.2f %8.2f %7.2f %6.1f\n",
          set.name.c_str(), count, f.ms_per_scene, f.worst_scene_ms, f.cpu_ms_per_scene,
          f.cpu_ms_per_scene / base.cpu_ms_per_scene, 100 * f.settled_share, 100 * f.static_share,
          f.sim_s, f.max_penetration_mm, f.max_float_mm, f.max_shift_mm, f.removed, parts);
      std::fflush(stdout);
    }
    std::printf("%-9s collision library built in %.2f s (%d decomposed)\n", set.name.c_str(),
                build_s, lib.num_decomposed);
    if (g_verbose) {
      // The proxies: shape kind, parts and vertices.
      for (size_t a = 0; a < lib.models.size(); ++a) {
        const CollisionModel& m = lib.models[a];
        size_t vertices = 0;
        for (const auto& part : m.parts_in_object_m) vertices += part.size();
        std::printf("  %-24s %-6s %2zu parts %5zu vertices, mesh %.2f mm outside\n",
                    set.assets.assets[a].spec.name.c_str(),
                    m.kind == CollisionShape::kHull ? "hull" : "decomp", m.parts_in_object_m.size(),
                    vertices, 1e3 * MeshOutsideProxyM(m, set.assets.assets[a].mesh));
      }
    }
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
  if (own_cache) std::filesystem::remove_all(physics.cache_dir, ec);
  return 0;
}

}  // namespace
}  // namespace bingrasp

int main(int argc, char** argv) { return bingrasp::Main(argc, argv); }
