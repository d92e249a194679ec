#include "formats/manifest.h"

#include <filesystem>
#include <set>

#include "formats/config.h"
#include "formats/error.h"
#include "formats/mesh.h"

namespace fs = std::filesystem;

namespace bingrasp {

const char* MaterialClassName(MaterialClass m) {
  switch (m) {
    case MaterialClass::kOther:
      return "other";
    case MaterialClass::kMetallic:
      return "metallic";
    case MaterialClass::kTransparent:
      return "transparent";
  }
  return "other";
}

namespace {

std::string Where(const ConfigMap& map) { return map.file() + ":" + std::to_string(map.line()); }

// Unknown keys are reported before anything else: a misspelt 'mass_kg' should not first
// show up as "mass_kg missing".
void CheckKnownKeys(const ConfigMap& m, const std::set<std::string>& known) {
  for (const std::string& key : m.Keys()) {
    if (known.count(key)) continue;
    std::string list;
    for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
    m.Fail(key, "unknown key (expected one of: " + list + ")");
  }
}

ObjectSpec ReadObject(const ConfigMap& m, const fs::path& folder) {
  CheckKnownKeys(
      m, {"name", "mesh", "unit", "mass_kg", "density_kg_m3", "friction", "restitution", "material",
          "color_srgb", "texture", "weight", "collision", "licence", "source"});
  ObjectSpec spec;
  spec.line = m.line();
  spec.name = m.GetString("name");
  if (spec.name.empty()) m.Fail("name", "must not be empty");
  spec.mesh_path = m.GetString("mesh");
  if (spec.mesh_path.empty()) m.Fail("mesh", "must name a mesh file");
  fs::path mesh = fs::path(spec.mesh_path);
  if (mesh.is_relative()) mesh = folder / mesh;
  mesh = mesh.lexically_normal();
  std::error_code ec;
  if (!fs::is_regular_file(mesh, ec)) {
    m.Fail("mesh", "file '" + mesh.string() + "' not found (paths are relative to the manifest)");
  }
  spec.mesh_abspath = mesh.string();

  m.Read("unit", &spec.unit);
  try {
    spec.metres_per_unit = MetresPerUnit(spec.unit, "unit");
  } catch (const InputError&) {
    m.Fail("unit", "unknown unit '" + spec.unit + "' (expected one of m, cm, mm, um, in, ft)");
  }

  const bool has_mass = m.Has("mass_kg"), has_density = m.Has("density_kg_m3");
  if (has_mass && has_density) {
    m.Fail("density_kg_m3", "give either mass_kg or density_kg_m3, not both");
  }
  if (!has_mass && !has_density) {
    m.Fail("mass_kg", "missing: give mass_kg (kg) or density_kg_m3 (kg/m^3)");
  }
  if (has_mass) {
    spec.mass_kg = m.GetDouble("mass_kg");
    if (!(*spec.mass_kg > 0) || !(*spec.mass_kg <= 1000)) {
      m.CheckRange("mass_kg", *spec.mass_kg, 1e-6, 1000);
    }
  } else {
    spec.density_kg_m3 = m.GetDouble("density_kg_m3");
    m.CheckRange("density_kg_m3", *spec.density_kg_m3, 1.0, 25000.0);
  }

  m.Read("friction", &spec.friction);
  m.CheckRange("friction", spec.friction, 0.0, 5.0);
  m.Read("restitution", &spec.restitution);
  m.CheckRange("restitution", spec.restitution, 0.0, 1.0);

  if (m.Has("material")) {
    const std::string mat = m.GetString("material");
    if (mat == "other") {
      spec.material = MaterialClass::kOther;
    } else if (mat == "metallic") {
      spec.material = MaterialClass::kMetallic;
    } else if (mat == "transparent") {
      spec.material = MaterialClass::kTransparent;
    } else {
      m.Fail("material",
             "unknown material class '" + mat + "' (expected other, metallic or transparent)");
    }
  }
  if (m.Has("color_srgb")) {
    Eigen::Vector3d c;
    m.Read("color_srgb", &c);
    for (int k = 0; k < 3; ++k) {
      if (!(c[k] >= 0 && c[k] <= 1)) m.Fail("color_srgb", "expected 3 numbers in [0, 1] (sRGB)");
    }
    spec.color_srgb = c;
  }
  if (m.Has("texture")) {
    const std::string tex = m.GetString("texture");
    fs::path p = fs::path(tex);
    if (p.is_relative()) p = folder / p;
    p = p.lexically_normal();
    if (!fs::is_regular_file(p, ec)) {
      m.Fail("texture", "file '" + p.string() + "' not found (paths are relative to the manifest)");
    }
    spec.texture_abspath = p.string();
  }
  m.Read("weight", &spec.weight);
  m.CheckPositive("weight", spec.weight);
  if (m.Has("licence")) spec.licence = m.GetString("licence");
  if (m.Has("source")) spec.source = m.GetString("source");
  if (m.Has("collision")) {
    const std::string c = m.GetString("collision");
    if (c == "auto") {
      spec.collision = CollisionShape::kAuto;
    } else if (c == "hull") {
      spec.collision = CollisionShape::kHull;
    } else if (c == "decomposition") {
      spec.collision = CollisionShape::kDecomposition;
    } else {
      m.Fail("collision",
             "unknown collision shape '" + c + "' (expected auto, hull or decomposition)");
    }
  }
  return spec;
}

}  // namespace

Manifest LoadManifest(const std::string& path) {
  ConfigMap root = ConfigMap::LoadFile(path);
  Manifest manifest;
  manifest.path = path;
  std::error_code ec;
  fs::path abs = fs::absolute(fs::path(path), ec);
  manifest.folder = abs.parent_path().lexically_normal().string();
  CheckKnownKeys(root, {"objects", "version"});
  if (root.Has("version")) {
    const int64_t version = root.GetInt("version");
    if (version != 1) {
      root.Fail("version",
                "this build reads manifest version 1, the file says " + std::to_string(version));
    }
  }
  if (!root.Has("objects")) root.Fail("objects", "missing: the manifest needs an 'objects:' list");
  std::set<std::string> names;
  for (const ConfigMap& m : root.GetMaps("objects")) {
    ObjectSpec spec = ReadObject(m, fs::path(manifest.folder));
    if (!names.insert(spec.name).second) {
      m.Fail("name", "duplicate object name '" + spec.name + "'");
    }
    manifest.objects.push_back(std::move(spec));
  }
  if (manifest.objects.empty()) {
    throw InputError(Where(root) + ": the manifest lists no objects");
  }
  root.Finish();
  return manifest;
}

}  // namespace bingrasp
