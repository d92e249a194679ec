// Benchmark of the formats stage: HDF5 scene writing (compression on 1 thread = baseline vs
// all cores), reading, and mesh loading. Prints figures and ratios measured in this run.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>

#include "formats/cli.h"
#include "formats/mesh.h"
#include "formats/random.h"
#include "formats/scene_io.h"

namespace fs = std::filesystem;
using namespace bingrasp;

namespace {

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// A scene of `views` 640x480 views whose rasters look like renders: smooth depth, blocky
// instance ids and labels, noisy RGB (compressibility close to real data).
SceneRecord MakeScene(int views) {
  RandomStream r(1, 0, "bench");
  SceneRecord s;
  const int w = 640, h = 480;
  for (int id = 1; id < 20; ++id) {  // instance ids 1..19 below (the reader checks them)
    SceneObject o;
    o.name = "object" + std::to_string(id);
    s.objects.push_back(o);
  }
  for (int i = 0; i < views; ++i) {
    ViewRecord v;
    v.intrinsics.width = w;
    v.intrinsics.height = h;
    v.rgb = Raster<uint8_t>(w, h, 3);
    v.depth = Raster<float>(w, h);
    v.depth_gt = Raster<float>(w, h);
    v.instance = Raster<uint16_t>(w, h);
    v.normals = Raster<float>(w, h, 3);
    v.material = Raster<uint8_t>(w, h);
    Raster<uint8_t> suction(w, h), finger(w, h), region(w, h);
    Raster<uint16_t> angles(w, h);
    Raster<float> seal(w, h);
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        const int id = ((x / 80) + (y / 60) * 8) % 20;
        const float d = 0.8f - 0.05f * ((id * 37) % 5) + 0.0001f * static_cast<float>(x % 80);
        v.depth_gt.at(x, y) = d;
        v.depth.at(x, y) = d + static_cast<float>(r.Normal(0, 0.001));
        v.instance.at(x, y) = static_cast<uint16_t>(id);
        for (int c = 0; c < 3; ++c) {
          v.rgb.at(x, y, c) = static_cast<uint8_t>((id * 50 + c * 70 + r.UniformInt(0, 15)) & 255);
          v.normals.at(x, y, c) = c == 2 ? -0.99f : 0.1f * static_cast<float>(id % 3);
        }
        v.material.at(x, y) = static_cast<uint8_t>(id % 3);
        suction.at(x, y) = static_cast<uint8_t>(id ? 1 + id % 2 : 0);
        finger.at(x, y) = static_cast<uint8_t>(id ? 1 + (id / 2) % 2 : 0);
        region.at(x, y) = static_cast<uint8_t>(x < 40 || y < 40 ? 1 : 0);
        angles.at(x, y) = static_cast<uint16_t>(id * 97 & 0xFFF);
        seal.at(x, y) = 0.05f * static_cast<float>(id);
      }
    }
    v.labels_u8 = {{"suction", suction}, {"finger", finger}, {"region", region}};
    v.labels_u16 = {{"finger_angles", angles}};
    v.scores = {{"seal", seal}};
    s.views.push_back(v);
  }
  return s;
}

template <typename F>
double Best(int reps, F f) {
  double best = 1e300;
  for (int i = 0; i < reps; ++i) {
    const double t0 = Now();
    f();
    best = std::min(best, Now() - t0);
  }
  return best;
}

}  // namespace

int main() {
  return RunTool("bingrasp-bench-scene-io", [] {
    const fs::path dir = fs::temp_directory_path() / ("bingrasp-bench-" + std::to_string(getpid()));
    fs::create_directories(dir);
    const int views = 4;
    const SceneRecord scene = MakeScene(views);
    const std::string path = (dir / "scene.h5").string();
    std::printf("scene_io: %d views of 640x480, %d cores\n", views, ResolveJobs(0));
    SceneWriteOptions one;
    one.compression_threads = 1;
    SceneWriteOptions all;
    all.compression_threads = 0;
    const double t1 = Best(3, [&] { WriteScene(path, scene, one); });
    const double tn = Best(3, [&] { WriteScene(path, scene, all); });
    const double size_mb = static_cast<double>(fs::file_size(path)) / 1e6;
    SceneWriteOptions raw;
    raw.deflate_level = 0;
    const double t0 = Best(3, [&] { WriteScene((dir / "raw.h5").string(), scene, raw); });
    const double raw_mb = static_cast<double>(fs::file_size(dir / "raw.h5")) / 1e6;
    const double tr = Best(3, [&] { ReadScene(path); });
    std::printf("  write, deflate 4, 1 compression thread (baseline): %7.1f ms/scene\n", 1e3 * t1);
    std::printf(
        "  write, deflate 4, all cores:                       %7.1f ms/scene  (%.2fx baseline)\n",
        1e3 * tn, t1 / tn);
    std::printf(
        "  write, no compression:                             %7.1f ms/scene  (%.2fx baseline)\n",
        1e3 * t0, t1 / t0);
    std::printf("  read (all rasters):                                %7.1f ms/scene\n", 1e3 * tr);
    std::printf("  file size: %.2f MB compressed vs %.2f MB uncompressed (%.2fx smaller)\n",
                size_mb, raw_mb, raw_mb / size_mb);

    const fs::path mug = fs::path(DefaultSamplePath("")) / ".." / ".." / "shared" / "data" /
                         "meshes" / "ycb-mini" / "025_mug" / "textured.obj";
    if (fs::exists(mug)) {
      MeshLoadOptions geometry_only;
      geometry_only.load_textures = false;
      const double tg = Best(3, [&] { LoadMesh(mug.string(), geometry_only); });
      const double tt = Best(3, [&] { LoadMesh(mug.string(), {}); });
      std::printf("mesh: YCB 025_mug (16k triangles)\n");
      std::printf("  load geometry only (baseline):                     %7.1f ms\n", 1e3 * tg);
      std::printf(
          "  load with its 4096^2 JPEG texture:                 %7.1f ms  (%.2fx baseline)\n",
          1e3 * tt, tt / tg);
    } else {
      std::printf("mesh: skipped, %s not found\n", mug.string().c_str());
    }
    fs::remove_all(dir);
    return 0;
  });
}
