#include "formats/assets.h"

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <exception>
#include <map>
#include <thread>

#include "formats/cli.h"
#include "formats/error.h"
#include "formats/image_io.h"
#include "formats/parallel.h"
#include "formats/scene.h"

namespace bingrasp {

namespace {

// Halves each texture of `mesh` while it keeps enough texels for the closest view
// (AssetLoadOptions::texture_px_per_m).
void CapTextures(const AssetLoadOptions& options, TriangleMesh* mesh) {
  if (!(options.texture_px_per_m > 0.0) || mesh->positions_m.empty()) return;
  const double diagonal_m = static_cast<double>((mesh->bbox_max_m() - mesh->bbox_min_m()).norm());
  const double needed_texels = kTexelsPerScreenPixel * options.texture_px_per_m * diagonal_m;
  for (Material& m : mesh->materials) {
    while (!m.texture.empty() && std::min(m.texture.width, m.texture.height) / 2 >= needed_texels &&
           std::min(m.texture.width, m.texture.height) >= 2) {
      m.texture = HalveImage8(m.texture);
    }
  }
}

Asset LoadOne(const Manifest& manifest, const ObjectSpec& spec, const AssetLoadOptions& load,
              std::vector<std::string>* warns) {
  const std::string where =
      manifest.path + ":" + std::to_string(spec.line) + ": object '" + spec.name + "': ";
  Asset asset;
  asset.spec = spec;
  MeshLoadOptions options;
  options.metres_per_unit = spec.metres_per_unit;
  options.load_textures = load.textures;
  try {
    asset.mesh = LoadMesh(spec.mesh_abspath, options, &asset.report);
  } catch (const InputError& e) {
    throw InputError(where + e.what());
  }
  if (spec.color_srgb) {
    // A colour override paints the object plainly: textures would hide it.
    for (auto& m : asset.mesh.materials) {
      m.base_color_srgb = spec.color_srgb->cast<float>();
      if (spec.texture_abspath.empty()) {
        m.texture = Image8();
        m.texture_path.clear();
      }
    }
  }
  if (!spec.texture_abspath.empty() && load.textures) {
    Image8 tex;
    try {
      tex = ReadImage8(spec.texture_abspath);
    } catch (const InputError& e) {
      throw InputError(where + "texture: " + e.what());
    }
    for (auto& m : asset.mesh.materials) {
      m.texture = tex;
      m.texture_path = spec.texture_abspath;
    }
    if (asset.mesh.uvs.empty()) {
      warns->push_back("object '" + spec.name + "': texture override ignored, the mesh has no UVs");
    }
  }
  CapTextures(load, &asset.mesh);
  for (const auto& w : asset.report.warnings) warns->push_back("object '" + spec.name + "': " + w);
  std::string mp_warning;
  asset.mass_properties = ComputeMassProperties(asset.mesh, &mp_warning);
  if (!mp_warning.empty()) warns->push_back("object '" + spec.name + "': " + mp_warning);
  if (!(asset.mass_properties.volume_m3 > 0)) {
    throw InputError(where + spec.mesh_abspath + ": the mesh encloses no volume");
  }
  asset.mass_kg =
      spec.mass_kg ? *spec.mass_kg : *spec.density_kg_m3 * asset.mass_properties.volume_m3;
  // Real scans come with wrong masses or units (5, 9 and 12,700 kg/m^3 in a public YCB set);
  // solids lie between foam (~50) and tungsten (~19,300).
  const double density = asset.mass_kg / asset.mass_properties.volume_m3;
  if (density < kMinPlausibleDensityKgM3 || density > kMaxPlausibleDensityKgM3) {
    char text[256];
    std::snprintf(text, sizeof(text),
                  "mass %.4g kg and mesh volume %.4g m^3 imply a density of %.4g kg/m^3, "
                  "outside %.0f-%.0f (wrong mass, mesh unit, or an open or hollow scan?)",
                  asset.mass_kg, asset.mass_properties.volume_m3, density, kMinPlausibleDensityKgM3,
                  kMaxPlausibleDensityKgM3);
    warns->push_back("object '" + spec.name + "': " + text);
  }
  asset.sha256 = Sha256OfFile(spec.mesh_abspath);
  return asset;
}

}  // namespace

AssetLibrary LoadAssets(const Manifest& manifest, int jobs, std::vector<std::string>* warnings,
                        const AssetLoadOptions& options) {
  const size_t n = manifest.objects.size();
  AssetLibrary library;
  library.manifest = manifest;
  library.assets.resize(n);
  std::vector<std::vector<std::string>> warns(n);
  // The first failure in manifest order, whatever thread hit it first.
  ParallelFor(static_cast<int>(n), jobs, [&](int i) {
    library.assets[i] = LoadOne(manifest, manifest.objects[i], options, &warns[i]);
  });
  if (warnings) {
    for (auto& w : warns) warnings->insert(warnings->end(), w.begin(), w.end());
  }
  return library;
}

std::vector<int> MatchSceneObjects(const std::vector<SceneObject>& objects,
                                   const AssetLibrary& library, const std::string& scene_path) {
  std::map<std::string, int> by_name;
  for (size_t i = 0; i < library.assets.size(); ++i)
    by_name[library.assets[i].spec.name] = static_cast<int>(i);
  std::vector<int> index;
  for (const SceneObject& object : objects) {
    const auto it = by_name.find(object.name);
    if (it == by_name.end()) {
      throw InputError(scene_path + ": object '" + object.name + "' is not in the manifest " +
                       library.manifest.path);
    }
    const Asset& asset = library.assets[it->second];
    if (!object.mesh_sha256.empty() && asset.sha256 != object.mesh_sha256) {
      throw InputError(scene_path + ": the mesh of object '" + object.name + "' (" +
                       asset.spec.mesh_abspath + ") changed since the scene was made: sha256 " +
                       asset.sha256 + ", the scene recorded " + object.mesh_sha256 +
                       "; re-generate the scene or restore the mesh");
    }
    index.push_back(it->second);
  }
  return index;
}

}  // namespace bingrasp
