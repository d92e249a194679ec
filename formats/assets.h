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

// Loads and validates every mesh of a manifest (in parallel on `jobs` threads; 0 = all
// cores). Throws InputError naming the manifest entry and the mesh for the first failure,
// before any simulation. Warnings (open surfaces, ...) go to `warnings` if given.
AssetLibrary LoadAssets(const Manifest& manifest, int jobs = 0,
                        std::vector<std::string>* warnings = nullptr);

}  // namespace bingrasp
