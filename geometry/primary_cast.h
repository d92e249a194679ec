// The primary rays of a view (one per pixel centre) and their hits, shared by the renderer
// (gen: depth_gt, instance, shading) and the labels (annotate): one cast, or the same cast
// again bit for bit (same rays, same 16-ray packets), so a label is 0 exactly where the
// instance map is 0.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include "formats/camera.h"
#include "geometry/scene_geometry.h"

namespace bingrasp {

// A pinhole camera's pixel-centre rays in float, the renderer's arithmetic.
struct PinholeRays {
  Eigen::Matrix3f world_from_cam_rot;
  Eigen::Vector3f eye;
  float fx, fy, cx, cy;
  int width, height;
  std::vector<float> x_of_u, y_of_v;  // (u - cx) / fx per column, (v - cy) / fy per row
  PinholeRays(const CameraIntrinsics& intrinsics, const Eigen::Matrix4d& world_from_cam);
  // The pixel centre's ray (world) and the camera-z of its unit direction (z-depth = t dz).
  // In plain floats (Dot3, Mul3: raycast.h).
  void PixelRay(int u, int v, Ray* ray, float* dz) const {
    const float x = x_of_u[u], y = y_of_v[v];
    const float inv = 1.0f / std::sqrt(Dot3(x, y, 1.0f, x, y, 1.0f));
    float dir[3];
    Mul3(world_from_cam_rot, x * inv, y * inv, inv, dir);
    ray->origin = eye;
    ray->dir = {dir[0], dir[1], dir[2]};
    ray->tmin = 0.0f;
    ray->tmax = std::numeric_limits<float>::infinity();
    *dz = inv;
  }
};

// 32 x 32 pixel blocks (a thread's unit of work) of 4 x 4 tiles (one 16-ray packet).
struct PixelBlock {
  int u0, v0, u1, v1;
};
std::vector<PixelBlock> MakePixelBlocks(int width, int height);
// Pixels of a block tile by tile, so that consecutive 16 rays form a 4 x 4 packet.
void BlockPixels(const PixelBlock& b, std::vector<std::pair<int, int>>* pixels);

// The primary hit of every pixel centre of a view (row-major). point_world = origin + t dir
// (undefined where nothing was hit).
struct PrimaryCast {
  int width = 0, height = 0;
  std::vector<RayHit> hits;
  std::vector<Eigen::Vector3f> point_world;
};
void ResetPrimaryCast(int width, int height, PrimaryCast* cast);
// Records a block's primary hits (rays and hits in BlockPixels order).
void StorePrimaryHits(const std::vector<std::pair<int, int>>& pixels, const std::vector<Ray>& rays,
                      const std::vector<RayHit>& hits, PrimaryCast* cast);
// The primary pass alone, exactly as the renderer casts it; threads <= 0: all cores.
PrimaryCast CastPrimaryRays(const SceneGeometry& geometry, const CameraIntrinsics& intrinsics,
                            const Eigen::Matrix4d& world_from_cam, int threads);

}  // namespace bingrasp
