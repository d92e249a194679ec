// COCO instances export: OUT/images/<scene_XXXXXX_view_NNN>.png and one
// OUT/annotations/instances_<split>.json per split (dataset.json "splits", else "all").
// Each visible object of a view is one annotation: segmentation as compressed RLE (the COCO
// format's column-major run lengths, alternately background and object, starting with
// background, packed as the COCO "counts" string), area = mask pixels, bbox = [x, y, w, h]
// of the mask in pixels (x, y = top-left corner of the top-left pixel). Categories: the
// objects of the manifest in its order (id = position + 1), supercategory = material class.
#include <filesystem>
#include <nlohmann/json.hpp>

#include "export/coco_rle.h"
#include "export/exporter.h"
#include "formats/atomic_file.h"
#include "formats/error.h"
#include "formats/image_io.h"
#include "formats/manifest.h"

namespace fs = std::filesystem;
using nlohmann::ordered_json;

namespace bingrasp {

std::string CocoRleString(const std::vector<uint32_t>& counts) {
  std::string s;
  for (size_t i = 0; i < counts.size(); ++i) {
    // From the third run on, each count is stored as the difference to the count two runs
    // back (runs alternate, so that is the previous run of the same kind).
    int64_t x = counts[i];
    if (i > 2) x -= counts[i - 2];
    bool more = true;
    while (more) {
      int64_t c = x & 0x1f;
      x >>= 5;  // arithmetic shift: negative differences keep their sign
      more = (c & 0x10) ? x != -1 : x != 0;
      if (more) c |= 0x20;
      s.push_back(static_cast<char>(c + 48));
    }
  }
  return s;
}

std::vector<uint32_t> CocoRunLengths(const Raster<uint16_t>& instance, uint16_t id) {
  std::vector<uint32_t> counts;
  bool current = false;  // runs start with background
  uint32_t run = 0;
  for (int u = 0; u < instance.width; ++u) {
    for (int v = 0; v < instance.height; ++v) {
      const bool on = instance.at(u, v) == id;
      if (on != current) {
        counts.push_back(run);
        run = 0;
        current = on;
      }
      ++run;
    }
  }
  counts.push_back(run);
  return counts;
}

std::vector<std::pair<std::string, MaterialClass>> CategoriesOf(const ExportSource& source,
                                                                const SceneRecord& first,
                                                                std::vector<std::string>* notes) {
  std::vector<std::pair<std::string, MaterialClass>> cats;
  std::string given;
  if (const auto manifest = SourceManifest(source, first, &given)) {
    for (const auto& o : manifest->objects) cats.emplace_back(o.name, o.material);
    return cats;
  }
  notes->push_back("object manifest '" + given +
                   "' not found: categories are the objects seen in the scenes, by name");
  return cats;
}

size_t CategoryIndex(std::vector<std::pair<std::string, MaterialClass>>* cats,
                     const std::string& name, MaterialClass material) {
  for (size_t c = 0; c < cats->size(); ++c) {
    if ((*cats)[c].first == name) return c;
  }
  cats->emplace_back(name, material);
  return cats->size() - 1;
}

namespace {

class CocoExporter : public Exporter {
 public:
  void Run(const ExportSource& source, const std::string& out, ExportSummary* summary) override {
    fs::create_directories(fs::path(out) / "images");
    fs::create_directories(fs::path(out) / "annotations");
    std::vector<std::pair<std::string, MaterialClass>> cats;
    std::map<size_t, ordered_json> images_of_row, anns_of_row;
    int64_t image_id = 0, ann_id = 0;
    for (size_t row = 0; row < source.size(); ++row) {
      const SceneRecord scene = source.Load(row);
      if (row == 0) cats = CategoriesOf(source, scene, &summary->notes);
      ordered_json images = ordered_json::array(), anns = ordered_json::array();
      for (size_t vi = 0; vi < scene.views.size(); ++vi) {
        const ViewRecord& v = scene.views[vi];
        if (v.rgb.empty() || v.instance.empty()) {
          throw InputError(source.scene_path(row) + ": view " + std::to_string(vi) +
                           " lacks rgb or instance (COCO needs both)");
        }
        const std::string stem = ViewStem(source.scene_index(row), vi);
        WritePngRgb((fs::path(out) / "images" / (stem + ".png")).string(), v.rgb);
        ++image_id;
        images.push_back({{"id", image_id},
                          {"file_name", stem + ".png"},
                          {"width", v.instance.width},
                          {"height", v.instance.height},
                          {"scene_index", source.scene_index(row)},
                          {"view", vi}});
        ++summary->views;
        for (size_t k = 0; k < scene.objects.size(); ++k) {
          const SceneObject& obj = scene.objects[k];
          const int64_t cat =
              static_cast<int64_t>(CategoryIndex(&cats, obj.name, obj.material)) + 1;
          const uint16_t id = static_cast<uint16_t>(k + 1);
          int umin = v.instance.width, vmin = v.instance.height, umax = -1, vmax = -1;
          int64_t area = 0;
          for (int y = 0; y < v.instance.height; ++y) {
            for (int x = 0; x < v.instance.width; ++x) {
              if (v.instance.at(x, y) != id) continue;
              ++area;
              umin = std::min(umin, x), umax = std::max(umax, x);
              vmin = std::min(vmin, y), vmax = std::max(vmax, y);
            }
          }
          if (area == 0) continue;
          ordered_json seg = {{"size", {v.instance.height, v.instance.width}},
                              {"counts", CocoRleString(CocoRunLengths(v.instance, id))}};
          anns.push_back({{"id", ++ann_id},
                          {"image_id", image_id},
                          {"category_id", cat},
                          {"segmentation", seg},
                          {"area", area},
                          {"bbox", {umin, vmin, umax - umin + 1, vmax - vmin + 1}},
                          {"iscrowd", 0},
                          {"instance_id", id}});
          ++summary->items;
        }
      }
      images_of_row[row] = images;
      anns_of_row[row] = anns;
    }
    ordered_json categories = ordered_json::array();
    for (size_t c = 0; c < cats.size(); ++c) {
      categories.push_back({{"id", c + 1},
                            {"name", cats[c].first},
                            {"supercategory", MaterialClassName(cats[c].second)}});
    }
    for (const auto& [split, rows] : source.splits()) {
      ordered_json j;
      j["info"] = {{"description", "bingrasp export of " + source.root()},
                   {"version", source.manifest().generator_version},
                   {"split", split}};
      j["images"] = ordered_json::array();
      j["annotations"] = ordered_json::array();
      for (size_t row : rows) {
        for (const auto& im : images_of_row[row]) j["images"].push_back(im);
        for (const auto& a : anns_of_row[row]) j["annotations"].push_back(a);
      }
      j["categories"] = categories;
      WriteFileAtomic((fs::path(out) / "annotations" / ("instances_" + split + ".json")).string(),
                      j.dump() + "\n");
    }
  }
};

}  // namespace

std::unique_ptr<Exporter> MakeCocoExporter(const ExportOptions&) {
  return std::make_unique<CocoExporter>();
}

}  // namespace bingrasp
