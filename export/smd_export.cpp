// SMD material crops (the Corner-Grasp paper's SMD-Net data): crop_px x crop_px RGB crops
// around grasp points, labelled metallic / transparent / other.
//   OUT/{metallic,transparent,other}/<scene_XXXXXX_view_NNN>_<k>.png   (torchvision ImageFolder)
//   OUT/index.csv, OUT/index.json   one row per crop: file, class, split, scene, view, centre
//                                   pixel, grasp pixel it was drawn around, instance, object
// Per view, grasp pixels are drawn (with replacement) from the success pixels of
// labels/suction and labels/finger, each pixel weighted by how many of the two succeed there
// (1 or 2); the crop centre is that pixel plus Gaussian noise of sigma_px in u and v. The
// crop's class is the material of the object under the centre pixel (the view's material
// map, else the instance map and /objects). Draws whose centre is on no object or whose crop
// leaves the image are rejected (at most 10 draws per wanted crop). All randomness comes from
// the stream (seed, scene index, "smd/view<N>"). --balanced keeps the same number of crops
// of every class present (the rarest class's count, chosen by the same seeded stream).
// Works on any scene file with rgb and a material map, e.g. bingrasp-reproject's --hdf5
// output of a real capture (its labels plus the material classes of the hand label).
#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "export/exporter.h"
#include "formats/atomic_file.h"
#include "formats/error.h"
#include "formats/image_io.h"
#include "formats/labels.h"
#include "formats/manifest.h"
#include "formats/random.h"

namespace fs = std::filesystem;
using nlohmann::ordered_json;

namespace bingrasp {
namespace {

// The ImageFolder class folders: other, metallic, transparent (formats/manifest.h).
constexpr int kNumMaterials = 3;
const char* MaterialDir(int material) {
  return MaterialClassName(static_cast<MaterialClass>(material));
}

struct Crop {
  size_t row = 0, view = 0;
  int u = 0, v = 0;              // crop centre
  int grasp_u = 0, grasp_v = 0;  // grasp pixel it was drawn around
  int instance = 0;
  int material = 0;
  std::string object;
  int k = 0;  // crop number within the view
};

Raster<uint8_t> MaterialMap(const SceneRecord& scene, const ViewRecord& v,
                            const std::string& where) {
  if (!v.material.empty()) return v.material;
  if (v.instance.empty()) {
    throw InputError(where +
                     ": has neither a material map nor an instance map (SMD crops need "
                     "the material class under each pixel)");
  }
  Raster<uint8_t> m(v.instance.width, v.instance.height, 1, kMaterialNone);
  for (size_t i = 0; i < m.data.size(); ++i) {
    const uint16_t id = v.instance.data[i];
    if (id > 0 && id <= scene.objects.size()) {
      m.data[i] = static_cast<uint8_t>(scene.objects[id - 1].material);
    }
  }
  return m;
}

class SmdExporter : public Exporter {
 public:
  explicit SmdExporter(const ExportOptions& o) : opt_(o) {
    if (opt_.crop_px < 8 || opt_.crop_px > 1024) throw InputError("--crop-px must be in 8..1024");
    if (!(opt_.sigma_px >= 0)) throw InputError("--sigma-px must be >= 0");
    if (opt_.crops_per_view < 1) throw InputError("--crops-per-view must be >= 1");
  }

  void Run(const ExportSource& source, const std::string& out, ExportSummary* summary) override {
    for (int m = 0; m < kNumMaterials; ++m) fs::create_directories(fs::path(out) / MaterialDir(m));
    std::map<size_t, std::string> split_of;
    for (const auto& [name, rows] : source.splits()) {
      for (size_t r : rows) split_of[r] = name;
    }
    // Pass 1: draw every crop centre (labels and material only).
    std::vector<Crop> crops;
    int64_t rejected = 0;
    for (size_t row = 0; row < source.size(); ++row) {
      const SceneRecord scene = source.Load(row);
      for (size_t vi = 0; vi < scene.views.size(); ++vi) {
        rejected += Draw(source, scene, row, vi, &crops);
        ++summary->views;
      }
    }
    if (opt_.balanced) Balance(&crops, &summary->notes);
    // Pass 2: cut the chosen crops, scene by scene.
    ordered_json index = ordered_json::array();
    std::ostringstream csv;
    csv << "file,class,split,scene,view,u,v,grasp_u,grasp_v,instance_id,object\n";
    size_t next = 0;
    for (size_t row = 0; row < source.size() && next < crops.size(); ++row) {
      if (crops[next].row != row) continue;
      const SceneRecord scene = source.Load(row);
      for (; next < crops.size() && crops[next].row == row; ++next) {
        const Crop& c = crops[next];
        const ViewRecord& v = scene.views[c.view];
        const std::string file = std::string(MaterialDir(c.material)) + "/" +
                                 ViewStem(source.scene_index(row), c.view) + "_" +
                                 std::to_string(c.k) + ".png";
        Raster<uint8_t> img(opt_.crop_px, opt_.crop_px, 3);
        const int u0 = c.u - opt_.crop_px / 2, v0 = c.v - opt_.crop_px / 2;
        for (int y = 0; y < opt_.crop_px; ++y) {
          for (int x = 0; x < opt_.crop_px; ++x) {
            for (int ch = 0; ch < 3; ++ch) img.at(x, y, ch) = v.rgb.at(u0 + x, v0 + y, ch);
          }
        }
        WritePngRgb((fs::path(out) / file).string(), img);
        const std::string split = split_of.count(row) ? split_of[row] : "";
        csv << file << "," << MaterialDir(c.material) << "," << split << ","
            << source.scene_index(row) << "," << c.view << "," << c.u << "," << c.v << ","
            << c.grasp_u << "," << c.grasp_v << "," << c.instance << "," << c.object << "\n";
        index.push_back({{"file", file},
                         {"class", MaterialDir(c.material)},
                         {"split", split},
                         {"scene", source.scene_index(row)},
                         {"view", c.view},
                         {"u", c.u},
                         {"v", c.v},
                         {"grasp_u", c.grasp_u},
                         {"grasp_v", c.grasp_v},
                         {"instance_id", c.instance},
                         {"object", c.object}});
        ++summary->items;
      }
    }
    int64_t count[3] = {0, 0, 0};
    for (const auto& c : crops) ++count[c.material];
    ordered_json j;
    j["crop_px"] = opt_.crop_px;
    j["sigma_px"] = opt_.sigma_px;
    j["crops_per_view"] = opt_.crops_per_view;
    j["balanced"] = opt_.balanced;
    j["seed"] = opt_.seed;
    j["counts"] = ordered_json::object();
    for (int m = 0; m < kNumMaterials; ++m) j["counts"][MaterialDir(m)] = count[m];
    j["rejected_draws"] = rejected;
    j["crops"] = index;
    WriteFileAtomic((fs::path(out) / "index.json").string(), j.dump(1) + "\n");
    WriteFileAtomic((fs::path(out) / "index.csv").string(), csv.str());
    summary->notes.push_back("crops: other " + std::to_string(count[0]) + ", metallic " +
                             std::to_string(count[1]) + ", transparent " +
                             std::to_string(count[2]));
  }

 private:
  // Draws up to crops_per_view crops of one view; returns the number of rejected draws.
  int64_t Draw(const ExportSource& source, const SceneRecord& scene, size_t row, size_t vi,
               std::vector<Crop>* crops) const {
    const ViewRecord& v = scene.views[vi];
    const std::string where = source.scene_path(row) + " view " + std::to_string(vi);
    if (v.rgb.empty()) throw InputError(where + ": has no rgb image");
    const Raster<uint8_t> material = MaterialMap(scene, v, where);
    const auto s = v.labels_u8.find("suction");
    const auto f = v.labels_u8.find("finger");
    if (s == v.labels_u8.end() && f == v.labels_u8.end()) {
      throw InputError(where + ": has neither labels/suction nor labels/finger");
    }
    std::vector<int64_t> pixels;
    std::vector<double> cumulative;
    double total = 0;
    for (size_t i = 0; i < material.data.size(); ++i) {
      const int w = (s != v.labels_u8.end() && s->second.data[i] == kLabelSuccess) +
                    (f != v.labels_u8.end() && f->second.data[i] == kLabelSuccess);
      if (w == 0) continue;
      total += w;
      pixels.push_back(static_cast<int64_t>(i));
      cumulative.push_back(total);
    }
    if (pixels.empty()) return 0;
    RandomStream rng(opt_.seed, source.scene_index(row), "smd/view" + std::to_string(vi));
    const int half = opt_.crop_px / 2;
    int made = 0;
    int64_t rejected = 0;
    for (int attempt = 0; attempt < 10 * opt_.crops_per_view && made < opt_.crops_per_view;
         ++attempt) {
      const double r = rng.Uniform(0, total);
      const size_t pick =
          std::upper_bound(cumulative.begin(), cumulative.end(), r) - cumulative.begin();
      const int64_t p = pixels[std::min(pick, pixels.size() - 1)];
      const int gu = static_cast<int>(p % material.width),
                gv = static_cast<int>(p / material.width);
      const int cu = static_cast<int>(std::lround(gu + rng.Normal(0, opt_.sigma_px)));
      const int cv = static_cast<int>(std::lround(gv + rng.Normal(0, opt_.sigma_px)));
      if (cu - half < 0 || cv - half < 0 || cu - half + opt_.crop_px > material.width ||
          cv - half + opt_.crop_px > material.height || material.at(cu, cv) > 2) {
        ++rejected;
        continue;
      }
      Crop c;
      c.row = row, c.view = vi, c.u = cu, c.v = cv, c.grasp_u = gu, c.grasp_v = gv;
      c.material = material.at(cu, cv);
      c.instance = v.instance.empty() ? 0 : v.instance.at(cu, cv);
      if (c.instance > 0 && c.instance <= static_cast<int>(scene.objects.size())) {
        c.object = scene.objects[c.instance - 1].name;
      }
      c.k = made++;
      crops->push_back(c);
    }
    return rejected;
  }

  void Balance(std::vector<Crop>* crops, std::vector<std::string>* notes) const {
    std::vector<size_t> of[3];
    for (size_t i = 0; i < crops->size(); ++i) of[(*crops)[i].material].push_back(i);
    size_t keep = SIZE_MAX;
    std::string missing;
    for (int c = 0; c < 3; ++c) {
      if (of[c].empty()) {
        missing += std::string(missing.empty() ? "" : ", ") + MaterialDir(c);
      } else {
        keep = std::min(keep, of[c].size());
      }
    }
    if (!missing.empty()) notes->push_back("balanced: no crops of " + missing);
    RandomStream rng(opt_.seed, 0, "smd/balance");
    std::vector<bool> chosen(crops->size(), false);
    for (auto& list : of) {
      // Partial Fisher-Yates: the first `keep` entries become a uniform sample.
      for (size_t i = 0; i < list.size() && i < keep; ++i) {
        std::swap(
            list[i],
            list[rng.UniformInt(static_cast<int64_t>(i), static_cast<int64_t>(list.size()) - 1)]);
        chosen[list[i]] = true;
      }
    }
    std::vector<Crop> kept;
    for (size_t i = 0; i < crops->size(); ++i) {
      if (chosen[i]) kept.push_back((*crops)[i]);
    }
    *crops = kept;
  }

  ExportOptions opt_;
};

}  // namespace

std::unique_ptr<Exporter> MakeSmdExporter(const ExportOptions& options) {
  return std::make_unique<SmdExporter>(options);
}

}  // namespace bingrasp
