#include "formats/mesh.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>

#include "formats/error.h"
#include "formats/image_io.h"
#include "formats/mass_properties.h"
#include "formats/test_util.h"

namespace bingrasp {
namespace {

using testing_util::TempDir;
using testing_util::WriteText;

// A cube of side `side` centred on `centre`, faces wound counter-clockwise from outside.
const int kCubeFaces[12][3] = {{0, 2, 1}, {0, 3, 2}, {4, 5, 6}, {4, 6, 7}, {0, 1, 5}, {0, 5, 4},
                               {2, 3, 7}, {2, 7, 6}, {0, 4, 7}, {0, 7, 3}, {1, 2, 6}, {1, 6, 5}};

std::vector<Eigen::Vector3d> CubeVertices(double side, const Eigen::Vector3d& centre = {0, 0, 0}) {
  const double h = side / 2;
  std::vector<Eigen::Vector3d> v = {{-h, -h, -h}, {h, -h, -h}, {h, h, -h}, {-h, h, -h},
                                    {-h, -h, h},  {h, -h, h},  {h, h, h},  {-h, h, h}};
  for (auto& p : v) p += centre;
  return v;
}

std::string CubeObj(double side, const std::string& header = "", bool with_uv = false) {
  std::string s = header;
  for (const auto& p : CubeVertices(side)) {
    s += "v " + std::to_string(p.x()) + " " + std::to_string(p.y()) + " " + std::to_string(p.z()) +
         "\n";
  }
  if (with_uv) s += "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n";
  for (const auto& f : kCubeFaces) {
    s += "f";
    for (int k = 0; k < 3; ++k) {
      s += " " + std::to_string(f[k] + 1);
      if (with_uv) s += "/" + std::to_string(k + 1);
    }
    s += "\n";
  }
  return s;
}

std::string CubeStlAscii(double side) {
  const auto v = CubeVertices(side);
  std::string s = "solid cube\n";
  for (const auto& f : kCubeFaces) {
    s += " facet normal 0 0 0\n  outer loop\n";
    for (int k = 0; k < 3; ++k) {
      s += "   vertex " + std::to_string(v[f[k]].x()) + " " + std::to_string(v[f[k]].y()) + " " +
           std::to_string(v[f[k]].z()) + "\n";
    }
    s += "  endloop\n endfacet\n";
  }
  return s + "endsolid cube\n";
}

std::string CubeStlBinary(double side, int declared_triangles = 12) {
  const auto v = CubeVertices(side);
  std::string s(80, '\0');
  const uint32_t n = static_cast<uint32_t>(declared_triangles);
  s.append(reinterpret_cast<const char*>(&n), 4);
  for (const auto& f : kCubeFaces) {
    float data[12] = {0, 0, 0};
    for (int k = 0; k < 3; ++k) {
      for (int c = 0; c < 3; ++c) data[3 + 3 * k + c] = static_cast<float>(v[f[k]][c]);
    }
    s.append(reinterpret_cast<const char*>(data), 48);
    s.append(2, '\0');
  }
  return s;
}

std::string CubePly(double side) {
  std::string s =
      "ply\nformat ascii 1.0\nelement vertex 8\nproperty float x\nproperty float y\n"
      "property float z\nelement face 12\nproperty list uchar int vertex_indices\nend_header\n";
  for (const auto& p : CubeVertices(side)) {
    s += std::to_string(p.x()) + " " + std::to_string(p.y()) + " " + std::to_string(p.z()) + "\n";
  }
  for (const auto& f : kCubeFaces) {
    s += "3 " + std::to_string(f[0]) + " " + std::to_string(f[1]) + " " + std::to_string(f[2]) +
         "\n";
  }
  return s;
}

std::string CubeOff(double side) {
  std::string s = "OFF\n8 12 0\n";
  for (const auto& p : CubeVertices(side)) {
    s += std::to_string(p.x()) + " " + std::to_string(p.y()) + " " + std::to_string(p.z()) + "\n";
  }
  for (const auto& f : kCubeFaces) {
    s += "3 " + std::to_string(f[0]) + " " + std::to_string(f[1]) + " " + std::to_string(f[2]) +
         "\n";
  }
  return s;
}

std::string Base64(const std::string& bytes) {
  static const char* kTable = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const uint32_t v =
        (uint8_t(bytes[i]) << 16) | (uint8_t(bytes[i + 1]) << 8) | uint8_t(bytes[i + 2]);
    for (int k = 3; k >= 0; --k) out += kTable[(v >> (6 * k)) & 63];
  }
  if (i + 1 == bytes.size()) {
    const uint32_t v = uint8_t(bytes[i]) << 16;
    out += kTable[(v >> 18) & 63];
    out += kTable[(v >> 12) & 63];
    out += "==";
  } else if (i + 2 == bytes.size()) {
    const uint32_t v = (uint8_t(bytes[i]) << 16) | (uint8_t(bytes[i + 1]) << 8);
    out += kTable[(v >> 18) & 63];
    out += kTable[(v >> 12) & 63];
    out += kTable[(v >> 6) & 63];
    out += '=';
  }
  return out;
}

// glTF 2.0 with the cube drawn by two nodes, the second translated by +0.3 m in x.
std::string CubeGltf(double side) {
  std::string buffer;
  for (const auto& p : CubeVertices(side)) {
    for (int c = 0; c < 3; ++c) {
      const float f = static_cast<float>(p[c]);
      buffer.append(reinterpret_cast<const char*>(&f), 4);
    }
  }
  for (const auto& f : kCubeFaces) {
    for (int k = 0; k < 3; ++k) {
      const uint16_t i = static_cast<uint16_t>(f[k]);
      buffer.append(reinterpret_cast<const char*>(&i), 2);
    }
  }
  const std::string h = std::to_string(side / 2);
  return R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0, 1]}],
  "nodes": [{"mesh": 0}, {"mesh": 0, "translation": [0.3, 0, 0]}],
  "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
  "buffers": [{"byteLength": )" +
         std::to_string(buffer.size()) + R"(, "uri": "data:application/octet-stream;base64,)" +
         Base64(buffer) + R"("}],
  "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 96},
                  {"buffer": 0, "byteOffset": 96, "byteLength": 72}],
  "accessors": [{"bufferView": 0, "componentType": 5126, "count": 8, "type": "VEC3",
                 "min": [-)" +
         h + ", -" + h + ", -" + h + R"(], "max": [)" + h + ", " + h + ", " + h + R"(]},
                {"bufferView": 1, "componentType": 5123, "count": 36, "type": "SCALAR"}]})";
}

// COLLADA with the cube under a node translated by +0.5 (file units) in x.
std::string CubeDae(double side) {
  std::string pos, idx;
  for (const auto& p : CubeVertices(side)) {
    pos += std::to_string(p.x()) + " " + std::to_string(p.y()) + " " + std::to_string(p.z()) + " ";
  }
  for (const auto& f : kCubeFaces) {
    idx += std::to_string(f[0]) + " " + std::to_string(f[1]) + " " + std::to_string(f[2]) + " ";
  }
  return R"(<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="meter" meter="1"/><up_axis>Z_UP</up_axis></asset>
  <library_geometries>
    <geometry id="cube" name="cube"><mesh>
      <source id="cube-pos"><float_array id="cube-pos-array" count="24">)" +
         pos + R"(</float_array>
        <technique_common><accessor source="#cube-pos-array" count="8" stride="3">
          <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
        </accessor></technique_common></source>
      <vertices id="cube-vtx"><input semantic="POSITION" source="#cube-pos"/></vertices>
      <triangles count="12"><input semantic="VERTEX" source="#cube-vtx" offset="0"/><p>)" +
         idx + R"(</p></triangles>
    </mesh></geometry>
  </library_geometries>
  <library_visual_scenes><visual_scene id="Scene">
    <node id="n1" name="n1"><matrix>1 0 0 0.5 0 1 0 0 0 0 1 0 0 0 0 1</matrix><instance_geometry url="#cube"/></node>
  </visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#Scene"/></scene>
</COLLADA>
)";
}

void ExpectCube(const TriangleMesh& mesh, const MeshReport& report, double side_m) {
  EXPECT_EQ(report.num_triangles, 12);
  EXPECT_EQ(mesh.num_triangles(), 12);
  EXPECT_TRUE(report.watertight())
      << report.boundary_edges << " boundary, " << report.nonmanifold_edges << " non-manifold";
  EXPECT_EQ(report.dropped_degenerate, 0);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(report.extent_m[k], side_m, 1e-6 * side_m);
  EXPECT_EQ(mesh.normals.size(), mesh.positions_m.size());
  EXPECT_EQ(mesh.triangle_material.size(), mesh.triangles.size());
  ASSERT_FALSE(mesh.materials.empty());
  const MassProperties mp = ComputeMassProperties(mesh);
  EXPECT_FALSE(mp.from_convex_hull);
  EXPECT_NEAR(mp.volume_m3, std::pow(side_m, 3), 1e-5 * std::pow(side_m, 3));
}

TEST(MeshLoad, ObjWithMaterialAndTextureInSubfolder) {
  TempDir dir;
  // The texture is found relative to the material file, and the MTL line's trailing spaces
  // (as in the YCB scans) are ignored.
  WriteText(dir.File("cube.obj"), CubeObj(0.1, "mtllib mat/cube.mtl\nusemtl red\n", true));
  WriteText(dir.File("mat/cube.mtl"), "newmtl red\nKd 0.5 0.25 0.125\nd 0.75\nmap_Kd tex.png  \n");
  Raster<uint8_t> tex(4, 2, 3, 0);
  tex.at(1, 0, 0) = 200;
  WritePngRgb(dir.File("mat/tex.png"), tex);
  MeshReport report;
  const TriangleMesh mesh = LoadMesh(dir.File("cube.obj"), {}, &report);
  ExpectCube(mesh, report, 0.1);
  ASSERT_EQ(mesh.materials.size(), 1u);
  const Material& m = mesh.materials[0];
  EXPECT_EQ(m.name, "red");
  EXPECT_NEAR(m.base_color_srgb.x(), 0.5, 1e-6);
  EXPECT_NEAR(m.base_color_srgb.y(), 0.25, 1e-6);
  EXPECT_NEAR(m.opacity, 0.75, 1e-6);
  EXPECT_EQ(std::filesystem::path(m.texture_path).filename(), "tex.png");
  EXPECT_EQ(m.texture.width, 4);
  EXPECT_EQ(m.texture.height, 2);
  EXPECT_EQ(m.texture.data[3], 200);  // pixel (1, 0) red, in RGB order
  EXPECT_EQ(mesh.uvs.size(), mesh.positions_m.size());
}

TEST(MeshLoad, ObjSkipsTextureDecodeWhenAsked) {
  TempDir dir;
  WriteText(dir.File("cube.obj"), CubeObj(0.1, "mtllib cube.mtl\nusemtl a\n", true));
  WriteText(dir.File("cube.mtl"), "newmtl a\nmap_Kd tex.png\n");
  WritePngRgb(dir.File("tex.png"), Raster<uint8_t>(2, 2, 3, 9));
  MeshLoadOptions options;
  options.load_textures = false;
  const TriangleMesh mesh = LoadMesh(dir.File("cube.obj"), options);
  EXPECT_FALSE(mesh.materials[0].texture_path.empty());
  EXPECT_TRUE(mesh.materials[0].texture.empty());
}

TEST(MeshLoad, StlAsciiInMillimetres) {
  TempDir dir;
  WriteText(dir.File("cube.stl"), CubeStlAscii(50));  // 50 mm
  MeshLoadOptions options;
  options.metres_per_unit = MetresPerUnit("mm", "test");
  MeshReport report;
  ExpectCube(LoadMesh(dir.File("cube.stl"), options, &report), report, 0.05);
}

TEST(MeshLoad, StlBinary) {
  TempDir dir;
  WriteText(dir.File("cube.stl"), CubeStlBinary(0.08));
  MeshReport report;
  ExpectCube(LoadMesh(dir.File("cube.stl"), {}, &report), report, 0.08);
}

TEST(MeshLoad, PlyInCentimetres) {
  TempDir dir;
  WriteText(dir.File("cube.ply"), CubePly(12));  // 12 cm
  MeshLoadOptions options;
  options.metres_per_unit = MetresPerUnit("cm", "test");
  MeshReport report;
  ExpectCube(LoadMesh(dir.File("cube.ply"), options, &report), report, 0.12);
}

TEST(MeshLoad, Off) {
  TempDir dir;
  WriteText(dir.File("cube.off"), CubeOff(0.07));
  MeshReport report;
  ExpectCube(LoadMesh(dir.File("cube.off"), {}, &report), report, 0.07);
}

TEST(MeshLoad, GltfMergesNodesInRootFrame) {
  TempDir dir;
  WriteText(dir.File("cube.gltf"), CubeGltf(0.1));
  MeshReport report;
  const TriangleMesh mesh = LoadMesh(dir.File("cube.gltf"), {}, &report);
  EXPECT_EQ(mesh.num_triangles(), 24);  // two instances
  EXPECT_NEAR(mesh.bbox_min_m().x(), -0.05, 1e-6);
  EXPECT_NEAR(mesh.bbox_max_m().x(), 0.35, 1e-6);  // second node at +0.3 m
  EXPECT_NEAR(report.extent_m.y(), 0.1, 1e-6);
  EXPECT_TRUE(report.watertight());
  EXPECT_NEAR(ComputeMassProperties(mesh).volume_m3, 2e-3, 1e-8);
}

TEST(MeshLoad, DaeAppliesNodeTransformKeepsFileAxes) {
  TempDir dir;
  WriteText(dir.File("cube.dae"), CubeDae(0.1));
  MeshReport report;
  const TriangleMesh mesh = LoadMesh(dir.File("cube.dae"), {}, &report);
  EXPECT_EQ(mesh.num_triangles(), 12);
  EXPECT_TRUE(report.watertight());
  EXPECT_NEAR(mesh.bbox_min_m().x(), 0.45, 1e-6);
  EXPECT_NEAR(mesh.bbox_max_m().x(), 0.55, 1e-6);
  EXPECT_NEAR(mesh.bbox_min_m().z(), -0.05, 1e-6);  // Z_UP kept: no axis swap
}

TEST(MeshLoad, UnitConversionScalesEverything) {
  TempDir dir;
  WriteText(dir.File("cube.obj"), CubeObj(2.0));  // 2 inches
  MeshLoadOptions options;
  options.metres_per_unit = MetresPerUnit("in", "test");
  const TriangleMesh mesh = LoadMesh(dir.File("cube.obj"), options);
  EXPECT_NEAR(mesh.bbox_max_m().x() - mesh.bbox_min_m().x(), 0.0508, 1e-7);
  EXPECT_NEAR(ComputeMassProperties(mesh).volume_m3, std::pow(0.0508, 3), 1e-10);
  EXPECT_DOUBLE_EQ(MetresPerUnit("m", "x"), 1.0);
  EXPECT_DOUBLE_EQ(MetresPerUnit("mm", "x"), 0.001);
  EXPECT_DOUBLE_EQ(MetresPerUnit("ft", "x"), 0.3048);
  EXPECT_THROW(MetresPerUnit("furlong", "x"), InputError);
}

TEST(MeshLoad, DegenerateTrianglesDroppedAndCounted) {
  TempDir dir;
  // The cube plus a zero-area sliver along one of its edges.
  std::string obj = CubeObj(0.1) + "v 0 -0.05 -0.05\nf 1 9 2\n";
  WriteText(dir.File("sliver.obj"), obj);
  MeshReport report;
  const TriangleMesh mesh = LoadMesh(dir.File("sliver.obj"), {}, &report);
  EXPECT_EQ(report.dropped_degenerate, 1);
  EXPECT_EQ(report.num_triangles, 12);
  EXPECT_FALSE(report.warnings.empty());
}

TEST(MeshLoad, OpenSurfaceCountedAndWarned) {
  TempDir dir;
  std::string obj = CubeObj(0.1);
  obj = obj.substr(0, obj.rfind("f "));  // drop the last face
  WriteText(dir.File("open.obj"), obj);
  MeshReport report;
  const TriangleMesh mesh = LoadMesh(dir.File("open.obj"), {}, &report);
  EXPECT_EQ(report.num_triangles, 11);
  EXPECT_EQ(report.boundary_edges, 3);
  EXPECT_EQ(report.nonmanifold_edges, 0);
  EXPECT_FALSE(report.watertight());
  ASSERT_FALSE(report.warnings.empty());
  EXPECT_NE(report.warnings[0].find("boundary"), std::string::npos);
}

TEST(MeshTopology, NonManifoldEdgeByWeldedPositions) {
  // Three triangles on one edge; vertices are duplicated, so welding must be by position.
  TriangleMesh m;
  m.positions_m = {{0, 0, 0},  {1, 0, 0}, {0, 1, 0}, {0, 0, 0}, {1, 0, 0},
                   {0, -1, 0}, {0, 0, 0}, {1, 0, 0}, {0, 0, 1}};
  m.triangles = {{0, 1, 2}, {3, 5, 4}, {6, 7, 8}};
  int boundary = -1, nonmanifold = -1;
  CountEdgeTopology(m, &boundary, &nonmanifold);
  EXPECT_EQ(nonmanifold, 1);
  EXPECT_EQ(boundary, 6);
}

// Each bad file gives one InputError whose single-line message names the file.
void ExpectInputError(const std::string& path, const std::string& must_mention,
                      const MeshLoadOptions& options = {}) {
  try {
    LoadMesh(path, options);
    ADD_FAILURE() << "no error for " << path;
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path), std::string::npos) << what;
    EXPECT_NE(what.find(must_mention), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "wrong exception type for " << path << ": " << e.what();
  }
}

TEST(MeshLoadErrors, MissingFile) {
  TempDir dir;
  ExpectInputError(dir.File("nothere.obj"), "not found");
}

TEST(MeshLoadErrors, EmptyFile) {
  TempDir dir;
  WriteText(dir.File("empty.stl"), "");
  ExpectInputError(dir.File("empty.stl"), "empty");
  WriteText(dir.File("comments.obj"), "# no geometry at all\n# really none\n");
  ExpectInputError(dir.File("comments.obj"), "comments.obj");
}

TEST(MeshLoadErrors, TruncatedBinaryStl) {
  TempDir dir;
  std::string stl = CubeStlBinary(0.1, 12);
  stl.resize(stl.size() - 200);  // header promises 12 triangles, fewer follow
  WriteText(dir.File("truncated.stl"), stl);
  ExpectInputError(dir.File("truncated.stl"), "declares 12 triangles");
}

TEST(MeshLoadErrors, NaNCoordinate) {
  TempDir dir;
  WriteText(dir.File("nan.obj"), "v nan 0 0\n" + CubeObj(0.1) + "f 1 2 3\n");
  ExpectInputError(dir.File("nan.obj"), "NaN");
}

TEST(MeshLoadErrors, IndexOutOfRange) {
  TempDir dir;
  WriteText(dir.File("badindex.obj"), CubeObj(0.1) + "f 1 2 99\n");
  ExpectInputError(dir.File("badindex.obj"), "index");
  std::string ply = CubePly(0.1);
  ply.replace(ply.rfind("3 1 6 5"), 7, "3 1 6 42");
  WriteText(dir.File("badindex.ply"), ply);
  ExpectInputError(dir.File("badindex.ply"), "badindex.ply");
}

TEST(MeshLoadErrors, MissingTextureNamed) {
  TempDir dir;
  WriteText(dir.File("cube.obj"), CubeObj(0.1, "mtllib cube.mtl\nusemtl a\n", true));
  WriteText(dir.File("cube.mtl"), "newmtl a\nmap_Kd wood_grain.png \n");
  ExpectInputError(dir.File("cube.obj"), "'wood_grain.png'");
}

TEST(MeshLoadErrors, WrongUnitSuggestsTheRightOne) {
  TempDir dir;
  WriteText(dir.File("mm_cube.obj"), CubeObj(100));  // a 100 mm cube declared in metres
  ExpectInputError(dir.File("mm_cube.obj"), "is the unit 'mm'?");
  WriteText(dir.File("tiny.obj"), CubeObj(0.1));  // a 10 cm cube declared in mm
  MeshLoadOptions mm;
  mm.metres_per_unit = 0.001;
  ExpectInputError(dir.File("tiny.obj"), "is the unit 'm'?", mm);
}

TEST(Sha256, KnownVectors) {
  // FIPS 180-2 test vectors.
  EXPECT_EQ(Sha256Hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(Sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(Sha256Hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  TempDir dir;
  const std::string million(1000000, 'a');
  WriteText(dir.File("a.bin"), million);
  EXPECT_EQ(Sha256OfFile(dir.File("a.bin")),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
  EXPECT_THROW(Sha256OfFile(dir.File("missing.bin")), InputError);
}

TEST(MeshWrite, WritersRoundTripThroughTheLoader) {
  TempDir dir;
  TriangleMesh cube;
  for (const auto& p : CubeVertices(0.09)) cube.positions_m.push_back(p.cast<float>());
  for (const auto& f : kCubeFaces) {
    cube.triangles.emplace_back(f[0], f[1], f[2]);
    cube.triangle_material.push_back(0);
  }
  cube.normals.assign(8, Eigen::Vector3f::UnitZ());
  cube.materials.emplace_back();
  cube.materials[0].base_color_srgb = {0.1f, 0.2f, 0.3f};
  MeshWriteOptions mm;
  mm.metres_per_unit = 0.001;
  WriteMeshObj(dir.File("c.obj"), cube, {});
  WriteMeshStl(dir.File("c.stl"), cube, mm, true);
  WriteMeshStl(dir.File("a.stl"), cube, {}, false);
  WriteMeshPly(dir.File("c.ply"), cube, {});
  MeshLoadOptions load_mm;
  load_mm.metres_per_unit = 0.001;
  for (const auto& [file, options] : std::vector<std::pair<std::string, MeshLoadOptions>>{
           {"c.obj", {}}, {"c.stl", load_mm}, {"a.stl", {}}, {"c.ply", {}}}) {
    MeshReport report;
    SCOPED_TRACE(file);
    ExpectCube(LoadMesh(dir.File(file), options, &report), report, 0.09);
  }
  EXPECT_NEAR(LoadMesh(dir.File("c.obj"), {}).materials[0].base_color_srgb.z(), 0.3f, 1e-4);
  // Same mesh, same bytes.
  std::filesystem::create_directories(dir.path() / "again");
  WriteMeshObj(dir.File("again/c.obj"), cube, {});
  EXPECT_EQ(testing_util::ReadBytes(dir.File("c.obj")),
            testing_util::ReadBytes(dir.File("again/c.obj")));
}

// The 8 real YCB scans: every one loads with its 16,384 triangles and a plausible size.
TEST(YcbMini, AllEightScansLoad) {
  const char* env = std::getenv("BINGRASP_SOURCE_DIR");
  const std::filesystem::path root = env ? env : ".";
  const std::filesystem::path dir = root / ".." / "shared" / "data" / "meshes" / "ycb-mini";
  if (!std::filesystem::is_directory(dir)) {
    GTEST_SKIP() << "real test data missing: " << dir.string()
                 << " (the YCB scans are in ../shared/data/meshes/ycb-mini; see its README)";
  }
  struct Expect {
    const char* name;
    double largest_side_m;  // from the YCB object sheet
  };
  const Expect objects[] = {{"003_cracker_box", 0.213},
                            {"005_tomato_soup_can", 0.102},
                            {"006_mustard_bottle", 0.191},
                            {"011_banana", 0.178},
                            {"025_mug", 0.117},
                            {"026_sponge", 0.112},
                            {"037_scissors", 0.202},
                            {"051_large_clamp", 0.171}};
  for (const auto& o : objects) {
    SCOPED_TRACE(o.name);
    const std::string path = (dir / o.name / "textured.obj").string();
    MeshReport report;
    MeshLoadOptions options;
    options.load_textures = false;  // the 4096^2 JPEG decode is covered once below
    const TriangleMesh mesh = LoadMesh(path, options, &report);
    EXPECT_EQ(report.num_triangles + report.dropped_degenerate, 16384);
    EXPECT_LE(report.dropped_degenerate, 8);
    EXPECT_LE(report.nonmanifold_edges, 5);
    EXPECT_EQ(report.boundary_edges, 0);
    EXPECT_NEAR(report.extent_m.maxCoeff(), o.largest_side_m, 0.01);
    EXPECT_FALSE(mesh.uvs.empty());
    ASSERT_EQ(mesh.materials.size(), 1u);
    EXPECT_FALSE(mesh.materials[0].texture_path.empty());  // despite the trailing space
    const MassProperties mp = ComputeMassProperties(mesh);
    EXPECT_FALSE(mp.from_convex_hull);
    const Eigen::Vector3d e = report.extent_m;
    EXPECT_GT(mp.volume_m3, 0.05 * e.prod());
    EXPECT_LT(mp.volume_m3, e.prod());
  }
  const TriangleMesh textured = LoadMesh((dir / "025_mug" / "textured.obj").string(), {});
  EXPECT_EQ(textured.materials[0].texture.width, 4096);
  EXPECT_EQ(textured.materials[0].texture.channels, 3);
}

}  // namespace
}  // namespace bingrasp
