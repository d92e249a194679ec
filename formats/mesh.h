// Triangle meshes and their import through assimp.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "formats/image.h"

namespace bingrasp {

struct Material {
  std::string name;
  Eigen::Vector3f base_color_srgb{0.8f, 0.8f, 0.8f};  // sRGB in [0, 1]
  float opacity = 1.0f;                               // 1 opaque (MTL 'd')
  std::string texture_path;                           // resolved absolute path, "" none
  Image8 texture;                                     // decoded texture (RGB), empty if none
};

// A triangle mesh in metres (after unit conversion), in the mesh file's own frame.
struct TriangleMesh {
  std::vector<Eigen::Vector3f> positions_m;
  std::vector<Eigen::Vector3f> normals;  // per vertex, unit; same size as positions_m
  std::vector<Eigen::Vector2f> uvs;      // per vertex; empty when the mesh has none
  std::vector<Eigen::Vector3i> triangles;
  std::vector<int> triangle_material;  // per triangle index into materials
  std::vector<Material> materials;     // at least one

  int num_triangles() const { return static_cast<int>(triangles.size()); }
  Eigen::Vector3f bbox_min_m() const;
  Eigen::Vector3f bbox_max_m() const;
};

// What validation found while loading a mesh.
struct MeshReport {
  int num_triangles = 0;       // after dropping degenerate ones
  int dropped_degenerate = 0;  // zero-area triangles dropped
  int boundary_edges = 0;      // edges used by one triangle (open surface)
  int nonmanifold_edges = 0;   // edges used by more than two triangles
  bool watertight() const { return boundary_edges == 0 && nonmanifold_edges == 0; }
  Eigen::Vector3d extent_m = Eigen::Vector3d::Zero();  // bounding box size
  std::vector<std::string> warnings;                   // human-readable, one per issue
};

// Metres per unit of a unit name: "m", "cm", "mm", "um", "in", "ft". Throws InputError
// naming `context` for anything else.
double MetresPerUnit(const std::string& unit, const std::string& context);

struct MeshLoadOptions {
  double metres_per_unit = 1.0;  // mesh-file coordinates x this = metres
  bool load_textures = true;     // decode texture images
  double min_extent_m = 0.002;   // smaller largest side -> error suggesting the unit
  double max_extent_m = 2.0;     // larger largest side -> error suggesting the unit
};

// Loads OBJ (+MTL, textures), STL, PLY, OFF, glTF/GLB, DAE. Merges all sub-meshes into one
// mesh in the file's root frame. Throws InputError naming the file for: unreadable or empty
// files, NaN/inf coordinates, out-of-range indices, a missing texture (by name), or a size
// outside [min_extent_m, max_extent_m]. Degenerate triangles are dropped and counted.
TriangleMesh LoadMesh(const std::string& path, const MeshLoadOptions& options,
                      MeshReport* report = nullptr);

// Counts boundary and non-manifold edges (by shared vertex positions, not indices).
void CountEdgeTopology(const TriangleMesh& mesh, int* boundary_edges, int* nonmanifold_edges);

// Mesh writers (samples, fixtures, exports). Coordinates are written as positions_m /
// metres_per_unit with `digits` significant digits, independent of the locale; the output is
// byte-identical for identical meshes. Throw WorkError when the file cannot be written.
struct MeshWriteOptions {
  double metres_per_unit = 1.0;  // file coordinates x this = metres
  int digits = 7;                // significant digits of text coordinates
  bool normals = false;          // write per-vertex normals (OBJ 'vn', PLY nx ny nz)
  bool uvs = false;              // write texture coordinates (OBJ 'vt') when the mesh has them
};
// OBJ with an optional MTL next to it holding each material's base colour (Kd), opacity (d)
// and texture (map_Kd: the file name of texture_path, which the caller puts next to the MTL).
void WriteMeshObj(const std::string& path, const TriangleMesh& mesh,
                  const MeshWriteOptions& options, bool write_mtl = true);
void WriteMeshStl(const std::string& path, const TriangleMesh& mesh,
                  const MeshWriteOptions& options, bool binary = true);
void WriteMeshPly(const std::string& path, const TriangleMesh& mesh,
                  const MeshWriteOptions& options);

// Hex SHA-256 of a file's bytes (throws InputError if unreadable).
std::string Sha256OfFile(const std::string& path);
// Hex SHA-256 of bytes in memory.
std::string Sha256Hex(const std::string& bytes);

}  // namespace bingrasp
