// Dataset card: OUT/README.md (and OUT/card_preview.png) for people who receive or publish
// the dataset: what made it (versions, commit, seed, config hash, object manifest with each
// object's material and mass), counts, class balance (per-class pixel fractions of every
// label map), splits, and a preview sheet. OUT is usually the dataset folder itself (the
// card is written in place, atomically); the other files there are not touched.
#include <filesystem>
#include <map>
#include <sstream>

#include "export/exporter.h"
#include "formats/atomic_file.h"
#include "formats/error.h"
#include "formats/image_io.h"
#include "formats/manifest.h"
#include "formats/mesh.h"
#include "formats/preview.h"

namespace fs = std::filesystem;

namespace bingrasp {
namespace {

std::string Percent(double x) {
  char b[32];
  std::snprintf(b, sizeof(b), "%.2f%%", 100 * x);
  return b;
}

class CardExporter : public Exporter {
 public:
  bool writes_in_place() const override { return true; }

  void Run(const ExportSource& source, const std::string& out, ExportSummary* summary) override {
    std::map<std::string, double> pixels;  // class -> pixel count
    std::map<std::string, double> totals;  // map -> pixel count
    std::map<std::string, int64_t> instances;
    std::map<std::string, std::string> material_of;
    int64_t views = 0, objects = 0, settled = 0;
    std::vector<Raster<uint8_t>> sheet_rows;
    std::vector<std::string> captions;
    SceneRecord first;
    for (size_t row = 0; row < source.size(); ++row) {
      const SceneRecord scene = source.Load(row);
      if (row == 0) first = scene;
      views += static_cast<int64_t>(scene.views.size());
      objects += static_cast<int64_t>(scene.objects.size());
      settled += scene.physics.settled;
      for (const auto& o : scene.objects) {
        ++instances[o.name];
        material_of[o.name] = MaterialClassName(o.material);
      }
      double view_pixels = 0;
      for (const auto& v : scene.views)
        view_pixels += double(v.intrinsics.width) * v.intrinsics.height;
      for (const auto& [key, frac] : ClassFractions(scene)) {
        pixels[key] += frac * view_pixels;
      }
      for (const char* m : {"suction", "finger", "material", "region"}) totals[m] += view_pixels;
      if (sheet_rows.size() < 4 && !scene.views.empty()) {
        std::vector<PreviewPanel> keep;
        for (auto& p : ViewPanels(scene.views[0])) {
          if (p.name == "rgb" || p.name == "depth" || p.name == "suction" || p.name == "finger") {
            keep.push_back(std::move(p));
          }
        }
        sheet_rows.push_back(PanelRow(keep, 240));
        captions.push_back("scene " + std::to_string(scene.scene_index) + ", view 0");
      }
    }
    summary->views = views;
    if (!sheet_rows.empty()) {
      WritePngRgb((fs::path(out) / "card_preview.png").string(), StackRows(sheet_rows, captions));
    }
    const DatasetManifest& m = source.manifest();
    std::ostringstream md;
    md << "# bingrasp dataset `" << fs::path(fs::absolute(source.root())).filename().string()
       << "`\n\nSynthetic RGB-D bin-picking views with per-pixel analytic grasp labels for a "
          "suction + two-finger gripper (suction and finger maps: 0 background, 1 success, 2 "
          "failure, 255 ignore; 12 finger angle bins), made by bingrasp.\n\n";
    md << "![preview](card_preview.png)\n\n## Provenance\n\n";
    md << "| | |\n|---|---|\n";
    md << "| generator | bingrasp " << first.generator_version << " @ " << first.git_sha << " |\n";
    md << "| seed | " << first.seed << " |\n";
    md << "| config sha256 | `" << Sha256Hex(first.config_yaml) << "` |\n";
    md << "| objects manifest | `"
       << (m.objects_manifest.empty() ? first.manifest_path : m.objects_manifest) << "` |\n";
    if (!m.gripper_yaml.empty()) {
      md << "| gripper sha256 | `" << Sha256Hex(m.gripper_yaml) << "` |\n";
    }
    if (!source.labels_dir().empty()) md << "| label set | `" << source.labels_dir() << "` |\n";
    md << "\n## Counts\n\n";
    md << "- " << source.size() << " scenes, " << views << " views, " << objects
       << " object instances (" << settled << " scenes settled in physics)\n";
    std::map<std::string, const ObjectSpec*> spec_of;
    std::string manifest_where;
    const std::optional<Manifest> manifest = SourceManifest(source, first, &manifest_where);
    if (manifest) {
      for (const ObjectSpec& o : manifest->objects) spec_of[o.name] = &o;
    }
    md << "\n| object | material | instances | licence | source |\n|---|---|---|---|---|\n";
    int unlicensed = 0;
    for (const auto& [name, n] : instances) {
      const auto it = spec_of.find(name);
      const ObjectSpec* spec = it == spec_of.end() ? nullptr : it->second;
      const bool has = spec && !spec->licence.empty();
      unlicensed += !has;
      md << "| " << name << " | " << material_of[name] << " | " << n << " | "
         << (has ? spec->licence : "**not given**") << " | "
         << (spec && !spec->source.empty() ? spec->source : "") << " |\n";
    }
    if (!manifest) {
      md << "\nLicences: the object manifest (" << manifest_where
         << ") was not found; check the licence of each mesh before publishing.\n";
    } else if (unlicensed > 0) {
      md << "\nLicences: " << unlicensed << " object(s) have no `licence:` in the manifest; "
         << "check their meshes' licences before publishing.\n";
    } else {
      md << "\nLicences: from the object manifest's `licence:` keys.\n";
    }
    md << "\n## Class balance (share of all pixels)\n\n| map | class | share |\n|---|---|---|\n";
    for (const auto& [key, n] : pixels) {
      const std::string map = key.substr(0, key.find('/'));
      md << "| " << map << " | " << key.substr(key.find('/') + 1) << " | "
         << Percent(totals[map] > 0 ? n / totals[map] : 0) << " |\n";
    }
    md << "\n## Splits\n\n";
    for (const auto& [name, rows] : source.splits()) {
      md << "- `" << name << "`: " << rows.size() << " scenes\n";
    }
    if (source.splits().count("all")) {
      md << "\n(no splits in dataset.json yet: `bingrasp-dataset split` writes them)\n";
    }
    md << "\n## Loading\n\n```python\nfrom bingrasp.torch import GraspDataset  # pip install "
          "./python from the bingrasp repository\nds = GraspDataset(\"<this folder>\", "
          "split=\"all\")\n```\n";
    WriteFileAtomic((fs::path(out) / "README.md").string(), md.str());
    summary->items = 1;
  }
};

}  // namespace

std::unique_ptr<Exporter> MakeCardExporter(const ExportOptions&) {
  return std::make_unique<CardExporter>();
}

}  // namespace bingrasp
