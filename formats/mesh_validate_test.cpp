// Bad mesh files (issue 16 items 1, 2, 8, 9): each is made here, small, and must be refused
// with an InputError naming the file before assimp parses it (or, for warnings, loaded with
// the warning). A hang or a crash fails the test by timeout or signal.
#include "formats/mesh_validate.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cstring>

#include "formats/error.h"
#include "formats/mass_properties.h"
#include "formats/mesh.h"
#include "formats/test_util.h"

namespace bingrasp {
namespace {

using testing_util::TempDir;
using testing_util::WriteText;

void ExpectRefused(const std::string& path, const std::string& text) {
  try {
    LoadMesh(path, {});
    ADD_FAILURE() << "no error for " << path;
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
    EXPECT_NE(msg.find(text), std::string::npos) << "expected '" << text << "' in: " << msg;
  }
}

// Binary STL of axis-aligned cubes (side, centre x), inward-wound when `inverted` is set.
std::string CubesStl(const std::vector<std::pair<double, bool>>& cubes, double spacing) {
  std::string tris;
  int n = 0;
  for (size_t c = 0; c < cubes.size(); ++c) {
    const double h = cubes[c].first / 2, cx = c * spacing;
    auto P = [&](int i) {
      return std::array<float, 3>{static_cast<float>(cx + ((i & 1) ? h : -h)),
                                  static_cast<float>((i & 2) ? h : -h),
                                  static_cast<float>((i & 4) ? h : -h)};
    };
    // Outward quads of the cube with corners indexed by bits (x, y, z).
    const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                             {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    for (const auto& q : quads) {
      for (const auto& tri : {std::array<int, 3>{q[0], q[1], q[2]}, {q[0], q[2], q[3]}}) {
        std::array<int, 3> t = tri;
        if (cubes[c].second) std::swap(t[1], t[2]);
        float rec[12] = {0, 0, 0};
        for (int k = 0; k < 3; ++k) std::memcpy(rec + 3 + 3 * k, P(t[k]).data(), 12);
        tris.append(reinterpret_cast<const char*>(rec), 48);
        tris.append(2, '\0');
        ++n;
      }
    }
  }
  std::string out(80, ' ');
  const uint32_t count = n;
  out.append(reinterpret_cast<const char*>(&count), 4);
  return out + tris;
}

TEST(MeshFormats, OnlyTestedFormatsReachAssimp) {
  TempDir dir;
  // Writes `contents` to file `name` and expects LoadMesh to refuse it with `text`.
  auto refused = [&dir](const char* name, const std::string& contents, const std::string& text) {
    WriteText(dir.File(name), contents);
    ExpectRefused(dir.File(name), text);
  };
  // A 3MF is a ZIP archive; two objects of one name crashed assimp's reader.
  const std::string zip = std::string("PK\x03\x04", 4) + std::string(200, '\x01');
  refused("two.3mf", zip, "unsupported mesh format '.3mf'");
  refused("part.amf", "<?xml version=\"1.0\"?><amf><object id=\"0\"/></amf>",
          "unsupported mesh format '.amf'");
  refused("noext", "solid x\nendsolid x\n", "unsupported mesh format");
  // Content sniffing: a ZIP named .stl / .obj never reaches assimp's signature fallback.
  refused("zip.stl", zip, "ZIP archive");
  refused("zip.obj", zip, "ZIP archive");
  refused("fake.glb", "not a glb at all", "not a GLB file");
  // A GLB chunk declaring more bytes than the file holds made assimp allocate them (2 GB for a
  // 656-byte file); an ASCII STL facet of 2 vertices, or a vertex of 2 coordinates, made it
  // throw and leak (probing it under ASan; inputs in tests/fuzz/regressions/mesh).
  std::string glb = "glTF";
  auto u32 = [&glb](uint32_t v) { glb.append(reinterpret_cast<const char*>(&v), 4); };
  u32(2);
  u32(12 + 8 + 4);
  u32(2147483647);
  glb += "JSON{}  ";
  refused("chunk.glb", glb, "GLB chunk at byte 12 declares 2147483647 bytes");
  const std::string facet_head = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n";
  refused("two.stl", facet_head + "vertex 1 0 0\nendloop\nendfacet\nendsolid t\n",
          "ASCII STL line 2: a facet with 2 vertices (expected 3)");
  refused("short.stl", facet_head + "vertex 1 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n",
          "ASCII STL line 5: a vertex with 2 coordinates");
  WriteText(dir.File("good.stl"),
            facet_head + "VERTEX 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n");
  std::vector<std::string> warnings;
  EXPECT_NO_THROW(CheckMeshFile(dir.File("good.stl"), &warnings));
  refused("fake.gltf", "<xml/>", "not a glTF file");
  refused("fake.dae", "{\"asset\": 1}", "not a COLLADA file");
  // A count larger than the file could hold ran assimp's COLLADA reader out of memory (found by
  // scripts/fuzz, kept in tests/fuzz/regressions/mesh); the valid cube of mesh_test still loads.
  // One mesh's <source> (from line 4 on) and primitives in an otherwise minimal file.
  auto dae = [](const std::string& mesh) {
    return "<?xml version=\"1.0\"?>\n<COLLADA version=\"1.4.1\">\n<library_geometries>"
           "<geometry id=\"g\"><mesh><source id=\"p\">\n" +
           mesh + "</mesh></geometry></library_geometries></COLLADA>\n";
  };
  refused("huge.dae",
          dae("<float_array id=\"pa\" count=\"129999999999\">0 0 0</float_array></source>"),
          "COLLADA line 4: count=\"129999999999\" is not a count");
  // A <p> index list holding bytes that are not numbers kept assimp's reader running for
  // minutes (found by scripts/fuzz, kept in tests/fuzz/regressions/mesh).
  refused("letters.dae",
          dae("<float_array id=\"pa\" count=\"3\">0 0.5 -1e-3</float_array></source>\n"
              "<triangles count=\"1\"><p>0 1PK 2</p></triangles>"),
          "COLLADA line 5: <p> holds a character that is not");
  // An array without its count attribute made assimp's reader read through a null pointer
  // (found by scripts/fuzz, kept in tests/fuzz/regressions/mesh); one whose count is not its
  // number of values is refused too, in either quotes, wherever the attribute sits.
  refused("nocount.dae",
          dae("<float_array id=\"pa\" comtllibunt=\"3\">0 0.5 -1e-3</float_array></source>"),
          "COLLADA line 4: <float_array> has no count=\"N\" attribute");
  refused("short.dae", dae("<float_array id=\"pa\"\n count='4'>0 0.5 -1e-3</float_array></source>"),
          "COLLADA line 4: <float_array> declares count=\"4\" but holds 3 values");
  refused("names.dae", dae("<Name_array id=\"n\" count=\"2\">a</Name_array></source>"),
          "<Name_array> declares count=\"2\" but holds 1 values");
  // A short <matrix> made assimp's reader throw and leak what it had built (scripts/fuzz's
  // leak check).
  refused("matrix.dae",
          dae("<float_array id=\"pa\" count=\"3\">0 0 0</float_array></source>\n"
              "<matrix>1 0 0</matrix>"),
          "COLLADA line 5: <matrix> holds 3 values, expected 16");
  // A <polylist> without <vcount> made assimp's reader read through a null pointer, and a node
  // instancing itself (or its parent) recursed until the stack overflowed (probing it under
  // ASan; inputs in tests/fuzz/regressions/mesh).
  refused("polylist.dae",
          dae("<float_array id=\"pa\" count=\"3\">0 0 0</float_array></source>\n"
              "<polylist count=\"1\"><p>0 0 0</p></polylist>"),
          "COLLADA line 5: <polylist> has no <vcount>");
  auto scene = [](const std::string& nodes) {
    return "<?xml version=\"1.0\"?>\n<COLLADA version=\"1.4.1\">\n<library_visual_scenes>"
           "<visual_scene id=\"s\">" +
           nodes + "</visual_scene></library_visual_scenes></COLLADA>\n";
  };
  refused("self.dae", scene("<node id=\"a\"><instance_node url=\"#a\"/></node>"),
          "COLLADA node 'a' contains itself");
  refused("parent.dae",
          scene("<node id=\"a\"><node id='b'><instance_node url=\"#a\"/></node></node>"),
          "COLLADA node 'a' contains itself");
  std::string nested;
  for (int i = 0; i < 1001; ++i) nested += "<node>";
  refused("deep.dae", scene(nested), "nodes nested deeper than 1000");
  for (const auto& e : SupportedMeshExtensions()) EXPECT_EQ(e[0], '.');
}

TEST(MeshFormats, PlyCountsCheckedBeforeParsing) {
  TempDir dir;
  const std::string vertex_props = "property float x\nproperty float y\nproperty float z\n";
  // A header without end_header made assimp loop forever.
  WriteText(dir.File("noend.ply"), "ply\nformat ascii 1.0\nelement vertex 3\n" + vertex_props +
                                       "element face 1\nproperty list uchar int vertex_indices\n" +
                                       "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  ExpectRefused(dir.File("noend.ply"), "end_header line missing");
  WriteText(dir.File("cut.ply"), "ply\nformat ascii 1.0\nelement vertex 3\n" + vertex_props);
  ExpectRefused(dir.File("cut.ply"), "no end_header");
  // 400 million ASCII vertices in 200 bytes ran for minutes at 4.7 GB.
  WriteText(dir.File("ascii_huge.ply"),
            "ply\nformat ascii 1.0\nelement vertex 400000000\n" + vertex_props +
                "element face 1\nproperty list uchar int vertex_indices\nend_header\n" +
                "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  ExpectRefused(dir.File("ascii_huge.ply"), "400000000 vertex");
  // 10^8 binary vertices took 13.7 s and 1.2 GB before failing.
  std::string bin = "ply\nformat binary_little_endian 1.0\nelement vertex 100000000\n" +
                    vertex_props +
                    "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
  bin += std::string(36 + 13, '\0');
  WriteText(dir.File("binary_huge.ply"), bin);
  ExpectRefused(dir.File("binary_huge.ply"), "truncated or corrupt");
  WriteText(dir.File("overflow.ply"), "ply\nformat ascii 1.0\nelement vertex 99999999999999\n" +
                                          vertex_props + "end_header\n0 0 0\n");
  ExpectRefused(dir.File("overflow.ply"), "more than bingrasp reads");
  WriteText(dir.File("noprops.ply"),
            "ply\nformat binary_little_endian 1.0\nelement junk 1000000\nend_header\n");
  ExpectRefused(dir.File("noprops.ply"), "has no properties");
  // A non-number list count made assimp's triangulation abort (found by scripts/fuzz).
  const std::string tetra_head = "ply\nformat ascii 1.0\nelement vertex 4\n" + vertex_props +
                                 "element face 4\nproperty list uchar int vertex_indices\n" +
                                 "end_header\n0 0 0\n0.05 0 0\n0 0.05 0\n0 0 0.05\n";
  WriteText(dir.File("badcount.ply"), tetra_head + "3 0 2 1\n! 0 1 3\n3 0 3 2\n3 1 2 3\n");
  ExpectRefused(dir.File("badcount.ply"), "PLY face 1: list length '!' is not a count");
  WriteText(dir.File("badindex.ply"), tetra_head + "3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 9\n");
  ExpectRefused(dir.File("badindex.ply"), "PLY face 3: vertex index '9' is not in 0..3");
  WriteText(dir.File("twocorners.ply"), tetra_head + "3 0 2 1\n2 0 1\n3 0 3 2\n3 1 2 3 0\n");
  ExpectRefused(dir.File("twocorners.ply"), "has 2 corners");
  WriteText(dir.File("nan.ply"),
            "ply\nformat ascii 1.0\nelement vertex 1\n" + vertex_props + "end_header\n0 zero 0\n");
  ExpectRefused(dir.File("nan.ply"), "'zero' is not a number");
  // One element per line, as assimp reads them: a vertex split over two lines shifted every
  // element after it into its triangulation's abort (found by scripts/fuzz, kept in
  // tests/fuzz/regressions/mesh). Windows line ends are fine.
  const std::string tetra_faces = "3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
  const std::string faces_head = "element face 4\nproperty list uchar int vertex_indices\n";
  WriteText(dir.File("split.ply"), "ply\nformat ascii 1.0\nelement vertex 4\n" + vertex_props +
                                       faces_head + "end_header\n0 0 0\n0.05\n0 0\n0 0.05 0\n" +
                                       "0 0 0.05\n" + tetra_faces);
  ExpectRefused(dir.File("split.ply"), "PLY vertex 1: its line ends early");
  WriteText(dir.File("extra.ply"), tetra_head + "3 0 2 1 3\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
  ExpectRefused(dir.File("extra.ply"), "PLY face 0: its line holds more values");
  std::string crlf = tetra_head + tetra_faces;
  for (size_t at = crlf.find('\n'); at != std::string::npos; at = crlf.find('\n', at + 2)) {
    crlf.insert(at, "\r");
  }
  WriteText(dir.File("crlf.ply"), crlf);
  EXPECT_EQ(LoadMesh(dir.File("crlf.ply"), {}).num_triangles(), 4);
  WriteText(dir.File("tetra.ply"), tetra_head + "3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
  EXPECT_EQ(LoadMesh(dir.File("tetra.ply"), {}).num_triangles(), 4);
  WriteText(dir.File("notply.ply"), "solid cube\n");
  ExpectRefused(dir.File("notply.ply"), "not a PLY file");
  // Binary bodies are walked too: a list running past the end of the file or an index out of
  // range made assimp's binary reader abort (found by scripts/fuzz, kept in
  // tests/fuzz/regressions/mesh). Good files load, in either byte order.
  for (const bool big : {false, true}) {
    SCOPED_TRACE(big ? "big endian" : "little endian");
    auto put = [&](std::string* out, const void* v, size_t n) {
      const char* c = static_cast<const char*>(v);
      for (size_t i = 0; i < n; ++i) out->push_back(big ? c[n - 1 - i] : c[i]);
    };
    auto body = [&](int last_count, int32_t last_index) {
      std::string b;
      for (const float xyz : {0.f, 0.f, 0.f, .05f, 0.f, 0.f, 0.f, .05f, 0.f, 0.f, 0.f, .05f})
        put(&b, &xyz, 4);
      const int32_t faces[4][3] = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, last_index}};
      for (int f = 0; f < 4; ++f) {
        b.push_back(static_cast<char>(f == 3 ? last_count : 3));
        for (int32_t i : faces[f]) put(&b, &i, 4);
      }
      return b;
    };
    const std::string head = std::string("ply\nformat ") +
                             (big ? "binary_big_endian" : "binary_little_endian") +
                             " 1.0\nelement vertex 4\n" + vertex_props +
                             "element face 4\nproperty list uchar int vertex_indices\nend_header\n";
    WriteText(dir.File("tetra_bin.ply"), head + body(3, 3));
    EXPECT_EQ(LoadMesh(dir.File("tetra_bin.ply"), {}).num_triangles(), 4);
    WriteText(dir.File("bin_long.ply"), head + body(122, 3));
    ExpectRefused(dir.File("bin_long.ply"), "PLY face 3: its list runs past the end of the file");
    WriteText(dir.File("bin_index.ply"), head + body(3, 7));
    ExpectRefused(dir.File("bin_index.ply"), "PLY face 3: vertex index 7 is not in 0..3");
    WriteText(dir.File("bin_corners.ply"), head + body(0, 3));
    ExpectRefused(dir.File("bin_corners.ply"), "PLY face 3: has fewer than 3 corners");
  }
}

TEST(MeshFormats, BinaryStlCountMustMatchSize) {
  TempDir dir;
  std::string stl = CubesStl({{0.05, false}}, 0);
  const uint32_t huge = 2000000000u;
  std::memcpy(stl.data() + 80, &huge, 4);
  WriteText(dir.File("huge.stl"), stl);
  ExpectRefused(dir.File("huge.stl"), "declares 2000000000 triangles");
  WriteText(dir.File("short.stl"), std::string(40, '\x07'));
  ExpectRefused(dir.File("short.stl"), "shorter than its 84-byte header");
  std::string zero(84, '\0');
  WriteText(dir.File("zero.stl"), zero);
  ExpectRefused(dir.File("zero.stl"), "0 triangles");
}

TEST(MeshFormats, OffFaceIndexOutOfRange) {
  TempDir dir;
  // assimp clamps index 77 to the last vertex and reported a watertight tetrahedron.
  WriteText(
      dir.File("bad.off"),
      "OFF\n4 4 0\n0 0 0\n0.05 0 0\n0 0.05 0\n0 0 0.05\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 77\n");
  ExpectRefused(dir.File("bad.off"), "uses vertex index 77 but the file declares 4 vertices");
  WriteText(dir.File("huge.off"), "OFF\n400000000 1 0\n0 0 0\n");
  ExpectRefused(dir.File("huge.off"), "more than the file's");
  WriteText(dir.File("short.off"), "OFF\n4 0 0\n0 0 0\n0.05 0 0\n");
  ExpectRefused(dir.File("short.off"), "ends after 2 of 4 vertices");
  WriteText(dir.File("ok.off"),
            "OFF\n4 4 0\n0 0 0\n0.05 0 0\n0 0.05 0\n0 0 0.05\n"
            "3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
  MeshReport report;
  EXPECT_EQ(LoadMesh(dir.File("ok.off"), {}, &report).num_triangles(), 4);
  EXPECT_TRUE(report.watertight());
}

TEST(MeshFormats, ObjWithMissingMaterialLibraryWarnsNamingIt) {
  TempDir dir;
  WriteText(dir.File("tet.obj"),
            "mtllib gone.mtl\nv 0 0 0\nv 0.05 0 0\nv 0 0.05 0\nv 0 0 0.05\n"
            "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n");
  MeshReport report;
  LoadMesh(dir.File("tet.obj"), {}, &report);
  bool named = false;
  for (const auto& w : report.warnings) named |= w.find("'gone.mtl'") != std::string::npos;
  EXPECT_TRUE(named) << "no warning names gone.mtl";
}

TEST(MeshFormats, DirectoryAndFifoAreNotCalledMissing) {
  TempDir dir;
  std::filesystem::create_directories(dir.File("folder.obj"));
  ExpectRefused(dir.File("folder.obj"), "is a directory");
  ASSERT_EQ(mkfifo(dir.File("pipe.stl").c_str(), 0600), 0);
  ExpectRefused(dir.File("pipe.stl"), "not a regular file");  // must not block on open
  ExpectRefused(dir.File("nothing.stl"), "not found");
}

TEST(MassProperties, TwoBodiesOneInvertedGetTheirSummedVolume) {
  TempDir dir;
  const double side = 0.05;
  WriteText(dir.File("two.stl"), CubesStl({{side, false}, {side, true}}, 0.2));
  MeshReport report;
  const TriangleMesh mesh = LoadMesh(dir.File("two.stl"), {}, &report);
  EXPECT_TRUE(report.watertight());
  std::string warning;
  const MassProperties mp = ComputeMassProperties(mesh, &warning);
  EXPECT_FALSE(mp.from_convex_hull) << warning;
  EXPECT_NEAR(mp.volume_m3, 2 * side * side * side, 1e-9);
  EXPECT_NEAR(mp.com_in_object.x(), 0.1, 1e-6);
  EXPECT_NE(warning.find("1 closed body(ies) wound inwards"), std::string::npos) << warning;
}

TEST(MassProperties, NestedBodyIsACavityWhateverItsWinding) {
  TempDir dir;
  for (bool inner_inverted : {true, false}) {
    // A 0.1 m box with a 0.05 m box inside it (same centre): a hollow solid.
    const std::string outer = CubesStl({{0.1, false}}, 0);
    const std::string inner = CubesStl({{0.05, inner_inverted}}, 0);
    std::string both = outer.substr(0, 80);
    const uint32_t n = 24;
    both.append(reinterpret_cast<const char*>(&n), 4);
    both += outer.substr(84) + inner.substr(84);
    WriteText(dir.File("hollow.stl"), both);
    const MassProperties mp = ComputeMassProperties(LoadMesh(dir.File("hollow.stl"), {}));
    EXPECT_FALSE(mp.from_convex_hull);
    EXPECT_NEAR(mp.volume_m3, 0.1 * 0.1 * 0.1 - 0.05 * 0.05 * 0.05, 1e-9) << inner_inverted;
  }
}

}  // namespace
}  // namespace bingrasp
