#include "formats/mesh.h"

#include <assimp/config.h>
#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <assimp/Importer.hpp>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <unordered_map>

#include "formats/error.h"
#include "formats/image_io.h"
#include "formats/mesh_validate.h"

namespace fs = std::filesystem;

namespace bingrasp {

Eigen::Vector3f TriangleMesh::bbox_min_m() const {
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::infinity());
  for (const auto& p : positions_m) lo = lo.cwiseMin(p);
  return positions_m.empty() ? Eigen::Vector3f::Zero() : lo;
}

Eigen::Vector3f TriangleMesh::bbox_max_m() const {
  Eigen::Vector3f hi = Eigen::Vector3f::Constant(-std::numeric_limits<float>::infinity());
  for (const auto& p : positions_m) hi = hi.cwiseMax(p);
  return positions_m.empty() ? Eigen::Vector3f::Zero() : hi;
}

namespace {

struct UnitName {
  const char* name;
  double metres;
};
constexpr UnitName kUnits[] = {{"m", 1.0},   {"cm", 0.01},   {"mm", 0.001},
                               {"um", 1e-6}, {"in", 0.0254}, {"ft", 0.3048}};

std::string FormatLength(double m) {
  char buf[64];
  if (m >= 1.0) {
    std::snprintf(buf, sizeof(buf), "%.3g m", m);
  } else if (m >= 0.01) {
    std::snprintf(buf, sizeof(buf), "%.3g cm", m * 100);
  } else {
    std::snprintf(buf, sizeof(buf), "%.3g mm", m * 1000);
  }
  return buf;
}

std::string UnitOfScale(double metres_per_unit) {
  for (const auto& u : kUnits) {
    if (std::abs(u.metres - metres_per_unit) <= 1e-12 * u.metres) return u.name;
  }
  char buf[64];
  std::snprintf(buf, sizeof(buf), "scale %g m per unit", metres_per_unit);
  return buf;
}

std::string TrimPath(std::string s) {
  // MTL lines of real scans end in spaces ("map_Kd texture_map.jpg "); quotes happen too.
  auto is_space = [](unsigned char c) { return std::isspace(c) || c == '"' || c == '\''; };
  while (!s.empty() && is_space(s.back())) s.pop_back();
  size_t b = 0;
  while (b < s.size() && is_space(s[b])) ++b;
  s = s.substr(b);
  std::replace(s.begin(), s.end(), '\\', '/');
  return s;
}

// Folders where an OBJ's material files live (its mtllib lines), for texture lookup.
std::vector<fs::path> MaterialFolders(const fs::path& mesh_path) {
  std::vector<fs::path> folders;
  const fs::path mesh_dir = mesh_path.parent_path();
  std::string ext = mesh_path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
  if (ext == ".obj") {
    std::ifstream in(mesh_path);
    std::string line;
    while (std::getline(in, line)) {
      if (line.compare(0, 7, "mtllib ") == 0 || line.compare(0, 7, "mtllib\t") == 0) {
        fs::path mtl = mesh_dir / TrimPath(line.substr(7));
        folders.push_back(mtl.parent_path());
      }
    }
  }
  folders.push_back(mesh_dir);
  return folders;
}

// Per-corner normals (for every file, whatever normals it carries): the area-weighted normals of
// the faces around a corner's position that meet its face at less than 45 deg, so a box keeps sharp
// edges while a lathe or a scan stays smooth. Corners are split first; WeldIdentical rejoins them.
void ComputeNormalsInPlace(TriangleMesh* mesh) {
  TriangleMesh& m = *mesh;
  std::vector<Eigen::Vector3f> positions;
  std::vector<Eigen::Vector2f> uvs;
  positions.reserve(m.triangles.size() * 3);
  for (auto& t : m.triangles) {
    for (int k = 0; k < 3; ++k) {
      positions.push_back(m.positions_m[t[k]]);
      if (!m.uvs.empty()) uvs.push_back(m.uvs[t[k]]);
    }
  }
  const size_t nt = m.triangles.size();
  std::vector<Eigen::Vector3d> face(nt), unit(nt);
  for (size_t f = 0; f < nt; ++f) {
    const Eigen::Vector3d a = positions[3 * f].cast<double>();
    face[f] =
        (positions[3 * f + 1].cast<double>() - a).cross(positions[3 * f + 2].cast<double>() - a);
    const double len = face[f].norm();
    unit[f] = len > 0 ? Eigen::Vector3d(face[f] / len) : Eigen::Vector3d::Zero();
  }
  struct PosHash {
    size_t operator()(const Eigen::Vector3f& p) const {
      uint64_t h = 0xCBF29CE484222325ULL;
      const unsigned char* b = reinterpret_cast<const unsigned char*>(p.data());
      for (int i = 0; i < 12; ++i) h = (h ^ b[i]) * 0x100000001B3ULL;
      return static_cast<size_t>(h);
    }
  };
  std::unordered_map<Eigen::Vector3f, std::vector<int>, PosHash> faces_at;
  for (size_t c = 0; c < positions.size(); ++c)
    faces_at[positions[c]].push_back(static_cast<int>(c / 3));
  const double cos_crease = std::cos(45.0 * 3.14159265358979323846 / 180.0);
  std::vector<Eigen::Vector3f> normals(positions.size());
  for (size_t c = 0; c < positions.size(); ++c) {
    const size_t f = c / 3;
    Eigen::Vector3d n = Eigen::Vector3d::Zero();
    for (int g : faces_at[positions[c]]) {
      if (unit[g].dot(unit[f]) >= cos_crease) n += face[g];
    }
    const double len = n.norm();
    normals[c] =
        len > 0 ? Eigen::Vector3f((n / len).cast<float>()) : Eigen::Vector3f(unit[f].cast<float>());
    if (!(normals[c].squaredNorm() > 0)) normals[c] = Eigen::Vector3f::UnitZ();
  }
  for (size_t f = 0; f < nt; ++f) {
    const int b = static_cast<int>(3 * f);
    m.triangles[f] = Eigen::Vector3i(b, b + 1, b + 2);
  }
  m.positions_m = std::move(positions);
  m.uvs = std::move(uvs);
  m.normals = std::move(normals);
}

// Exact weld of identical (position, normal, uv) vertices: assimp's OBJ importer emits one
// vertex per face corner; welding only identical attributes keeps UV seams intact.
void WeldIdentical(TriangleMesh* mesh) {
  struct Key {
    std::array<float, 8> v;
    bool operator==(const Key& o) const { return std::memcmp(v.data(), o.v.data(), 32) == 0; }
  };
  struct Hash {
    size_t operator()(const Key& k) const {
      uint64_t h = 0xCBF29CE484222325ULL;
      const unsigned char* p = reinterpret_cast<const unsigned char*>(k.v.data());
      for (int i = 0; i < 32; ++i) h = (h ^ p[i]) * 0x100000001B3ULL;
      return static_cast<size_t>(h);
    }
  };
  const bool has_uv = !mesh->uvs.empty();
  std::unordered_map<Key, int, Hash> index;
  index.reserve(mesh->positions_m.size());
  std::vector<int> remap(mesh->positions_m.size());
  TriangleMesh out;
  for (size_t i = 0; i < mesh->positions_m.size(); ++i) {
    Key k;
    const auto& p = mesh->positions_m[i];
    const auto& n = mesh->normals[i];
    Eigen::Vector2f uv = has_uv ? mesh->uvs[i] : Eigen::Vector2f::Zero();
    k.v = {p.x(), p.y(), p.z(), n.x(), n.y(), n.z(), uv.x(), uv.y()};
    for (float& f : k.v) {
      if (f == 0.0f) f = 0.0f;  // -0 and +0 weld
    }
    auto [it, inserted] = index.emplace(k, static_cast<int>(out.positions_m.size()));
    if (inserted) {
      out.positions_m.push_back(p);
      out.normals.push_back(n);
      if (has_uv) out.uvs.push_back(uv);
    }
    remap[i] = it->second;
  }
  for (auto& t : mesh->triangles) t = Eigen::Vector3i(remap[t[0]], remap[t[1]], remap[t[2]]);
  mesh->positions_m = std::move(out.positions_m);
  mesh->normals = std::move(out.normals);
  mesh->uvs = std::move(out.uvs);
}

Image8 DecodeEmbedded(const aiTexture* tex, const std::string& context) {
  Image8 img;
  if (tex->mHeight == 0) {
    // Compressed (PNG/JPEG) bytes: decode through a temporary-free OpenCV path.
    std::vector<uint8_t> bytes(reinterpret_cast<const uint8_t*>(tex->pcData),
                               reinterpret_cast<const uint8_t*>(tex->pcData) + tex->mWidth);
    img = DecodeImage8(bytes, context);
  } else {
    img.width = static_cast<int>(tex->mWidth);
    img.height = static_cast<int>(tex->mHeight);
    img.channels = 3;
    img.data.resize(static_cast<size_t>(img.width) * img.height * 3);
    for (size_t i = 0; i < static_cast<size_t>(img.width) * img.height; ++i) {
      img.data[3 * i + 0] = tex->pcData[i].r;
      img.data[3 * i + 1] = tex->pcData[i].g;
      img.data[3 * i + 2] = tex->pcData[i].b;
    }
  }
  return img;
}

void CollectMeshes(const aiScene* scene, const aiNode* node, const aiMatrix4x4& parent,
                   std::vector<std::pair<unsigned, aiMatrix4x4>>* out) {
  const aiMatrix4x4 m = parent * node->mTransformation;
  for (unsigned i = 0; i < node->mNumMeshes; ++i) out->push_back({node->mMeshes[i], m});
  for (unsigned c = 0; c < node->mNumChildren; ++c)
    CollectMeshes(scene, node->mChildren[c], m, out);
}

}  // namespace

double MetresPerUnit(const std::string& unit, const std::string& context) {
  for (const auto& u : kUnits) {
    if (unit == u.name) return u.metres;
  }
  if (unit == "metre" || unit == "meter" || unit == "metres" || unit == "meters") return 1.0;
  if (unit == "µm") return 1e-6;
  throw InputError(context + ": unknown unit '" + unit +
                   "' (expected one of m, cm, mm, um, in, ft)");
}

void CountEdgeTopology(const TriangleMesh& mesh, int* boundary_edges, int* nonmanifold_edges) {
  struct PosHash {
    size_t operator()(const Eigen::Vector3f& p) const {
      uint64_t h = 0xCBF29CE484222325ULL;
      const unsigned char* b = reinterpret_cast<const unsigned char*>(p.data());
      for (int i = 0; i < 12; ++i) h = (h ^ b[i]) * 0x100000001B3ULL;
      return static_cast<size_t>(h);
    }
  };
  struct PosEq {
    bool operator()(const Eigen::Vector3f& a, const Eigen::Vector3f& b) const { return a == b; }
  };
  std::unordered_map<Eigen::Vector3f, int, PosHash, PosEq> ids;
  ids.reserve(mesh.positions_m.size());
  std::vector<int> weld(mesh.positions_m.size());
  for (size_t i = 0; i < mesh.positions_m.size(); ++i) {
    Eigen::Vector3f p = mesh.positions_m[i];
    for (int k = 0; k < 3; ++k) {
      if (p[k] == 0.0f) p[k] = 0.0f;
    }
    weld[i] = ids.emplace(p, static_cast<int>(ids.size())).first->second;
  }
  std::unordered_map<uint64_t, int> edges;
  edges.reserve(mesh.triangles.size() * 2);
  for (const auto& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      uint32_t a = weld[t[k]], b = weld[t[(k + 1) % 3]];
      if (a == b) continue;
      if (a > b) std::swap(a, b);
      ++edges[(static_cast<uint64_t>(a) << 32) | b];
    }
  }
  int boundary = 0, nonmanifold = 0;
  for (const auto& [key, count] : edges) {
    if (count == 1) ++boundary;
    if (count > 2) ++nonmanifold;
  }
  if (boundary_edges) *boundary_edges = boundary;
  if (nonmanifold_edges) *nonmanifold_edges = nonmanifold;
}

namespace {

// The file's materials (base colour, opacity, texture resolved relative to the material
// file and decoded once per file); one "default" material when it has none.
std::vector<Material> ReadMaterials(const aiScene* scene, const std::string& path,
                                    const MeshLoadOptions& options) {
  std::error_code ec;
  TriangleMesh mesh;
  const std::vector<fs::path> folders = MaterialFolders(fs::path(path));
  std::map<std::string, size_t> texture_owner;  // texture path -> material holding it
  for (unsigned mi = 0; mi < scene->mNumMaterials; ++mi) {
    const aiMaterial* am = scene->mMaterials[mi];
    Material m;
    aiString name;
    if (am->Get(AI_MATKEY_NAME, name) == AI_SUCCESS) m.name = name.C_Str();
    aiColor4D c;
    if (am->Get(AI_MATKEY_BASE_COLOR, c) == AI_SUCCESS ||
        am->Get(AI_MATKEY_COLOR_DIFFUSE, c) == AI_SUCCESS) {
      m.base_color_srgb = Eigen::Vector3f(c.r, c.g, c.b).cwiseMax(0.0f).cwiseMin(1.0f);
    }
    float opacity = 1.0f;
    if (am->Get(AI_MATKEY_OPACITY, opacity) == AI_SUCCESS && std::isfinite(opacity)) {
      m.opacity = std::clamp(opacity, 0.0f, 1.0f);
    }
    aiString tex;
    bool has_tex = am->GetTexture(aiTextureType_BASE_COLOR, 0, &tex) == AI_SUCCESS ||
                   am->GetTexture(aiTextureType_DIFFUSE, 0, &tex) == AI_SUCCESS;
    if (has_tex) {
      const std::string raw = tex.C_Str();
      const std::string ref = TrimPath(raw);
      if (const aiTexture* embedded = scene->GetEmbeddedTexture(ref.c_str())) {
        m.texture_path = path + "#" + ref;
        if (options.load_textures) m.texture = DecodeEmbedded(embedded, path + " texture " + ref);
      } else if (!ref.empty()) {
        fs::path found;
        for (const auto& folder : folders) {
          fs::path candidate = fs::path(ref).is_absolute() ? fs::path(ref) : folder / ref;
          if (fs::is_regular_file(candidate, ec)) {
            found = candidate;
            break;
          }
        }
        if (found.empty()) {
          throw InputError(path + ": texture '" + ref + "' of material '" + m.name +
                           "' not found (looked in " +
                           (folders.front().empty() ? "." : folders.front().string()) + ")");
        }
        m.texture_path = fs::absolute(found).lexically_normal().string();
        if (options.load_textures) {
          // Decode each file once; a second material using it gets a copy.
          auto it = texture_owner.find(m.texture_path);
          if (it == texture_owner.end()) {
            m.texture = ReadImage8(m.texture_path);
            texture_owner.emplace(m.texture_path, mesh.materials.size());
          } else {
            m.texture = mesh.materials[it->second].texture;
          }
        }
      }
    }
    mesh.materials.push_back(std::move(m));
  }
  if (mesh.materials.empty()) {
    mesh.materials.emplace_back();
    mesh.materials.back().name = "default";
  }

  return std::move(mesh.materials);
}

// Appends the triangles of every mesh of the node tree, in the root frame and metres;
// zero-area triangles are dropped and counted in rep->dropped_degenerate.
void AppendTriangles(const aiScene* scene, const std::string& path, double s, TriangleMesh* out,
                     MeshReport* report) {
  TriangleMesh& mesh = *out;
  MeshReport& rep = *report;
  std::vector<std::pair<unsigned, aiMatrix4x4>> instances;
  CollectMeshes(scene, scene->mRootNode, aiMatrix4x4(), &instances);
  bool any_uv = false;
  for (const auto& [index, m] : instances) {
    if (index >= scene->mNumMeshes) throw InputError(path + ": node refers to a missing mesh");
    const aiMesh* am = scene->mMeshes[index];
    if (!(am->mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;
    if (am->HasTextureCoords(0)) any_uv = true;
  }
  for (const auto& [index, m] : instances) {
    const aiMesh* am = scene->mMeshes[index];
    if (!(am->mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;
    const int base = static_cast<int>(mesh.positions_m.size());
    for (unsigned v = 0; v < am->mNumVertices; ++v) {
      const aiVector3D p = m * am->mVertices[v];
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
        char buf[128];
        std::snprintf(buf, sizeof(buf), "(%g, %g, %g)", am->mVertices[v].x, am->mVertices[v].y,
                      am->mVertices[v].z);
        throw InputError(path + ": a vertex has a NaN or infinite coordinate " + buf);
      }
      mesh.positions_m.emplace_back(static_cast<float>(p.x * s), static_cast<float>(p.y * s),
                                    static_cast<float>(p.z * s));
      if (any_uv) {
        if (am->HasTextureCoords(0)) {
          const aiVector3D& t = am->mTextureCoords[0][v];
          mesh.uvs.emplace_back(std::isfinite(t.x) ? t.x : 0.f, std::isfinite(t.y) ? t.y : 0.f);
        } else {
          mesh.uvs.emplace_back(0.f, 0.f);
        }
      }
    }
    const int material =
        am->mMaterialIndex < mesh.materials.size() ? static_cast<int>(am->mMaterialIndex) : 0;
    for (unsigned f = 0; f < am->mNumFaces; ++f) {
      const aiFace& face = am->mFaces[f];
      if (face.mNumIndices != 3) continue;
      Eigen::Vector3i t;
      for (int k = 0; k < 3; ++k) {
        if (face.mIndices[k] >= am->mNumVertices) {
          throw InputError(path + ": face " + std::to_string(f + 1) + " uses vertex index " +
                           std::to_string(face.mIndices[k] + 1) + " but the mesh has " +
                           std::to_string(am->mNumVertices) + " vertices");
        }
        t[k] = base + static_cast<int>(face.mIndices[k]);
      }
      const Eigen::Vector3f& a = mesh.positions_m[t[0]];
      const Eigen::Vector3f& b = mesh.positions_m[t[1]];
      const Eigen::Vector3f& c = mesh.positions_m[t[2]];
      const double area2 = (b - a).cast<double>().cross((c - a).cast<double>()).norm();
      const double longest2 =
          std::max({(b - a).squaredNorm(), (c - b).squaredNorm(), (a - c).squaredNorm()});
      if (!(area2 > 1e-12 * longest2) || longest2 == 0) {
        ++rep.dropped_degenerate;
        continue;
      }
      mesh.triangles.push_back(t);
      mesh.triangle_material.push_back(material);
    }
  }
}

// Keeps only the materials triangles use (assimp's OBJ reader adds an unused default).
void KeepUsedMaterials(TriangleMesh* out) {
  TriangleMesh& mesh = *out;
  std::vector<int> remap(mesh.materials.size(), -1);
  std::vector<Material> used;
  for (int& tm : mesh.triangle_material) {
    if (remap[tm] < 0) {
      remap[tm] = static_cast<int>(used.size());
      used.push_back(std::move(mesh.materials[tm]));
    }
    tm = remap[tm];
  }
  mesh.materials = std::move(used);
}

// Drops vertices no triangle uses (degenerate drops leave some behind).
void DropUnusedVertices(TriangleMesh* out) {
  TriangleMesh& mesh = *out;
  std::vector<int> remap(mesh.positions_m.size(), -1);
  TriangleMesh packed;
  for (auto& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      if (remap[t[k]] < 0) {
        remap[t[k]] = static_cast<int>(packed.positions_m.size());
        packed.positions_m.push_back(mesh.positions_m[t[k]]);
        packed.normals.push_back(mesh.normals[t[k]]);
        if (!mesh.uvs.empty()) packed.uvs.push_back(mesh.uvs[t[k]]);
      }
      t[k] = remap[t[k]];
    }
  }
  mesh.positions_m = std::move(packed.positions_m);
  mesh.normals = std::move(packed.normals);
  mesh.uvs = std::move(packed.uvs);
}

// Triangle count, extent and edge topology of the loaded mesh, with their warnings.
void FillReport(const TriangleMesh& mesh, MeshReport* report) {
  MeshReport& rep = *report;
  rep.num_triangles = mesh.num_triangles();
  rep.extent_m = (mesh.bbox_max_m() - mesh.bbox_min_m()).cast<double>();
  CountEdgeTopology(mesh, &rep.boundary_edges, &rep.nonmanifold_edges);
  if (rep.dropped_degenerate > 0) {
    rep.warnings.push_back(std::to_string(rep.dropped_degenerate) +
                           " zero-area triangle(s) dropped");
  }
  if (rep.boundary_edges > 0) {
    rep.warnings.push_back("open surface: " + std::to_string(rep.boundary_edges) +
                           " boundary edge(s)");
  }
  if (rep.nonmanifold_edges > 0) {
    rep.warnings.push_back(std::to_string(rep.nonmanifold_edges) +
                           " non-manifold edge(s) (shared by more than two triangles)");
  }
}

// A largest side outside the plausible range is a wrong unit far more often than a real
// object: refused, naming the unit that would put it nearest a typical 8 cm object.
void CheckExtent(const std::string& path, const MeshReport& rep, const MeshLoadOptions& options) {
  const double s = options.metres_per_unit;
  const double largest = rep.extent_m.maxCoeff();
  if (largest < options.min_extent_m || largest > options.max_extent_m) {
    const std::string unit = UnitOfScale(s);
    // Suggest the unit that puts the largest side nearest a typical 8 cm bin-picking object.
    const double raw = largest / s;
    const char* best = nullptr;
    double best_score = 1e300;
    for (const auto& u : kUnits) {
      const double l = raw * u.metres;
      if (l < options.min_extent_m || l > options.max_extent_m) continue;
      const double score = std::abs(std::log(l / 0.08));
      if (score < best_score) {
        best_score = score;
        best = u.name;
      }
    }
    std::string msg = path + ": largest side " + FormatLength(largest) + " with unit '" + unit +
                      "' is outside " + FormatLength(options.min_extent_m) + " .. " +
                      FormatLength(options.max_extent_m);
    if (best && unit != best) msg += ": is the unit '" + std::string(best) + "'?";
    throw InputError(msg);
  }
}

}  // namespace

TriangleMesh LoadMesh(const std::string& path, const MeshLoadOptions& options, MeshReport* report) {
  std::vector<std::string> file_warnings;
  CheckMeshFile(path, &file_warnings);
  if (!(options.metres_per_unit > 0) || !std::isfinite(options.metres_per_unit)) {
    throw InputError(path + ": metres_per_unit must be positive");
  }

  Assimp::Importer importer;
  RestrictToSupportedImporters(&importer);
  // Keep the file's own frame: the object frame is the mesh file's frame.
  importer.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION, true);
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE,
                              aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  const unsigned flags =
      aiProcess_Triangulate | aiProcess_SortByPType | aiProcess_ValidateDataStructure;
  const aiScene* scene = importer.ReadFile(path, flags);
  if (!scene) {
    throw InputError(path + ": cannot read mesh: " + importer.GetErrorString());
  }
  if (!scene->mRootNode || scene->mNumMeshes == 0) {
    throw InputError(path + ": the file holds no triangles");
  }

  TriangleMesh mesh;
  MeshReport local_report;
  MeshReport& rep = report ? *report : local_report;
  rep = MeshReport();
  rep.warnings = file_warnings;

  mesh.materials = ReadMaterials(scene, path, options);
  AppendTriangles(scene, path, options.metres_per_unit, &mesh, &rep);
  if (mesh.triangles.empty()) {
    throw InputError(path + ": the mesh has no triangles" +
                     (rep.dropped_degenerate ? " of non-zero area" : std::string()));
  }
  KeepUsedMaterials(&mesh);
  // Normals from the positions for every format, never the file's: STL carries only facet
  // normals (assimp hands them out as vertex normals), OBJ/PLY/glTF may carry any or none, so
  // trusting them made labels depend on the file format. Corners at one position are welded
  // for this (ComputeNormalsInPlace), so copies of a mesh in any format load identically.
  ComputeNormalsInPlace(&mesh);
  WeldIdentical(&mesh);
  DropUnusedVertices(&mesh);
  FillReport(mesh, &rep);
  CheckExtent(path, rep, options);
  return mesh;
}

// ---- SHA-256 (FIPS 180-4), kept here to avoid a crypto dependency for one checksum ----

namespace {

constexpr uint32_t kSha256K[64] = {
    0x428a2f98, 0x71374491, 0xb5c0fbcf, 0xe9b5dba5, 0x3956c25b, 0x59f111f1, 0x923f82a4, 0xab1c5ed5,
    0xd807aa98, 0x12835b01, 0x243185be, 0x550c7dc3, 0x72be5d74, 0x80deb1fe, 0x9bdc06a7, 0xc19bf174,
    0xe49b69c1, 0xefbe4786, 0x0fc19dc6, 0x240ca1cc, 0x2de92c6f, 0x4a7484aa, 0x5cb0a9dc, 0x76f988da,
    0x983e5152, 0xa831c66d, 0xb00327c8, 0xbf597fc7, 0xc6e00bf3, 0xd5a79147, 0x06ca6351, 0x14292967,
    0x27b70a85, 0x2e1b2138, 0x4d2c6dfc, 0x53380d13, 0x650a7354, 0x766a0abb, 0x81c2c92e, 0x92722c85,
    0xa2bfe8a1, 0xa81a664b, 0xc24b8b70, 0xc76c51a3, 0xd192e819, 0xd6990624, 0xf40e3585, 0x106aa070,
    0x19a4c116, 0x1e376c08, 0x2748774c, 0x34b0bcb5, 0x391c0cb3, 0x4ed8aa4a, 0x5b9cca4f, 0x682e6ff3,
    0x748f82ee, 0x78a5636f, 0x84c87814, 0x8cc70208, 0x90befffa, 0xa4506ceb, 0xbef9a3f7, 0xc67178f2};

inline uint32_t Rotr(uint32_t x, int n) { return (x >> n) | (x << (32 - n)); }

struct Sha256 {
  uint32_t h[8] = {0x6a09e667, 0xbb67ae85, 0x3c6ef372, 0xa54ff53a,
                   0x510e527f, 0x9b05688c, 0x1f83d9ab, 0x5be0cd19};
  uint8_t block[64];
  size_t block_len = 0;
  uint64_t total_bytes = 0;

  void Compress(const uint8_t* p) {
    uint32_t w[64];
    for (int i = 0; i < 16; ++i) {
      w[i] = (uint32_t(p[4 * i]) << 24) | (uint32_t(p[4 * i + 1]) << 16) |
             (uint32_t(p[4 * i + 2]) << 8) | uint32_t(p[4 * i + 3]);
    }
    for (int i = 16; i < 64; ++i) {
      const uint32_t s0 = Rotr(w[i - 15], 7) ^ Rotr(w[i - 15], 18) ^ (w[i - 15] >> 3);
      const uint32_t s1 = Rotr(w[i - 2], 17) ^ Rotr(w[i - 2], 19) ^ (w[i - 2] >> 10);
      w[i] = w[i - 16] + s0 + w[i - 7] + s1;
    }
    uint32_t a = h[0], b = h[1], c = h[2], d = h[3], e = h[4], f = h[5], g = h[6], hh = h[7];
    for (int i = 0; i < 64; ++i) {
      const uint32_t S1 = Rotr(e, 6) ^ Rotr(e, 11) ^ Rotr(e, 25);
      const uint32_t ch = (e & f) ^ (~e & g);
      const uint32_t t1 = hh + S1 + ch + kSha256K[i] + w[i];
      const uint32_t S0 = Rotr(a, 2) ^ Rotr(a, 13) ^ Rotr(a, 22);
      const uint32_t maj = (a & b) ^ (a & c) ^ (b & c);
      const uint32_t t2 = S0 + maj;
      hh = g;
      g = f;
      f = e;
      e = d + t1;
      d = c;
      c = b;
      b = a;
      a = t1 + t2;
    }
    h[0] += a;
    h[1] += b;
    h[2] += c;
    h[3] += d;
    h[4] += e;
    h[5] += f;
    h[6] += g;
    h[7] += hh;
  }
  void Update(const uint8_t* data, size_t n) {
    total_bytes += n;
    while (n > 0) {
      const size_t take = std::min(n, 64 - block_len);
      std::memcpy(block + block_len, data, take);
      block_len += take;
      data += take;
      n -= take;
      if (block_len == 64) {
        Compress(block);
        block_len = 0;
      }
    }
  }
  std::string HexDigest() {
    const uint64_t bits = total_bytes * 8;
    const uint8_t pad = 0x80;
    Update(&pad, 1);
    const uint8_t zero = 0;
    while (block_len != 56) Update(&zero, 1);
    uint8_t len[8];
    for (int i = 0; i < 8; ++i) len[i] = static_cast<uint8_t>(bits >> (56 - 8 * i));
    Update(len, 8);
    static const char* kHex = "0123456789abcdef";
    std::string out;
    for (uint32_t v : h) {
      for (int i = 7; i >= 0; --i) out += kHex[(v >> (4 * i)) & 0xF];
    }
    return out;
  }
};

}  // namespace

std::string Sha256Hex(const std::string& bytes) {
  Sha256 sha;
  sha.Update(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
  return sha.HexDigest();
}

std::string Sha256OfFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open file for its SHA-256");
  Sha256 sha;
  std::vector<char> buf(1 << 16);
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    const std::streamsize n = in.gcount();
    if (n > 0) sha.Update(reinterpret_cast<const uint8_t*>(buf.data()), static_cast<size_t>(n));
  }
  if (in.bad()) throw InputError(path + ": read error while hashing");
  return sha.HexDigest();
}

}  // namespace bingrasp
