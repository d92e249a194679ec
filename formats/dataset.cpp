#include "formats/dataset.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "formats/atomic_file.h"
#include "formats/error.h"
#include "formats/image_io.h"
#include "formats/scene_io.h"

namespace fs = std::filesystem;

namespace bingrasp {

std::string SceneFileName(int64_t scene_index) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "scenes/scene_%06lld.h5", static_cast<long long>(scene_index));
  return buf;
}

std::string SidecarFileName(int64_t scene_index) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "scene_%06lld.labels.h5", static_cast<long long>(scene_index));
  return buf;
}

int64_t SceneIndexOfFile(const std::string& path) {
  const std::string name = fs::path(path).filename().string();
  if (name.size() == 15 && name.rfind("scene_", 0) == 0 && name.substr(12) == ".h5" &&
      std::all_of(name.begin() + 6, name.begin() + 12,
                  [](char c) { return c >= '0' && c <= '9'; })) {
    return std::stoll(name.substr(6, 6));
  }
  SceneReadOptions meta;
  meta.images = false;
  return ReadScene(path, meta).scene_index;
}

void WriteDatasetManifest(const std::string& dataset_dir, const DatasetManifest& m,
                          const std::string& file_name) {
  nlohmann::ordered_json j;
  j["format_version"] = m.format_version;
  j["generator_version"] = m.generator_version;
  j["git_sha"] = m.git_sha;
  j["seed"] = m.seed;
  j["num_scenes"] = m.num_scenes;
  j["num_views"] = m.num_views;
  j["objects_manifest"] = m.objects_manifest;
  j["config"] = m.config_yaml;
  j["gripper"] = m.gripper_yaml;
  std::vector<std::string> files = m.scene_files;
  std::sort(files.begin(), files.end());
  j["scene_files"] = files;
  if (!m.json_extra.empty()) {
    nlohmann::ordered_json extra;
    try {
      extra = nlohmann::ordered_json::parse(m.json_extra);
    } catch (const nlohmann::json::exception& e) {
      throw WorkError("dataset.json extra fields are not valid JSON: " + std::string(e.what()));
    }
    if (!extra.is_object()) throw WorkError("dataset.json extra fields must be a JSON object");
    for (auto it = extra.begin(); it != extra.end(); ++it) j[it.key()] = it.value();
  }
  const std::string path = (fs::path(dataset_dir) / file_name).string();
  WriteFileAtomic(path, j.dump(2) + "\n");
}

DatasetManifest ReadDatasetManifest(const std::string& dataset_dir, const std::string& file_name) {
  const std::string path = (fs::path(dataset_dir) / file_name).string();
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": not found (is this a bingrasp dataset folder?)");
  std::stringstream buf;
  buf << in.rdbuf();
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(buf.str());
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path + ": malformed JSON: " + e.what());
  }
  DatasetManifest m;
  auto get = [&](const char* key, auto* value, bool required) {
    if (!j.is_object() || !j.contains(key)) {
      if (required) throw InputError(path + ": missing key '" + std::string(key) + "'");
      return;
    }
    try {
      j.at(key).get_to(*value);
    } catch (const nlohmann::json::exception&) {
      throw InputError(path + ": key '" + std::string(key) + "' has the wrong type");
    }
  };
  get("format_version", &m.format_version, true);
  if (m.format_version != 1) {
    throw InputError(path + ": has format_version " + std::to_string(m.format_version) +
                     "; this build reads format_version 1");
  }
  get("generator_version", &m.generator_version, false);
  get("git_sha", &m.git_sha, false);
  get("seed", &m.seed, false);
  get("num_scenes", &m.num_scenes, false);
  get("num_views", &m.num_views, false);
  get("objects_manifest", &m.objects_manifest, false);
  get("config", &m.config_yaml, false);
  get("gripper", &m.gripper_yaml, false);
  get("scene_files", &m.scene_files, true);
  nlohmann::ordered_json extra = nlohmann::ordered_json::object();
  static const char* kKnown[] = {
      "format_version", "generator_version", "git_sha", "seed",    "num_scenes",
      "num_views",      "objects_manifest",  "config",  "gripper", "scene_files"};
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (std::find(std::begin(kKnown), std::end(kKnown), it.key()) == std::end(kKnown)) {
      extra[it.key()] = it.value();
    }
  }
  if (!extra.empty()) m.json_extra = extra.dump();
  return m;
}

std::vector<std::string> ResolveScenePaths(const std::string& file_or_dataset_dir) {
  std::error_code ec;
  const fs::path p(file_or_dataset_dir);
  if (fs::is_regular_file(p, ec)) return {p.string()};
  if (!fs::is_directory(p, ec)) {
    throw InputError(file_or_dataset_dir + ": no such scene file or dataset folder");
  }
  std::vector<std::string> out;
  if (fs::is_regular_file(p / "dataset.json", ec)) {
    const DatasetManifest m = ReadDatasetManifest(p.string());
    for (const auto& f : m.scene_files) {
      const fs::path scene = p / f;
      if (!fs::is_regular_file(scene, ec)) {
        throw InputError((p / "dataset.json").string() + ": lists '" + f +
                         "', which does not exist");
      }
      out.push_back(scene.string());
    }
  } else {
    fs::path scenes = fs::is_directory(p / "scenes", ec) ? p / "scenes" : p;
    for (const auto& e : fs::directory_iterator(scenes, ec)) {
      if (e.is_regular_file() && e.path().extension() == ".h5") out.push_back(e.path().string());
    }
    std::sort(out.begin(), out.end());
  }
  if (out.empty()) {
    throw InputError(file_or_dataset_dir + ": holds no scene files (expected scenes/*.h5)");
  }
  return out;
}

}  // namespace bingrasp
