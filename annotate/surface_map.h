// What lies under every pixel of a view (SurfaceMap): the input of every labeler.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "annotate/annotate_options.h"
#include "formats/scene.h"
#include "geometry/primary_cast.h"
#include "geometry/scene_geometry.h"

namespace bingrasp {

// What lies under every pixel of a view, from exact geometry: the renderer's primary hits
// (gen/render.h PrimaryCast, shared with the rendered instance and depth_gt maps, or cast
// again by the same code, bit-identical), so a label is 0 exactly where instance is 0.
struct SurfaceMap {
  int width = 0;
  int height = 0;
  std::vector<RayHit> hits;                  // row-major, one per pixel
  std::vector<Eigen::Vector3f> point_world;  // hit points (undefined where !hit)
  Eigen::Matrix4d world_from_cam = Eigen::Matrix4d::Identity();
  CameraIntrinsics intrinsics;
  // Unit approach direction for top-down grasps in world (camera axis or world down).
  Eigen::Vector3d reference_approach_world = -Eigen::Vector3d::UnitZ();
  const RayHit& at(int u, int v) const { return hits[static_cast<size_t>(v) * width + u]; }
};
SurfaceMap CastPrimary(const SceneGeometry& geometry, const CameraIntrinsics& intrinsics,
                       const Eigen::Matrix4d& world_from_cam, ApproachReference approach,
                       int threads);
// The SurfaceMap of a view from the primary hits its render cast (moved from `cast`).
SurfaceMap SurfaceFromPrimary(PrimaryCast&& cast, const CameraIntrinsics& intrinsics,
                              const Eigen::Matrix4d& world_from_cam, ApproachReference approach);

}  // namespace bingrasp
