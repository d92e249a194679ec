// bingrasp-gen's pipeline: config + manifest -> assets -> collision models and raycast
// meshes -> scenes (one per worker thread: physics, views, labels) ->
// scenes/scene_XXXXXX.h5 and dataset.json. The composition layer: it uses gen (physics,
// rendering) and annotate (labels), neither of which knows about the other.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "annotate/annotate.h"
#include "annotate/gripper.h"
#include "formats/assets.h"
#include "formats/config.h"
#include "formats/scene.h"
#include "gen/physics.h"
#include "gen/render.h"
#include "geometry/scene_geometry.h"

namespace bingrasp {

// Config section `dataset:`.
struct GenOptions {
  int64_t scenes = 10;       // scenes to make
  uint64_t seed = 20240513;  // dataset seed; scene i of seed S is the same in any run
  int64_t first_scene = 0;   // index of the first scene (to make shards of one dataset)
  int jobs = 0;              // worker threads, 0 = all cores (not part of the output)
  int deflate_level = 4;     // HDF5 deflate level of images, 0..9

  void Declare(OptionTable* table);
  static GenOptions FromConfig(const ConfigMap& config);
  void Write(ConfigWriter* writer) const;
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
  std::optional<int64_t> scenes;  // overrides dataset.scenes
  std::optional<uint64_t> seed;   // overrides dataset.seed
  std::optional<int> jobs;        // overrides dataset.jobs
  std::vector<std::string> sets;  // --set KEY=VALUE overrides of config keys, in order
  bool overwrite = false;         // allow a non-empty out_dir (its old scene files are replaced)
  bool preview = false;           // preview PNGs beside each scene file
  bool profile = false;           // per-stage times on stderr at the end
  bool quiet = false;             // no summary line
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
  double write_s = 0.0;      // HDF5 scene files (compression included)
  double preview_s = 0.0;    // preview PNGs
  void Add(const StageTimes& o);
};

// Shared, read-only state of a run: what every scene is made from.
struct GenContext {
  GenConfig config;
  std::string config_yaml;       // config.ResolvedYaml()
  std::string manifest_abspath;  // written to each scene's `manifest` attribute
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
};

// Makes scene `scene_index` (all stages but writing). Thread-safe; `times` may be null.
SceneRecord ProcessScene(const GenContext& context, int64_t scene_index,
                         StageTimes* times = nullptr);

// Preview PNGs of a scene beside its file: <prefix>_viewNN_{rgb,depth,instance}.png, plus
// the label previews when `gripper` is given.
void WriteScenePreviews(const SceneRecord& scene, const std::string& prefix,
                        const GripperModel* gripper);

// Runs bingrasp-gen. Returns an exit code; throws InputError/WorkError (RunTool maps them).
int RunGen(const GenCommand& command);

}  // namespace bingrasp
