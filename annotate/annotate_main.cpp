// bingrasp-annotate: re-labels scene files (or a whole dataset) from their exact geometry
// with a gripper file, without re-rendering.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>
#include <string>

#include "annotate/annotate.h"
#include "annotate/gripper.h"
#include "annotate/labeler.h"
#include "formats/assets.h"
#include "formats/atomic_file.h"
#include "formats/cli.h"
#include "formats/config.h"
#include "formats/dataset.h"
#include "formats/dataset_lock.h"
#include "formats/dataset_merge.h"
#include "formats/error.h"
#include "formats/image_io.h"
#include "formats/manifest.h"
#include "formats/mesh.h"
#include "formats/options.h"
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
  std::vector<std::string> sets;  // --set annotate.KEY=V / gripper.KEY=V (--stride N included)
  bool preview = false;
  std::string out_dir;   // "" = re-label in place; else a folder of sidecar label files
  std::string scenes;    // --scenes A:B ("" = all)
  bool partial = false;  // label a dataset that is not complete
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
  // dataset.json, or the plan of a dataset still being written (--partial).
  for (const char* json : {"dataset.json", ".bingrasp-plan.json"}) {
    if (!found.empty() || !fs::is_regular_file(dataset_dir / json, ec)) continue;
    const DatasetManifest m = ReadDatasetManifest(dataset_dir.string(), json);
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

// annotate rewrites each scene file in place (temporary file + rename in its folder) and
// dataset.json: a folder it cannot write is bad input found before any work, not after.
void CheckWritableBeforeWork(const std::vector<std::string>& scenes, const std::string& dataset) {
  std::vector<std::string> folders;
  if (!dataset.empty()) folders.push_back(dataset);
  for (const std::string& s : scenes) {
    const fs::path dir = fs::path(s).parent_path();
    folders.push_back(dir.empty() ? "." : dir.string());
  }
  std::sort(folders.begin(), folders.end());
  folders.erase(std::unique(folders.begin(), folders.end()), folders.end());
  for (const std::string& dir : folders) {
    if (::access(dir.c_str(), W_OK | X_OK) != 0) {
      throw InputError(dir + ": folder is not writable (" + std::strerror(errno) +
                       "); bingrasp-annotate rewrites the scene files in place");
    }
  }
}

// A scene from bingrasp-reproject --hdf5 carries labels propagated onto a real capture: no
// objects, no exact geometry to label from.
void RefuseCaptureScene(const SceneRecord& scene, const std::string& path) {
  if (!scene.objects.empty()) return;
  if (scene.generator_version.rfind("bingrasp-reproject", 0) == 0 ||
      (!scene.views.empty() && scene.views[0].depth_gt.empty())) {
    throw InputError(path + ": is a capture scene (" + scene.generator_version +
                     "; labels propagated onto real images) without object geometry: "
                     "bingrasp-annotate re-labels generated scenes only");
  }
}

// The scene's annotate options with the command line's `annotate.*` overrides on top.
// A scene config recorded before annotate.labelers existed says `suction: true|false` and
// `finger: true|false` in its annotate: section (region was always written): the same
// choice as a labelers list, so such files can still be re-labelled.
std::string UpgradeAnnotateSection(const std::string& config_yaml) {
  std::istringstream in(config_yaml);
  std::string out, section;
  std::vector<std::string> labelers;
  bool old_keys = false;
  for (std::string line; std::getline(in, line);) {
    if (!line.empty() && line[0] != ' ' && line[0] != '#') section = line;
    if (section.rfind("annotate:", 0) == 0) {
      bool dropped = false;
      for (const char* key : {"suction", "finger"}) {
        const std::string prefix = std::string("  ") + key + ": ";
        if (line.rfind(prefix, 0) == 0) {
          old_keys = dropped = true;
          if (line.substr(prefix.size()) == "true") labelers.push_back(key);
        }
      }
      if (dropped) continue;
    }
    out += line + "\n";
  }
  if (!old_keys) return config_yaml;
  labelers.push_back("region");
  std::string list;
  for (const std::string& l : labelers) list += (list.empty() ? "" : ", ") + l;
  const size_t at = out.find("annotate:\n");
  return out.insert(at + std::string("annotate:\n").size(), "  labelers: [" + list + "]\n");
}

AnnotateOptions OptionsOfScene(const SceneRecord& scene, const std::string& scene_path,
                               const std::vector<std::string>& sets) {
  ConfigMap root =
      ConfigMap::LoadString(UpgradeAnnotateSection(scene.config_yaml), scene_path + ":/config");
  for (const std::string& set : sets) root.Override(set);
  if (!root.Has("annotate")) return AnnotateOptions();
  return AnnotateOptions::FromConfig(root.GetMap("annotate"));
}

// The resolved config with its `annotate:` section replaced by `options` (the config
// writer puts every section at column 0, each key indented below it).
std::string WithAnnotateSection(const std::string& config_yaml, const AnnotateOptions& options) {
  std::string out;
  std::istringstream in(config_yaml);
  bool skipping = false;
  for (std::string line; std::getline(in, line);) {
    const bool top = !line.empty() && line[0] != ' ' && line[0] != '#';
    if (top) skipping = line.rfind("annotate:", 0) == 0;
    if (!skipping) out += line + "\n";
  }
  ConfigWriter writer;
  writer.BeginMap("annotate");
  options.Write(&writer);
  writer.EndMap();
  return out + writer.Text();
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

// The gripper to label with: --gripper, else the one the labels were made with (recorded in
// dataset.json by gen and by every annotate run), never silently the default.
ConfigMap ResolveGripperConfig(const Options& opt, const std::string& dataset,
                               std::string* source) {
  if (!opt.gripper_path.empty()) {
    *source = opt.gripper_path;
    return ConfigMap::LoadFile(opt.gripper_path);
  }
  std::error_code ec;
  for (const char* json : {"dataset.json", ".bingrasp-plan.json"}) {
    if (dataset.empty() || !fs::is_regular_file(fs::path(dataset) / json, ec)) continue;
    const DatasetManifest manifest = ReadDatasetManifest(dataset, json);
    if (!manifest.gripper_yaml.empty()) {
      *source = (fs::path(dataset) / json).string() + " (the recorded gripper)";
      return ConfigMap::LoadString(manifest.gripper_yaml, *source);
    }
    throw InputError((fs::path(dataset) / json).string() +
                     ": records no gripper (its scenes hold labels of different grippers, or "
                     "none); pass --gripper FILE");
  }
  // A loose scene file: the gripper its labels record (each view's labels/ 'gripper').
  const std::vector<std::string> scenes = ResolveScenePaths(opt.input);
  if (dataset.empty() && !scenes.empty()) {
    const SceneRecord first = ReadScene(scenes.front());  // also validates it, images too
    if (!first.views.empty() && first.views.front().labels_attrs.count("gripper")) {
      *source = scenes.front() + " (the gripper its labels record)";
      return ConfigMap::LoadString(first.views.front().labels_attrs.at("gripper"), *source);
    }
  }
  throw InputError(opt.input +
                   ": no --gripper given and no gripper is recorded for these scenes "
                   "(dataset.json 'gripper'); pass --gripper FILE (e.g. " +
                   DefaultSamplePath("gripper.yaml") + ")");
}

// The dataset folder a scene or folder belongs to, complete or still being written (DIR, or
// DIR of DIR/scenes/scene_X.h5 when DIR looks like a dataset); "" for a loose file.
std::string DatasetFolderOf(const std::string& input) {
  std::error_code ec;
  if (fs::is_directory(input, ec)) return input;
  const fs::path scenes = fs::path(input).parent_path();
  if (scenes.filename() != "scenes") return "";
  const fs::path dir = scenes.parent_path();
  for (const char* marker : {"dataset.json", ".bingrasp-plan.json", ".bingrasp.lock"}) {
    if (fs::exists(dir / marker, ec)) return dir.empty() ? "." : dir.string();
  }
  return "";
}

// The scene files to label: those of the input, restricted to --scenes A:B.
std::vector<std::string> SelectScenes(const Options& opt) {
  std::vector<std::string> all = ResolveScenePaths(opt.input);
  if (opt.scenes.empty()) return all;
  const SceneRange range = ParseSceneRange(opt.scenes);
  std::vector<std::string> chosen;
  for (const std::string& path : all) {
    const int64_t index = SceneIndexOfFile(path);
    if (index >= range.begin && index < range.end) chosen.push_back(path);
  }
  if (chosen.empty()) {
    throw InputError(opt.input + ": no scene files in --scenes " + opt.scenes + " (it holds " +
                     std::to_string(all.size()) + ")");
  }
  return chosen;
}

// Free space needed for the re-labelled copies: in place, every new file is written beside
// the old one and all are renamed at the end.
void CheckFreeSpace(const std::vector<std::string>& scenes) {
  std::error_code ec;
  std::uintmax_t need = 0;
  for (const std::string& s : scenes) need += fs::file_size(s, ec);
  const fs::path dir = fs::absolute(scenes.front()).parent_path();
  const fs::space_info space = fs::space(dir, ec);
  if (!ec && space.available < need + (need / 20)) {
    throw InputError(dir.string() + ": " + std::to_string(space.available >> 20) +
                     " MiB free, but re-labelling in place writes a new copy of the " +
                     std::to_string(scenes.size()) + " scene files (" + std::to_string(need >> 20) +
                     " MiB) before it replaces them; free space, or write sidecar labels with "
                     "--out LABELDIR");
  }
}

// One scene to label, checked before any file is changed.
struct SceneJob {
  std::string path;
  int64_t index = 0;
  std::string manifest_path;
  std::vector<int> asset_of_object;
  AnnotateOptions options;
  std::string target;  // the file it becomes: the scene itself, or its sidecar
};

// Temporaries not yet renamed into place; removed unless Commit() ran.
class PendingFiles {
 public:
  ~PendingFiles() {
    std::error_code ec;
    for (const auto& f : files_) fs::remove(f.first, ec);
  }
  void Add(const std::string& tmp, const std::string& target) { files_.push_back({tmp, target}); }
  void Commit() {
    for (size_t i = 0; i < files_.size(); ++i) {
      CommitTemporary(files_[i].first, files_[i].second);
      files_[i].first.clear();
    }
    files_.clear();
  }

 private:
  std::vector<std::pair<std::string, std::string>> files_;
};

// Step 1 of Run: opens and validates every scene file and finds its meshes (loaded once per
// manifest into `libraries`, geometry only) and its annotate options, before any file changes.
std::vector<SceneJob> PlanScenes(const Options& opt, const std::vector<std::string>& scenes,
                                 bool in_place, const std::vector<std::string>& annotate_sets,
                                 int jobs, const RaycastDevice& device,
                                 std::map<std::string, std::unique_ptr<LoadedLibrary>>* libs) {
  std::map<std::string, std::unique_ptr<LoadedLibrary>>& libraries = *libs;
  std::vector<SceneJob> work;
  for (const std::string& path : scenes) {
    SceneReadOptions meta;
    meta.images = false;
    const SceneRecord scene = ReadScene(path, meta);
    if (scene.objects.empty() && scene.generator_version.rfind("bingrasp-reproject", 0) == 0) {
      RefuseCaptureScene(scene, path);
    }
    SceneJob job;
    job.path = path;
    job.index = scene.scene_index;
    job.manifest_path = ResolveManifestPath(scene, path, opt.objects_path);
    auto& loaded = libraries[job.manifest_path];
    if (!loaded) {
      loaded = std::make_unique<LoadedLibrary>();
      try {
        AssetLoadOptions geometry_only;  // labels never look at textures
        geometry_only.textures = false;
        loaded->library = LoadAssets(LoadManifest(job.manifest_path), jobs, nullptr, geometry_only);
      } catch (const InputError& e) {
        libraries.erase(job.manifest_path);
        throw InputError(path + ": its object manifest " + job.manifest_path + " (the scene's " +
                         "'manifest' attribute) cannot be used: " + e.what());
      }
      loaded->meshes = std::make_unique<RaycastAssets>(BuildRaycastAssets(device, loaded->library));
    }
    job.asset_of_object = MatchSceneObjects(scene.objects, loaded->library, path);
    job.options = OptionsOfScene(scene, path, annotate_sets);
    job.target = in_place ? path : (fs::path(opt.out_dir) / SidecarFileName(job.index)).string();
    work.push_back(std::move(job));
  }
  return work;
}

// dataset.json records the gripper of its scenes' labels: the new one when `all` its scenes
// were re-labelled, none when one file of it now has other labels than the rest.
void RecordGripper(const std::string& dataset, const GripperModel& gripper, bool all,
                   DatasetLock* lock) {
  if (lock) lock->Lock(DatasetLock::kManifest, true);
  ScopedSlot hold_manifest(lock, DatasetLock::kManifest);
  DatasetManifest manifest = ReadDatasetManifest(dataset);
  ConfigWriter writer;
  gripper.Write(&writer);
  if (all || manifest.gripper_yaml == writer.Text()) {
    manifest.gripper_yaml = writer.Text();
  } else {
    manifest.gripper_yaml.clear();
    std::fprintf(stderr,
                 "bingrasp-annotate: %s now holds labels of two grippers; its dataset.json "
                 "records none (re-label the whole dataset to record one)\n",
                 dataset.c_str());
  }
  WriteDatasetManifest(dataset, manifest);
}

int Run(const Options& opt) {
  CheckSetPrefixes(opt.sets, {"annotate", "gripper"},
                   "bingrasp-annotate takes annotate.KEY=VALUE and gripper.KEY=VALUE");
  const bool in_place = opt.out_dir.empty();
  const std::string folder = DatasetFolderOf(opt.input);
  // A dataset being written, or one whose run died, is not re-labelled unless asked.
  if (!folder.empty() && !opt.partial) {
    const std::string reason = DatasetIncompleteReason(folder);
    if (!reason.empty()) {
      throw InputError(folder + ": " + reason +
                       "; or pass --partial to label the scene files present now");
    }
  }
  std::error_code ec;  // the folder's dataset.json, if it has one (gripper, manifest record)
  const std::string dataset =
      !folder.empty() && fs::is_regular_file(fs::path(folder) / "dataset.json", ec) ? folder : "";
  std::string gripper_path;
  ConfigMap gripper_root = ResolveGripperConfig(opt, folder, &gripper_path);
  for (const std::string& set : SetsUnder(opt.sets, "gripper", false)) {
    gripper_root.Override(set.substr(std::string("gripper.").size()), "--set " + set);
  }
  const GripperModel gripper = GripperFromConfig(gripper_root);
  const std::vector<std::string> annotate_sets = SetsUnder(opt.sets, "annotate", false);
  const int jobs = ResolveJobs(opt.jobs);
  const std::vector<std::string> scenes = SelectScenes(opt);
  const bool whole_dataset = fs::is_directory(opt.input) && opt.scenes.empty();

  if (in_place) {
    CheckWritableBeforeWork(scenes, whole_dataset ? opt.input : std::string());
  } else {
    std::error_code ec;
    if (fs::exists(opt.out_dir, ec) && !fs::is_directory(opt.out_dir, ec)) {
      throw InputError(opt.out_dir + ": --out must be a folder for the sidecar label files");
    }
    fs::create_directories(opt.out_dir, ec);
    if (ec) throw InputError(opt.out_dir + ": cannot create the label folder: " + ec.message());
    CheckWritableBeforeWork({(fs::path(opt.out_dir) / "x").string()}, "");
  }
  // In place, annotate holds the dataset's writers lock exclusively: no gen run writes the
  // scenes while they are re-labelled, and no second annotate re-labels them at once.
  std::unique_ptr<DatasetLock> lock;
  if (in_place && !folder.empty()) {
    lock = std::make_unique<DatasetLock>(folder);
    if (!lock->TryLock(DatasetLock::kWriters, true)) {
      throw InputError(folder +
                       ": another bingrasp run (gen or annotate) is writing this dataset (its "
                       ".bingrasp.lock is held); wait for it to finish");
    }
  }
  if (in_place) CheckFreeSpace(scenes);

  // 1. Every scene file opens, validates and finds its meshes before any file is changed.
  RaycastDevice device;
  std::map<std::string, std::unique_ptr<LoadedLibrary>> libraries;
  const std::vector<SceneJob> work =
      PlanScenes(opt, scenes, in_place, annotate_sets, jobs, device, &libraries);

  // 2. Label each scene into a temporary file; 3. rename them all into place. A failure
  // before the renames leaves every file as it was.
  PendingFiles pending;
  Tally tally;
  LabelTally classes;  // every class map, named by its labeler
  long long views = 0;
  ProgressLine progress("annotate", static_cast<long long>(work.size()));
  for (size_t k = 0; k < work.size(); ++k) {
    const SceneJob& job = work[k];
    SceneRecord scene = ReadScene(job.path);
    RefuseCaptureScene(scene, job.path);
    const LoadedLibrary& loaded = *libraries.at(job.manifest_path);
    const std::unique_ptr<SceneGeometry> geometry =
        BuildSceneGeometry(device, loaded.library, *loaded.meshes, scene, job.asset_of_object);
    AnnotateScene(*geometry, gripper, job.options, jobs, &scene);
    scene.config_yaml = WithAnnotateSection(scene.config_yaml, job.options);
    const std::string tmp = TemporaryPathFor(job.target);
    pending.Add(tmp, job.target);
    if (in_place) {
      RewriteSceneLabels(job.path, scene, {}, tmp);
    } else {
      WriteSidecarLabels(tmp, scene);
    }
    for (size_t v = 0; v < scene.views.size(); ++v) {
      const ViewRecord& view = scene.views[v];
      tally.Add(view);
      classes.Add(view);
      ++views;
      if (opt.preview && view.labels_u8.count("suction") && !view.rgb.empty()) {
        WritePngOverlay(PreviewPath(job.target, v), view.rgb, view.labels_u8.at("suction"));
      }
    }
    progress.Update(static_cast<long long>(k + 1));
  }
  pending.Commit();
  progress.Finish();
  if (in_place && !dataset.empty()) {
    const bool all = whole_dataset || ResolveScenePaths(dataset).size() == scenes.size();
    RecordGripper(dataset, gripper, all, lock.get());
  }
  std::printf("bingrasp-annotate: %zu scenes, %lld views with gripper '%s' (%s)%s\n", work.size(),
              views, gripper.name.c_str(), gripper_path.c_str(),
              in_place ? "" : (", sidecar labels in " + opt.out_dir).c_str());
  std::printf("%s", classes.Summary().c_str());
  if (tally.object_px > 0) {
    std::printf(
        "suction scores: %lld object pixels, success %.2f%% (avoidance mode %.2f%%), "
        "seal holds %.2f%%, wrench holds %.2f%%\n",
        tally.object_px, Percent(tally.success_px, tally.object_px),
        Percent(tally.avoidance_px, tally.object_px), Percent(tally.seal_ok_px, tally.object_px),
        Percent(tally.wrench_ok_px, tally.object_px));
  }
  return kExitOk;
}

}  // namespace
}  // namespace bingrasp

int main(int argc, char** argv) {
  bingrasp::Options opt;
  CLI::App app{
      "Re-label scene files (suction, finger, region) from their exact geometry with a "
      "gripper file, without re-rendering. The annotate options and the gripper used are "
      "recorded with each view's labels.",
      "bingrasp-annotate"};
  bingrasp::ToolArgs common;
  bingrasp::AddToolArgs(app, &common);
  std::string stride;
  app.add_option("input", opt.input, "dataset folder or scene .h5 file")->required();
  app.add_option("--gripper", opt.gripper_path,
                 "gripper YAML (default: the gripper recorded in the dataset's dataset.json)");
  app.add_option("--objects", opt.objects_path,
                 "object manifest the scenes were made from (default: the dataset's, from "
                 "dataset.json, or the scene's file name beside the dataset)");
  app.add_option("--jobs", opt.jobs, "worker threads (0 = all cores)")->check(CLI::Range(0, 4096));
  app.add_option(
      "--stride", stride,
      "label every N-th pixel (default: the scene config's, 1); = --set annotate.stride=N");
  app.add_option("--out", opt.out_dir,
                 "write the labels as sidecar files LABELDIR/scene_XXXXXX.labels.h5 (labels/, "
                 "scores/, the gripper and options) instead of re-writing the scene files; "
                 "e.g. DIR/labels/NAME, which inspect and the Python loader find by NAME");
  app.add_option("--scenes", opt.scenes, "only the scenes with index in A:B (half-open), or 0:N");
  app.add_flag("--partial", opt.partial,
               "label a dataset that is not complete (no dataset.json, or scenes missing): "
               "only the scene files present now");
  app.add_flag("--preview", opt.preview,
               "write <scene>_viewNN_suction.png overlays (success green, failure red)");
  app.footer(
      "Keys for --set annotate.KEY=VALUE (default  # meaning [limits]; the scene's own config "
      "gives the starting values):\nannotate:\n" +
      bingrasp::OptionsHelp<bingrasp::AnnotateOptions>(2) +
      "Keys of the gripper file, also for --set gripper.KEY=VALUE:\n" +
      bingrasp::OptionsHelp<bingrasp::GripperModel>(2));
  int rc = 0;
  if (!bingrasp::ParseArgs(app, argc, argv, &rc)) return rc;
  opt.sets = common.sets;
  if (!stride.empty()) opt.sets.push_back("annotate.stride=" + stride);
  return bingrasp::RunTool("bingrasp-annotate", [&] { return bingrasp::Run(opt); });
}
