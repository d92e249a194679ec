// bingrasp-inspect: a readable summary of scene files and datasets, and a check of one mesh.
#include <CLI/CLI.hpp>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "annotate/labeler.h"
#include "formats/assets.h"
#include "formats/cli.h"
#include "formats/dataset.h"
#include "formats/error.h"
#include "formats/inspect_modes.h"
#include "formats/manifest.h"
#include "formats/mass_properties.h"
#include "formats/mesh.h"
#include "formats/scene_io.h"

namespace fs = std::filesystem;
using nlohmann::ordered_json;

namespace bingrasp {
namespace {

struct InspectOptions {
  std::string path;               // scene file or dataset folder
  std::string mesh;               // --mesh FILE
  std::string manifest;           // --manifest FILE
  std::string unit = "m";         // unit of --mesh coordinates
  double density_kg_m3 = 1000.0;  // for the mass and inertia shown with --mesh
  bool json = false;
  int max_scenes = 10;  // scenes shown in detail (0 = all)
  bool show_config = true;
};

std::string Fmt(const char* f, double a) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), f, a);
  return buf;
}

double RotationAngleDeg(const Eigen::Matrix4d& m) {
  const double c = std::clamp((m.topLeftCorner<3, 3>().trace() - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(c) * 180.0 / 3.14159265358979323846;
}

// Class fractions of a uint8 map, named by the labeler that writes it (annotate/labeler.h);
// a map no labeler declares shows its values.
ordered_json ClassFractions(const Raster<uint8_t>& r, const std::string& map_name) {
  std::vector<LabelClass> classes = LabelMapClasses(map_name);
  std::vector<long long> counts(256, 0);
  for (uint8_t v : r.data) ++counts[v];
  if (classes.empty()) {
    for (int v = 0; v < 256; ++v) {
      if (counts[v] > 0) classes.push_back({v, std::to_string(v)});
    }
  }
  ordered_json j = ordered_json::object();
  long long known = 0;
  const double n = std::max<size_t>(1, r.data.size());
  for (const auto& c : classes) {
    j[c.name] = counts[c.value & 0xff] / n;
    known += counts[c.value & 0xff];
  }
  if (known != static_cast<long long>(r.data.size())) {
    j["other_values"] = (static_cast<double>(r.data.size()) - known) / n;
  }
  return j;
}

ordered_json FloatStats(const Raster<float>& r, bool zero_invalid) {
  double lo = INFINITY, hi = -INFINITY, sum = 0;
  long long valid = 0;
  for (float v : r.data) {
    if (!std::isfinite(v) || (zero_invalid && v <= 0)) continue;
    lo = std::min<double>(lo, v);
    hi = std::max<double>(hi, v);
    sum += v;
    ++valid;
  }
  ordered_json j;
  j["valid_fraction"] = static_cast<double>(valid) / std::max<size_t>(1, r.data.size());
  if (valid) {
    j["min"] = lo;
    j["max"] = hi;
    j["mean"] = sum / valid;
  }
  return j;
}

ordered_json Matrix(const Eigen::MatrixXd& m) {
  ordered_json j = ordered_json::array();
  for (int r = 0; r < m.rows(); ++r) {
    ordered_json row = ordered_json::array();
    for (int c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    j.push_back(row);
  }
  return j;
}

ordered_json SceneJson(const std::string& path, const SceneRecord& s) {
  ordered_json j;
  j["file"] = path;
  j["format_version"] = s.format_version;
  j["generator_version"] = s.generator_version;
  j["git_sha"] = s.git_sha;
  j["seed"] = s.seed;
  j["scene_index"] = s.scene_index;
  j["manifest"] = s.manifest_path;
  j["physics"] = {
      {"settled", s.physics.settled},
      {"simulated_time_s", s.physics.simulated_time_s},
      {"max_penetration_m", s.physics.max_penetration_m},
      {"max_float_m", std::isnan(s.physics.max_float_m) ? ordered_json(nullptr)
                                                        : ordered_json(s.physics.max_float_m)},
      {"spawned_objects", s.physics.spawned_objects},
      {"removed_objects", s.physics.removed_objects}};
  j["bin"] = {
      {"inner_size_m", {s.bin.inner_size_m.x(), s.bin.inner_size_m.y(), s.bin.inner_size_m.z()}},
      {"wall_thickness_m", s.bin.wall_thickness_m},
      {"world_from_bin", Matrix(s.bin.world_from_bin)}};
  ordered_json objects = ordered_json::array();
  for (size_t i = 0; i < s.objects.size(); ++i) {
    const auto& o = s.objects[i];
    objects.push_back({{"instance_id", i + 1},
                       {"name", o.name},
                       {"mesh_path", o.mesh_path},
                       {"mesh_sha256", o.mesh_sha256},
                       {"material", MaterialClassName(o.material)},
                       {"mass_kg", o.mass_kg},
                       {"scale", o.scale},
                       {"world_from_object", Matrix(o.world_from_object)}});
  }
  j["objects"] = objects;
  ordered_json views = ordered_json::array();
  for (size_t i = 0; i < s.views.size(); ++i) {
    const auto& v = s.views[i];
    ordered_json vj;
    vj["index"] = i;
    vj["width"] = v.intrinsics.width;
    vj["height"] = v.intrinsics.height;
    vj["K"] = Matrix(v.intrinsics.K);
    vj["distortion"] = v.intrinsics.distortion;
    vj["world_from_cam"] = Matrix(v.world_from_cam);
    ordered_json rasters = ordered_json::array();
    if (!v.rgb.empty()) rasters.push_back("rgb");
    if (!v.depth.empty()) rasters.push_back("depth");
    if (!v.depth_gt.empty()) rasters.push_back("depth_gt");
    if (!v.instance.empty()) rasters.push_back("instance");
    if (!v.normals.empty()) rasters.push_back("normals");
    if (!v.material.empty()) rasters.push_back("material");
    vj["rasters"] = rasters;
    if (!v.depth.empty()) vj["depth_m"] = FloatStats(v.depth, true);
    if (!v.depth_gt.empty()) vj["depth_gt_m"] = FloatStats(v.depth_gt, true);
    if (!v.instance.empty()) {
      std::vector<long long> count(s.objects.size() + 2, 0);
      long long any = 0;
      for (uint16_t id : v.instance.data) {
        if (id == 0) continue;
        ++any;
        if (id <= s.objects.size()) ++count[id];
      }
      int visible = 0;
      for (size_t k = 1; k <= s.objects.size(); ++k) visible += count[k] > 0;
      vj["instance"] = {{"object_fraction", static_cast<double>(any) / v.instance.data.size()},
                        {"visible_objects", visible}};
    }
    if (!v.material.empty())
      vj["material_classes"] = [&] {
        std::vector<long long> c(256, 0);
        for (uint8_t m : v.material.data) ++c[m];
        const double n = std::max<size_t>(1, v.material.data.size());
        ordered_json out = ordered_json::object();
        for (const LabelClass& m : MaterialMapClasses()) out[m.name] = c[m.value] / n;
        return out;
      }();
    ordered_json labels = ordered_json::object();
    for (const auto& [name, r] : v.labels_u8) labels[name] = ClassFractions(r, name);
    for (const auto& [name, r] : v.labels_u16) {
      long long any = 0, bits = 0;
      for (uint16_t b : r.data) {
        any += b != 0;
        bits += __builtin_popcount(b);
      }
      const double n = std::max<size_t>(1, r.data.size());
      labels[name] = {
          {"any_bin_fraction", any / n},
          {"mean_bins_per_pixel_with_any", any ? static_cast<double>(bits) / any : 0.0}};
    }
    vj["labels"] = labels;
    ordered_json scores = ordered_json::object();
    for (const auto& [name, r] : v.scores) scores[name] = FloatStats(r, false);
    vj["scores"] = scores;
    views.push_back(vj);
  }
  j["views"] = views;
  return j;
}

void PrintFractions(std::ostream& out, const ordered_json& j) {
  bool first = true;
  for (auto it = j.begin(); it != j.end(); ++it) {
    out << (first ? "" : ", ") << it.key() << " " << Fmt("%.1f%%", 100 * it.value().get<double>());
    first = false;
  }
}

void PrintScene(std::ostream& out, const ordered_json& j) {
  out << "scene " << j["scene_index"].get<int64_t>() << "  (" << j["file"].get<std::string>()
      << ")\n";
  out << "  format_version " << j["format_version"] << ", generator "
      << j["generator_version"].get<std::string>() << " @ " << j["git_sha"].get<std::string>()
      << ", seed " << j["seed"] << ", manifest " << j["manifest"].get<std::string>() << "\n";
  const auto& p = j["physics"];
  out << "  physics: " << (p["settled"].get<bool>() ? "settled" : "NOT settled") << " after "
      << Fmt("%.3f", p["simulated_time_s"].get<double>()) << " s, max penetration "
      << Fmt("%.2f", 1000 * p["max_penetration_m"].get<double>()) << " mm, max float "
      << (p["max_float_m"].is_number() ? Fmt("%.2f", 1000 * p["max_float_m"].get<double>()) + " mm"
                                       : std::string("unknown"))
      << ", " << p["spawned_objects"] << " spawned, " << p["removed_objects"] << " removed\n";
  const auto& b = j["bin"];
  out << "  bin: inner " << Fmt("%.0f", 1000 * b["inner_size_m"][0].get<double>()) << " x "
      << Fmt("%.0f", 1000 * b["inner_size_m"][1].get<double>()) << " x "
      << Fmt("%.0f", 1000 * b["inner_size_m"][2].get<double>()) << " mm, wall "
      << Fmt("%.1f", 1000 * b["wall_thickness_m"].get<double>()) << " mm\n";
  out << "  objects: " << j["objects"].size() << "\n";
  for (const auto& o : j["objects"]) {
    const auto& m = o["world_from_object"];
    Eigen::Matrix4d pose;
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) pose(r, c) = m[r][c].get<double>();
    }
    char buf[256];
    std::snprintf(buf, sizeof(buf),
                  "    %3d %-24s %-11s %7.1f g  scale %.4g  at (%+7.1f %+7.1f %+7.1f) mm, "
                  "rotated %5.1f deg\n",
                  o["instance_id"].get<int>(), o["name"].get<std::string>().c_str(),
                  o["material"].get<std::string>().c_str(), 1000 * o["mass_kg"].get<double>(),
                  o["scale"].get<double>(), 1000 * pose(0, 3), 1000 * pose(1, 3), 1000 * pose(2, 3),
                  RotationAngleDeg(pose));
    out << buf;
  }
  out << "  views: " << j["views"].size() << "\n";
  for (const auto& v : j["views"]) {
    const auto& K = v["K"];
    const auto& T = v["world_from_cam"];
    char buf[256];
    std::snprintf(buf, sizeof(buf),
                  "    view %03d: %dx%d, fx %.1f fy %.1f cx %.1f cy %.1f px, camera at (%+.3f "
                  "%+.3f %+.3f) m\n",
                  v["index"].get<int>(), v["width"].get<int>(), v["height"].get<int>(),
                  K[0][0].get<double>(), K[1][1].get<double>(), K[0][2].get<double>(),
                  K[1][2].get<double>(), T[0][3].get<double>(), T[1][3].get<double>(),
                  T[2][3].get<double>());
    out << buf;
    out << "      rasters:";
    for (const auto& r : v["rasters"]) out << " " << r.get<std::string>();
    if (v["rasters"].empty()) out << " (none)";
    out << "\n";
    for (const char* d : {"depth_m", "depth_gt_m"}) {
      if (!v.contains(d)) continue;
      const auto& s = v[d];
      out << "      " << std::string(d).substr(0, std::string(d).size() - 2) << ": "
          << Fmt("%.1f%%", 100 * s["valid_fraction"].get<double>()) << " valid";
      if (s.contains("min")) {
        out << ", " << Fmt("%.3f", s["min"].get<double>()) << " .. "
            << Fmt("%.3f", s["max"].get<double>()) << " m";
      }
      out << "\n";
    }
    if (v.contains("instance")) {
      out << "      instance: " << v["instance"]["visible_objects"] << " objects visible, "
          << Fmt("%.1f%%", 100 * v["instance"]["object_fraction"].get<double>()) << " of pixels\n";
    }
    if (v.contains("material_classes")) {
      out << "      material: ";
      PrintFractions(out, v["material_classes"]);
      out << "\n";
    }
    for (auto it = v["labels"].begin(); it != v["labels"].end(); ++it) {
      out << "      labels/" << it.key() << ": ";
      if (it.value().contains("any_bin_fraction")) {
        out << Fmt("%.1f%%", 100 * it.value()["any_bin_fraction"].get<double>())
            << " of pixels with a good angle bin, "
            << Fmt("%.2f", it.value()["mean_bins_per_pixel_with_any"].get<double>())
            << " bins each on average";
      } else {
        PrintFractions(out, it.value());
      }
      out << "\n";
    }
    for (auto it = v["scores"].begin(); it != v["scores"].end(); ++it) {
      out << "      scores/" << it.key() << ": ";
      if (it.value().contains("min")) {
        out << Fmt("%.3g", it.value()["min"].get<double>()) << " .. "
            << Fmt("%.3g", it.value()["max"].get<double>()) << ", mean "
            << Fmt("%.3g", it.value()["mean"].get<double>());
      } else {
        out << "no finite values";
      }
      out << "\n";
    }
  }
}

int InspectScenes(const InspectOptions& opt) {
  const std::vector<std::string> scenes = ResolveScenePaths(opt.path);
  ordered_json out;
  std::error_code ec;
  const bool is_dataset = fs::is_directory(opt.path, ec) &&
                          fs::is_regular_file(fs::path(opt.path) / "dataset.json", ec);
  if (is_dataset) {
    const DatasetManifest m = ReadDatasetManifest(opt.path);
    out["dataset"] = {{"folder", opt.path},
                      {"format_version", m.format_version},
                      {"generator_version", m.generator_version},
                      {"git_sha", m.git_sha},
                      {"seed", m.seed},
                      {"num_scenes", m.num_scenes},
                      {"num_views", m.num_views},
                      {"objects_manifest", m.objects_manifest}};
    if (!m.json_extra.empty()) out["dataset"]["extra"] = ordered_json::parse(m.json_extra);
  }
  out["num_scene_files"] = scenes.size();
  const size_t shown =
      opt.max_scenes > 0 ? std::min<size_t>(opt.max_scenes, scenes.size()) : scenes.size();
  ordered_json list = ordered_json::array();
  std::string config;
  long long views = 0, objects = 0;
  for (size_t i = 0; i < shown; ++i) {
    const SceneRecord s = ReadScene(scenes[i]);
    if (i == 0) config = s.config_yaml;
    views += static_cast<long long>(s.views.size());
    objects += static_cast<long long>(s.objects.size());
    list.push_back(SceneJson(scenes[i], s));
  }
  out["scenes"] = list;
  out["config"] = config;
  if (opt.json) {
    std::cout << out.dump(2) << "\n";
    return kExitOk;
  }
  std::ostream& o = std::cout;
  if (is_dataset) {
    const auto& d = out["dataset"];
    o << "dataset " << opt.path << ": " << d["num_scenes"] << " scenes, " << d["num_views"]
      << " views, seed " << d["seed"] << ", generator " << d["generator_version"].get<std::string>()
      << " @ " << d["git_sha"].get<std::string>() << ", objects from "
      << d["objects_manifest"].get<std::string>() << "\n";
  }
  o << scenes.size() << " scene file(s)";
  if (shown < scenes.size()) o << ", showing the first " << shown << " (--max-scenes 0 for all)";
  o << "; " << objects << " objects and " << views << " views in those shown\n\n";
  for (const auto& s : list) {
    PrintScene(o, s);
    o << "\n";
  }
  if (opt.show_config) {
    o << "config (resolved, from the first scene):\n";
    std::istringstream lines(config);
    std::string line;
    while (std::getline(lines, line)) o << "  " << line << "\n";
    if (config.empty()) o << "  (empty)\n";
  }
  return kExitOk;
}

int InspectMesh(const InspectOptions& opt) {
  MeshLoadOptions load;
  load.metres_per_unit = MetresPerUnit(opt.unit, "--unit");
  if (!(opt.density_kg_m3 > 0)) throw InputError("--density must be positive");
  MeshReport report;
  const TriangleMesh mesh = LoadMesh(opt.mesh, load, &report);
  std::string mp_warning;
  const MassProperties mp = ComputeMassProperties(mesh, &mp_warning);
  if (!(mp.volume_m3 > 0)) throw InputError(opt.mesh + ": the mesh encloses no volume");
  std::vector<std::string> warnings = report.warnings;
  if (!mp_warning.empty()) warnings.push_back(mp_warning);
  const double mass = opt.density_kg_m3 * mp.volume_m3;
  const Eigen::Matrix3d inertia = mp.InertiaAtCom(mass);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(inertia);
  const Eigen::Vector3f lo = mesh.bbox_min_m(), hi = mesh.bbox_max_m();

  ordered_json j;
  j["file"] = opt.mesh;
  j["unit"] = opt.unit;
  j["sha256"] = Sha256OfFile(opt.mesh);
  j["triangles"] = report.num_triangles;
  j["vertices"] = mesh.positions_m.size();
  j["dropped_degenerate"] = report.dropped_degenerate;
  j["boundary_edges"] = report.boundary_edges;
  j["nonmanifold_edges"] = report.nonmanifold_edges;
  j["watertight"] = report.watertight();
  j["extent_m"] = {report.extent_m.x(), report.extent_m.y(), report.extent_m.z()};
  j["bbox_min_m"] = {lo.x(), lo.y(), lo.z()};
  j["bbox_max_m"] = {hi.x(), hi.y(), hi.z()};
  j["has_uvs"] = !mesh.uvs.empty();
  ordered_json mats = ordered_json::array();
  for (const auto& m : mesh.materials) {
    ordered_json mj = {
        {"name", m.name},
        {"base_color_srgb", {m.base_color_srgb.x(), m.base_color_srgb.y(), m.base_color_srgb.z()}},
        {"opacity", m.opacity}};
    if (!m.texture_path.empty()) {
      mj["texture"] = m.texture_path;
      mj["texture_size_px"] = {m.texture.width, m.texture.height};
    }
    mats.push_back(mj);
  }
  j["materials"] = mats;
  j["mass_properties"] = {
      {"volume_m3", mp.volume_m3},
      {"from_convex_hull", mp.from_convex_hull},
      {"com_in_object_m", {mp.com_in_object.x(), mp.com_in_object.y(), mp.com_in_object.z()}},
      {"density_kg_m3", opt.density_kg_m3},
      {"mass_kg", mass},
      {"inertia_at_com_kg_m2", Matrix(inertia)},
      {"principal_inertia_kg_m2",
       {eig.eigenvalues()(0), eig.eigenvalues()(1), eig.eigenvalues()(2)}}};
  j["warnings"] = warnings;
  if (opt.json) {
    std::cout << j.dump(2) << "\n";
    return kExitOk;
  }
  std::ostream& o = std::cout;
  char buf[512];
  o << "mesh " << opt.mesh << " (unit '" << opt.unit << "')\n";
  o << "  sha256      " << j["sha256"].get<std::string>() << "\n";
  std::snprintf(
      buf, sizeof(buf),
      "  size        %.1f x %.1f x %.1f mm (bbox %+.1f %+.1f %+.1f .. %+.1f %+.1f %+.1f mm)\n",
      1000 * report.extent_m.x(), 1000 * report.extent_m.y(), 1000 * report.extent_m.z(),
      1000 * lo.x(), 1000 * lo.y(), 1000 * lo.z(), 1000 * hi.x(), 1000 * hi.y(), 1000 * hi.z());
  o << buf;
  o << "  triangles   " << report.num_triangles << " (" << report.dropped_degenerate
    << " zero-area dropped), " << mesh.positions_m.size() << " vertices, "
    << (mesh.uvs.empty() ? "no UVs" : "UVs") << "\n";
  o << "  watertight  " << (report.watertight() ? "yes" : "no") << " (" << report.boundary_edges
    << " boundary edges, " << report.nonmanifold_edges << " non-manifold edges)\n";
  for (const auto& m : mesh.materials) {
    std::snprintf(buf, sizeof(buf),
                  "  material    '%s': colour (%.2f %.2f %.2f) sRGB, opacity %.2f", m.name.c_str(),
                  m.base_color_srgb.x(), m.base_color_srgb.y(), m.base_color_srgb.z(), m.opacity);
    o << buf;
    if (!m.texture_path.empty()) {
      o << ", texture " << m.texture_path << " (" << m.texture.width << "x" << m.texture.height
        << " px)";
    }
    o << "\n";
  }
  std::snprintf(buf, sizeof(buf), "  volume      %.6g m^3 (%.2f cm^3)%s\n", mp.volume_m3,
                mp.volume_m3 * 1e6, mp.from_convex_hull ? " from the convex hull" : "");
  o << buf;
  std::snprintf(buf, sizeof(buf), "  centre of mass (%+.2f %+.2f %+.2f) mm in the mesh frame\n",
                1000 * mp.com_in_object.x(), 1000 * mp.com_in_object.y(),
                1000 * mp.com_in_object.z());
  o << buf;
  std::snprintf(
      buf, sizeof(buf),
      "  at %.0f kg/m^3 (--density): mass %.4g kg, principal inertia %.4g %.4g %.4g kg m^2\n",
      opt.density_kg_m3, mass, eig.eigenvalues()(0), eig.eigenvalues()(1), eig.eigenvalues()(2));
  o << buf;
  if (warnings.empty()) {
    o << "  warnings    none\n";
  } else {
    for (const auto& w : warnings) o << "  warning     " << w << "\n";
  }
  return kExitOk;
}

// Loads every object of a manifest exactly as bingrasp-gen does and reports each one.
int InspectManifest(const InspectOptions& opt) {
  const Manifest manifest = LoadManifest(opt.manifest);
  std::vector<std::string> warnings;
  const AssetLibrary lib = LoadAssets(manifest, 0, &warnings);
  ordered_json j;
  j["manifest"] = opt.manifest;
  ordered_json objects = ordered_json::array();
  double weight_sum = 0;
  for (const auto& a : lib.assets) weight_sum += a.spec.weight;
  for (const auto& a : lib.assets) {
    const Eigen::Vector3d& e = a.report.extent_m;
    objects.push_back({{"name", a.spec.name},
                       {"mesh", a.spec.mesh_path},
                       {"unit", a.spec.unit},
                       {"triangles", a.report.num_triangles},
                       {"extent_m", {e.x(), e.y(), e.z()}},
                       {"watertight", a.report.watertight()},
                       {"volume_m3", a.mass_properties.volume_m3},
                       {"from_convex_hull", a.mass_properties.from_convex_hull},
                       {"mass_kg", a.mass_kg},
                       {"material", MaterialClassName(a.spec.material)},
                       {"friction", a.spec.friction},
                       {"sampling_probability", a.spec.weight / weight_sum},
                       {"sha256", a.sha256}});
  }
  j["objects"] = objects;
  j["warnings"] = warnings;
  if (opt.json) {
    std::cout << j.dump(2) << "\n";
    return kExitOk;
  }
  std::printf("manifest %s: %zu objects, all loaded\n", opt.manifest.c_str(), lib.assets.size());
  std::printf("  %-22s %6s  %-20s %-5s %9s %8s  %-11s %5s\n", "object", "tris", "size (mm)",
              "tight", "volume", "mass", "material", "p");
  for (const auto& o : objects) {
    char size[64];
    std::snprintf(size, sizeof(size), "%.0f x %.0f x %.0f", 1000 * o["extent_m"][0].get<double>(),
                  1000 * o["extent_m"][1].get<double>(), 1000 * o["extent_m"][2].get<double>());
    std::printf("  %-22s %6d  %-20s %-5s %6.1f cm3 %6.1f g  %-11s %5.2f\n",
                o["name"].get<std::string>().c_str(), o["triangles"].get<int>(), size,
                o["watertight"].get<bool>() ? "yes" : "no", o["volume_m3"].get<double>() * 1e6,
                o["mass_kg"].get<double>() * 1000, o["material"].get<std::string>().c_str(),
                o["sampling_probability"].get<double>());
  }
  if (warnings.empty()) {
    std::printf("  no warnings\n");
  } else {
    for (const auto& w : warnings) std::printf("  warning: %s\n", w.c_str());
  }
  return kExitOk;
}

}  // namespace
}  // namespace bingrasp

int main(int argc, char** argv) {
  using namespace bingrasp;
  return RunTool("bingrasp-inspect", [&]() -> int {
    InspectOptions opt;
    CLI::App app(
        "bingrasp-inspect: summarise a scene file or dataset folder (scenes, views, objects, "
        "physics, label class fractions, config), or check one mesh as the manifest loader "
        "would (size, triangles, watertightness, mass properties), or load every object of a "
        "manifest as bingrasp-gen would.\n"
        "Exit codes: 0 ok, 1 failure while working, 2 bad input or usage.");
    app.add_option("path", opt.path,
                   "Scene file (.h5) or dataset folder (with dataset.json or scenes/*.h5)");
    app.add_option("--mesh", opt.mesh,
                   "Check this mesh file instead (OBJ, STL, PLY, OFF, glTF/GLB, DAE)");
    app.add_option("--manifest", opt.manifest,
                   "Check every object of this object manifest (YAML) instead");
    app.add_option("--unit", opt.unit, "Unit of the --mesh coordinates: m, cm, mm, um, in, ft")
        ->capture_default_str();
    app.add_option("--density", opt.density_kg_m3,
                   "Density in kg/m^3 for the mass and inertia shown with --mesh")
        ->capture_default_str();
    app.add_flag("--json", opt.json, "Print JSON for scripts instead of text");
    app.add_option("--max-scenes", opt.max_scenes, "Scenes shown in detail (0 = all)")
        ->capture_default_str();
    bool no_config = false;
    app.add_flag("--no-config", no_config, "Do not print the resolved config");
    ToolArgs common;
    AddToolArgs(app, &common);
    std::string preview, labels;
    std::vector<std::string> diff;
    DiffRequest dr;
    app.add_option("--preview", preview,
                   "Write pictures of every view (rgb, depth, instance, material, suction, finger, "
                   "region), a contact sheet per scene and index.html into this folder");
    app.add_option("--labels", labels,
                   "With --preview: take labels from this sidecar label set folder "
                   "(scene_XXXXXX.labels.h5)");
    app.add_option("--diff", diff,
                   "Compare the labels of A and B (scene files, dataset folders, A and a sidecar "
                   "label set, or two label-map PNG/PGM images); exit 0 equal, 1 different")
        ->expected(2);
    app.add_option("--tolerance", dr.tolerance.score,
                   "With --diff: largest score difference still counted equal")
        ->capture_default_str();
    app.add_option("--label-tolerance-px", dr.tolerance.label_px,
                   "With --diff: changed pixels per label map and view still counted equal")
        ->capture_default_str();
    app.add_option("--diff-out", dr.png_dir,
                   "With --diff: write a diff PNG per differing view here (changed pixels "
                   "coloured by old -> new class)");
    app.add_flag("--verbose", dr.verbose, "With --diff: list equal maps too");
    std::string verify;
    app.add_option("--verify", verify,
                   "Check a dataset folder is whole and its assets unchanged: the object "
                   "manifest, gripper and every mesh against the sha256 that made it, every "
                   "scene file listed present and decodable; exit 0 all match, 1 a problem");
    int rc = 0;
    if (!ParseArgs(app, argc, argv, &rc)) return rc;
    CheckSetPrefixes(common.sets, {}, "bingrasp-inspect reads no config keys");
    opt.show_config = !no_config;
    if (!diff.empty()) {
      if (!opt.path.empty() || !opt.mesh.empty() || !opt.manifest.empty() || !preview.empty()) {
        throw InputError("--diff A B takes no other path, --mesh, --manifest or --preview");
      }
      if (!(dr.tolerance.score >= 0) || dr.tolerance.label_px < 0) {
        throw InputError("--tolerance and --label-tolerance-px must be >= 0");
      }
      dr.a = diff[0];
      dr.b = diff[1];
      dr.json = opt.json;
      return RunDiff(dr);
    }
    if (!verify.empty()) {
      if (!opt.path.empty() || !opt.mesh.empty() || !opt.manifest.empty() || !preview.empty()) {
        throw InputError("--verify DIR takes no other path, --mesh, --manifest or --preview");
      }
      return RunVerify(verify, opt.json);
    }
    if (!labels.empty() && preview.empty()) throw InputError("--labels goes with --preview");
    if (!preview.empty()) {
      if (opt.path.empty()) throw InputError("--preview OUT needs a scene file or dataset folder");
      return RunPreview(opt.path, labels, preview);
    }
    const int modes = !opt.path.empty() + !opt.mesh.empty() + !opt.manifest.empty();
    if (modes != 1) {
      throw InputError(
          "give one of: a scene file or dataset folder, --mesh FILE, --manifest FILE, --diff A B "
          "(see --help)");
    }
    if (opt.max_scenes < 0) throw InputError("--max-scenes must be >= 0");
    if (!opt.manifest.empty()) return InspectManifest(opt);
    return opt.mesh.empty() ? InspectScenes(opt) : InspectMesh(opt);
  });
}
