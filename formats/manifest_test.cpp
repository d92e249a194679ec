#include "formats/manifest.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include "formats/assets.h"
#include "formats/error.h"
#include "formats/mesh.h"
#include "formats/primitives.h"
#include "formats/test_util.h"

namespace bingrasp {
namespace {

using testing_util::TempDir;
using testing_util::WriteText;

void WriteCube(const std::string& path, double side_units, double metres_per_unit) {
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  MeshWriteOptions o;
  o.metres_per_unit = metres_per_unit;
  WriteMeshObj(path, MakeBox(Eigen::Vector3d::Constant(side_units * metres_per_unit)), o, false);
}

std::string ErrorOf(const std::string& manifest) {
  try {
    LoadManifest(manifest);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no InputError)";
}

TEST(Manifest, ReadsEveryKey) {
  TempDir dir;
  WriteCube(dir.File("meshes/cube.obj"), 50, 0.001);
  WriteText(dir.File("tex.png"), "");  // existence is what the manifest checks
  WriteText(dir.File("objects.yaml"),
            "version: 1\n"
            "objects:\n"
            "  - name: cube\n"
            "    mesh: meshes/cube.obj\n"
            "    unit: mm\n"
            "    mass_kg: 0.2\n"
            "    friction: 0.8\n"
            "    restitution: 0.3\n"
            "    material: metallic\n"
            "    color_srgb: [1, 0.5, 0]\n"
            "    texture: tex.png\n"
            "    weight: 2.5\n"
            "    collision: hull\n"
            "  - name: dense\n"
            "    mesh: meshes/cube.obj\n"
            "    unit: mm\n"
            "    density_kg_m3: 1000\n");
  const Manifest m = LoadManifest(dir.File("objects.yaml"));
  ASSERT_EQ(m.objects.size(), 2u);
  const ObjectSpec& a = m.objects[0];
  EXPECT_EQ(a.name, "cube");
  EXPECT_EQ(a.mesh_path, "meshes/cube.obj");
  EXPECT_TRUE(std::filesystem::equivalent(a.mesh_abspath, dir.File("meshes/cube.obj")));
  EXPECT_DOUBLE_EQ(a.metres_per_unit, 0.001);
  EXPECT_DOUBLE_EQ(*a.mass_kg, 0.2);
  EXPECT_FALSE(a.density_kg_m3.has_value());
  EXPECT_DOUBLE_EQ(a.friction, 0.8);
  EXPECT_DOUBLE_EQ(a.restitution, 0.3);
  EXPECT_EQ(a.material, MaterialClass::kMetallic);
  EXPECT_DOUBLE_EQ(a.color_srgb->y(), 0.5);
  EXPECT_FALSE(a.texture_abspath.empty());
  EXPECT_DOUBLE_EQ(a.weight, 2.5);
  EXPECT_EQ(a.collision, CollisionShape::kHull);
  EXPECT_EQ(a.line, 3);
  EXPECT_DOUBLE_EQ(*m.objects[1].density_kg_m3, 1000);
  EXPECT_EQ(m.objects[1].material, MaterialClass::kOther);
  EXPECT_EQ(m.objects[1].collision, CollisionShape::kAuto);
  EXPECT_STREQ(MaterialClassName(MaterialClass::kTransparent), "transparent");
}

TEST(Manifest, ErrorsNameFileLineAndKey) {
  TempDir dir;
  WriteCube(dir.File("cube.obj"), 0.05, 1.0);
  const std::string head = "objects:\n  - name: a\n    mesh: cube.obj\n";
  struct Case {
    std::string body;      // lines after the head (line 4 onwards)
    std::string expected;  // a fragment of the message
  };
  const Case cases[] = {
      {"    mass_kgg: 0.1\n", ":4: key 'objects[0].mass_kgg': unknown key"},
      {"    mass_kg: 0.1\n    friction: 7\n",
       ":5: key 'objects[0].friction': expected a value in [0.0, 5.0]"},
      {"    mass_kg: 0.1\n    material: wood\n",
       ":5: key 'objects[0].material': unknown material class 'wood'"},
      {"    mass_kg: 0.1\n    unit: parsec\n", ":5: key 'objects[0].unit': unknown unit 'parsec'"},
      {"    mass_kg: -1\n", ":4: key 'objects[0].mass_kg'"},
      {"    mass_kg: 0.1\n    density_kg_m3: 900\n", "not both"},
      {"    friction: 0.5\n", "key 'objects[0].mass_kg': missing"},
      {"    mass_kg: 0.1\n    weight: 0\n", "key 'objects[0].weight': expected a positive value"},
      {"    mass_kg: 0.1\n    color_srgb: [1, 2, 0]\n", "key 'objects[0].color_srgb'"},
      {"    mass_kg: 0.1\n    collision: blob\n", "unknown collision shape 'blob'"},
      {"    mass_kg: abc\n", "expected a number, got 'abc'"},
      {"    mass_kg: 0.1\n  - name: a\n    mesh: cube.obj\n    mass_kg: 0.1\n",
       "duplicate object name 'a'"},
  };
  for (const auto& c : cases) {
    WriteText(dir.File("objects.yaml"), head + c.body);
    const std::string e = ErrorOf(dir.File("objects.yaml"));
    EXPECT_NE(e.find(dir.File("objects.yaml")), std::string::npos) << e;
    EXPECT_NE(e.find(c.expected), std::string::npos) << "wanted '" << c.expected << "' in: " << e;
  }
  WriteText(dir.File("m.yaml"), "objects:\n  - name: a\n    mesh: nothere.obj\n    mass_kg: 1\n");
  EXPECT_NE(ErrorOf(dir.File("m.yaml")).find("nothere.obj' not found"), std::string::npos);
  WriteText(dir.File("m.yaml"), "version: 2\nobjects: []\n");
  EXPECT_NE(ErrorOf(dir.File("m.yaml")).find("version 1"), std::string::npos);
  WriteText(dir.File("m.yaml"), "objets:\n  - name: a\n");
  EXPECT_NE(ErrorOf(dir.File("m.yaml")).find("'objets': unknown key"), std::string::npos);
  WriteText(dir.File("m.yaml"), "objects: []\n");
  EXPECT_NE(ErrorOf(dir.File("m.yaml")).find("no objects"), std::string::npos);
  EXPECT_NE(ErrorOf(dir.File("absent.yaml")).find("absent.yaml"), std::string::npos);
}

TEST(Assets, LoadsMeshesComputesMassAndNamesTheEntryOnFailure) {
  TempDir dir;
  WriteCube(dir.File("cube_mm.obj"), 40, 0.001);
  WriteText(
      dir.File("ok.yaml"),
      "objects:\n"
      "  - {name: light, mesh: cube_mm.obj, unit: mm, density_kg_m3: 500}\n"
      "  - {name: fixed, mesh: cube_mm.obj, unit: mm, mass_kg: 0.3, color_srgb: [0, 1, 0]}\n");
  std::vector<std::string> warnings;
  const AssetLibrary lib = LoadAssets(LoadManifest(dir.File("ok.yaml")), 2, &warnings);
  ASSERT_EQ(lib.assets.size(), 2u);
  EXPECT_NEAR(lib.assets[0].mass_kg, 500 * 6.4e-5, 1e-6 * 500 * 6.4e-5);  // float32 mesh
  EXPECT_DOUBLE_EQ(lib.assets[1].mass_kg, 0.3);
  EXPECT_EQ(lib.assets[1].mesh.materials[0].base_color_srgb.y(), 1.0f);
  EXPECT_EQ(lib.assets[0].sha256, Sha256OfFile(dir.File("cube_mm.obj")));
  EXPECT_TRUE(warnings.empty());
  // The same mesh declared in metres: the error names the manifest entry and the unit.
  WriteText(dir.File("bad.yaml"),
            "objects:\n"
            "  - {name: fine, mesh: cube_mm.obj, unit: mm, mass_kg: 0.1}\n"
            "  - {name: giant, mesh: cube_mm.obj, unit: m, mass_kg: 0.1}\n");
  try {
    LoadAssets(LoadManifest(dir.File("bad.yaml")), 2);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("bad.yaml:3: object 'giant'"), std::string::npos) << what;
    EXPECT_NE(what.find("is the unit 'mm'?"), std::string::npos) << what;
  }
}

TEST(Assets, ImplausibleDensityFromMassAndVolumeIsAWarningNamingTheObject) {
  TempDir dir;
  WriteCube(dir.File("cube_mm.obj"), 40, 0.001);  // 64 cm^3
  WriteText(dir.File("m.yaml"),
            "objects:\n"
            "  - {name: foam_ok, mesh: cube_mm.obj, unit: mm, mass_kg: 0.0040}\n"    // 62.5
            "  - {name: too_light, mesh: cube_mm.obj, unit: mm, mass_kg: 0.0030}\n"  // 46.9
            "  - {name: steel_ok, mesh: cube_mm.obj, unit: mm, mass_kg: 0.5}\n"      // 7812
            "  - {name: too_heavy, mesh: cube_mm.obj, unit: mm, mass_kg: 1.3}\n");   // 20312
  std::vector<std::string> warnings;
  LoadAssets(LoadManifest(dir.File("m.yaml")), 1, &warnings);
  ASSERT_EQ(warnings.size(), 2u);
  std::string all = warnings[0] + "\n" + warnings[1];
  EXPECT_NE(all.find("object 'too_light'"), std::string::npos) << all;
  EXPECT_NE(all.find("object 'too_heavy'"), std::string::npos) << all;
  EXPECT_NE(all.find("46.88 kg/m^3"), std::string::npos) << all;
  EXPECT_NE(all.find("outside 50-20000"), std::string::npos) << all;
}

TEST(Assets, EmbeddedSamplesAreCleanSolids) {
  const char* env = std::getenv("BINGRASP_SOURCE_DIR");
  const std::string path = std::string(env ? env : ".") + "/samples/objects.yaml";
  ASSERT_TRUE(std::filesystem::exists(path)) << path << " missing: run scripts/make-samples";
  const Manifest m = LoadManifest(path);
  EXPECT_GE(m.objects.size(), 8u);
  EXPECT_LE(m.objects.size(), 12u);
  std::vector<std::string> warnings;
  const AssetLibrary lib = LoadAssets(m, 0, &warnings);
  bool metallic = false, transparent = false, textured = false;
  for (const auto& a : lib.assets) {
    SCOPED_TRACE(a.spec.name);
    EXPECT_TRUE(a.report.watertight());
    EXPECT_FALSE(a.mass_properties.from_convex_hull);
    EXPECT_LE(a.report.num_triangles, 3000);
    EXPECT_GT(a.mass_kg, 0.005);
    EXPECT_LT(a.mass_kg, 1.5);
    const double density = a.mass_kg / a.mass_properties.volume_m3;
    EXPECT_GT(density, 50);    // hollow boxes and balls are light ...
    EXPECT_LT(density, 9000);  // ... steel is the heaviest
    metallic |= a.spec.material == MaterialClass::kMetallic;
    transparent |= a.spec.material == MaterialClass::kTransparent;
    textured |= !a.mesh.uvs.empty() && !a.mesh.materials[0].texture.empty();
  }
  EXPECT_TRUE(textured);  // one sample exercises the OBJ + MTL + texture path
  EXPECT_TRUE(metallic);
  EXPECT_TRUE(transparent);
  EXPECT_TRUE(warnings.empty()) << warnings.front();
}

// Textures are kept at the resolution the closest view needs (AssetLoadOptions), and not
// decoded at all where nothing looks at them (labels, physics).
TEST(Assets, TexturesAreCappedByTheClosestViewOrSkipped) {
  const char* env = std::getenv("BINGRASP_SOURCE_DIR");
  const std::string path = std::string(env ? env : ".") + "/samples/objects.yaml";
  ASSERT_TRUE(std::filesystem::exists(path)) << path << " missing: run scripts/make-samples";
  const Manifest m = LoadManifest(path);
  const AssetLibrary full = LoadAssets(m, 0);
  AssetLoadOptions none;
  none.textures = false;
  const AssetLibrary bare = LoadAssets(m, 0, nullptr, none);
  int checked = 0;
  for (size_t i = 0; i < full.assets.size(); ++i) {
    const TriangleMesh& mesh = full.assets[i].mesh;
    EXPECT_TRUE(bare.assets[i].mesh.materials[0].texture.empty());
    EXPECT_EQ(bare.assets[i].mesh.positions_m.size(), mesh.positions_m.size());
    const Image8& tex = mesh.materials[0].texture;
    if (tex.empty() || tex.width % 4 != 0 || tex.height % 4 != 0) continue;
    // Bounding-box diagonal, and the pixels per metre at which the object needs exactly a
    // quarter of its texture's smaller side: two halvings, not three.
    Eigen::Vector3f lo = mesh.positions_m[0], hi = lo;
    for (const auto& p : mesh.positions_m) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
    const double diagonal_m = (hi - lo).norm();
    const int side = std::min(tex.width, tex.height);
    AssetLoadOptions capped;
    capped.texture_px_per_m = (side / 4) / (kTexelsPerScreenPixel * diagonal_m) * (1 - 1e-9);
    Manifest one = m;
    one.objects = {m.objects[i]};
    const Image8 small = LoadAssets(one, 1, nullptr, capped).assets[0].mesh.materials[0].texture;
    EXPECT_EQ(small.width, tex.width / 4);
    EXPECT_EQ(small.height, tex.height / 4);
    EXPECT_EQ(small.channels, 3);
    // Each texel is the mean of its 4x4 block (two 2x2 means, each rounded).
    for (int c = 0; c < 3; ++c) {
      double mean = 0;
      for (int v = 0; v < 4; ++v)
        for (int u = 0; u < 4; ++u) mean += tex.at(u, v, c) / 16.0;
      EXPECT_NEAR(small.at(0, 0, c), mean, 1.0);
    }
    // Far away, or no limit: the full texture.
    capped.texture_px_per_m = side / diagonal_m;
    EXPECT_EQ(LoadAssets(one, 1, nullptr, capped).assets[0].mesh.materials[0].texture.width,
              tex.width);
    ++checked;
  }
  EXPECT_GE(checked, 1) << "no sample has a texture whose sides divide by 4";
}

}  // namespace
}  // namespace bingrasp
