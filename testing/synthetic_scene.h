// An analytic capture for tests and benchmarks: boxes on a floor, raycast exactly from known
// camera poses, with ground-truth labels defined on the surfaces (independent of gen).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "formats/camera.h"
#include "formats/scene.h"
#include "reproject/hand_label.h"

namespace bingrasp {

struct SyntheticBox {
  Eigen::Vector2d centre_m{0, 0};           // on the floor (world x, y)
  Eigen::Vector3d size_m{0.1, 0.06, 0.05};  // local x, y, z (height)
  double yaw_rad = 0.0;                     // about world z
  bool finger_success = true;               // finger label of the box's pixels
};

// Surface labels: floor -> suction 0 / finger 0; box top -> suction 1; box sides ->
// suction 2; box pixels -> finger 1 or 2; finger-success top faces carry the closing
// direction along the box's local y axis (the short side) as angle bits.
struct SyntheticScene {
  double floor_half_size_m = 0.6;  // the floor is the square |x|, |y| <= this; beyond: no hit
  std::vector<SyntheticBox> boxes;

  static SyntheticScene Default();  // four boxes of different yaws and heights
};

struct SyntheticView {
  CameraIntrinsics intrinsics;
  Eigen::Matrix4d world_from_cam = Eigen::Matrix4d::Identity();
  Raster<float> depth_m;    // exact z-depth, 0 = nothing hit
  Raster<int16_t> surface;  // -1 nothing, 0 floor, 1 + 6 * box + face (face 5 = top)
  LabelSet labels;          // ground truth: suction, finger, finger_angles
};

// Camera at `eye_in_world` looking at `target_in_world` (world z up), rolled by `roll_rad`
// about its optical axis.
Eigen::Matrix4d LookAt(const Eigen::Vector3d& eye_in_world, const Eigen::Vector3d& target_in_world,
                       double roll_rad = 0.0);

// Kinect-like 640 x 480, f = 525 px.
CameraIntrinsics SyntheticIntrinsics(int width = 640, int height = 480);

SyntheticView RenderSyntheticView(const SyntheticScene& scene, const CameraIntrinsics& intrinsics,
                                  const Eigen::Matrix4d& world_from_cam);

// Distance along the ray from `origin_in_world` in direction `dir_in_world` (unit) to the
// first surface; infinity when nothing is hit. `surface` receives the id.
double RaycastSynthetic(const SyntheticScene& scene, const Eigen::Vector3d& origin_in_world,
                        const Eigen::Vector3d& dir_in_world, int* surface);

}  // namespace bingrasp
