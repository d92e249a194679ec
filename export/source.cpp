// ExportSource and the helpers shared by exporters.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "export/exporter.h"
#include "formats/error.h"
#include "formats/image_io.h"
#include "formats/scene_io.h"

namespace fs = std::filesystem;

namespace bingrasp {
namespace {

std::string SidecarPath(const std::string& labels_dir, int64_t scene_index) {
  return (fs::path(labels_dir) / SidecarFileName(scene_index)).string();
}

// dataset.json "splits": {name: [scene index | "scenes/scene_XXXXXX.h5", ...]} (or
// {name: {"scenes": [...]}}), mapped to rows of the source.
std::map<std::string, std::vector<size_t>> ParseSplits(const std::string& manifest_path,
                                                       const std::string& json_extra,
                                                       const std::vector<std::string>& rel,
                                                       const std::vector<int64_t>& index) {
  std::map<std::string, std::vector<size_t>> out;
  if (json_extra.empty()) return out;
  const nlohmann::json extra = nlohmann::json::parse(json_extra);
  if (!extra.contains("splits")) return out;
  const nlohmann::json& splits = extra["splits"];
  if (!splits.is_object()) throw InputError(manifest_path + ": 'splits' must be an object");
  for (auto it = splits.begin(); it != splits.end(); ++it) {
    nlohmann::json list = it.value();
    if (list.is_object() && list.contains("scenes")) list = list["scenes"];
    if (!list.is_array()) {
      throw InputError(manifest_path + ": splits." + it.key() + " must list scenes");
    }
    std::vector<size_t>& rows = out[it.key()];
    for (const auto& e : list) {
      size_t row = rel.size();
      for (size_t i = 0; i < rel.size(); ++i) {
        if ((e.is_number_integer() && e.get<int64_t>() == index[i]) ||
            (e.is_string() && e.get<std::string>() == rel[i])) {
          row = i;
          break;
        }
      }
      if (row == rel.size()) {
        throw InputError(manifest_path + ": splits." + it.key() + " names scene " + e.dump() +
                         ", which is not in scene_files");
      }
      rows.push_back(row);
    }
  }
  return out;
}

}  // namespace

ExportSource ExportSource::Open(const std::string& file_or_dir, const std::string& labels_dir) {
  ExportSource s;
  std::error_code ec;
  std::vector<std::string> rel;
  if (fs::is_directory(file_or_dir, ec)) {
    s.root_ = file_or_dir;
    s.is_dataset_ = fs::is_regular_file(fs::path(file_or_dir) / "dataset.json", ec);
    if (s.is_dataset_) s.manifest_ = ReadDatasetManifest(file_or_dir);
    s.scene_paths_ = ResolveScenePaths(file_or_dir);
  } else if (fs::is_regular_file(file_or_dir, ec)) {
    s.root_ = fs::path(file_or_dir).parent_path().string();
    if (s.root_.empty()) s.root_ = ".";
    s.scene_paths_ = {file_or_dir};
  } else {
    throw InputError(file_or_dir + ": no such scene file or dataset folder");
  }
  for (const auto& p : s.scene_paths_) {
    s.scene_indices_.push_back(SceneIndexOfFile(p));
    rel.push_back(fs::relative(p, s.root_, ec).generic_string());
  }
  if (!labels_dir.empty()) {
    if (!fs::is_directory(labels_dir, ec)) {
      throw InputError(labels_dir + ": no such label set folder (of scene_XXXXXX.labels.h5)");
    }
    for (int64_t idx : s.scene_indices_) {
      const std::string side = SidecarPath(labels_dir, idx);
      if (!fs::is_regular_file(side, ec)) {
        throw InputError(side + ": the label set has no sidecar for scene " + std::to_string(idx));
      }
    }
    s.labels_dir_ = labels_dir;
  }
  if (s.is_dataset_) {
    s.splits_ = ParseSplits((fs::path(file_or_dir) / "dataset.json").string(),
                            s.manifest_.json_extra, rel, s.scene_indices_);
  }
  if (s.splits_.empty()) {
    std::vector<size_t>& all = s.splits_["all"];
    for (size_t i = 0; i < s.scene_paths_.size(); ++i) all.push_back(i);
  }
  return s;
}

SceneRecord ExportSource::Load(size_t i, bool images) const {
  SceneReadOptions opt;
  opt.images = images;
  SceneRecord scene = ReadScene(scene_paths_[i], opt);
  if (!labels_dir_.empty() && images) {
    ReadSidecarLabels(SidecarPath(labels_dir_, scene_indices_[i]), &scene);
  }
  return scene;
}

std::string ViewStem(int64_t scene_index, size_t view) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "scene_%06lld_view_%03zu", static_cast<long long>(scene_index),
                view);
  return buf;
}

std::optional<Manifest> SourceManifest(const ExportSource& source, const SceneRecord& first,
                                       std::string* where) {
  const std::string given =
      source.is_dataset() ? source.manifest().objects_manifest : first.manifest_path;
  *where = given;
  std::error_code ec;
  for (const fs::path p : {fs::path(given), fs::path(source.root()) / given}) {
    if (given.empty() || !fs::is_regular_file(p, ec)) continue;
    return LoadManifest(p.string());
  }
  return std::nullopt;
}

std::string ResolveObjectMesh(const ExportSource& source, const SceneRecord& scene,
                              const SceneObject& object) {
  std::vector<fs::path> folders;
  // The dataset's manifest (dataset.json: objects_manifest, relative to the dataset folder)
  // first: scene files record only the manifest's file name and sha256.
  if (!source.manifest().objects_manifest.empty()) {
    const fs::path m(source.manifest().objects_manifest);
    folders.push_back((m.is_absolute() ? m : fs::path(source.root()) / m).parent_path());
  }
  const fs::path manifest(scene.manifest_path);
  folders.push_back(manifest.parent_path());
  folders.push_back(fs::path(source.root()) / manifest.parent_path());
  folders.push_back(fs::path(source.root()));
  std::error_code ec;
  std::string tried;
  for (const auto& f : folders) {
    const fs::path p = f / object.mesh_path;
    if (fs::is_regular_file(p, ec)) return p.string();
    tried += (tried.empty() ? "" : ", ") + p.string();
  }
  throw InputError("mesh of object '" + object.name + "' not found (tried " + tried +
                   "); run from the folder bingrasp-gen ran in, or next to the manifest " +
                   scene.manifest_path);
}

}  // namespace bingrasp
