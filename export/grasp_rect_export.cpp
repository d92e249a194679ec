// Grasp-rectangle exports from the per-pixel finger labels (formats/finger_rects.h says how
// rectangles are extracted, scored and non-maximum-suppressed per object).
//
// Angle mapping: bingrasp's bin k is the closing direction theta_k = -90 deg + 15 deg k in the
// image, measured from +u (right) towards +v (down); every rectangle takes its bin's centre.
// Score: the share of the 5x5 pixels around the labelled pixel that succeed at the same bin,
// in (0, 1] (1 = inside a fully successful patch). Width: scores/finger_width (the distance
// between the two contacts, metres) x fx / z. Height: --jaw-size-m x fx / z.
//
// graspnet-rect (GraspNet-1Billion's layout, camera folder "bingrasp"):
//   OUT/scenes/scene_XXXX/bingrasp/{rgb,depth,label}/NNNN.png (depth uint16 mm; label =
//   instance ids), rect/NNNN.npy (float32 N x 7 rows: centre_x, centre_y, open_x, open_y,
//   height, score, object_id), camK.npy (3x3 float64, view 0); OUT/object_names.txt lists
//   the objects, line i = object_id i (0-based, the manifest's order). open = centre +
//   width/2 (cos theta, sin theta): the open point is where one jaw sits, opened.
// jacquard (Jacquard's per-image files; one image holds several objects here):
//   OUT/<scene_XXXXXX_view_NNN>/<stem>_RGB.png, <stem>_mask.png (objects 255),
//   <stem>_perfect_depth.tiff (float32 metres), <stem>_grasps.txt with one "x;y;theta;w;h"
//   line per grasp: centre (px), theta in degrees as above (Jacquard's loaders, e.g. GG-CNN's
//   `-theta` into its y-up angle, read it as the closing direction from +u towards +v), w =
//   opening width (px), h = jaw size (px).
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "export/exporter.h"
#include "formats/atomic_file.h"
#include "formats/error.h"
#include "formats/finger_rects.h"
#include "formats/image_io.h"

namespace fs = std::filesystem;

namespace bingrasp {
namespace {

// A .npy file (NumPy format 1.0): magic, header dict padded to 64 bytes, raw little-endian.
void WriteNpy(const std::string& path, const char* descr, const std::vector<size_t>& shape,
              const void* data, size_t bytes) {
  std::string dims;
  for (size_t d : shape) dims += std::to_string(d) + ", ";
  if (shape.size() > 1) dims.resize(dims.size() - 1);  // (N, 7) but (N,) for one dimension
  std::string header =
      "{'descr': '" + std::string(descr) + "', 'fortran_order': False, 'shape': (" + dims + "), }";
  while ((10 + header.size() + 1) % 64 != 0) header += ' ';
  header += '\n';
  std::string bytes_out = "\x93NUMPY";
  bytes_out += '\x01';
  bytes_out += '\x00';
  const uint16_t len = static_cast<uint16_t>(header.size());
  bytes_out += static_cast<char>(len & 0xff);
  bytes_out += static_cast<char>(len >> 8);
  bytes_out += header;
  bytes_out.append(static_cast<const char*>(data), bytes);
  WriteFileAtomic(path, bytes_out);
}

FingerRectOptions RectOptions(const ExportOptions& o) {
  if (!(o.nms_radius_px >= 0)) throw InputError("--nms-radius-px must be >= 0");
  if (o.max_grasps_per_object < 1) throw InputError("--max-grasps-per-object must be >= 1");
  if (!(o.jaw_size_m > 0)) throw InputError("--jaw-size-m must be positive");
  FingerRectOptions r;
  r.nms_radius_px = o.nms_radius_px;
  r.max_per_object = o.max_grasps_per_object;
  r.jaw_size_m = o.jaw_size_m;
  return r;
}

void RequireFingerLabels(const ExportSource& source, size_t row, size_t vi, const ViewRecord& v) {
  if (!v.labels_u8.count("finger") || !v.labels_u16.count("finger_angles") || v.rgb.empty()) {
    throw InputError(source.scene_path(row) + ": view " + std::to_string(vi) +
                     " lacks rgb, labels/finger or labels/finger_angles");
  }
}

class GraspnetRectExporter : public Exporter {
 public:
  explicit GraspnetRectExporter(const ExportOptions& o) : rect_(RectOptions(o)) {}
  void Run(const ExportSource& source, const std::string& out, ExportSummary* summary) override {
    std::vector<std::pair<std::string, MaterialClass>> cats;
    for (size_t row = 0; row < source.size(); ++row) {
      const SceneRecord scene = source.Load(row);
      if (row == 0) cats = CategoriesOf(source, scene, &summary->notes);
      char name[32];
      std::snprintf(name, sizeof(name), "scene_%04lld",
                    static_cast<long long>(source.scene_index(row)));
      const fs::path cam = fs::path(out) / "scenes" / name / "bingrasp";
      for (const char* sub : {"rgb", "depth", "label", "rect"}) fs::create_directories(cam / sub);
      for (size_t vi = 0; vi < scene.views.size(); ++vi) {
        const ViewRecord& v = scene.views[vi];
        RequireFingerLabels(source, row, vi, v);
        char ann[16];
        std::snprintf(ann, sizeof(ann), "%04zu", vi);
        WritePngRgb((cam / "rgb" / (std::string(ann) + ".png")).string(), v.rgb);
        if (!v.depth.empty()) {
          WritePngDepth16((cam / "depth" / (std::string(ann) + ".png")).string(), v.depth, 1000);
        }
        if (!v.instance.empty())
          WritePng16((cam / "label" / (std::string(ann) + ".png")).string(), v.instance);
        if (vi == 0) {
          double K[9];
          for (int i = 0; i < 9; ++i) K[i] = v.intrinsics.K(i / 3, i % 3);
          WriteNpy((cam / "camK.npy").string(), "<f8", {3, 3}, K, sizeof(K));
        }
        std::vector<float> rows;
        for (const FingerRect& r : ExtractFingerRects(v, rect_)) {
          int obj = -1;
          if (r.instance > 0 && r.instance <= static_cast<int>(scene.objects.size())) {
            const SceneObject& o = scene.objects[r.instance - 1];
            obj = static_cast<int>(CategoryIndex(&cats, o.name, o.material));
          }
          const double half = 0.5 * r.width_px;
          rows.insert(rows.end(), {static_cast<float>(r.centre_u), static_cast<float>(r.centre_v),
                                   static_cast<float>(r.centre_u + half * std::cos(r.theta_rad)),
                                   static_cast<float>(r.centre_v + half * std::sin(r.theta_rad)),
                                   static_cast<float>(r.height_px), static_cast<float>(r.score),
                                   static_cast<float>(obj)});
          ++summary->items;
        }
        WriteNpy((cam / "rect" / (std::string(ann) + ".npy")).string(), "<f4", {rows.size() / 7, 7},
                 rows.data(), rows.size() * sizeof(float));
        ++summary->views;
      }
    }
    std::string names;
    for (const auto& c : cats) names += c.first + "\n";
    WriteFileAtomic((fs::path(out) / "object_names.txt").string(), names);
  }

 private:
  FingerRectOptions rect_;
};

class JacquardExporter : public Exporter {
 public:
  explicit JacquardExporter(const ExportOptions& o) : rect_(RectOptions(o)) {}
  void Run(const ExportSource& source, const std::string& out, ExportSummary* summary) override {
    for (size_t row = 0; row < source.size(); ++row) {
      const SceneRecord scene = source.Load(row);
      for (size_t vi = 0; vi < scene.views.size(); ++vi) {
        const ViewRecord& v = scene.views[vi];
        RequireFingerLabels(source, row, vi, v);
        const std::string stem = ViewStem(source.scene_index(row), vi);
        const fs::path dir = fs::path(out) / stem;
        fs::create_directories(dir);
        WritePngRgb((dir / (stem + "_RGB.png")).string(), v.rgb);
        if (!v.instance.empty()) {
          Raster<uint8_t> mask(v.instance.width, v.instance.height, 1, 0);
          for (size_t i = 0; i < mask.data.size(); ++i) mask.data[i] = v.instance.data[i] ? 255 : 0;
          WritePngGray8((dir / (stem + "_mask.png")).string(), mask);
        }
        const Raster<float>& depth = v.depth_gt.empty() ? v.depth : v.depth_gt;
        if (!depth.empty()) WriteTiffFloat((dir / (stem + "_perfect_depth.tiff")).string(), depth);
        std::ostringstream txt;
        char line[160];
        for (const FingerRect& r : ExtractFingerRects(v, rect_)) {
          std::snprintf(line, sizeof(line), "%.2f;%.2f;%.2f;%.2f;%.2f\n", r.centre_u, r.centre_v,
                        r.theta_rad * 180.0 / 3.14159265358979323846, r.width_px, r.height_px);
          txt << line;
          ++summary->items;
        }
        WriteFileAtomic((dir / (stem + "_grasps.txt")).string(), txt.str());
        ++summary->views;
      }
    }
  }

 private:
  FingerRectOptions rect_;
};

}  // namespace

std::unique_ptr<Exporter> MakeGraspnetRectExporter(const ExportOptions& options) {
  return std::make_unique<GraspnetRectExporter>(options);
}
std::unique_ptr<Exporter> MakeJacquardExporter(const ExportOptions& options) {
  return std::make_unique<JacquardExporter>(options);
}

}  // namespace bingrasp
