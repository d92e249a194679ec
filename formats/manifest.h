// The object manifest (YAML): which meshes can go into a scene and their physical facts.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "formats/labels.h"

namespace bingrasp {

enum class CollisionShape { kAuto, kHull, kDecomposition };

struct ObjectSpec {
  std::string name;          // unique within the manifest
  std::string mesh_path;     // as written in the manifest (relative to its folder)
  std::string mesh_abspath;  // resolved
  std::string unit = "m";    // unit of the mesh file's coordinates
  double metres_per_unit = 1.0;
  std::optional<double> mass_kg;  // one of mass_kg / density_kg_m3 is set
  std::optional<double> density_kg_m3;
  double friction = 0.5;     // Coulomb coefficient, dimensionless
  double restitution = 0.1;  // dimensionless
  MaterialClass material = MaterialClass::kOther;
  std::optional<Eigen::Vector3d> color_srgb;  // overrides the mesh's base colour, [0, 1]
  std::string texture_abspath;                // overrides the mesh's texture, "" none
  double weight = 1.0;                        // relative sampling weight, > 0
  CollisionShape collision = CollisionShape::kAuto;
  std::string licence;  // of the mesh (SPDX id or text), "" = not given; the dataset card lists it
  std::string source;   // where the mesh comes from (URL, scan, dataset), "" = not given
  int line = 0;         // line of the entry in the manifest, for messages
};

struct Manifest {
  std::string path;    // as given
  std::string folder;  // absolute folder of the manifest; mesh paths are relative to it
  std::vector<ObjectSpec> objects;
};

// Loads and validates a manifest. Unknown keys and bad values (missing mesh file, unknown
// unit or material, non-positive mass/density/weight, friction outside [0, 5]) throw
// InputError naming file, line and key. Mesh contents are not read here.
Manifest LoadManifest(const std::string& path);

const char* MaterialClassName(MaterialClass m);  // "other", "metallic", "transparent"

}  // namespace bingrasp
