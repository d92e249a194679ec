#include "geometry/primary_cast.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <thread>

namespace bingrasp {

namespace {
constexpr int kBlock = 32;  // block side, pixels
constexpr int kTile = 4;    // tile side, pixels: one 16-ray packet
}  // namespace

PinholeRays::PinholeRays(const CameraIntrinsics& k, const Eigen::Matrix4d& world_from_cam) {
  world_from_cam_rot = world_from_cam.topLeftCorner<3, 3>().cast<float>();
  eye = world_from_cam.topRightCorner<3, 1>().cast<float>();
  fx = static_cast<float>(k.fx());
  fy = static_cast<float>(k.fy());
  cx = static_cast<float>(k.cx());
  cy = static_cast<float>(k.cy());
  width = k.width;
  height = k.height;
  x_of_u.resize(std::max(0, width));
  y_of_v.resize(std::max(0, height));
  for (int u = 0; u < width; ++u) x_of_u[u] = (u - cx) / fx;
  for (int v = 0; v < height; ++v) y_of_v[v] = (v - cy) / fy;
}

std::vector<PixelBlock> MakePixelBlocks(int width, int height) {
  std::vector<PixelBlock> blocks;
  for (int v = 0; v < height; v += kBlock) {
    for (int u = 0; u < width; u += kBlock) {
      blocks.push_back({u, v, std::min(width, u + kBlock), std::min(height, v + kBlock)});
    }
  }
  return blocks;
}

void BlockPixels(const PixelBlock& b, std::vector<std::pair<int, int>>* pixels) {
  pixels->clear();
  for (int tv = b.v0; tv < b.v1; tv += kTile) {
    for (int tu = b.u0; tu < b.u1; tu += kTile) {
      for (int v = tv; v < std::min(b.v1, tv + kTile); ++v) {
        for (int u = tu; u < std::min(b.u1, tu + kTile); ++u) pixels->emplace_back(u, v);
      }
    }
  }
}

void ResetPrimaryCast(int width, int height, PrimaryCast* cast) {
  cast->width = width;
  cast->height = height;
  const size_t n = static_cast<size_t>(width) * height;
  cast->hits.assign(n, RayHit());
  cast->point_world.assign(n, Eigen::Vector3f::Zero());
}

void StorePrimaryHits(const std::vector<std::pair<int, int>>& pixels, const std::vector<Ray>& rays,
                      const std::vector<RayHit>& hits, PrimaryCast* cast) {
  for (size_t i = 0; i < pixels.size(); ++i) {
    const size_t at = static_cast<size_t>(pixels[i].second) * cast->width + pixels[i].first;
    cast->hits[at] = hits[i];
    if (hits[i].hit()) cast->point_world[at] = rays[i].origin + rays[i].dir * hits[i].t;
  }
}

PrimaryCast CastPrimaryRays(const SceneGeometry& geometry, const CameraIntrinsics& intrinsics,
                            const Eigen::Matrix4d& world_from_cam, int threads) {
  const PinholeRays cam(intrinsics, world_from_cam);
  PrimaryCast cast;
  ResetPrimaryCast(cam.width, cam.height, &cast);
  const std::vector<PixelBlock> blocks = MakePixelBlocks(cam.width, cam.height);
  if (threads <= 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  threads = std::max(1, std::min<int>(threads, static_cast<int>(blocks.size())));
  std::atomic<size_t> next{0};
  std::vector<std::exception_ptr> errors(threads);
  // Blocks write disjoint pixels: the result does not depend on which thread cast which.
  auto worker = [&](int w) {
    try {
      std::vector<std::pair<int, int>> pixels;
      std::vector<Ray> rays;
      std::vector<RayHit> hits;
      for (size_t b = next++; b < blocks.size(); b = next++) {
        BlockPixels(blocks[b], &pixels);
        rays.resize(pixels.size());
        float dz = 0.0f;
        for (size_t i = 0; i < pixels.size(); ++i) {
          cam.PixelRay(pixels[i].first, pixels[i].second, &rays[i], &dz);
        }
        geometry.raycast.IntersectMany(rays, &hits);
        StorePrimaryHits(pixels, rays, hits, &cast);
      }
    } catch (...) {
      errors[w] = std::current_exception();
      next = blocks.size();
    }
  };
  std::vector<std::thread> pool;
  for (int w = 1; w < threads; ++w) pool.emplace_back(worker, w);
  worker(0);
  for (std::thread& t : pool) t.join();
  for (const std::exception_ptr& e : errors) {
    if (e) std::rethrow_exception(e);
  }
  return cast;
}

}  // namespace bingrasp
