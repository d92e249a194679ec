// The exporter registry and RunExport (see exporter.h for how to add an exporter).
#include "formats/registry.h"

#include <algorithm>
#include <filesystem>

#include "export/exporter.h"
#include "formats/atomic_file.h"
#include "formats/error.h"

namespace fs = std::filesystem;

namespace bingrasp {
namespace {

NamedRegistry<ExporterInfo>& Registry() {
  // One line per built-in exporter.
  static NamedRegistry<ExporterInfo> registry(
      "exporter",
      {
          {"bop", "BOP: scene_gt/scene_camera/scene_gt_info JSON, rgb, 16-bit depth, masks, models",
           MakeBopExporter},
          {"card", "dataset card README.md (provenance, counts, class balance, splits, preview)",
           MakeCardExporter},
          {"coco", "COCO instances: one JSON per split, RLE masks, bbox, area; images/",
           MakeCocoExporter},
          {"graspnet-rect",
           "GraspNet-1Billion rectangle grasps (.npy rows: centre, open point, "
           "height, score, object id) from the finger labels",
           MakeGraspnetRectExporter},
          {"jacquard", "Jacquard grasps (x;y;theta;w;h per line) from the finger labels",
           MakeJacquardExporter},
          {"smd", "SMD material crops (metallic/transparent/other ImageFolder + CSV/JSON index)",
           MakeSmdExporter},
      });
  return registry;
}

}  // namespace

std::vector<ExporterInfo> Exporters() {
  std::vector<ExporterInfo> all = Registry().All();
  std::sort(all.begin(), all.end(),
            [](const ExporterInfo& a, const ExporterInfo& b) { return a.name < b.name; });
  return all;
}

void RegisterExporter(const ExporterInfo& info) { Registry().Add(info); }

ExportSummary RunExport(const std::string& format, const std::string& input,
                        const std::string& out_dir, const ExportOptions& options) {
  const std::vector<ExporterInfo> all = Exporters();
  auto it =
      std::find_if(all.begin(), all.end(), [&](const ExporterInfo& e) { return e.name == format; });
  if (it == all.end()) {
    std::string known;
    for (const auto& e : all) known += (known.empty() ? "" : ", ") + e.name;
    throw InputError("--format '" + format + "' is not an exporter (known: " + known + ")");
  }
  const ExportSource source = ExportSource::Open(input, options.labels_dir);
  std::unique_ptr<Exporter> exporter = it->make(options);
  ExportSummary summary;
  std::error_code ec;
  if (exporter->writes_in_place()) {
    fs::create_directories(out_dir, ec);
    if (ec) throw WorkError(out_dir + ": cannot create the folder (" + ec.message() + ")");
    exporter->Run(source, out_dir, &summary);
    return summary;
  }
  if (fs::exists(out_dir, ec)) {
    throw InputError(out_dir +
                     ": already exists; give a new folder (exports never merge into "
                     "old output)");
  }
  const std::string staging = CreateStagingFolder(out_dir);
  try {
    exporter->Run(source, staging, &summary);
    CommitStagingFolder(staging, out_dir);
  } catch (...) {
    fs::remove_all(staging, ec);
    throw;
  }
  return summary;
}

}  // namespace bingrasp
