// bingrasp-bench-render: time per 640x480 view of a 20-object bin scene, all in one run:
//   (a) bare Embree depth-only pass, 16-wide packets over 4x4 tiles (the floor here),
//   (b) our depth + instance pass (RenderDepthInstance),
//   (c) our full view (RGB with shadows, depth, masks, normals, sensor noise: RenderView),
//   (d) Open3D's RaycastingScene casting the same rays (/usr/bin/python3, a subprocess), its
//       hit distances checked against ours: the time is printed only if >= 99.9 % agree.
// Usage: bingrasp-bench-render [--threads N] [--repeats R] [--preview DIR]
#include <embree3/rtcore.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <string>
#include <thread>
#include <vector>

#include "formats/assets.h"
#include "formats/image_io.h"
#include "formats/primitives.h"
#include "gen/bare_embree.h"
#include "gen/render.h"
#include "gen/render_parallel.h"

namespace bingrasp {
namespace {

using Clock = std::chrono::steady_clock;

struct BenchScene {
  RaycastDevice device;
  AssetLibrary library;
  RaycastAssets meshes;
  SceneRecord record;
  std::vector<int> asset_of_object;
  std::unique_ptr<SceneGeometry> geometry;
};

// 20 objects from primitives, laid out in the bin in two loose layers (no physics needed
// for a raycast benchmark), with metallic and transparent ones among them.
void BuildScene(BenchScene* s) {
  const std::vector<TriangleMesh> shapes = {
      MakeBox({0.08, 0.05, 0.04}),
      MakeCylinder(0.03, 0.09),
      MakeSphere(0.03),
      MakeTorus(0.035, 0.012),
      MakeLathe(
          {{0.0, 0.0}, {0.035, 0.0}, {0.04, 0.09}, {0.036, 0.09}, {0.031, 0.004}, {0.0, 0.004}}),
      MakeBox({0.12, 0.03, 0.03})};
  const Eigen::Vector3f colours[6] = {{0.8f, 0.3f, 0.2f}, {0.2f, 0.5f, 0.8f}, {0.9f, 0.8f, 0.2f},
                                      {0.3f, 0.7f, 0.3f}, {0.9f, 0.9f, 0.9f}, {0.6f, 0.3f, 0.7f}};
  for (size_t i = 0; i < shapes.size(); ++i) {
    Asset asset;
    asset.spec.name = "shape" + std::to_string(i);
    asset.mesh = shapes[i];
    for (Material& m : asset.mesh.materials) m.base_color_srgb = colours[i];
    s->library.assets.push_back(asset);
  }
  for (int i = 0; i < 20; ++i) {
    const int layer = i / 10, k = i % 10;
    SceneObject o;
    const int a = i % static_cast<int>(shapes.size());
    o.name = s->library.assets[a].spec.name;
    o.material = i % 7 == 3 ? MaterialClass::kMetallic
                            : (i % 9 == 4 ? MaterialClass::kTransparent : MaterialClass::kOther);
    Eigen::Matrix4d pose = Eigen::Matrix4d::Identity();
    pose.topLeftCorner<3, 3>() = (Eigen::AngleAxisd(0.7 * i, Eigen::Vector3d::UnitZ()) *
                                  Eigen::AngleAxisd(layer ? 0.4 : 0.0, Eigen::Vector3d::UnitX()))
                                     .toRotationMatrix();
    pose.topRightCorner<3, 1>() =
        Eigen::Vector3d(-0.14 + 0.07 * (k % 5) + 0.02 * layer,
                        -0.07 + 0.14 * (k / 5) - 0.03 * layer, 0.045 + 0.07 * layer);
    o.world_from_object = pose;
    s->record.objects.push_back(o);
    s->asset_of_object.push_back(a);
  }
  s->meshes = BuildRaycastAssets(s->device, s->library);
  s->geometry = BuildSceneGeometry(s->device, s->library, s->meshes, s->record, s->asset_of_object);
}

template <typename Fn>
double MsPerCall(int repeats, Fn&& fn) {
  fn();  // warm-up (thread start, caches)
  std::vector<double> times;
  for (int r = 0; r < repeats; ++r) {
    const auto t0 = Clock::now();
    fn();
    times.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
  }
  std::sort(times.begin(), times.end());
  return times[times.size() / 2];  // median: robust to other jobs on a shared machine
}

std::string FindOpen3dScript(const char* argv0) {
  std::vector<std::filesystem::path> candidates = {"scripts/bench-open3d.py"};
  if (const char* root = std::getenv("BINGRASP_SOURCE_DIR")) {
    candidates.push_back(std::filesystem::path(root) / "scripts/bench-open3d.py");
  }
  std::error_code ec;
  const auto exe = std::filesystem::canonical(argv0, ec);
  if (!ec) {
    for (auto p = exe.parent_path(); p.has_parent_path() && p != p.parent_path();
         p = p.parent_path()) {
      candidates.push_back(p / "scripts/bench-open3d.py");
    }
  }
  for (const auto& c : candidates) {
    if (std::filesystem::exists(c, ec)) return c.string();
  }
  return "";
}

// What Open3D's pass came to: its time and how many of its hits agree with ours.
struct PeerResult {
  double ms = -1.0;  // median per frame; < 0: the peer did not run
  size_t rays = 0;   // rays cast
  size_t hits = 0;   // rays the peer says hit something
  size_t agree = 0;  // pixels whose hit distance is within 1 mm of ours (or both miss)
};

// (d): writes the scene's world triangles and the view's rays, times Open3D on them and
// compares its hit distances with ours (`range_m`, per pixel, 0 = miss).
PeerResult Open3dPass(const BenchScene& s, const ViewPose& pose, int repeats,
                      const std::string& script, const std::vector<float>& range_m) {
  std::vector<float> vertices;
  std::vector<uint32_t> triangles;
  auto append = [&](const TriangleMesh& m, const Eigen::Matrix4d& xf) {
    const uint32_t base = static_cast<uint32_t>(vertices.size() / 3);
    for (const auto& p : m.positions_m) {
      const Eigen::Vector3d q = (xf * p.cast<double>().homogeneous()).head<3>();
      vertices.insert(vertices.end(), {float(q.x()), float(q.y()), float(q.z())});
    }
    for (const auto& t : m.triangles)
      triangles.insert(triangles.end(), {base + t[0], base + t[1], base + t[2]});
  };
  for (const ObjectGeometry& o : s.geometry->objects) append(o.asset->mesh, o.world_from_mesh);
  append(BinMesh(s.record.bin), Eigen::Matrix4d::Identity());
  append(TableMesh(s.record.bin), Eigen::Matrix4d::Identity());
  const CameraIntrinsics& K = pose.intrinsics;
  std::vector<float> rays;
  const Eigen::Matrix3d R = pose.world_from_cam.topLeftCorner<3, 3>();
  const Eigen::Vector3d eye = pose.world_from_cam.topRightCorner<3, 1>();
  for (int v = 0; v < K.height; ++v) {
    for (int u = 0; u < K.width; ++u) {
      const Eigen::Vector3d d =
          R * Eigen::Vector3d((u - K.cx()) / K.fx(), (v - K.cy()) / K.fy(), 1).normalized();
      rays.insert(rays.end(), {float(eye.x()), float(eye.y()), float(eye.z()), float(d.x()),
                               float(d.y()), float(d.z())});
    }
  }
  const auto path = std::filesystem::temp_directory_path() /
                    ("bingrasp-bench-open3d-" + std::to_string(::getpid()) + ".bin");
  {
    std::ofstream f(path, std::ios::binary);
    const int64_t header[3] = {static_cast<int64_t>(vertices.size() / 3),
                               static_cast<int64_t>(triangles.size() / 3),
                               static_cast<int64_t>(rays.size() / 6)};
    f.write(reinterpret_cast<const char*>(header), sizeof(header));
    f.write(reinterpret_cast<const char*>(vertices.data()), vertices.size() * 4);
    f.write(reinterpret_cast<const char*>(triangles.data()), triangles.size() * 4);
    f.write(reinterpret_cast<const char*>(rays.data()), rays.size() * 4);
  }
  const std::string cmd = "/usr/bin/python3 '" + script + "' '" + path.string() + "' " +
                          std::to_string(repeats) + " 2>&1";
  PeerResult result;
  result.rays = rays.size() / 6;
  double& ms = result.ms;
  if (FILE* pipe = popen(cmd.c_str(), "r")) {
    char line[512];
    while (fgets(line, sizeof(line), pipe)) {
      std::string text(line);
      const auto pos = text.find("open3d_ms=");
      if (pos != std::string::npos) {
        ms = std::atof(text.c_str() + pos + 10);
      } else {
        std::cerr << "open3d: " << text;
      }
    }
    pclose(pipe);
  }
  std::ifstream t_file(path.string() + ".t", std::ios::binary);
  std::vector<float> t_hit(result.rays, std::numeric_limits<float>::infinity());
  t_file.read(reinterpret_cast<char*>(t_hit.data()), t_hit.size() * 4);
  if (!t_file) ms = -1;  // no distances: the pass cannot be checked, so it does not count
  for (size_t i = 0; i < t_hit.size() && i < range_m.size(); ++i) {
    const bool hit = std::isfinite(t_hit[i]);
    result.hits += hit ? 1 : 0;
    const bool ours = range_m[i] > 0.0f;
    result.agree += (hit == ours && (!hit || std::abs(t_hit[i] - range_m[i]) <= 1e-3f)) ? 1 : 0;
  }
  std::error_code ec;
  std::filesystem::remove(path, ec);
  std::filesystem::remove(path.string() + ".t", ec);
  return result;
}

int Main(int argc, char** argv) {
  int threads = 2, repeats = 9;
  std::string preview;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--threads" && i + 1 < argc) {
      threads = std::atoi(argv[++i]);
    } else if (a == "--repeats" && i + 1 < argc) {
      repeats = std::max(1, std::atoi(argv[++i]));
    } else if (a == "--preview" && i + 1 < argc) {
      preview = argv[++i];
    } else {
      std::cerr << "usage: bingrasp-bench-render [--threads N] [--repeats R] [--preview DIR]\n";
      return 2;
    }
  }
  BenchScene s;
  BuildScene(&s);
  const CameraOptions camera;
  const RenderOptions render;
  const SensorOptions sensor;  // l515
  const uint64_t seed = 20240513;
  const std::vector<ViewPose> poses = SampleViews(camera, s.record.bin, seed, 0);
  RenderAppearance look = SampleAppearance(*s.geometry, render, seed, 0);
  int triangles = 0;
  for (const ObjectGeometry& o : s.geometry->objects) triangles += o.asset->mesh.num_triangles();
  std::printf(
      "scene: %zu objects, %d object triangles, %dx%d, %d threads, %zu lights, "
      "sensor %s, median of %d runs x %zu views\n",
      s.geometry->objects.size(), triangles, camera.width_px, camera.height_px, threads,
      look.lights.size(), sensor.profile.c_str(), repeats, poses.size());

  BareEmbree bare(*s.geometry);
  std::vector<float> depth_bare;
  Raster<float> depth;
  Raster<uint16_t> instance;
  ViewRecord view;
  RenderTimings timings;
  double a = 0, b = 0, c = 0;
  for (size_t k = 0; k < poses.size(); ++k) {
    a += MsPerCall(repeats, [&] { bare.Depth(poses[k], threads, &depth_bare); });
    b += MsPerCall(repeats,
                   [&] { RenderDepthInstance(*s.geometry, poses[k], threads, &depth, &instance); });
    c += MsPerCall(repeats, [&] {
      RenderView(*s.geometry, look, poses[k], render, sensor, seed, 0, static_cast<int>(k), threads,
                 &view, &timings);
    });
    // The bare pass and ours must see the same thing, or the comparison means nothing.
    size_t differ = 0;
    for (size_t i = 0; i < depth_bare.size(); ++i) differ += depth_bare[i] != depth.data[i];
    if (differ)
      std::printf("warning: view %zu: %zu pixels differ between (a) and (b)\n", k, differ);
    if (!preview.empty()) {
      std::filesystem::create_directories(preview);
      const std::string stem = preview + "/view_" + std::to_string(k);
      WritePngRgb(stem + "_rgb.png", view.rgb);
      WritePngDepthPreview(stem + "_depth.png", view.depth, 0.3, 0.9);
      WritePngInstance(stem + "_instance.png", view.instance);
    }
  }
  const double n = static_cast<double>(poses.size());
  a /= n, b /= n, c /= n;
  const double runs = n * (repeats + 1);
  std::printf("(a) bare Embree depth, 16-wide packets : %7.2f ms/view\n", a);
  std::printf(
      "(b) our depth + instance               : %7.2f ms/view   (b)/(a) = %.2f  (target <= 1.5)\n",
      b, b / a);
  std::printf(
      "(c) our full view (RGB+shadows+noise)  : %7.2f ms/view   (c)/(a) = %.2f  (target c <= 25 "
      "ms)\n",
      c, c / a);
  std::printf("    stages of (c): raycast %.2f, shading %.2f, post %.2f, sensor %.2f ms/view\n",
              timings.raycast_ms / runs, timings.shading_ms / runs, timings.post_ms / runs,
              timings.sensor_ms / runs);
  const std::string script = FindOpen3dScript(argv[0]);
  if (script.empty()) {
    std::printf(
        "(d) Open3D: skipped (scripts/bench-open3d.py not found; run from the repo root)\n");
    return 0;
  }
  // Our hit distance along each ray of view 0 (the peer reports distance, not z).
  bare.Depth(poses[0], threads, &depth_bare);
  std::vector<float> range(depth_bare.size(), 0.0f);
  const CameraIntrinsics& K0 = poses[0].intrinsics;
  for (int v = 0; v < K0.height; ++v) {
    for (int u = 0; u < K0.width; ++u) {
      const size_t i = static_cast<size_t>(v) * K0.width + u;
      range[i] = depth_bare[i] *
                 static_cast<float>(
                     Eigen::Vector3d((u - K0.cx()) / K0.fx(), (v - K0.cy()) / K0.fy(), 1).norm());
    }
  }
  const PeerResult d = Open3dPass(s, poses[0], repeats, script, range);
  if (d.ms < 0) {
    std::printf("(d) Open3D: failed (needs /usr/bin/python3 with open3d: python3-open3d)\n");
    return 0;
  }
  const double agree = 100.0 * d.agree / std::max<size_t>(1, d.rays);
  if (agree < 99.9) {
    // A peer that does not compute the same thing has no time worth printing.
    std::printf(
        "(d) Open3D RaycastingScene: DROPPED: it hit %zu of %zu rays (ours %zu) and agrees with "
        "our "
        "hit distance within 1 mm on %.2f %% of pixels (needs >= 99.9 %%); Debian's "
        "python3-open3d 0.16 misses every ray on this machine\n",
        d.hits, d.rays,
        static_cast<size_t>(
            std::count_if(range.begin(), range.end(), [](float r) { return r > 0; })),
        agree);
    return 0;
  }
  std::printf(
      "(d) Open3D RaycastingScene, same rays  : %7.2f ms/view   (d)/(b) = %.2f  (target >= 4); "
      "agrees within 1 mm on %.2f %% of pixels\n",
      d.ms, d.ms / b, agree);
  return 0;
}

}  // namespace
}  // namespace bingrasp

int main(int argc, char** argv) { return bingrasp::Main(argc, argv); }
