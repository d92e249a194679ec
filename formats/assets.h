// Loaded object assets: immutable after loading, shared read-only by every worker.
#pragma once

#include <string>
#include <vector>

#include "formats/manifest.h"
#include "formats/mass_properties.h"
#include "formats/mesh.h"

namespace bingrasp {

struct Asset {
  ObjectSpec spec;
  TriangleMesh mesh;  // metres (spec.metres_per_unit applied), mesh file's own frame
  MeshReport report;
  MassProperties mass_properties;  // of `mesh`
  double mass_kg = 0.0;            // spec.mass_kg, or density x volume
  std::string sha256;              // of the mesh file
};

// Densities (kg/m^3) outside this range draw a warning when assets are loaded.
constexpr double kMinPlausibleDensityKgM3 = 50.0;
constexpr double kMaxPlausibleDensityKgM3 = 20000.0;

struct AssetLibrary {
  Manifest manifest;
  std::vector<Asset> assets;  // one per manifest object, same order
};

struct AssetLoadOptions {
  bool textures = true;  // decode texture images (labels and physics need none)
  // The most image pixels per metre of object any view can show (focal length over the
  // nearest distance a surface can come to the camera); 0 = keep textures at full size.
  // Each texture is halved (one mip level, 2x2 means) while it keeps at least
  // kTexelsPerScreenPixel texels per pixel across the object's bounding-box diagonal at
  // that distance: a 4096^2 scan texture on a 10 cm object seen from 20 cm is kept at 1024^2
  // (3 MB instead of 50 MB) without visible loss.
  double texture_px_per_m = 0.0;
};
// Texels per on-screen pixel kept by AssetLoadOptions::texture_px_per_m (a margin for UV
// atlases, which give one face of an object only part of the texture's width).
constexpr double kTexelsPerScreenPixel = 2.0;

// Loads and validates every mesh of a manifest (in parallel on `jobs` threads; 0 = all
// cores). Throws InputError naming the manifest entry and the mesh for the first failure,
// before any simulation. Warnings (open surfaces, ...) go to `warnings` if given.
AssetLibrary LoadAssets(const Manifest& manifest, int jobs = 0,
                        std::vector<std::string>* warnings = nullptr,
                        const AssetLoadOptions& options = {});

struct SceneObject;
// The library index of each of a scene's `objects`, matched by name. Throws InputError naming
// `scene_path` for an object the manifest does not list, or whose mesh file changed (sha256)
// since the scene was made.
std::vector<int> MatchSceneObjects(const std::vector<SceneObject>& objects,
                                   const AssetLibrary& library, const std::string& scene_path);

}  // namespace bingrasp
