// bingrasp-make-samples: writes samples/meshes/* and samples/objects.yaml, the embedded
// default object set, from procedural solids with real-world sizes and masses. The output
// is deterministic (same bytes every run), so the files can be committed and regenerated.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "formats/assets.h"
#include "formats/atomic_file.h"
#include "formats/cli.h"
#include "formats/error.h"
#include "formats/image_io.h"
#include "formats/manifest.h"
#include "formats/mesh.h"
#include "formats/primitives.h"
#include "formats/scene_io.h"

namespace fs = std::filesystem;

namespace bingrasp {
namespace {

constexpr double kPi = 3.14159265358979323846;

enum class Format { kObj, kObjMm, kStlBinaryMm, kStlAsciiMm, kStlBinary, kPly };

struct Sample {
  std::string name;
  std::string comment;  // what it is and where its size and mass come from
  TriangleMesh mesh;    // metres
  Format format;
  std::string mass_line;  // "mass_kg: 0.35" or "density_kg_m3: 2700"
  std::string material;   // other | metallic | transparent
  Eigen::Vector3d color_srgb;
  double opacity = 1.0;
  double friction = 0.5;
  double restitution = 0.1;
  double weight = 1.0;
  bool texture = false;  // a printed label: <name>.png, mapped on every face
};

// A printed-carton look for the tea box: a coloured ground, a cream band with "text" lines,
// and a border. Deterministic, tiny (128 x 128 px).
Raster<uint8_t> CartonTexture(const Eigen::Vector3d& ground_srgb) {
  const int n = 128;
  Raster<uint8_t> img(n, n, 3);
  for (int v = 0; v < n; ++v) {
    for (int u = 0; u < n; ++u) {
      Eigen::Vector3d c = ground_srgb;
      const bool border = u < 4 || v < 4 || u >= n - 4 || v >= n - 4;
      const bool band = v >= 44 && v < 84;
      const bool text = band && v % 8 < 3 && u >= 16 && u < 112 && (u / 6 + v / 8) % 5 != 0;
      if (band) c = Eigen::Vector3d(0.93, 0.90, 0.80);
      if (text) c = Eigen::Vector3d(0.15, 0.15, 0.15);
      if (border) c = Eigen::Vector3d(0.85, 0.70, 0.20);
      for (int k = 0; k < 3; ++k) img.at(u, v, k) = static_cast<uint8_t>(std::lround(255 * c[k]));
    }
  }
  return img;
}

std::vector<Eigen::Vector2d> P(std::initializer_list<std::pair<double, double>> rz) {
  std::vector<Eigen::Vector2d> out;
  for (const auto& [r, z] : rz) out.emplace_back(r, z);
  return out;
}

void Paint(TriangleMesh* m, const Eigen::Vector3d& c, double opacity) {
  for (auto& mat : m->materials) {
    mat.base_color_srgb = c.cast<float>();
    mat.opacity = static_cast<float>(opacity);
  }
}

// Merges materials into one so that appended parts share a colour.
void SingleMaterial(TriangleMesh* m) {
  m->materials.resize(1);
  for (int& t : m->triangle_material) t = 0;
}

Eigen::Matrix4d Translation(double x, double y, double z) {
  Eigen::Matrix4d t = Eigen::Matrix4d::Identity();
  t(0, 3) = x;
  t(1, 3) = y;
  t(2, 3) = z;
  return t;
}

// The sample catalogue, one object each.
Sample TeaBox() {
  Sample x;
  x.name = "tea_box";
  x.comment = "cardboard tea box, 135 x 75 x 65 mm, 110 g with 25 bags; textured";
  x.mesh = MakeBox({0.135, 0.075, 0.065}, {0, 0, 0.0325});
  x.texture = true;
  x.format = Format::kObj;
  x.mass_line = "mass_kg: 0.110";
  x.material = "other";
  x.color_srgb = {0.20, 0.45, 0.25};
  x.friction = 0.5;
  return x;
}

Sample SodaCan() {
  Sample x;
  x.name = "soda_can";
  x.comment = "330 ml aluminium drink can, 66 mm x 122 mm, 350 g full";
  x.mesh = MakeLathe(P({{0, 0.005},
                        {0.022, 0.002},
                        {0.026, 0.0},
                        {0.031, 0.0015},
                        {0.033, 0.008},
                        {0.033, 0.108},
                        {0.0285, 0.118},
                        {0.027, 0.1225},
                        {0.0245, 0.122},
                        {0, 0.121}}),
                     48);
  x.format = Format::kStlBinaryMm;
  x.mass_line = "mass_kg: 0.350";
  x.material = "metallic";
  x.color_srgb = {0.75, 0.10, 0.12};
  x.friction = 0.35;
  return x;
}

Sample WaterBottle() {
  Sample x;
  x.name = "water_bottle";
  x.comment = "500 ml PET water bottle with cap, 64 mm x 218 mm, 520 g full";
  x.mesh = MakeLathe(P({{0, 0.002},
                        {0.025, 0.0},
                        {0.031, 0.004},
                        {0.032, 0.012},
                        {0.032, 0.060},
                        {0.030, 0.075},
                        {0.032, 0.090},
                        {0.032, 0.140},
                        {0.028, 0.165},
                        {0.018, 0.185},
                        {0.0135, 0.192},
                        {0.0135, 0.202},
                        {0.0145, 0.203},
                        {0.0145, 0.218},
                        {0, 0.218}}),
                     40);
  x.format = Format::kPly;
  x.mass_line = "mass_kg: 0.520";
  x.material = "transparent";
  x.color_srgb = {0.85, 0.92, 0.95};
  x.opacity = 0.3;
  x.friction = 0.3;
  return x;
}

Sample Mug() {
  Sample x;
  x.name = "mug";
  x.comment = "ceramic coffee mug with handle, 82 mm x 95 mm (+26 mm handle), 300 g";
  // Up the outside, over the rim and down the inside: a hollow vessel with a 3.5 mm wall.
  x.mesh = MakeLathe(P({{0, 0},
                        {0.038, 0},
                        {0.041, 0.003},
                        {0.041, 0.095},
                        {0.0375, 0.095},
                        {0.0375, 0.007},
                        {0, 0.007}}),
                     48);
  std::vector<Eigen::Vector3d> path = {{0.038, 0, 0.078}, {0.041, 0, 0.078}};
  for (int i = 1; i < 12; ++i) {
    const double t = kPi / 2 - kPi * i / 12;
    path.emplace_back(0.041 + 0.026 * std::cos(t), 0, 0.050 + 0.028 * std::sin(t));
  }
  path.emplace_back(0.041, 0, 0.022);
  path.emplace_back(0.038, 0, 0.022);
  // The handle's ends sit inside the wall, so the solid is one piece.
  AppendMesh(&x.mesh, MakeSweptTube(path, std::vector<double>(path.size(), 0.005), 16));
  SingleMaterial(&x.mesh);
  x.format = Format::kObj;
  x.mass_line = "mass_kg: 0.300";
  x.material = "other";
  x.color_srgb = {0.92, 0.92, 0.88};
  x.friction = 0.45;
  return x;
}

Sample CerealBowl() {
  Sample x;
  x.name = "cereal_bowl";
  x.comment = "ceramic cereal bowl, 150 mm x 55 mm, 300 g";
  x.mesh = MakeLathe(P({{0, 0},
                        {0.034, 0},
                        {0.036, 0.008},
                        {0.055, 0.020},
                        {0.068, 0.036},
                        {0.075, 0.055},
                        {0.071, 0.055},
                        {0.064, 0.037},
                        {0.051, 0.022},
                        {0.032, 0.012},
                        {0, 0.012}}),
                     48);
  x.format = Format::kObj;
  x.mass_line = "mass_kg: 0.300";
  x.material = "other";
  x.color_srgb = {0.75, 0.35, 0.25};
  x.friction = 0.45;
  return x;
}

Sample Banana() {
  Sample x;
  x.name = "banana";
  x.comment = "banana, 190 mm along the curve, 36 mm thick, 120 g";
  std::vector<Eigen::Vector3d> path;
  std::vector<double> radius;
  const int n = 20;
  for (int i = 0; i <= n; ++i) {
    const double u = static_cast<double>(i) / n;
    const double t = (-0.25 + 0.5 * u) * kPi;  // a 90 deg arc of radius 120 mm
    path.emplace_back(0.12 * std::sin(t), 0.12 * (1 - std::cos(t)), 0.018);
    radius.push_back(0.004 + 0.014 * std::pow(std::sin(kPi * u), 0.6));
  }
  x.mesh = MakeSweptTube(path, radius, 16);
  x.format = Format::kPly;
  x.mass_line = "mass_kg: 0.120";
  x.material = "other";
  x.color_srgb = {0.95, 0.80, 0.20};
  x.friction = 0.5;
  return x;
}

Sample AluminiumPlate() {
  Sample x;
  x.name = "aluminium_plate";
  x.comment = "thin aluminium plate, 150 x 100 x 2 mm, density of aluminium (81 g)";
  x.mesh = MakeBox({0.150, 0.100, 0.002}, {0, 0, 0.001});
  x.format = Format::kStlAsciiMm;
  x.mass_line = "density_kg_m3: 2700";
  x.material = "metallic";
  x.color_srgb = {0.80, 0.80, 0.82};
  x.friction = 0.3;
  return x;
}

Sample HexBoltM8x40() {
  Sample x;
  x.name = "hex_bolt_m8x40";
  x.comment = "M8 x 40 steel hex bolt (13 mm across flats), density of steel (~20 g)";
  const double head_r = 0.0065 / std::cos(kPi / 6);  // circumradius of the hexagon
  x.mesh = MakeLathe(P({{0, 0}, {head_r, 0}, {head_r, 0.0053}, {0, 0.0053}}), 6);
  std::vector<std::pair<double, double>> shaft = {{0, 0.0053}, {0.0040, 0.0053}, {0.0040, 0.0233}};
  for (int i = 0; i < 16; ++i) {  // 1.25 mm thread pitch
    shaft.emplace_back(0.0034, 0.0233 + 0.00125 * i + 0.000625);
    shaft.emplace_back(0.0040, 0.0233 + 0.00125 * (i + 1));
  }
  shaft.emplace_back(0.0036, 0.0453);
  shaft.emplace_back(0, 0.0453);
  std::vector<Eigen::Vector2d> profile;
  for (const auto& [r, z] : shaft) profile.emplace_back(r, z);
  AppendMesh(&x.mesh, MakeLathe(profile, 20));
  SingleMaterial(&x.mesh);
  x.format = Format::kStlBinaryMm;
  x.mass_line = "density_kg_m3: 7850";
  x.material = "metallic";
  x.color_srgb = {0.55, 0.56, 0.58};
  x.friction = 0.35;
  x.weight = 0.5;
  return x;
}

Sample RubberRing() {
  Sample x;
  x.name = "rubber_ring";
  x.comment = "rubber ring (torus), 76 mm outer diameter, 16 mm thick, density of rubber (44 g)";
  x.mesh = MakeTorus(0.030, 0.008, 48, 16);
  TransformMesh(&x.mesh, Translation(0, 0, 0.008));
  x.format = Format::kObj;
  x.mass_line = "density_kg_m3: 1150";
  x.material = "other";
  x.color_srgb = {0.80, 0.15, 0.10};
  x.friction = 0.9;
  x.restitution = 0.4;
  return x;
}

Sample GlassTumbler() {
  Sample x;
  x.name = "glass_tumbler";
  x.comment = "glass tumbler, 76 mm x 100 mm, 230 g";
  x.mesh = MakeLathe(P({{0, 0},
                        {0.030, 0},
                        {0.032, 0.002},
                        {0.038, 0.100},
                        {0.0355, 0.100},
                        {0.0295, 0.012},
                        {0, 0.012}}),
                     48);
  x.format = Format::kObj;
  x.mass_line = "mass_kg: 0.230";
  x.material = "transparent";
  x.color_srgb = {0.90, 0.95, 0.95};
  x.opacity = 0.2;
  x.friction = 0.35;
  return x;
}

Sample TennisBall() {
  Sample x;
  x.name = "tennis_ball";
  x.comment = "tennis ball, 67 mm diameter, 58 g (ITF rules)";
  x.mesh = MakeSphere(0.0335, 20, 32);
  TransformMesh(&x.mesh, Translation(0, 0, 0.0335));
  x.format = Format::kStlBinary;
  x.mass_line = "mass_kg: 0.058";
  x.material = "other";
  x.color_srgb = {0.80, 0.90, 0.20};
  x.friction = 0.7;
  x.restitution = 0.6;
  return x;
}

std::vector<Sample> MakeSamples() {
  std::vector<Sample> s = {TeaBox(),     SodaCan(),      WaterBottle(),    Mug(),
                           CerealBowl(), Banana(),       AluminiumPlate(), HexBoltM8x40(),
                           RubberRing(), GlassTumbler(), TennisBall()};
  for (auto& x : s) Paint(&x.mesh, x.color_srgb, x.opacity);
  return s;
}

std::string FileName(const Sample& x) {
  switch (x.format) {
    case Format::kObj:
    case Format::kObjMm:
      return x.name + ".obj";
    case Format::kStlBinaryMm:
    case Format::kStlAsciiMm:
    case Format::kStlBinary:
      return x.name + ".stl";
    case Format::kPly:
      return x.name + ".ply";
  }
  return x.name;
}

const char* Unit(const Sample& x) {
  return x.format == Format::kObjMm || x.format == Format::kStlBinaryMm ||
                 x.format == Format::kStlAsciiMm
             ? "mm"
             : "m";
}

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.3g", v);  // digits and '.' only: small known values
  std::string s = buf;
  for (char& c : s) {
    if (c == ',') c = '.';  // a comma-decimal locale must not leak into the YAML
  }
  return s;
}

int Run(const std::string& out_dir) {
  const fs::path out(out_dir);
  const fs::path meshes = out / "meshes";
  std::error_code ec;
  fs::create_directories(meshes, ec);
  if (ec) throw WorkError(meshes.string() + ": cannot create folder: " + ec.message());
  const std::vector<Sample> samples = MakeSamples();
  std::string yaml =
      "# The embedded default object set of bingrasp: procedural solids with real-world sizes\n"
      "# and masses. Generated by scripts/make-samples (bingrasp-make-samples); do not edit by\n"
      "# hand, change formats/make_samples_main.cpp and regenerate. Mesh paths are relative to\n"
      "# this file. Sizes and masses are typical catalogue values of the named products.\n"
      "version: 1\n"
      "objects:\n";
  for (const auto& x : samples) {
    const std::string file = FileName(x);
    MeshWriteOptions w;
    w.metres_per_unit = std::string(Unit(x)) == "mm" ? 0.001 : 1.0;
    const std::string path = (meshes / file).string();
    switch (x.format) {
      case Format::kObj:
      case Format::kObjMm:
        if (x.texture) {
          const std::string png = x.name + ".png";
          WritePngRgb((meshes / png).string(), CartonTexture(x.color_srgb));
          TriangleMesh textured = x.mesh;
          textured.materials[0].texture_path = png;
          w.uvs = true;
          WriteMeshObj(path, textured, w);
        } else {
          WriteMeshObj(path, x.mesh, w);
        }
        break;
      case Format::kStlBinaryMm:
      case Format::kStlBinary:
        WriteMeshStl(path, x.mesh, w, true);
        break;
      case Format::kStlAsciiMm:
        WriteMeshStl(path, x.mesh, w, false);
        break;
      case Format::kPly:
        WriteMeshPly(path, x.mesh, w);
        break;
    }
    yaml += "  - name: " + x.name + "   # " + x.comment + "\n";
    yaml += "    mesh: meshes/" + file + "\n";
    yaml += "    unit: " + std::string(Unit(x)) + "\n";
    yaml += "    " + x.mass_line + "\n";
    yaml += "    material: " + x.material + "\n";
    if (x.format != Format::kObj && x.format != Format::kObjMm) {
      // STL and PLY carry no colour: give it here.
      yaml += "    color_srgb: [" + Num(x.color_srgb.x()) + ", " + Num(x.color_srgb.y()) + ", " +
              Num(x.color_srgb.z()) + "]\n";
    }
    yaml += "    friction: " + Num(x.friction) + "\n";
    yaml += "    restitution: " + Num(x.restitution) + "\n";
    if (x.weight != 1.0) yaml += "    weight: " + Num(x.weight) + "\n";
    yaml += "    licence: CC0-1.0\n";
    yaml += "    source: bingrasp-make-samples (procedural)\n";
  }
  const std::string manifest_path = (out / "objects.yaml").string();
  WriteFileAtomic(manifest_path, yaml);

  // Check what we wrote exactly as bingrasp-gen will read it.
  const Manifest manifest = LoadManifest(manifest_path);
  std::vector<std::string> warnings;
  const AssetLibrary lib = LoadAssets(manifest, 0, &warnings);
  std::printf("%-18s %-24s %6s  %-22s %10s %9s %9s\n", "object", "file", "tris", "size (mm)",
              "volume", "mass", "density");
  long long total_bytes = 0;
  for (const auto& a : lib.assets) {
    char size[64];
    std::snprintf(size, sizeof(size), "%.0f x %.0f x %.0f", 1000 * a.report.extent_m.x(),
                  1000 * a.report.extent_m.y(), 1000 * a.report.extent_m.z());
    std::printf("%-18s %-24s %6d  %-22s %7.1f cm3 %7.1f g %5.0f kg/m3\n", a.spec.name.c_str(),
                a.spec.mesh_path.c_str(), a.report.num_triangles, size,
                a.mass_properties.volume_m3 * 1e6, a.mass_kg * 1000,
                a.mass_kg / a.mass_properties.volume_m3);
    total_bytes += static_cast<long long>(fs::file_size(a.spec.mesh_abspath, ec));
    if (!a.report.watertight() || a.report.dropped_degenerate > 0 ||
        a.mass_properties.from_convex_hull) {
      throw WorkError(a.spec.name + ": generated mesh is not a clean closed surface (" +
                      std::to_string(a.report.boundary_edges) + " boundary, " +
                      std::to_string(a.report.nonmanifold_edges) + " non-manifold edges, " +
                      std::to_string(a.report.dropped_degenerate) + " degenerate triangles)");
    }
  }
  for (const auto& w : warnings) std::printf("warning: %s\n", w.c_str());
  std::printf("wrote %zu meshes (%.0f kB) and %s\n", lib.assets.size(), total_bytes / 1024.0,
              manifest_path.c_str());
  return warnings.empty() ? kExitOk : kExitWorkFailure;
}

// A small synthetic scene record in the real file layout (not a rendering): the first objects
// of the manifest standing on the bin floor, one top-down view with plausible rasters and
// label maps. It lets users and tests try bingrasp-inspect and HDF5 readers without gen.
void WriteExampleScene(const std::string& manifest_path, const std::string& scene_path) {
  const Manifest manifest = LoadManifest(manifest_path);
  const AssetLibrary lib = LoadAssets(manifest, 0);
  SceneRecord scene;
  scene.generator_version = BingraspVersion();
  scene.git_sha = BingraspGitSha();
  scene.seed = 1;
  scene.scene_index = 0;
  scene.manifest_path = manifest_path;
  scene.config_yaml =
      "example: true  # synthetic record written by bingrasp-make-samples, not a rendering\n";
  const int n = std::min<int>(5, static_cast<int>(lib.assets.size()));
  for (int i = 0; i < n; ++i) {
    const Asset& a = lib.assets[i];
    SceneObject o;
    o.name = a.spec.name;
    o.mesh_path = a.spec.mesh_path;
    o.mesh_sha256 = a.sha256;
    o.material = a.spec.material;
    o.mass_kg = a.mass_kg;
    o.scale = a.spec.metres_per_unit;
    const double angle = 0.4 * i;
    o.world_from_object.topLeftCorner<2, 2>() << std::cos(angle), -std::sin(angle), std::sin(angle),
        std::cos(angle);
    o.world_from_object(0, 3) = -0.12 + 0.06 * i;
    o.world_from_object(1, 3) = i % 2 ? 0.06 : -0.06;
    scene.objects.push_back(o);
  }
  scene.physics.settled = true;
  scene.physics.simulated_time_s = 1.5;
  scene.physics.spawned_objects = n;
  ViewRecord view;
  const int w = 64, h = 48;
  view.intrinsics.width = w;
  view.intrinsics.height = h;
  view.intrinsics.K << 80, 0, 31.5, 0, 80, 23.5, 0, 0, 1;
  // Looking straight down from 0.8 m: camera z along world -z, camera y along world -y.
  view.world_from_cam << 1, 0, 0, 0, 0, -1, 0, 0, 0, 0, -1, 0.8, 0, 0, 0, 1;
  view.rgb = Raster<uint8_t>(w, h, 3);
  view.depth = Raster<float>(w, h, 1);
  view.depth_gt = Raster<float>(w, h, 1);
  view.instance = Raster<uint16_t>(w, h, 1);
  view.normals = Raster<float>(w, h, 3);
  view.material = Raster<uint8_t>(w, h, 1, kMaterialNone);
  Raster<uint8_t> suction(w, h, 1), finger(w, h, 1), region(w, h, 1);
  Raster<uint16_t> angles(w, h, 1);
  Raster<float> seal(w, h, 1);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      // Object i covers a disc under its position; everything else is the bin floor.
      const Eigen::Vector3d ray = view.intrinsics.Backproject(u, v, 1.0);
      const Eigen::Vector2d floor_xy(ray.x() * 0.8, -ray.y() * 0.8);
      int id = 0;
      for (int i = 0; i < n; ++i) {
        const Eigen::Vector2d c(scene.objects[i].world_from_object(0, 3),
                                scene.objects[i].world_from_object(1, 3));
        if ((floor_xy - c).norm() < 0.03) id = i + 1;
      }
      const double z = id ? 0.8 - lib.assets[id - 1].report.extent_m.z() : 0.8;
      view.depth_gt.at(u, v) = static_cast<float>(z);
      view.depth.at(u, v) =
          (u * 7 + v * 3) % 29 == 0 ? 0.0f : static_cast<float>(z + 0.001 * ((u + v) % 3 - 1));
      view.instance.at(u, v) = static_cast<uint16_t>(id);
      view.normals.at(u, v, 2) = -1.0f;
      const Eigen::Vector3d c =
          id ? lib.assets[id - 1].mesh.materials[0].base_color_srgb.cast<double>()
             : Eigen::Vector3d(0.35, 0.35, 0.4);
      for (int k = 0; k < 3; ++k)
        view.rgb.at(u, v, k) = static_cast<uint8_t>(std::lround(255 * c[k]));
      if (id) view.material.at(u, v) = static_cast<uint8_t>(scene.objects[id - 1].material);
      const bool edge = u < 6 || v < 6 || u >= w - 6 || v >= h - 6;
      region.at(u, v) = (u < 6 || u >= w - 6) && (v < 6 || v >= h - 6) ? kRegionCorner
                        : edge                                         ? kRegionEdge
                                                                       : kRegionInterior;
      suction.at(u, v) = !id ? kLabelBackground : (id % 2 ? kLabelSuccess : kLabelFailure);
      finger.at(u, v) = !id ? kLabelBackground : (id % 3 ? kLabelSuccess : kLabelFailure);
      angles.at(u, v) = finger.at(u, v) == kLabelSuccess ? static_cast<uint16_t>(0x041) : 0;
      seal.at(u, v) = id ? 0.2f * id : 0.0f;
    }
  }
  view.labels_u8["suction"] = suction;
  view.labels_u8["finger"] = finger;
  view.labels_u8["region"] = region;
  view.labels_u16["finger_angles"] = angles;
  view.scores["seal"] = seal;
  scene.views.push_back(view);
  WriteScene(scene_path, scene);
  std::printf("wrote example scene %s (%d objects, 1 view of %dx%d; synthetic rasters)\n",
              scene_path.c_str(), n, w, h);
}

}  // namespace
}  // namespace bingrasp

int main(int argc, char** argv) {
  using namespace bingrasp;
  return RunTool("bingrasp-make-samples", [&]() -> int {
    std::string out = DefaultSamplePath("");
    CLI::App app(
        "bingrasp-make-samples: write the procedural sample objects (samples/meshes/*, "
        "samples/objects.yaml) with real-world sizes (metres or millimetres, as each file's "
        "unit says) and masses (kg), then load them back as the manifest loader would.");
    app.add_option("--out", out, "Output folder (meshes/ and objects.yaml go inside)")
        ->capture_default_str();
    std::string example_scene;
    app.add_option("--example-scene", example_scene,
                   "Instead, write a small synthetic scene file (.h5) from OUT/objects.yaml, to "
                   "try bingrasp-inspect and HDF5 readers without running bingrasp-gen");
    ToolArgs common;
    AddToolArgs(app, &common);
    int rc = 0;
    if (!ParseArgs(app, argc, argv, &rc)) return rc;
    CheckSetPrefixes(common.sets, {}, "bingrasp-make-samples reads no config keys");
    if (!example_scene.empty()) {
      WriteExampleScene((fs::path(out) / "objects.yaml").string(), example_scene);
      return kExitOk;
    }
    return Run(out);
  });
}
