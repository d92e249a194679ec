// Camera views of a scene, sampled like a wrist camera above the bin looking roughly down
// (the paper's L515 on the robot's wrist; 8 views per scene).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "formats/camera.h"
#include "formats/config.h"
#include "formats/scene.h"

namespace bingrasp {

class OptionTable;

// Config section `camera:`.
struct CameraOptions {
  int views = 8;                     // views per scene
  int width_px = 640;                // image width, pixels
  int height_px = 480;               // image height, pixels
  double fx_px = 615.0;              // focal length, pixels (L515 colour stream at 640x480: ~615)
  double fy_px = 615.0;              // focal length, pixels
  double cx_px = 319.5;              // principal point, pixels (image centre by default)
  double cy_px = 239.5;              // principal point, pixels
  double focal_jitter = 0.0;         // relative: fx, fy scaled by 1 + U(-j, j)
  double principal_jitter_px = 0.0;  // cx, cy shifted by U(-j, j) pixels
  double distance_min_m = 0.45;      // camera to look-at point on the bin floor, metres
  double distance_max_m = 0.75;
  double tilt_max_deg = 20.0;      // optical axis from straight down, degrees
  double look_at_jitter_m = 0.05;  // look-at point: bin floor centre + U(-j, j) in x, y
  double roll_min_deg = -180.0;    // roll about the optical axis, degrees
  double roll_max_deg = 180.0;

  void Declare(OptionTable* table);  // the one declaration of every key
  static CameraOptions FromConfig(const ConfigMap& config);
  void Write(ConfigWriter* writer) const;
  void Check() const;  // throws InputError naming the key
};

// One camera of one view: RGB and depth share it (registered).
struct ViewPose {
  CameraIntrinsics intrinsics;                                   // no distortion (pinhole)
  Eigen::Matrix4d world_from_cam = Eigen::Matrix4d::Identity();  // OpenCV camera frame
};

// options.views poses. View k draws from RandomStream(seed, scene_index, "camera.view.<k>"),
// so view k does not change when the number of views does.
std::vector<ViewPose> SampleViews(const CameraOptions& options, const BinRecord& bin, uint64_t seed,
                                  int64_t scene_index);

// world_from_cam of a camera at `eye_in_world` looking at `target_in_world`, rolled by
// roll_rad about its optical axis (roll 0: camera x along world x projected).
Eigen::Matrix4d LookAt(const Eigen::Vector3d& eye_in_world, const Eigen::Vector3d& target_in_world,
                       double roll_rad);

}  // namespace bingrasp
