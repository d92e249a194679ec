// Consistency checks of a scene record as read from a file: what every tool may rely on
// (finite intrinsics with positive focal lengths, rigid poses, rasters of the view's size,
// instance ids of existing objects). A tool never casts a ray through a NaN camera.
#pragma once

#include <string>

#include "formats/scene.h"

namespace bingrasp {

// Throws InputError "<path>: <dataset>: <what is wrong> (expected ...)" for the first
// problem found. With `images` false only metadata is checked (rasters were not read).
// Rules: at least one view; every view has width, height in 1..65535, K finite with fx, fy
// in 0.001 .. 1e7 px and last row (0 0 1), finite distortion, a rigid world_from_cam within
// 1e4 m of the origin (rays are cast in float); rgb and depth
// present; depth_gt, instance, normals and material present in every view or in none
// (a capture scene from bingrasp-reproject has none), and present when the scene has
// objects; every raster H x W of its view; instance ids <= the object count; object and bin
// poses rigid, masses finite >= 0, scales finite > 0, bin size finite > 0.
void ValidateSceneRecord(const SceneRecord& scene, const std::string& path, bool images);

// True when `pose` is finite, its rotation orthonormal with determinant +1 (to 1e-5) and its
// last row (0 0 0 1).
bool IsRigidPose(const Eigen::Matrix4d& pose);
// The rigid pose nearest `pose`: its rotation part replaced by the nearest rotation (SVD),
// last row (0 0 0 1). For poses read to a looser tolerance (real captures) before writing.
Eigen::Matrix4d NearestRigidPose(const Eigen::Matrix4d& pose);

}  // namespace bingrasp
