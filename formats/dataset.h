// A dataset folder: scenes/scene_XXXXXX.h5 and a dataset.json manifest.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace bingrasp {

struct DatasetManifest {
  int format_version = 1;
  std::string generator_version;
  std::string git_sha;
  uint64_t seed = 0;
  std::string config_yaml;
  std::string objects_manifest;
  std::string gripper_yaml;  // resolved gripper, "" if no labels
  int64_t num_scenes = 0;
  int64_t num_views = 0;
  std::vector<std::string> scene_files;  // relative to the dataset folder, sorted
  std::string json_extra;                // a JSON object text merged in ("counts", ...)
};

// "scenes/scene_000042.h5"
std::string SceneFileName(int64_t scene_index);

// "scene_000042.labels.h5": the sidecar label file of a scene in a label set folder.
std::string SidecarFileName(int64_t scene_index);
// Scene index of a scene file: from its name (scene_XXXXXX.h5), else its scene_index attribute.
int64_t SceneIndexOfFile(const std::string& path);

// Writes DIR/dataset.json (or DIR/<file_name>) atomically.
void WriteDatasetManifest(const std::string& dataset_dir, const DatasetManifest& manifest,
                          const std::string& file_name = "dataset.json");
// Reads DIR/dataset.json (or DIR/<file_name>); throws InputError naming the file when
// missing or malformed.
DatasetManifest ReadDatasetManifest(const std::string& dataset_dir,
                                    const std::string& file_name = "dataset.json");

// Scene files of a path that is either a scene file or a dataset folder (via dataset.json,
// or by listing scenes/*.h5 when dataset.json is absent). Throws InputError if none.
std::vector<std::string> ResolveScenePaths(const std::string& file_or_dataset_dir);

}  // namespace bingrasp
