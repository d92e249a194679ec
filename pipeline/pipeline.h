// bingrasp-gen's pipeline: config + manifest -> assets -> collision models and raycast
// meshes -> scenes (one per worker thread: physics, views, labels) ->
// scenes/scene_XXXXXX.h5 and dataset.json. The composition layer: it uses gen (physics,
// rendering) and annotate (labels), neither of which knows about the other.
#pragma once

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "annotate/annotate.h"
#include "annotate/gripper.h"
#include "formats/assets.h"
#include "formats/config.h"
#include "formats/dataset_merge.h"
#include "formats/scene.h"
#include "gen/physics.h"
#include "gen/render.h"
#include "geometry/scene_geometry.h"

namespace bingrasp {

// Config section `dataset:`.
struct GenOptions {
  // Run-level keys (scenes, first_scene, jobs) choose which scenes a run makes and how; they
  // are not part of any output, so scene i of seed S is byte-identical from any run.
  int64_t scenes = 10;       // scenes to make (run-level; --scenes overrides)
  uint64_t seed = 20240513;  // dataset seed; scene i of seed S is the same in any run
  int64_t first_scene = 0;   // index of the first scene (run-level; --scenes A:B overrides)
  int jobs = 0;              // worker threads, 0 = all cores (run-level)
  int deflate_level = 4;     // HDF5 deflate level of images, 0..9

  void Declare(OptionTable* table);
  static GenOptions FromConfig(const ConfigMap& config);
  void Write(ConfigWriter* writer) const;  // the scene-level keys only (seed, deflate_level)
  void Check() const;
};

// Every option of a generation run, as resolved from the config file and the command line.
struct GenConfig {
  GenOptions dataset;
  BinOptions bin;
  ObjectSamplingOptions objects;
  PhysicsOptions physics;
  CameraOptions camera;
  RenderOptions render;
  SensorOptions sensor;
  std::optional<ConfigMap> annotate;  // the `annotate:` section, read with the gripper

  // Reads the sections of a config file (absent sections keep their defaults; unknown
  // sections or keys are errors; camera/render/sensor/annotate are left to their stages).
  static GenConfig FromConfig(const ConfigMap& root);
  void Check() const;
  std::string ResolvedYaml() const;  // the full resolved config, written into every output
  static std::string Help();         // every key of the sections above: default, doc, limits
};

// What the command line asks for (gen_main.cpp parses it; tests fill it directly).
struct GenCommand {
  std::string config_path;        // "" = samples/gen.yaml
  std::string objects_path;       // "" = samples/objects.yaml
  std::string gripper_path;       // "" = samples/gripper.yaml
  std::string out_dir;            // dataset folder to create
  std::optional<int64_t> scenes;  // overrides dataset.scenes (a count from first_scene)
  std::string scenes_spec;        // --scenes "N" (count) or "A:B" (half-open index range)
  std::string shard_spec;         // --shard "I/N": the scenes i of the range with i mod N == I
  bool range_given = false;       // --scenes A:B or --shard: may join a folder of this dataset
  bool resume = false;            // skip finished scenes of a non-empty --out of this dataset
  bool merge = true;              // rebuild dataset.json at the end (--no-merge: cluster tasks)
  bool dry_run = false;           // validate, print the plan and a one-scene estimate; no output
  std::string log_file;           // one line per finished scene appended here too
  std::optional<uint64_t> seed;   // overrides dataset.seed
  std::optional<int> jobs;        // overrides dataset.jobs
  std::vector<std::string> sets;  // --set KEY=VALUE overrides of config keys, in order
  bool overwrite = false;         // allow a non-empty out_dir (its old scene files are replaced)
  bool preview = false;           // preview PNGs beside each scene file
  bool profile = false;           // per-stage times on stderr at the end
  bool quiet = false;             // no progress lines and no summary (errors still show)
  bool labels = true;             // false: views without labels (tests of physics alone)
};

// Per-stage wall time summed over scenes, in seconds.
struct StageTimes {
  double load_s = 0.0;       // config, manifest, meshes
  double collision_s = 0.0;  // collision models (hulls, decompositions)
  double physics_s = 0.0;    // drop and settle
  double geometry_s = 0.0;   // per-scene raycast scene (instances of the shared meshes)
  double render_s = 0.0;     // primary and shadow rays, shading, RGB post-processing
  double noise_s = 0.0;      // sensor faults on depth
  double labels_s = 0.0;     // analytic grasp labels
  std::map<std::string, double> labeler_s;  // labels_s by labeler (and "normals"; AnnotateView)
  double write_s = 0.0;                     // HDF5 scene files (compression included)
  double preview_s = 0.0;                   // preview PNGs
  void Add(const StageTimes& o);
};

// Shared, read-only state of a run: what every scene is made from.
struct GenContext {
  GenConfig config;
  std::string config_yaml;      // config.ResolvedYaml()
  std::string manifest_path;    // as given (dataset.json records it relative to the folder)
  std::string manifest_sha256;  // written into every scene with the manifest's file name
  std::string gripper_path;     // as given (labels on)
  AssetLibrary assets;
  CollisionLibrary collision;
  std::unique_ptr<RaycastDevice> device;
  RaycastAssets raycast_meshes;  // one per asset, shared read-only by all workers
  // The analytic labels of every view, absent when labels are off or there are no views.
  struct Labels {
    AnnotateOptions options;
    GripperModel gripper;
  };
  std::optional<Labels> labels;
  int threads_per_scene = 1;  // render/label threads inside one scene
  // Set by RunScenes while its workers run: how many of them have no scene left. A view is
  // then rendered and labelled on 1 + that many threads (up to threads_per_scene), so that
  // the cores of finished workers help the last scenes. Null: threads_per_scene always.
  const std::atomic<int>* idle_workers = nullptr;
  int ThreadsNow() const;
};

// Makes scene `scene_index` (all stages but writing). Thread-safe; `times` may be null.
SceneRecord ProcessScene(const GenContext& context, int64_t scene_index,
                         StageTimes* times = nullptr);

// Preview PNGs of a scene beside its file: <prefix>_viewNN_{rgb,depth,instance}.png, plus
// the label previews when `gripper` is given.
void WriteScenePreviews(const SceneRecord& scene, const std::string& prefix,
                        const GripperModel* gripper);

// The scene indices a command asks for (--scenes, --shard, dataset.scenes/first_scene).
SceneRange SceneRangeOf(const GenCommand& command, const GenOptions& dataset);

// The scene-writing phase (gen_run.cpp): prepares --out (locks, dataset.json), makes the
// scenes of `range` that are not done yet, logs, rebuilds dataset.json.
int RunScenes(const GenCommand& command, GenContext& context, const SceneRange& range,
              StageTimes* times, double run_start_s);
// --dry-run: prints the resolved config, the plan and a one-scene estimate; writes nothing.
int DryRun(const GenCommand& command, GenContext& context, const SceneRange& range,
           double run_start_s);
// The --profile table on stderr.
void PrintProfile(const GenContext& context, const StageTimes& times, int threads, int64_t scenes,
                  int64_t views, double simulated_s, double wall_s);

// Runs bingrasp-gen. Returns an exit code; throws InputError/WorkError (RunTool maps them).
// Reads and checks everything a run needs (config with --set overrides, manifest and meshes,
// collision models, gripper, raycast meshes) into `context`, the scenes to make into `range`,
// and the load, collision and geometry times into `times`. Throws InputError on bad input,
// before any scene is made.
void LoadGenContext(const GenCommand& command, GenContext* context, SceneRange* range,
                    StageTimes* times);

// Tunes the C allocator for a run's large, short-lived rasters (RunGen does it first).
void KeepFreedRasterMemory();

int RunGen(const GenCommand& command);

}  // namespace bingrasp
