#include <Eigen/Geometry>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "formats/atomic_file.h"
#include "formats/error.h"
#include "formats/image_io.h"
#include "formats/mesh.h"

namespace fs = std::filesystem;

namespace bingrasp {

namespace {

void Num(std::string* out, double v, int digits) {
  char buf[64];
  if (std::abs(v) < 1e-30) v = 0.0;  // no "-0"
  auto r = std::to_chars(buf, buf + sizeof(buf), v, std::chars_format::general, digits);
  out->append(buf, r.ptr);
}

void Int(std::string* out, long long v) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof(buf), v);
  out->append(buf, r.ptr);
}

void WriteAtomically(const std::string& path, const std::string& bytes) {
  const std::string tmp = TemporaryPathFor(path);
  {
    std::ofstream out(tmp, std::ios::binary);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) {
      std::error_code ec;
      fs::remove(tmp, ec);
      throw WorkError(path + ": cannot write (is the folder writable?)");
    }
  }
  CommitTemporary(tmp, path);
}

Eigen::Vector3d FaceNormal(const TriangleMesh& m, const Eigen::Vector3i& t) {
  const Eigen::Vector3d a = m.positions_m[t[0]].cast<double>();
  const Eigen::Vector3d n =
      (m.positions_m[t[1]].cast<double>() - a).cross(m.positions_m[t[2]].cast<double>() - a);
  const double len = n.norm();
  return len > 0 ? Eigen::Vector3d(n / len) : Eigen::Vector3d::Zero();
}

}  // namespace

void WriteMeshObj(const std::string& path, const TriangleMesh& mesh,
                  const MeshWriteOptions& options, bool write_mtl) {
  const double inv = 1.0 / options.metres_per_unit;
  const bool normals = options.normals && mesh.normals.size() == mesh.positions_m.size();
  std::string out = "# bingrasp mesh\n";
  const std::string mtl_name = fs::path(path).stem().string() + ".mtl";
  if (write_mtl) out += "mtllib " + mtl_name + "\n";
  for (const auto& p : mesh.positions_m) {
    out += "v";
    for (int k = 0; k < 3; ++k) {
      out += ' ';
      Num(&out, p[k] * inv, options.digits);
    }
    out += '\n';
  }
  if (normals) {
    for (const auto& n : mesh.normals) {
      out += "vn";
      for (int k = 0; k < 3; ++k) {
        out += ' ';
        Num(&out, n[k], 5);
      }
      out += '\n';
    }
  }
  const bool uvs = options.uvs && mesh.uvs.size() == mesh.positions_m.size();
  if (uvs) {
    for (const auto& t : mesh.uvs) {
      out += "vt ";
      Num(&out, t.x(), 6);
      out += ' ';
      Num(&out, t.y(), 6);
      out += '\n';
    }
  }
  int current = -1;
  for (size_t f = 0; f < mesh.triangles.size(); ++f) {
    const int mat = f < mesh.triangle_material.size() ? mesh.triangle_material[f] : 0;
    if (write_mtl && mat != current) {
      out += "usemtl m" + std::to_string(mat) + "\n";
      current = mat;
    }
    out += "f";
    for (int k = 0; k < 3; ++k) {
      out += ' ';
      Int(&out, mesh.triangles[f][k] + 1);
      if (uvs || normals) out += '/';
      if (uvs) Int(&out, mesh.triangles[f][k] + 1);
      if (normals) {
        out += '/';
        Int(&out, mesh.triangles[f][k] + 1);
      }
    }
    out += '\n';
  }
  WriteAtomically(path, out);
  if (write_mtl) {
    std::string mtl = "# bingrasp materials\n";
    for (size_t i = 0; i < std::max<size_t>(1, mesh.materials.size()); ++i) {
      Material m;
      if (i < mesh.materials.size()) m = mesh.materials[i];
      mtl += "newmtl m" + std::to_string(i) + "\nKd";
      for (int k = 0; k < 3; ++k) {
        mtl += ' ';
        Num(&mtl, m.base_color_srgb[k], 4);
      }
      mtl += "\nd ";
      Num(&mtl, m.opacity, 4);
      mtl += "\n";
      if (!m.texture_path.empty()) {
        mtl += "map_Kd " + fs::path(m.texture_path).filename().string() + "\n";
      }
    }
    WriteAtomically((fs::path(path).parent_path() / mtl_name).string(), mtl);
  }
}

void WriteMeshStl(const std::string& path, const TriangleMesh& mesh,
                  const MeshWriteOptions& options, bool binary) {
  const double inv = 1.0 / options.metres_per_unit;
  std::string out;
  if (binary) {
    out.assign(80, '\0');
    const char* header = "bingrasp binary STL";
    std::memcpy(out.data(), header, std::strlen(header));
    const uint32_t n = static_cast<uint32_t>(mesh.triangles.size());
    out.append(reinterpret_cast<const char*>(&n), 4);
    for (const auto& t : mesh.triangles) {
      float v[12];
      const Eigen::Vector3d fn = FaceNormal(mesh, t);
      for (int k = 0; k < 3; ++k) v[k] = static_cast<float>(fn[k]);
      for (int c = 0; c < 3; ++c) {
        for (int k = 0; k < 3; ++k)
          v[3 + 3 * c + k] = static_cast<float>(mesh.positions_m[t[c]][k] * inv);
      }
      out.append(reinterpret_cast<const char*>(v), 48);
      out.append(2, '\0');
    }
  } else {
    out = "solid bingrasp\n";
    for (const auto& t : mesh.triangles) {
      const Eigen::Vector3d fn = FaceNormal(mesh, t);
      out += "  facet normal";
      for (int k = 0; k < 3; ++k) {
        out += ' ';
        Num(&out, fn[k], 6);
      }
      out += "\n    outer loop\n";
      for (int c = 0; c < 3; ++c) {
        out += "      vertex";
        for (int k = 0; k < 3; ++k) {
          out += ' ';
          Num(&out, mesh.positions_m[t[c]][k] * inv, options.digits);
        }
        out += '\n';
      }
      out += "    endloop\n  endfacet\n";
    }
    out += "endsolid bingrasp\n";
  }
  WriteAtomically(path, out);
}

void WriteMeshPly(const std::string& path, const TriangleMesh& mesh,
                  const MeshWriteOptions& options) {
  const double inv = 1.0 / options.metres_per_unit;
  const bool normals = options.normals && mesh.normals.size() == mesh.positions_m.size();
  std::string out = "ply\nformat ascii 1.0\ncomment bingrasp mesh\nelement vertex ";
  Int(&out, static_cast<long long>(mesh.positions_m.size()));
  out += "\nproperty float x\nproperty float y\nproperty float z\n";
  if (normals) out += "property float nx\nproperty float ny\nproperty float nz\n";
  out += "element face ";
  Int(&out, static_cast<long long>(mesh.triangles.size()));
  out += "\nproperty list uchar int vertex_indices\nend_header\n";
  for (size_t i = 0; i < mesh.positions_m.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      if (k) out += ' ';
      Num(&out, mesh.positions_m[i][k] * inv, options.digits);
    }
    if (normals) {
      for (int k = 0; k < 3; ++k) {
        out += ' ';
        Num(&out, mesh.normals[i][k], 5);
      }
    }
    out += '\n';
  }
  for (const auto& t : mesh.triangles) {
    out += "3";
    for (int k = 0; k < 3; ++k) {
      out += ' ';
      Int(&out, t[k]);
    }
    out += '\n';
  }
  WriteAtomically(path, out);
}

}  // namespace bingrasp
