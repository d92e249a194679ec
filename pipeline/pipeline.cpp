// bingrasp-gen's pipeline (see pipeline.h).
#include "pipeline/pipeline.h"

#include <malloc.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>
#include <vector>

#include "annotate/label_preview.h"
#include "formats/cli.h"
#include "formats/dataset.h"
#include "formats/error.h"
#include "formats/image_io.h"
#include "formats/manifest.h"
#include "formats/mesh.h"
#include "formats/options.h"
#include "formats/scene_io.h"

namespace bingrasp {

namespace fs = std::filesystem;

namespace {
// Depth preview colour range: the cameras sit 0.45-0.75 m above the bin floor.
constexpr double kPreviewNearM = 0.3;
constexpr double kPreviewFarM = 0.9;

double NowS() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
}  // namespace

void GenOptions::Declare(OptionTable* t) {
  // scenes, first_scene and jobs say which scenes a run makes, not what a scene is: run-level,
  // so scene i is byte-identical from a full run, a shard or a resumed run.
  t->Add("scenes", &scenes, "scenes to make (--scenes overrides)").Range(0, 1e9).RunLevel();
  t->Add("seed", &seed,
         "dataset seed, 0..2^64-1 (--seed overrides); the same seed gives the same bytes");
  t->Add("first_scene", &first_scene, "index of the first scene (shards of one dataset)")
      .Range(0, 1e12)
      .RunLevel();
  t->Add("jobs", &jobs, "worker threads, 0 = all cores (--jobs overrides)")
      .Range(0, 4096)
      .RunLevel();
  t->Add("deflate_level", &deflate_level, "HDF5 image compression").Range(0, 9);
}

GenOptions GenOptions::FromConfig(const ConfigMap& c) { return ReadOptions<GenOptions>(c); }
void GenOptions::Write(ConfigWriter* w) const { WriteOptions(*this, w); }
void GenOptions::Check() const { CheckOptions(*this, "dataset"); }

GenConfig GenConfig::FromConfig(const ConfigMap& root) {
  GenConfig config;
  if (root.Has("dataset")) config.dataset = GenOptions::FromConfig(root.GetMap("dataset"));
  if (root.Has("bin")) config.bin = BinOptions::FromConfig(root.GetMap("bin"));
  if (root.Has("objects"))
    config.objects = ObjectSamplingOptions::FromConfig(root.GetMap("objects"));
  if (root.Has("physics")) config.physics = PhysicsOptions::FromConfig(root.GetMap("physics"));
  if (root.Has("camera")) config.camera = CameraOptions::FromConfig(root.GetMap("camera"));
  if (root.Has("render")) config.render = RenderOptions::FromConfig(root.GetMap("render"));
  if (root.Has("sensor")) config.sensor = SensorOptions::FromConfig(root.GetMap("sensor"));
  if (root.Has("annotate")) config.annotate = root.GetMap("annotate");
  const std::vector<std::string> sections = {"dataset", "bin",    "objects", "physics",
                                             "camera",  "render", "sensor",  "annotate"};
  for (const auto& key : root.Keys()) {
    if (std::find(sections.begin(), sections.end(), key) != sections.end()) continue;
    root.Fail(key,
              "unknown section (expected dataset, bin, objects, physics, camera, render, "
              "sensor or annotate)");
  }
  return config;
}

std::string GenConfig::Help() {
  return "dataset:\n" + OptionsHelp<GenOptions>(2) + "bin:\n" + OptionsHelp<BinOptions>(2) +
         "objects:\n" + OptionsHelp<ObjectSamplingOptions>(2) + "physics:\n" +
         OptionsHelp<PhysicsOptions>(2) + "camera:\n" + OptionsHelp<CameraOptions>(2) +
         "render:\n" + OptionsHelp<RenderOptions>(2) + "sensor:\n" + SensorOptions::Help(2);
}

void GenConfig::Check() const {
  dataset.Check();
  bin.Check();
  objects.Check();
  physics.Check();
  camera.Check();
  render.Check();
  sensor.Check();
}

namespace {
// Writes `options` as the mapping `name:` of a resolved config.
template <typename Options>
void WriteSection(ConfigWriter* w, const std::string& name, const Options& options) {
  w->BeginMap(name);
  options.Write(w);
  w->EndMap();
}
}  // namespace

std::string GenConfig::ResolvedYaml() const {
  ConfigWriter w;
  WriteSection(&w, "dataset", dataset);
  WriteSection(&w, "bin", bin);
  WriteSection(&w, "objects", objects);
  WriteSection(&w, "physics", physics);
  WriteSection(&w, "camera", camera);
  WriteSection(&w, "render", render);
  WriteSection(&w, "sensor", sensor);
  return w.Text();
}

int GenContext::ThreadsNow() const {
  if (idle_workers == nullptr) return threads_per_scene;
  return std::max(1, std::min(threads_per_scene, 1 + idle_workers->load()));
}

void StageTimes::Add(const StageTimes& o) {
  physics_s += o.physics_s;
  geometry_s += o.geometry_s;
  render_s += o.render_s;
  noise_s += o.noise_s;
  labels_s += o.labels_s;
  for (const auto& [name, s] : o.labeler_s) labeler_s[name] += s;
  write_s += o.write_s;
  preview_s += o.preview_s;
}

void WriteScenePreviews(const SceneRecord& scene, const std::string& prefix,
                        const GripperModel* gripper) {
  for (size_t k = 0; k < scene.views.size(); ++k) {
    const ViewRecord& view = scene.views[k];
    char name[32];
    std::snprintf(name, sizeof(name), "_view%02zu_", k);
    WritePngRgb(prefix + name + "rgb.png", view.rgb);
    WritePngDepthPreview(prefix + name + "depth.png", view.depth, kPreviewNearM, kPreviewFarM);
    WritePngInstance(prefix + name + "instance.png", view.instance);
  }
  if (gripper) WriteSceneLabelPreviews(scene, *gripper, prefix);
}

SceneRecord ProcessScene(const GenContext& context, int64_t scene_index, StageTimes* times) {
  const GenConfig& config = context.config;
  SceneRecord scene;
  scene.generator_version = BingraspVersion();
  scene.git_sha = BingraspGitSha();
  scene.seed = config.dataset.seed;
  scene.scene_index = scene_index;
  scene.config_yaml = context.config_yaml;
  scene.manifest_path = fs::path(context.manifest_path).filename().string();
  scene.manifest_sha256 = context.manifest_sha256;

  double t0 = NowS();
  SettledScene settled =
      SimulateScene(context.assets, context.collision, config.bin, config.objects, config.physics,
                    config.dataset.seed, scene_index);
  scene.objects = std::move(settled.objects);
  scene.bin = settled.bin;
  scene.physics = settled.physics;
  if (scene.objects.empty() && scene.physics.spawned_objects > 0) {
    // An empty bin is not what was asked for: the scene fails (recorded, retried by --resume).
    char what[320];
    std::snprintf(what, sizeof(what),
                  "none of the %d objects dropped stayed in the bin (inner %.3f x %.3f m, walls "
                  "%.3f m): each ended outside it or on a wall top. Check bin.inner_size_x_m, "
                  "bin.inner_size_y_m and bin.wall_height_m against the objects' sizes "
                  "(objects.scale_jitter)",
                  scene.physics.spawned_objects, scene.bin.inner_size_m.x(),
                  scene.bin.inner_size_m.y(), scene.bin.inner_size_m.z());
    throw WorkError(what);
  }
  StageTimes local;
  local.physics_s = NowS() - t0;

  if (config.camera.views > 0) {
    t0 = NowS();
    std::unique_ptr<SceneGeometry> geometry = BuildSceneGeometry(
        *context.device, context.assets, context.raycast_meshes, scene, settled.asset_of_object);
    const RenderAppearance appearance =
        SampleAppearance(*geometry, config.render, config.dataset.seed, scene_index);
    const std::vector<ViewPose> poses =
        SampleViews(config.camera, scene.bin, config.dataset.seed, scene_index);
    local.geometry_s = NowS() - t0;
    RenderTimings render_ms;
    scene.views.resize(poses.size());
    // Kept for the labeler only: one primary cast per view serves render and labels.
    std::vector<PrimaryCast> primaries(context.labels ? poses.size() : 0);
    for (size_t k = 0; k < poses.size(); ++k) {
      RenderView(*geometry, appearance, poses[k], config.render, config.sensor, config.dataset.seed,
                 scene_index, static_cast<int>(k), context.ThreadsNow(), &scene.views[k],
                 &render_ms, context.labels ? &primaries[k] : nullptr);
    }
    local.render_s = 1e-3 * (render_ms.raycast_ms + render_ms.shading_ms + render_ms.post_ms);
    local.noise_s = 1e-3 * render_ms.sensor_ms;
    if (context.labels) {
      t0 = NowS();
      AnnotateScene(
          *geometry, context.labels->gripper, context.labels->options,
          [&context] { return context.ThreadsNow(); }, &scene, &primaries, &local.labeler_s);
      local.labels_s = NowS() - t0;
    }
  }
  if (times) times->Add(local);
  return scene;
}

void LoadGenContext(const GenCommand& command, GenContext* out, SceneRange* range,
                    StageTimes* times) {
  GenContext& context = *out;
  const std::string config_path =
      command.config_path.empty() ? DefaultSamplePath("gen.yaml") : command.config_path;
  const std::string objects_path =
      command.objects_path.empty() ? DefaultSamplePath("objects.yaml") : command.objects_path;
  double t0 = NowS();
  ConfigMap config_root = ConfigMap::LoadFile(config_path);
  if (config_root.Empty()) {
    throw InputError(config_path +
                     ": the config is empty (no sections); omit --config for the defaults of "
                     "samples/gen.yaml, or give at least one section such as 'dataset: {}'");
  }
  for (const std::string& set : command.sets) config_root.Override(set);
  context.config = GenConfig::FromConfig(config_root);
  if (command.scenes) context.config.dataset.scenes = *command.scenes;
  if (command.seed) context.config.dataset.seed = *command.seed;
  if (command.jobs) context.config.dataset.jobs = *command.jobs;
  context.config.Check();
  context.config_yaml = context.config.ResolvedYaml();
  *range = SceneRangeOf(command, context.config.dataset);  // a bad range fails before the meshes
  const int jobs = ResolveJobs(context.config.dataset.jobs);
  Manifest manifest = LoadManifest(objects_path);
  context.manifest_path = objects_path;
  context.manifest_sha256 = Sha256OfFile(objects_path);
  std::vector<std::string> warnings;
  // Textures are kept at the resolution the closest possible view can show: a camera at its
  // nearest distance to the bin floor, looking at a surface as high as the walls.
  const CameraOptions& camera = context.config.camera;
  const double nearest_m =
      std::max(0.05, camera.distance_min_m - context.config.bin.wall_height_max_m);
  AssetLoadOptions load;
  load.texture_px_per_m =
      std::max(camera.fx_px, camera.fy_px) * (1.0 + camera.focal_jitter) / nearest_m;
  context.assets = LoadAssets(manifest, jobs, &warnings, load);
  if (context.assets.assets.empty()) {
    throw InputError("object manifest " + objects_path + " lists no objects");
  }
  times->load_s = NowS() - t0;
  t0 = NowS();
  context.collision =
      CollisionLibrary::Build(context.assets, context.config.physics, jobs, &warnings);
  times->collision_s = NowS() - t0;
  for (const auto& w : warnings) std::fprintf(stderr, "bingrasp-gen: warning: %s\n", w.c_str());
  if (command.labels && context.config.camera.views > 0) {
    context.gripper_path =
        command.gripper_path.empty() ? DefaultSamplePath("gripper.yaml") : command.gripper_path;
    GenContext::Labels labels;
    if (context.config.annotate) {
      labels.options = AnnotateOptions::FromConfig(*context.config.annotate);
    }
    labels.options.Check();
    labels.gripper = LoadGripper(context.gripper_path);
    context.labels = std::move(labels);
  } else if (context.config.annotate) {
    // No labels are made (no views, or physics alone), but the section is still checked, so a
    // typo is an error whichever config it sits in (samples/gen.yaml carries one).
    AnnotateOptions::FromConfig(*context.config.annotate).Check();
  }
  if (context.labels) {
    // The resolved config: everything above plus the `annotate:` section.
    ConfigWriter annotate_writer;
    annotate_writer.BeginMap("annotate");
    context.labels->options.Write(&annotate_writer);
    annotate_writer.EndMap();
    context.config_yaml += annotate_writer.Text();  // the scene files carry all of it
  }
  t0 = NowS();
  context.device = std::make_unique<RaycastDevice>();
  context.raycast_meshes = BuildRaycastAssets(*context.device, context.assets);
  times->geometry_s = NowS() - t0;
}

void KeepFreedRasterMemory() {
  // Every view allocates and frees tens of MB of rasters (1.2 MB per float map). By default
  // glibc serves each from fresh mmap'd pages and returns them on free, so every view pays
  // for page faults again (about 10 % of gen's time on this VM in perf). Served from the heap
  // and not trimmed, the pages are reused: RSS stays at the run's peak instead.
  mallopt(M_MMAP_THRESHOLD, 32 << 20);  // glibc's largest allowed on 64-bit
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
}

int RunGen(const GenCommand& command) {
  KeepFreedRasterMemory();
  StageTimes times;
  double run_start_s = NowS();
  if (command.out_dir.empty()) throw InputError("--out DIR is required");
  // The output folder must be a folder; whether it may already hold scenes is decided under
  // its lock (RunScenes).
  fs::path out(command.out_dir);
  std::error_code ec;
  if (fs::exists(out, ec)) {
    if (!fs::is_directory(out, ec)) {
      throw InputError("--out " + command.out_dir + " exists and is not a folder");
    }
  }
  // Everything that can be wrong with the input fails here, before any simulation.
  GenContext context;
  SceneRange range;
  LoadGenContext(command, &context, &range, &times);
  if (command.dry_run) return DryRun(command, context, range, run_start_s);
  return RunScenes(command, context, range, &times, run_start_s);
}

SceneRange SceneRangeOf(const GenCommand& command, const GenOptions& dataset) {
  SceneRange range;
  if (!command.scenes_spec.empty()) {
    range = ParseSceneRange(command.scenes_spec);
  } else {
    range.begin = dataset.first_scene;
    range.end = dataset.first_scene + (command.scenes ? *command.scenes : dataset.scenes);
  }
  if (!command.shard_spec.empty()) ParseShard(command.shard_spec, &range);
  return range;
}

void PrintProfile(const GenContext& context, const StageTimes& times, int threads, int64_t scenes,
                  int64_t views, double simulated_s, double wall_s) {
  std::fprintf(stderr,
               "profile (wall s; per-scene stages summed over %d workers):\n"
               "  load       %8.3f  (config, manifest, %zu meshes)\n"
               "  collision  %8.3f  (%d decomposed, %d from cache in %s)\n"
               "  physics    %8.3f  (%.1f simulated s, %.1f ms per scene)\n"
               "  geometry   %8.3f  (raycast meshes once, then one scene BVH per scene)\n"
               "  render     %8.3f  (%.1f ms per view)\n"
               "  noise      %8.3f\n"
               "  labels     %8.3f  (%.1f ms per view",
               threads, times.load_s, context.assets.assets.size(), times.collision_s,
               context.collision.num_decomposed, context.collision.num_from_cache,
               context.collision.cache_dir.c_str(), times.physics_s, simulated_s,
               scenes > 0 ? 1e3 * times.physics_s / scenes : 0.0, times.geometry_s, times.render_s,
               views > 0 ? 1e3 * times.render_s / views : 0.0, times.noise_s, times.labels_s,
               views > 0 ? 1e3 * times.labels_s / views : 0.0);
  // Each labeler's share (and the label normals'), ms per view.
  const char* sep = ": ";
  for (const auto& [name, s] : times.labeler_s) {
    if (views == 0) break;
    std::fprintf(stderr, "%s%s %.1f", sep, name.c_str(), 1e3 * s / static_cast<double>(views));
    sep = ", ";
  }
  std::fprintf(stderr,
               ")\n"
               "  write      %8.3f  (HDF5, compression on the workers)\n"
               "  preview    %8.3f\n"
               "  total      %8.3f\n",
               times.write_s, times.preview_s, wall_s);
}

}  // namespace bingrasp
