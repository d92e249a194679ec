// bingrasp-bench-pipeline: labelled views per second of bingrasp-gen end to end (the default
// config: 640x480, 8 views per scene, suction with region, finger with push; previews off),
// on the sample objects and on the YCB scans of ../shared/data, with the per-stage split and
// two baselines measured in the same run:
//   end to end  RunScenes, exactly what `bingrasp-gen --scenes N --jobs J` does (locks, HDF5
//               files, dataset.json), J workers; stage times summed over the workers;
//   (b)         the sum of the stages run alone, one after the other on one core (physics,
//               render, labels, write of the same scenes): the rate J cores would reach if
//               no core ever idled, and end to end / (b), the pipeline's efficiency; the
//               scenes are also written at deflate levels 0, 1, 4, 6 (time and size);
//   (a)         the bare Embree packet pass per view (gen/bare_embree.h) on the same scenes
//               and cameras: the floor the renderer is compared to, with its depth checked
//               against ours.
// Prints views/s, CPU-ms per view per stage, and the hours 100,000 views take on this machine.
// Usage: bingrasp-bench-pipeline [--scenes N] [--jobs J] [--case samples|ycb]...
//                                [--set KEY=VALUE]...   (config overrides, as bingrasp-gen's)
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "formats/cli.h"
#include "formats/error.h"
#include "formats/scene_io.h"
#include "gen/bare_embree.h"
#include "pipeline/pipeline.h"

namespace bingrasp {
namespace {

namespace fs = std::filesystem;

double NowS() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

struct Case {
  std::string name;
  std::string manifest;  // object manifest
};

double StageSumS(const StageTimes& t) {
  return t.physics_s + t.geometry_s + t.render_s + t.noise_s + t.labels_s + t.write_s;
}

// Milliseconds per view of each per-scene stage in `t` (physics and the scene BVH are per
// scene, spread over its views).
void PrintStages(const char* label, const StageTimes& t, double views) {
  const double k = 1e3 / views;
  std::printf(
      "  %s ms/view: physics %.1f, scene BVH %.1f, render %.1f, sensor %.1f, labels %.1f, "
      "write %.1f = %.1f\n",
      label, k * t.physics_s, k * t.geometry_s, k * t.render_s, k * t.noise_s, k * t.labels_s,
      k * t.write_s, k * StageSumS(t));
  std::printf("    labels by labeler:");
  for (const auto& [name, s] : t.labeler_s) std::printf(" %s %.1f", name.c_str(), k * s);
  std::printf(" ms/view\n");
}

int RunCase(const Case& c, int scenes, int jobs, const std::vector<std::string>& sets,
            const fs::path& tmp) {
  GenCommand command;
  command.sets = sets;
  command.objects_path = c.manifest;
  command.out_dir = (tmp / c.name).string();
  command.scenes = scenes;
  command.jobs = jobs;
  command.quiet = true;
  GenContext context;
  SceneRange range;
  StageTimes setup;
  LoadGenContext(command, &context, &range, &setup);
  const int views_per_scene = context.config.camera.views;
  std::printf("== %s (%s, %zu objects): %d scenes x %d views, %dx%d, %d worker(s)\n",
              c.name.c_str(), c.manifest.c_str(), context.assets.assets.size(), scenes,
              views_per_scene, context.config.camera.width_px, context.config.camera.height_px,
              jobs);
  for (const std::string& set : sets) std::printf("  config override: %s\n", set.c_str());
  std::printf(
      "  setup (once per run): load %.2f s, collision models %.2f s, raycast meshes %.2f s\n",
      setup.load_s, setup.collision_s, setup.geometry_s);

  // End to end: what bingrasp-gen does.
  StageTimes e2e;
  const double t0 = NowS();
  RunScenes(command, context, range, &e2e, t0);
  const double wall_s = NowS() - t0;
  const double views = static_cast<double>(scenes) * views_per_scene;
  const double rate = views / wall_s;
  std::printf("  end to end: %.2f views/s (%.0f views in %.1f s); 100,000 views: %.1f h\n", rate,
              views, wall_s, 1e5 / rate / 3600.0);
  // Each worker's wall time in each stage (a scene's stages may use spare cores too).
  PrintStages("end to end, worker time summed over workers,", e2e, views);

  // (b) and (a): the same scenes again, each stage alone on one core.
  const int alone_scenes = scenes;
  context.threads_per_scene = 1;
  StageTimes alone;
  double bare_ms = 0.0, agree = 0.0, compared = 0.0;
  int bare_views = 0;
  SceneWriteOptions write_options;
  write_options.deflate_level = context.config.dataset.deflate_level;
  write_options.compression_threads = 1;
  // The same scenes written at other deflate levels: time on one core and size.
  const std::vector<int> levels = {0, 1, 4, 6};
  std::vector<double> level_s(levels.size(), 0.0), level_bytes(levels.size(), 0.0);
  const std::vector<int64_t> indices = range.Indices();
  for (int s = 0; s < alone_scenes; ++s) {
    const int64_t index = indices[static_cast<size_t>(s)];
    const SceneRecord scene = ProcessScene(context, index, &alone);
    const std::string path = (tmp / (c.name + "-alone.h5")).string();
    double w0 = NowS();
    WriteScene(path, scene, write_options);
    alone.write_s += NowS() - w0;
    for (size_t l = 0; l < levels.size(); ++l) {
      SceneWriteOptions o = write_options;
      o.deflate_level = levels[l];
      w0 = NowS();
      WriteScene(path, scene, o);
      level_s[l] += NowS() - w0;
      level_bytes[l] += static_cast<double>(fs::file_size(path));
    }
    // (a) on the same meshes and cameras.
    const std::unique_ptr<SceneGeometry> geometry =
        BuildSceneGeometry(*context.device, context.assets, context.raycast_meshes, scene,
                           MatchSceneObjects(scene.objects, context.assets, path));
    const BareEmbree bare(*geometry);
    std::vector<float> depth;
    for (const ViewRecord& view : scene.views) {
      const ViewPose pose{view.intrinsics, view.world_from_cam};
      bare.Depth(pose, 1, &depth);  // warm
      w0 = NowS();
      bare.Depth(pose, 1, &depth);
      bare_ms += 1e3 * (NowS() - w0);
      ++bare_views;
      for (size_t i = 0; i < depth.size(); ++i) {
        agree += std::abs(depth[i] - view.depth_gt.data[i]) <= 1e-3f ? 1.0 : 0.0;
      }
      compared += static_cast<double>(depth.size());
    }
  }
  const double alone_views = static_cast<double>(alone_scenes) * views_per_scene;
  PrintStages("(b) stages alone, 1 core, CPU", alone, alone_views);
  const double ideal = jobs * alone_views / StageSumS(alone);
  std::printf("  (b) %d cores with no idle time: %.2f views/s; end to end / (b) = %.2f\n", jobs,
              ideal, rate / ideal);
  std::printf("  write per view by deflate level (1 core):");
  for (size_t l = 0; l < levels.size(); ++l) {
    std::printf("%s level %d %.1f ms %.2f MB", l ? ";" : "", levels[l],
                1e3 * level_s[l] / alone_views, level_bytes[l] / 1e6 / alone_views);
  }
  std::printf("\n");
  const double bare_per_view = bare_ms / std::max(1, bare_views);
  const double render_per_view = 1e3 * alone.render_s / alone_views;
  std::printf(
      "  (a) bare Embree packet pass, 1 core: %.2f ms/view (depth within 1 mm of ours on %.3f %% "
      "of pixels); our render / (a) = %.1f, labels / (a) = %.1f\n",
      bare_per_view, 100.0 * agree / std::max(1.0, compared), render_per_view / bare_per_view,
      1e3 * alone.labels_s / alone_views / bare_per_view);
  std::printf("  RSS at the end: %.0f MiB\n", ResidentMiB());
  return 0;
}

// A whole number in [1, 4096] from option `name`'s value, or false (with a message).
bool ParseCount(const char* name, const char* text, int* out) {
  char* end = nullptr;
  const long value = std::strtol(text, &end, 10);
  if (end == text || *end != '\0' || value < 1 || value > 4096) {
    std::fprintf(stderr, "bingrasp-bench-pipeline: %s '%s': expected a whole number in [1, 4096]\n",
                 name, text);
    return false;
  }
  *out = static_cast<int>(value);
  return true;
}

int Main(int argc, char** argv) {
  int scenes = 4, jobs = 2;
  std::vector<std::string> cases, sets;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--scenes" && i + 1 < argc) {
      if (!ParseCount("--scenes", argv[++i], &scenes)) return 2;
    } else if (a == "--jobs" && i + 1 < argc) {
      if (!ParseCount("--jobs", argv[++i], &jobs)) return 2;
    } else if (a == "--case" && i + 1 < argc) {
      cases.push_back(argv[++i]);
    } else if (a == "--set" && i + 1 < argc) {
      sets.push_back(argv[++i]);
    } else {
      std::fprintf(stderr,
                   "usage: bingrasp-bench-pipeline [--scenes N] [--jobs J] [--case samples|ycb]... "
                   "[--set KEY=VALUE]...\n");
      return 2;
    }
  }
  if (cases.empty()) cases = {"samples", "ycb"};
  KeepFreedRasterMemory();  // as bingrasp-gen does
  const fs::path root = fs::path(DefaultSamplePath("objects.yaml")).parent_path().parent_path();
  const fs::path tmp =
      fs::temp_directory_path() / ("bingrasp-bench-pipeline-" + std::to_string(getpid()));
  fs::create_directories(tmp);
  int code = 0;
  for (const std::string& name : cases) {
    Case c{name, ""};
    if (name == "samples") {
      c.manifest = (root / "samples/objects.yaml").string();
    } else if (name == "ycb") {
      c.manifest = (root / "tests/ycb-mini.yaml").string();
      if (!fs::exists(root / "../shared/data/meshes/ycb-mini")) {
        std::printf("== ycb: SKIPPED: ../shared/data/meshes/ycb-mini is missing\n");
        continue;
      }
    } else {
      std::fprintf(stderr, "bingrasp-bench-pipeline: --case %s: expected samples or ycb\n",
                   name.c_str());
      code = 2;
      break;
    }
    try {
      RunCase(c, scenes, jobs, sets, tmp);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "bingrasp-bench-pipeline: %s: %s\n", name.c_str(), e.what());
      code = 1;
    }
  }
  std::error_code ec;
  fs::remove_all(tmp, ec);
  return code;
}

}  // namespace
}  // namespace bingrasp

int main(int argc, char** argv) { return bingrasp::Main(argc, argv); }
