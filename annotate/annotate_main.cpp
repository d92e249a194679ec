// bingrasp-annotate: re-labels scene files (or a whole dataset) from their exact geometry
// with a gripper file, without re-rendering.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <string>

#include "annotate/annotate.h"
#include "annotate/gripper.h"
#include "formats/assets.h"
#include "formats/cli.h"
#include "formats/config.h"
#include "formats/dataset.h"
#include "formats/error.h"
#include "formats/image_io.h"
#include "formats/manifest.h"
#include "formats/mesh.h"
#include "formats/scene_io.h"
#include "geometry/scene_geometry.h"

namespace fs = std::filesystem;

namespace bingrasp {
namespace {

struct Options {
  std::string input;
  std::string gripper_path;
  std::string objects_path;  // "" = the dataset's / the scene's
  int jobs = 0;
  int stride = 0;  // 0: the scene config's (or the default)
  bool preview = false;
};

// Assets of one manifest, loaded once for all scenes that use it.
struct LoadedLibrary {
  AssetLibrary library;
  std::unique_ptr<RaycastAssets> meshes;
};

// The object manifest a scene was made from: --objects if given; else the dataset's
// (dataset.json's objects_manifest, relative to the dataset folder); else the scene's
// `manifest` (a file name, looked for beside the scene and its dataset folder; older files
// hold a path). Refused when its sha256 is not the one the scene recorded.
std::string ResolveManifestPath(const SceneRecord& scene, const std::string& scene_path,
                                const std::string& objects_override) {
  const fs::path scene_dir = fs::path(scene_path).parent_path();
  const fs::path dataset_dir = scene_dir.parent_path();
  std::string found = objects_override;
  std::error_code ec;
  if (found.empty() && fs::is_regular_file(dataset_dir / "dataset.json", ec)) {
    const DatasetManifest m = ReadDatasetManifest(dataset_dir.string());
    if (!m.objects_manifest.empty()) {
      const fs::path p(m.objects_manifest);
      const fs::path resolved = p.is_absolute() ? p : dataset_dir / p;
      if (fs::is_regular_file(resolved, ec)) found = resolved.string();
    }
  }
  if (found.empty()) {
    if (scene.manifest_path.empty()) {
      throw InputError(scene_path +
                       ": the scene has no 'manifest' attribute; give the object manifest with "
                       "--objects FILE");
    }
    const fs::path p(scene.manifest_path);
    for (const fs::path& candidate : {p, scene_dir / p, dataset_dir / p}) {
      if (fs::is_regular_file(candidate, ec)) {
        found = candidate.string();
        break;
      }
    }
  }
  if (found.empty()) {
    throw InputError(scene_path + ": object manifest '" + scene.manifest_path +
                     "' not found (not in dataset.json, nor beside the scene); give it with "
                     "--objects FILE");
  }
  if (!scene.manifest_sha256.empty() && Sha256OfFile(found) != scene.manifest_sha256) {
    throw InputError(scene_path + ": object manifest " + found +
                     " is not the one the scene was made from (sha256 " + Sha256OfFile(found) +
                     ", the scene recorded " + scene.manifest_sha256 +
                     "); give the right one with --objects FILE");
  }
  return found;
}

// Library index of every scene object, by name; refuses changed meshes.
std::vector<int> MatchObjects(const SceneRecord& scene, const AssetLibrary& library,
                              const std::string& scene_path) {
  std::map<std::string, int> by_name;
  for (size_t i = 0; i < library.assets.size(); ++i)
    by_name[library.assets[i].spec.name] = static_cast<int>(i);
  std::vector<int> index;
  for (const SceneObject& object : scene.objects) {
    const auto it = by_name.find(object.name);
    if (it == by_name.end()) {
      throw InputError(scene_path + ": object '" + object.name + "' is not in the manifest " +
                       library.manifest.path);
    }
    const Asset& asset = library.assets[it->second];
    if (!object.mesh_sha256.empty() && asset.sha256 != object.mesh_sha256) {
      throw InputError(scene_path + ": the mesh of object '" + object.name + "' (" +
                       asset.spec.mesh_abspath + ") changed since the scene was made: sha256 " +
                       asset.sha256 + ", the scene recorded " + object.mesh_sha256 +
                       "; re-generate the scene or restore the mesh");
    }
    index.push_back(it->second);
  }
  return index;
}

AnnotateOptions OptionsOfScene(const SceneRecord& scene, const std::string& scene_path) {
  if (scene.config_yaml.empty()) return AnnotateOptions();
  const ConfigMap root = ConfigMap::LoadString(scene.config_yaml, scene_path + ":/config");
  if (!root.Has("annotate")) return AnnotateOptions();
  return AnnotateOptions::FromConfig(root.GetMap("annotate"));
}

std::string PreviewPath(const std::string& scene_path, size_t view) {
  const fs::path p(scene_path);
  char suffix[32];
  std::snprintf(suffix, sizeof(suffix), "_view%02zu_suction.png", view);
  return (p.parent_path() / (p.stem().string() + suffix)).string();
}

struct Tally {
  long long object_px = 0, success_px = 0, avoidance_px = 0, seal_ok_px = 0, wrench_ok_px = 0;
  void Add(const ViewRecord& view) {
    const auto s = view.labels_u8.find("suction");
    if (s == view.labels_u8.end()) return;
    const Raster<uint8_t>& mode = view.labels_u8.at("suction_mode");
    const Raster<float>& seal = view.scores.at("suction_seal");
    const Raster<float>& wrench = view.scores.at("suction_wrench");
    for (size_t i = 0; i < s->second.data.size(); ++i) {
      const uint8_t l = s->second.data[i];
      if (l != kLabelSuccess && l != kLabelFailure) continue;
      ++object_px;
      success_px += l == kLabelSuccess;
      avoidance_px += mode.data[i] == kSuctionModeAvoidance;
      seal_ok_px += seal.data[i] >= 0.5f;
      wrench_ok_px += wrench.data[i] >= 0.5f;
    }
  }
};

double Percent(long long a, long long b) { return b > 0 ? 100.0 * a / b : 0.0; }

int Run(const Options& opt) {
  const std::string gripper_path =
      opt.gripper_path.empty() ? DefaultSamplePath("gripper.yaml") : opt.gripper_path;
  const GripperModel gripper = LoadGripper(gripper_path);
  const int jobs = ResolveJobs(opt.jobs);
  const std::vector<std::string> scenes = ResolveScenePaths(opt.input);
  const bool is_dataset = fs::is_directory(opt.input);

  RaycastDevice device;
  std::map<std::string, std::unique_ptr<LoadedLibrary>> libraries;
  Tally tally;
  long long views = 0;
  ProgressLine progress("annotate", static_cast<long long>(scenes.size()));
  for (size_t k = 0; k < scenes.size(); ++k) {
    const std::string& path = scenes[k];
    SceneRecord scene = ReadScene(path);
    const std::string manifest_path = ResolveManifestPath(scene, path, opt.objects_path);
    auto& loaded = libraries[manifest_path];
    if (!loaded) {
      loaded = std::make_unique<LoadedLibrary>();
      loaded->library = LoadAssets(LoadManifest(manifest_path), jobs);
      loaded->meshes = std::make_unique<RaycastAssets>(BuildRaycastAssets(device, loaded->library));
    }
    const std::vector<int> asset_of_object = MatchObjects(scene, loaded->library, path);
    AnnotateOptions options = OptionsOfScene(scene, path);
    if (opt.stride > 0) options.stride = opt.stride;
    const std::unique_ptr<SceneGeometry> geometry =
        BuildSceneGeometry(device, loaded->library, *loaded->meshes, scene, asset_of_object);
    AnnotateScene(*geometry, gripper, options, jobs, &scene);
    RewriteSceneLabels(path, scene);
    for (size_t v = 0; v < scene.views.size(); ++v) {
      const ViewRecord& view = scene.views[v];
      tally.Add(view);
      ++views;
      if (opt.preview && view.labels_u8.count("suction") && !view.rgb.empty()) {
        WritePngOverlay(PreviewPath(path, v), view.rgb, view.labels_u8.at("suction"));
      }
    }
    progress.Update(static_cast<long long>(k + 1));
  }
  progress.Finish();
  if (is_dataset && fs::exists(fs::path(opt.input) / "dataset.json")) {
    DatasetManifest manifest = ReadDatasetManifest(opt.input);
    ConfigWriter writer;
    gripper.Write(&writer);
    manifest.gripper_yaml = writer.Text();
    WriteDatasetManifest(opt.input, manifest);
  }
  std::printf("bingrasp-annotate: %zu scenes, %lld views with gripper '%s' (%s)\n", scenes.size(),
              views, gripper.name.c_str(), gripper_path.c_str());
  std::printf(
      "suction: %lld object pixels, success %.2f%% (avoidance mode %.2f%%), "
      "seal holds %.2f%%, wrench holds %.2f%%\n",
      tally.object_px, Percent(tally.success_px, tally.object_px),
      Percent(tally.avoidance_px, tally.object_px), Percent(tally.seal_ok_px, tally.object_px),
      Percent(tally.wrench_ok_px, tally.object_px));
  return kExitOk;
}

}  // namespace
}  // namespace bingrasp

int main(int argc, char** argv) {
  bingrasp::Options opt;
  CLI::App app{
      "Re-label scene files (suction, finger, region) from their exact geometry with a "
      "gripper file, without re-rendering."};
  app.add_option("input", opt.input, "dataset folder or scene .h5 file")->required();
  app.add_option("--gripper", opt.gripper_path, "gripper YAML (default samples/gripper.yaml)");
  app.add_option("--objects", opt.objects_path,
                 "object manifest the scenes were made from (default: the dataset's, from "
                 "dataset.json, or the scene's file name beside the dataset)");
  app.add_option("--jobs", opt.jobs, "worker threads (0 = all cores)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--stride", opt.stride, "label every N-th pixel (default: the scene config's, 1)")
      ->check(CLI::Range(0, 64));
  app.add_flag("--preview", opt.preview,
               "write <scene>_viewNN_suction.png overlays (success green, failure red)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help exits 0; a bad command line is bad input (exit 2), like every bingrasp tool.
    return app.exit(e) == 0 ? bingrasp::kExitOk : bingrasp::kExitBadInput;
  }
  return bingrasp::RunTool("bingrasp-annotate", [&] { return bingrasp::Run(opt); });
}
