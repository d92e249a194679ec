// libFuzzer harness of the strict YAML readers: the first byte picks the reader (config
// map walk, object manifest, gripper file), the rest is the YAML text. Seeded with
// samples/*.yaml and tests/*.yaml.
#include "annotate/gripper.h"
#include "formats/config.h"
#include "formats/manifest.h"
#include "fuzz/fuzz_util.h"

namespace {

// Reads every value of a config map the way tools do, in every type, recursively.
void Walk(const bingrasp::ConfigMap& map, int depth) {
  if (depth > 16) return;
  for (const std::string& key : map.Keys()) {
    auto quiet = [](auto&& f) {
      try {
        f();
      } catch (const bingrasp::InputError&) {
      }
    };
    quiet([&] { map.GetDouble(key); });
    quiet([&] { map.GetInt(key); });
    quiet([&] { map.GetBool(key); });
    quiet([&] { map.GetString(key); });
    quiet([&] { map.GetDoubles(key); });
    quiet([&] { map.GetStrings(key); });
    quiet([&] {
      double lo, hi;
      map.ReadRange(key, &lo, &hi);
    });
    quiet([&] {
      Eigen::Vector3d v;
      map.Read(key, &v);
    });
    quiet([&] { Walk(map.GetMap(key), depth + 1); });
    quiet([&] {
      for (const auto& m : map.GetMaps(key)) Walk(m, depth + 1);
    });
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace bingrasp;
  if (size < 1) return 0;
  const int mode = data[0] % 3;
  const std::string text(reinterpret_cast<const char*>(data + 1), size - 1);
  if (mode == 0) {
    fuzz::Expect("ConfigMap", [&] {
      const ConfigMap map = ConfigMap::LoadString(text, "fuzz.yaml");
      Walk(map, 0);
      map.Finish();
    });
  } else if (mode == 1) {
    // The manifest's folder holds a mesh the seeds name (meshes/tetra.obj).
    static const bool made = [] {
      std::filesystem::create_directories(fuzz::ScratchDir() / "meshes");
      const std::string tetra =
          "v 0 0 0\nv 0.05 0 0\nv 0 0.05 0\nv 0 0 0.05\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
      fuzz::WriteInput("meshes/tetra.obj", reinterpret_cast<const uint8_t*>(tetra.data()),
                       tetra.size());
      return true;
    }();
    (void)made;
    const std::string path = fuzz::WriteInput("objects.yaml", data + 1, size - 1);
    fuzz::Expect("LoadManifest", [&] { LoadManifest(path); });
  } else {
    const std::string path = fuzz::WriteInput("gripper.yaml", data + 1, size - 1);
    fuzz::Expect("LoadGripper", [&] { LoadGripper(path); });
  }
  return 0;
}
