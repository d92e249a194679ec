#include "gen/camera_sampler.h"

#include <Eigen/Geometry>
#include <cmath>
#include <string>

#include "formats/error.h"
#include "formats/options.h"
#include "formats/random.h"

namespace bingrasp {
namespace {
constexpr double kDegToRad = M_PI / 180.0;
}

void CameraOptions::Declare(OptionTable* t) {
  t->Add("views", &views, "views per scene (the paper: 8)").Range(1, 1000);
  t->Add("width_px", &width_px, "image width").Range(16, 8192);
  t->Add("height_px", &height_px, "image height").Range(16, 8192);
  t->Add("fx_px", &fx_px, "focal length (L515 colour stream at 640x480: ~615)").Above(0);
  t->Add("fy_px", &fy_px, "focal length").Above(0);
  t->Add("cx_px", &cx_px, "principal point (default: the image centre)");
  t->Add("cy_px", &cy_px, "principal point (default: the image centre)");
  t->Add("focal_jitter", &focal_jitter, "fx, fy scaled by 1 + U(-j, j) per view").Range(0.0, 0.5);
  t->Add("principal_jitter_px", &principal_jitter_px, "cx, cy shifted by U(-j, j) per view")
      .Range(0.0, 100.0);
  t->AddRange("distance_m", &distance_min_m, &distance_max_m,
              "camera to its look-at point on the bin floor")
      .Range(0.05, 10.0);
  t->Add("tilt_max_deg", &tilt_max_deg, "optical axis from straight down (uniform on the cap)")
      .Range(0.0, 80.0);
  t->Add("look_at_jitter_m", &look_at_jitter_m, "look-at point: floor centre + U(-j, j) in x, y")
      .Range(0.0, 1.0);
  t->AddRange("roll_deg", &roll_min_deg, &roll_max_deg, "roll about the optical axis")
      .Range(-360.0, 360.0);
  // The principal point follows the image size unless given.
  t->AfterRead([this](const ConfigMap& c) {
    if (!c.Has("cx_px")) cx_px = (width_px - 1) / 2.0;
    if (!c.Has("cy_px")) cy_px = (height_px - 1) / 2.0;
  });
}

CameraOptions CameraOptions::FromConfig(const ConfigMap& c) {
  return ReadOptions<CameraOptions>(c);
}
void CameraOptions::Write(ConfigWriter* w) const { WriteOptions(*this, w); }
void CameraOptions::Check() const { CheckOptions(*this, "camera"); }

Eigen::Matrix4d LookAt(const Eigen::Vector3d& eye_in_world, const Eigen::Vector3d& target_in_world,
                       double roll_rad) {
  const Eigen::Vector3d z = (target_in_world - eye_in_world).normalized();
  // Camera x along world x made perpendicular to the axis (world y if x is the axis).
  Eigen::Vector3d ref = Eigen::Vector3d::UnitX();
  if (std::abs(z.dot(ref)) > 0.99) ref = Eigen::Vector3d::UnitY();
  Eigen::Vector3d x = (ref - ref.dot(z) * z).normalized();
  Eigen::Vector3d y = z.cross(x);
  const double c = std::cos(roll_rad), s = std::sin(roll_rad);
  const Eigen::Vector3d xr = c * x + s * y, yr = -s * x + c * y;
  Eigen::Matrix4d world_from_cam = Eigen::Matrix4d::Identity();
  world_from_cam.block<3, 1>(0, 0) = xr;
  world_from_cam.block<3, 1>(0, 1) = yr;
  world_from_cam.block<3, 1>(0, 2) = z;
  world_from_cam.block<3, 1>(0, 3) = eye_in_world;
  return world_from_cam;
}

std::vector<ViewPose> SampleViews(const CameraOptions& o, const BinRecord& bin, uint64_t seed,
                                  int64_t scene_index) {
  o.Check();
  std::vector<ViewPose> views;
  for (int k = 0; k < o.views; ++k) {
    RandomStream rng(seed, scene_index, "camera.view." + std::to_string(k));
    ViewPose view;
    CameraIntrinsics& in = view.intrinsics;
    in.width = o.width_px;
    in.height = o.height_px;
    const double focal_scale = 1.0 + rng.Uniform(-o.focal_jitter, o.focal_jitter);
    in.K = Eigen::Matrix3d::Identity();
    in.K(0, 0) = o.fx_px * focal_scale;
    in.K(1, 1) = o.fy_px * focal_scale;
    in.K(0, 2) = o.cx_px + rng.Uniform(-o.principal_jitter_px, o.principal_jitter_px);
    in.K(1, 2) = o.cy_px + rng.Uniform(-o.principal_jitter_px, o.principal_jitter_px);
    // Look-at point on the bin floor, camera on a spherical cap above it (uniform in solid
    // angle up to the tilt limit), so tilts are not crowded at the pole or the rim.
    const Eigen::Vector3d target_in_bin(rng.Uniform(-o.look_at_jitter_m, o.look_at_jitter_m),
                                        rng.Uniform(-o.look_at_jitter_m, o.look_at_jitter_m), 0.0);
    const double cos_tilt = 1.0 - rng.Uniform01() * (1.0 - std::cos(o.tilt_max_deg * kDegToRad));
    const double sin_tilt = std::sqrt(std::max(0.0, 1.0 - cos_tilt * cos_tilt));
    const double azimuth = rng.Uniform(0.0, 2.0 * M_PI);
    const double distance = rng.Uniform(o.distance_min_m, o.distance_max_m + 1e-12);
    const Eigen::Vector3d eye_in_bin =
        target_in_bin + distance * Eigen::Vector3d(sin_tilt * std::cos(azimuth),
                                                   sin_tilt * std::sin(azimuth), cos_tilt);
    const double roll = rng.Uniform(o.roll_min_deg, o.roll_max_deg + 1e-12) * kDegToRad;
    const Eigen::Vector3d eye = (bin.world_from_bin * eye_in_bin.homogeneous()).head<3>();
    const Eigen::Vector3d target = (bin.world_from_bin * target_in_bin.homogeneous()).head<3>();
    view.world_from_cam = LookAt(eye, target, roll);
    views.push_back(view);
  }
  return views;
}

}  // namespace bingrasp
