// BOP export (the BOP toolkit's dataset layout, docs/bop_datasets_format.md of bop_toolkit):
//   OUT/camera.json                      cx, cy, fx, fy, width, height, depth_scale
//   OUT/models/obj_XXXXXX.ply            model in millimetres (the object frame, scaled)
//   OUT/models/models_info.json          obj_id -> diameter, min_x/y/z, size_x/y/z (mm)
//   OUT/<split>/<scene_id:06d>/          split = dataset.json split name, else "train_pbr"
//     rgb/<im_id:06d>.png, depth/<im_id:06d>.png (uint16; mm = value * depth_scale)
//     mask/<im_id>_<gt_idx:06d>.png      full silhouette of object gt_idx (0/255)
//     mask_visib/<im_id>_<gt_idx>.png    its visible part (the instance map)
//     scene_gt.json       im_id -> [{cam_R_m2c (row-major 3x3), cam_t_m2c (mm), obj_id}]
//     scene_camera.json   im_id -> {cam_K, depth_scale, cam_R_w2c, cam_t_w2c (mm)}
//     scene_gt_info.json  im_id -> [{bbox_obj, bbox_visib, px_count_all, px_count_valid,
//                                    px_count_visib, visib_fract}]
// scene_id = bingrasp scene index, im_id = view index, gt_idx = row of /objects. obj_id: one
// per distinct (object name, scale) in order of first appearance; models_info.json also
// names it ("name", "scale") so ids can be traced back. The full silhouette is rasterised
// from the model (pixel centres inside a projected triangle; lens distortion not applied),
// the visible mask is bingrasp's instance map (exact, no depth tolerance).
#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "export/exporter.h"
#include "formats/atomic_file.h"
#include "formats/error.h"
#include "formats/image_io.h"
#include "formats/mesh.h"

namespace fs = std::filesystem;
using nlohmann::ordered_json;

namespace bingrasp {
namespace {

struct Model {
  std::string name;
  double scale = 1;
  TriangleMesh mesh;  // metres, object frame
};

std::string Id6(int64_t i) {
  char b[32];
  std::snprintf(b, sizeof(b), "%06lld", static_cast<long long>(i));
  return b;
}

ordered_json Row9(const Eigen::Matrix3d& R) {
  ordered_json j = ordered_json::array();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) j.push_back(R(r, c));
  }
  return j;
}

// Largest vertex distance: exact over all pairs up to 3000 vertices; above that over the
// vertices extreme along 400 spread directions (the diameter's endpoints lie on the hull).
double Diameter(const std::vector<Eigen::Vector3f>& pts) {
  std::vector<Eigen::Vector3f> cand;
  if (pts.size() <= 3000) {
    cand = pts;
  } else {
    const int n = 400;
    for (int i = 0; i < n; ++i) {
      const double z = 1 - 2 * (i + 0.5) / n, r = std::sqrt(1 - z * z), a = 2.39996323 * i;
      const Eigen::Vector3f d(r * std::cos(a), r * std::sin(a), z);
      size_t best = 0;
      for (size_t k = 1; k < pts.size(); ++k) {
        if (pts[k].dot(d) > pts[best].dot(d)) best = k;
      }
      cand.push_back(pts[best]);
    }
  }
  double best = 0;
  for (size_t a = 0; a < cand.size(); ++a) {
    for (size_t b = a + 1; b < cand.size(); ++b) {
      best = std::max<double>(best, (cand[a] - cand[b]).squaredNorm());
    }
  }
  return std::sqrt(best);
}

// Pixels whose centre falls inside a projected triangle of the mesh (z > 1 mm).
Raster<uint8_t> Silhouette(const TriangleMesh& mesh, const Eigen::Matrix4d& cam_from_obj,
                           const CameraIntrinsics& cam) {
  Raster<uint8_t> mask(cam.width, cam.height, 1, 0);
  std::vector<Eigen::Vector2d> px(mesh.positions_m.size());
  std::vector<bool> front(mesh.positions_m.size());
  for (size_t i = 0; i < px.size(); ++i) {
    const Eigen::Vector3d p =
        (cam_from_obj * mesh.positions_m[i].cast<double>().homogeneous()).head<3>();
    front[i] = p.z() > 1e-3;
    if (front[i]) px[i] = cam.Project(p);
  }
  for (const auto& t : mesh.triangles) {
    if (!front[t[0]] || !front[t[1]] || !front[t[2]]) continue;
    const Eigen::Vector2d &a = px[t[0]], &b = px[t[1]], &c = px[t[2]];
    const double area = (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
    if (std::abs(area) < 1e-12) continue;
    const int u0 = std::max(0, static_cast<int>(std::ceil(std::min({a.x(), b.x(), c.x()}))));
    const int u1 =
        std::min(cam.width - 1, static_cast<int>(std::floor(std::max({a.x(), b.x(), c.x()}))));
    const int v0 = std::max(0, static_cast<int>(std::ceil(std::min({a.y(), b.y(), c.y()}))));
    const int v1 =
        std::min(cam.height - 1, static_cast<int>(std::floor(std::max({a.y(), b.y(), c.y()}))));
    for (int v = v0; v <= v1; ++v) {
      for (int u = u0; u <= u1; ++u) {
        const Eigen::Vector2d p(u, v);
        auto edge = [&](const Eigen::Vector2d& s, const Eigen::Vector2d& e) {
          return ((e - s).x() * (p - s).y() - (e - s).y() * (p - s).x()) / area;
        };
        if (edge(a, b) >= 0 && edge(b, c) >= 0 && edge(c, a) >= 0) mask.at(u, v) = 255;
      }
    }
  }
  return mask;
}

ordered_json Bbox(int umin, int vmin, int umax, int vmax) {
  if (umax < umin) return {-1, -1, 0, 0};  // BOP's value for "not visible"
  return {umin, vmin, umax - umin + 1, vmax - vmin + 1};
}

class BopExporter : public Exporter {
 public:
  explicit BopExporter(const ExportOptions& o) : units_per_m_(o.depth_units_per_m) {
    if (!(units_per_m_ > 0)) throw InputError("--depth-units-per-m must be positive");
  }

  void Run(const ExportSource& source, const std::string& out, ExportSummary* summary) override {
    fs::create_directories(fs::path(out) / "models");
    std::map<size_t, std::string> split_of;
    for (const auto& [name, rows] : source.splits()) {
      for (size_t r : rows) split_of[r] = name == "all" ? "train_pbr" : name;
    }
    ordered_json camera;
    for (size_t row = 0; row < source.size(); ++row) {
      const SceneRecord scene = source.Load(row);
      if (!split_of.count(row)) continue;  // a scene in no split is not exported
      std::vector<int> obj_ids;
      for (const auto& o : scene.objects) obj_ids.push_back(ModelId(source, scene, o));
      const fs::path dir = fs::path(out) / split_of[row] / Id6(source.scene_index(row));
      for (const char* sub : {"rgb", "depth", "mask", "mask_visib"}) {
        fs::create_directories(dir / sub);
      }
      ordered_json gt, cams, info;
      for (size_t vi = 0; vi < scene.views.size(); ++vi) {
        const ViewRecord& v = scene.views[vi];
        if (v.rgb.empty() || v.depth.empty() || v.instance.empty()) {
          throw InputError(source.scene_path(row) + ": view " + std::to_string(vi) +
                           " lacks rgb, depth or instance (BOP needs them)");
        }
        if (camera.empty()) {
          camera = {{"cx", v.intrinsics.cx()},
                    {"cy", v.intrinsics.cy()},
                    {"depth_scale", 1000.0 / units_per_m_},
                    {"fx", v.intrinsics.fx()},
                    {"fy", v.intrinsics.fy()},
                    {"height", v.intrinsics.height},
                    {"width", v.intrinsics.width}};
        }
        const std::string im = Id6(static_cast<int64_t>(vi));
        const std::string key = std::to_string(vi);
        WritePngRgb((dir / "rgb" / (im + ".png")).string(), v.rgb);
        WritePngDepth16((dir / "depth" / (im + ".png")).string(), v.depth, units_per_m_);
        const Eigen::Matrix4d cam_from_world = v.world_from_cam.inverse();
        ordered_json K = ordered_json::array();
        for (int r = 0; r < 3; ++r) {
          for (int c = 0; c < 3; ++c) K.push_back(v.intrinsics.K(r, c));
        }
        cams[key] = {{"cam_K", K},
                     {"depth_scale", 1000.0 / units_per_m_},
                     {"cam_R_w2c", Row9(cam_from_world.topLeftCorner<3, 3>())},
                     {"cam_t_w2c",
                      {1000 * cam_from_world(0, 3), 1000 * cam_from_world(1, 3),
                       1000 * cam_from_world(2, 3)}}};
        gt[key] = ordered_json::array();
        info[key] = ordered_json::array();
        for (size_t k = 0; k < scene.objects.size(); ++k) {
          const Eigen::Matrix4d cam_from_obj = cam_from_world * scene.objects[k].world_from_object;
          gt[key].push_back(
              {{"cam_R_m2c", Row9(cam_from_obj.topLeftCorner<3, 3>())},
               {"cam_t_m2c",
                {1000 * cam_from_obj(0, 3), 1000 * cam_from_obj(1, 3), 1000 * cam_from_obj(2, 3)}},
               {"obj_id", obj_ids[k]}});
          info[key].push_back(ObjectViewInfo(v, static_cast<uint16_t>(k + 1), cam_from_obj,
                                             models_[obj_ids[k] - 1].mesh, dir,
                                             im + "_" + Id6(static_cast<int64_t>(k)) + ".png"));
          ++summary->items;
        }
        ++summary->views;
      }
      WriteFileAtomic((dir / "scene_gt.json").string(), gt.dump(2) + "\n");
      WriteFileAtomic((dir / "scene_camera.json").string(), cams.dump(2) + "\n");
      WriteFileAtomic((dir / "scene_gt_info.json").string(), info.dump(2) + "\n");
    }
    WriteModels(out);
    WriteFileAtomic((fs::path(out) / "camera.json").string(), camera.dump(2) + "\n");
  }

 private:
  int ModelId(const ExportSource& source, const SceneRecord& scene, const SceneObject& o) {
    for (size_t i = 0; i < models_.size(); ++i) {
      if (models_[i].name == o.name && std::abs(models_[i].scale - o.scale) < 1e-12) {
        return static_cast<int>(i) + 1;
      }
    }
    MeshLoadOptions load;
    load.metres_per_unit = o.scale;
    load.load_textures = false;
    models_.push_back({o.name, o.scale, LoadMesh(ResolveObjectMesh(source, scene, o), load)});
    return static_cast<int>(models_.size());
  }

  ordered_json ObjectViewInfo(const ViewRecord& v, uint16_t id, const Eigen::Matrix4d& cam_from_obj,
                              const TriangleMesh& mesh, const fs::path& dir,
                              const std::string& mask_name) {
    const Raster<uint8_t> full = Silhouette(mesh, cam_from_obj, v.intrinsics);
    Raster<uint8_t> visib(v.instance.width, v.instance.height, 1, 0);
    int64_t all = 0, valid = 0, vis = 0;
    int vu0 = v.instance.width, vv0 = v.instance.height, vu1 = -1, vv1 = -1;
    for (int y = 0; y < v.instance.height; ++y) {
      for (int x = 0; x < v.instance.width; ++x) {
        if (full.at(x, y)) {
          ++all;
          valid += v.depth.at(x, y) > 0;
        }
        if (v.instance.at(x, y) != id) continue;
        visib.at(x, y) = 255;
        ++vis;
        vu0 = std::min(vu0, x), vu1 = std::max(vu1, x);
        vv0 = std::min(vv0, y), vv1 = std::max(vv1, y);
      }
    }
    // bbox_obj: the projected model's box, not clipped to the image (as the toolkit does).
    double u0 = INFINITY, v0 = INFINITY, u1 = -INFINITY, v1 = -INFINITY;
    for (const auto& p : mesh.positions_m) {
      const Eigen::Vector3d q = (cam_from_obj * p.cast<double>().homogeneous()).head<3>();
      if (q.z() <= 1e-3) continue;
      const Eigen::Vector2d uv = v.intrinsics.Project(q);
      u0 = std::min(u0, uv.x()), u1 = std::max(u1, uv.x());
      v0 = std::min(v0, uv.y()), v1 = std::max(v1, uv.y());
    }
    WritePngGray8((dir / "mask" / mask_name).string(), full);
    WritePngGray8((dir / "mask_visib" / mask_name).string(), visib);
    ordered_json bbox_obj = {-1, -1, 0, 0};
    if (u1 >= u0) {
      const int a = static_cast<int>(std::floor(u0 + 0.5)),
                b = static_cast<int>(std::floor(v0 + 0.5));
      bbox_obj = {a, b, static_cast<int>(std::floor(u1 + 0.5)) - a + 1,
                  static_cast<int>(std::floor(v1 + 0.5)) - b + 1};
    }
    return {{"bbox_obj", bbox_obj},
            {"bbox_visib", Bbox(vu0, vv0, vu1, vv1)},
            {"px_count_all", all},
            {"px_count_valid", valid},
            {"px_count_visib", vis},
            {"visib_fract", all > 0 ? std::min(1.0, static_cast<double>(vis) / all) : 0.0}};
  }

  void WriteModels(const std::string& out) {
    ordered_json info;
    for (size_t i = 0; i < models_.size(); ++i) {
      const TriangleMesh& m = models_[i].mesh;
      MeshWriteOptions w;
      w.metres_per_unit = 0.001;  // BOP models are in millimetres
      w.normals = true;
      WriteMeshPly((fs::path(out) / "models" / ("obj_" + Id6(i + 1) + ".ply")).string(), m, w);
      const Eigen::Vector3f lo = m.bbox_min_m(), hi = m.bbox_max_m();
      info[std::to_string(i + 1)] = {{"diameter", 1000 * Diameter(m.positions_m)},
                                     {"min_x", 1000 * lo.x()},
                                     {"min_y", 1000 * lo.y()},
                                     {"min_z", 1000 * lo.z()},
                                     {"size_x", 1000 * (hi.x() - lo.x())},
                                     {"size_y", 1000 * (hi.y() - lo.y())},
                                     {"size_z", 1000 * (hi.z() - lo.z())},
                                     {"name", models_[i].name},
                                     {"scale", models_[i].scale}};
    }
    WriteFileAtomic((fs::path(out) / "models" / "models_info.json").string(), info.dump(2) + "\n");
  }

  double units_per_m_;
  std::vector<Model> models_;
};

}  // namespace

std::unique_ptr<Exporter> MakeBopExporter(const ExportOptions& options) {
  return std::make_unique<BopExporter>(options);
}

}  // namespace bingrasp
