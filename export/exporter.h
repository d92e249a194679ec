// Exporters: write a bingrasp dataset (or one scene file) in another format's layout.
//
// How to add an exporter (one file + one registry line):
//   1. Write export/<name>_export.cpp holding a class derived from Exporter whose Run()
//      reads scenes through the ExportSource and writes files under out_dir, and a factory
//        std::unique_ptr<Exporter> MakeNameExporter(const ExportOptions& options);
//      declared at the end of this header.
//   2. Add one line to the built-in table of Registry() in export/registry.cpp:
//        {"name", "one line saying what it writes", MakeNameExporter},
//   Code outside the library (a plug-in, a test) registers with one static line instead:
//        static ExporterRegistration reg{{"name", "what it writes", MakeNameExporter}};
// bingrasp-export --format name then finds it; RunExport stages the output in a sibling
// folder and renames it when complete, so an exporter never leaves partial output behind.
// Exporters depend on formats/ only (the file I/O layer), never on gen/ or annotate/.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "formats/dataset.h"
#include "formats/manifest.h"
#include "formats/scene.h"

namespace bingrasp {

// Options of every exporter; each reads the fields that apply to it.
struct ExportOptions {
  std::string labels_dir;  // sidecar label set to use instead of the scene files' labels
  uint64_t seed = 1;       // smd crop sampling
  // smd: crop size, Gaussian spread of the crop centre around a grasp pixel, crops per view
  int crop_px = 80;
  double sigma_px = 8.0;
  int crops_per_view = 24;
  bool balanced = false;  // smd: the same number of crops of each material class
  // bop: stored depth units per metre in depth/ PNGs (1000 = mm; BOP's depth_scale = 1000/x)
  double depth_units_per_m = 10000.0;
  // graspnet-rect, jacquard: suppression radius and grasps kept per object and view
  double nms_radius_px = 6.0;
  int max_grasps_per_object = 16;
  double jaw_size_m = 0.02;  // rectangle side along the jaws (finger breadth)
};

// The scenes to export: a dataset folder (dataset.json, splits) or a single scene file,
// with an optional sidecar label set replacing the scene files' labels.
class ExportSource {
 public:
  // Throws InputError naming the path when it is neither a scene file nor a dataset folder,
  // or when the label set lacks a sidecar for one of its scenes.
  static ExportSource Open(const std::string& file_or_dir, const std::string& labels_dir = "");

  size_t size() const { return scene_paths_.size(); }
  const std::string& scene_path(size_t i) const { return scene_paths_[i]; }
  int64_t scene_index(size_t i) const { return scene_indices_[i]; }
  // Reads scene i (with the sidecar's labels when a label set was given).
  SceneRecord Load(size_t i, bool images = true) const;

  bool is_dataset() const { return is_dataset_; }
  const std::string& root() const { return root_; }  // dataset folder or the file's folder
  const DatasetManifest& manifest() const { return manifest_; }  // empty for a single file
  const std::string& labels_dir() const { return labels_dir_; }
  // Split name -> rows of this source (dataset.json "splits"); {"all": every row} when the
  // dataset has none.
  const std::map<std::string, std::vector<size_t>>& splits() const { return splits_; }

 private:
  bool is_dataset_ = false;
  std::string root_;
  std::string labels_dir_;
  DatasetManifest manifest_;
  std::vector<std::string> scene_paths_;
  std::vector<int64_t> scene_indices_;
  std::map<std::string, std::vector<size_t>> splits_;
};

// What an export wrote, for the tool's summary line and the README figures.
struct ExportSummary {
  int64_t views = 0;
  int64_t items = 0;  // format-specific: annotations, crops, grasps, ...
  std::vector<std::string> notes;
};

class Exporter {
 public:
  virtual ~Exporter() = default;
  // Writes the export under out_dir (an empty folder the caller made). Throws InputError
  // for unusable input (naming file and reason), WorkError when writing fails.
  virtual void Run(const ExportSource& source, const std::string& out_dir,
                   ExportSummary* summary) = 0;
  // True for exporters that add files into an existing folder (the dataset card).
  virtual bool writes_in_place() const { return false; }
};

using ExporterFactory = std::unique_ptr<Exporter> (*)(const ExportOptions&);

struct ExporterInfo {
  std::string name;
  std::string description;
  ExporterFactory make = nullptr;
};

// Built-in exporters and any registered since, sorted by name.
std::vector<ExporterInfo> Exporters();
// Adds an exporter; throws WorkError if the name is taken.
void RegisterExporter(const ExporterInfo& info);
struct ExporterRegistration {
  explicit ExporterRegistration(const ExporterInfo& info) { RegisterExporter(info); }
};

// Runs exporter `format` on `input` into `out_dir`. The output is staged in a hidden sibling
// folder and renamed to out_dir when complete; out_dir must not exist yet (unless the
// exporter writes in place). Throws InputError for an unknown format (listing the known
// ones), an existing out_dir, or bad input.
ExportSummary RunExport(const std::string& format, const std::string& input,
                        const std::string& out_dir, const ExportOptions& options);

// ---- shared helpers for exporters ----
// "scene_000012_view_003"
std::string ViewStem(int64_t scene_index, size_t view);
// Object mesh of a scene (mesh_path is relative to the manifest's folder), tried relative to
// the scene's manifest path as given, to the dataset folder and to the current folder.
// Throws InputError naming the mesh when no candidate exists.
// The object manifest the source was made from (dataset.json's objects_manifest, relative
// to the dataset folder, or the first scene's `manifest`), loaded; nullopt when it is not
// found (then *where says what was looked for).
std::optional<Manifest> SourceManifest(const ExportSource& source, const SceneRecord& first,
                                       std::string* where);

std::string ResolveObjectMesh(const ExportSource& source, const SceneRecord& scene,
                              const SceneObject& object);

// Categories (name, material) from the dataset's object manifest, in its order; empty with a
// note when the manifest cannot be found (then callers add objects as they meet them).
std::vector<std::pair<std::string, MaterialClass>> CategoriesOf(const ExportSource& source,
                                                                const SceneRecord& first,
                                                                std::vector<std::string>* notes);
// Position of `name` in `cats`, appended (with `material`) when absent.
size_t CategoryIndex(std::vector<std::pair<std::string, MaterialClass>>* cats,
                     const std::string& name, MaterialClass material);

// ---- the built-in exporters (registry.cpp lists them) ----
std::unique_ptr<Exporter> MakeBopExporter(const ExportOptions& options);
std::unique_ptr<Exporter> MakeCocoExporter(const ExportOptions& options);
std::unique_ptr<Exporter> MakeSmdExporter(const ExportOptions& options);
std::unique_ptr<Exporter> MakeGraspnetRectExporter(const ExportOptions& options);
std::unique_ptr<Exporter> MakeJacquardExporter(const ExportOptions& options);
std::unique_ptr<Exporter> MakeCardExporter(const ExportOptions& options);

}  // namespace bingrasp
