// libFuzzer harness of the mesh loader. The first input byte picks the file extension (one
// per supported format, then unsupported ones), the rest is the file. scripts/fuzz seeds it
// with the sample meshes and tests/fuzz/seeds/mesh (OFF, glTF, DAE).
#include <cmath>

#include "formats/mass_properties.h"
#include "formats/mesh.h"
#include "fuzz/fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace bingrasp;
  if (size < 1) return 0;
  static const char* kExt[] = {".obj", ".stl", ".ply", ".off", ".gltf", ".glb", ".dae", ".3mf"};
  const std::string ext = kExt[data[0] % (sizeof(kExt) / sizeof(kExt[0]))];
  const std::string path = fuzz::WriteInput("mesh" + ext, data + 1, size - 1);
  fuzz::Expect("LoadMesh", [&] {
    MeshLoadOptions options;
    options.min_extent_m = 1e-9;  // explore geometry of any size, not only bin-picking sizes
    options.max_extent_m = 1e9;
    MeshReport report;
    const TriangleMesh mesh = LoadMesh(path, options, &report);
    fuzz::Check(mesh.num_triangles() > 0, "a loaded mesh has triangles");
    fuzz::Check(mesh.normals.size() == mesh.positions_m.size(), "one normal per vertex");
    for (const auto& t : mesh.triangles) {
      for (int k = 0; k < 3; ++k)
        fuzz::Check(t[k] >= 0 && t[k] < static_cast<int>(mesh.positions_m.size()), "index");
    }
    for (const auto& p : mesh.positions_m) fuzz::Check(p.allFinite(), "finite positions");
    const MassProperties mp = ComputeMassProperties(mesh);
    fuzz::Check(!(mp.volume_m3 < 0), "volume is not negative");
  });
  return 0;
}
