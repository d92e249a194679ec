// The primary hits under every pixel of a view (surface_map.h).
#include "annotate/surface_map.h"

#include <utility>

#include "formats/error.h"

namespace bingrasp {

SurfaceMap SurfaceFromPrimary(PrimaryCast&& cast, const CameraIntrinsics& intrinsics,
                              const Eigen::Matrix4d& world_from_cam, ApproachReference approach) {
  if (cast.width != intrinsics.width || cast.height != intrinsics.height ||
      cast.hits.size() != static_cast<size_t>(cast.width) * cast.height ||
      cast.point_world.size() != cast.hits.size()) {
    throw WorkError("annotate: the primary hits do not match the view's image size");
  }
  SurfaceMap map;
  map.width = cast.width;
  map.height = cast.height;
  map.world_from_cam = world_from_cam;
  map.intrinsics = intrinsics;
  const Eigen::Matrix3d world_from_cam_rot = world_from_cam.topLeftCorner<3, 3>();
  map.reference_approach_world = approach == ApproachReference::kCameraAxis
                                     ? Eigen::Vector3d(world_from_cam_rot.col(2).normalized())
                                     : Eigen::Vector3d(-Eigen::Vector3d::UnitZ());
  map.hits = std::move(cast.hits);
  map.point_world = std::move(cast.point_world);
  return map;
}

SurfaceMap CastPrimary(const SceneGeometry& geometry, const CameraIntrinsics& intrinsics,
                       const Eigen::Matrix4d& world_from_cam, ApproachReference approach,
                       int threads) {
  if (intrinsics.width <= 0 || intrinsics.height <= 0) {
    throw InputError("CastPrimary: the view has no image size");
  }
  return SurfaceFromPrimary(CastPrimaryRays(geometry, intrinsics, world_from_cam, threads),
                            intrinsics, world_from_cam, approach);
}

}  // namespace bingrasp
