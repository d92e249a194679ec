#include "formats/scene_validate.h"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <cmath>
#include <cstdio>

#include "formats/error.h"

namespace bingrasp {

namespace {

std::string ViewGroup(size_t i) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "/views/%03zu", i);
  return buf;
}

std::string Num(double v) {
  char buf[48];
  std::snprintf(buf, sizeof(buf), "%.9g", v);
  return buf;
}

class Checker {
 public:
  explicit Checker(const std::string& path) : path_(path) {}
  [[noreturn]] void Fail(const std::string& dataset, const std::string& what) const {
    throw InputError(path_ + ": " + dataset + ": " + what);
  }
  void Pose(const Eigen::Matrix4d& pose, const std::string& dataset) const {
    if (!pose.allFinite()) Fail(dataset, "has a NaN or infinite entry (expected a rigid pose)");
    if (!IsRigidPose(pose)) {
      Fail(dataset,
           "is not a rigid transform (expected an orthonormal rotation with "
           "determinant +1 and last row 0 0 0 1)");
    }
    // Ray casting runs in float: a translation near 1e38 m would become infinite there.
    if (pose.topRightCorner<3, 1>().cwiseAbs().maxCoeff() > 1e4) {
      Fail(dataset, "translates by more than 1e4 m");
    }
  }
  template <typename T>
  void Raster(const bingrasp::Raster<T>& r, const std::string& dataset, int width, int height,
              bool required) const {
    if (r.empty()) {
      if (required) Fail(dataset, "is missing (required in every view)");
      return;
    }
    if (r.width != width || r.height != height) {
      Fail(dataset, "is " + std::to_string(r.height) + "x" + std::to_string(r.width) +
                        " but the view is " + std::to_string(height) + "x" + std::to_string(width) +
                        " (H x W)");
    }
  }

 private:
  std::string path_;
};

void CheckIntrinsics(const Checker& c, const CameraIntrinsics& in, const std::string& g) {
  if (in.width < 1 || in.width > 65535 || in.height < 1 || in.height > 65535) {
    c.Fail(g, "size " + std::to_string(in.width) + "x" + std::to_string(in.height) +
                  " (attributes width, height) is outside 1..65535");
  }
  const Eigen::Matrix3d& K = in.K;
  if (!K.allFinite()) {
    c.Fail(g + "/K", "fx " + Num(K(0, 0)) + ", fy " + Num(K(1, 1)) + ", cx " + Num(K(0, 2)) +
                         ", cy " + Num(K(1, 2)) + ": has a NaN or infinite entry");
  }
  // Bounds keep every ray direction K^-1 [u v 1] finite and non-zero in float.
  constexpr double kMaxPx = 1e7;
  if (!(K(0, 0) >= 1e-3) || !(K(1, 1) >= 1e-3) || K(0, 0) > kMaxPx || K(1, 1) > kMaxPx) {
    c.Fail(g + "/K", "fx " + Num(K(0, 0)) + ", fy " + Num(K(1, 1)) +
                         " (expected focal lengths > 0 in pixels, within 0.001 .. 1e7)");
  }
  if (std::abs(K(0, 1)) > kMaxPx || std::abs(K(0, 2)) > kMaxPx || std::abs(K(1, 2)) > kMaxPx) {
    c.Fail(g + "/K", "skew or principal point beyond 1e7 pixels");
  }
  if (K(1, 0) != 0 || K(2, 0) != 0 || K(2, 1) != 0 || K(2, 2) != 1) {
    c.Fail(g + "/K", "is not an upper-triangular camera matrix with K[2] = (0 0 1)");
  }
  for (double d : in.distortion) {
    if (!std::isfinite(d)) c.Fail(g + "/distortion", "has a NaN or infinite coefficient");
  }
}

void CheckObjects(const Checker& c, const SceneRecord& s) {
  for (size_t i = 0; i < s.objects.size(); ++i) {
    const SceneObject& o = s.objects[i];
    const std::string row = "[" + std::to_string(i) + "] (" + o.name + ")";
    if (!std::isfinite(o.mass_kg) || o.mass_kg < 0)
      c.Fail("/objects/mass_kg" + row, Num(o.mass_kg) + " (expected a finite mass >= 0)");
    if (!std::isfinite(o.scale) || !(o.scale > 0) || o.scale > 1e3)
      c.Fail("/objects/scale" + row, Num(o.scale) + " (expected a scale > 0, at most 1000)");
    c.Pose(o.world_from_object, "/objects/world_from_object" + row);
  }
  const Eigen::Vector3d& inner = s.bin.inner_size_m;
  if (!inner.allFinite() || !(inner.minCoeff() > 0) || inner.maxCoeff() > 100) {
    c.Fail("/bin/inner_size", Num(inner.x()) + " " + Num(inner.y()) + " " + Num(inner.z()) +
                                  " (expected sizes > 0, at most 100 m)");
  }
  if (!std::isfinite(s.bin.wall_thickness_m) || s.bin.wall_thickness_m < 0 ||
      s.bin.wall_thickness_m > 10) {
    c.Fail("/bin/wall_thickness", Num(s.bin.wall_thickness_m) + " (expected 0 .. 10 m)");
  }
  c.Pose(s.bin.world_from_bin, "/bin/world_from_bin");
}

void CheckViewRasters(const Checker& c, const SceneRecord& s, const ViewRecord& v,
                      const std::string& g, bool geometry) {
  const int w = v.intrinsics.width, h = v.intrinsics.height;
  c.Raster(v.rgb, g + "/rgb", w, h, true);
  c.Raster(v.depth, g + "/depth", w, h, true);
  c.Raster(v.depth_gt, g + "/depth_gt", w, h, geometry);
  c.Raster(v.instance, g + "/instance", w, h, geometry);
  c.Raster(v.normals, g + "/normals", w, h, geometry);
  c.Raster(v.material, g + "/material", w, h, geometry);
  for (const auto& [name, r] : v.labels_u8) c.Raster(r, g + "/labels/" + name, w, h, false);
  for (const auto& [name, r] : v.labels_u16) c.Raster(r, g + "/labels/" + name, w, h, false);
  for (const auto& [name, r] : v.scores) c.Raster(r, g + "/scores/" + name, w, h, false);
  for (uint16_t id : v.instance.data) {
    if (id > s.objects.size()) {
      c.Fail(g + "/instance", "holds instance id " + std::to_string(id) + " but the scene has " +
                                  std::to_string(s.objects.size()) +
                                  " object(s) (ids 0..N, 0 = none)");
    }
  }
  for (uint8_t m : v.material.data) {
    if (m > 2 && m != kMaterialNone)
      c.Fail(g + "/material", "holds " + std::to_string(m) + " (expected 0, 1, 2 or 255)");
  }
}

}  // namespace

Eigen::Matrix4d NearestRigidPose(const Eigen::Matrix4d& pose) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(pose.topLeftCorner<3, 3>(),
                                        Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d r = svd.matrixU() * svd.matrixV().transpose();
  if (r.determinant() < 0) {
    Eigen::Matrix3d u = svd.matrixU();
    u.col(2) = -u.col(2);
    r = u * svd.matrixV().transpose();
  }
  Eigen::Matrix4d out = Eigen::Matrix4d::Identity();
  out.topLeftCorner<3, 3>() = r;
  out.topRightCorner<3, 1>() = pose.topRightCorner<3, 1>();
  return out;
}

bool IsRigidPose(const Eigen::Matrix4d& pose) {
  if (!pose.allFinite()) return false;
  if (pose(3, 0) != 0 || pose(3, 1) != 0 || pose(3, 2) != 0 || pose(3, 3) != 1) return false;
  const Eigen::Matrix3d R = pose.topLeftCorner<3, 3>();
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-5) return false;
  return R.determinant() > 0;
}

void ValidateSceneRecord(const SceneRecord& s, const std::string& path, bool images) {
  const Checker c(path);
  if (s.views.empty()) c.Fail("/views", "holds no views (expected at least one)");
  CheckObjects(c, s);
  // depth_gt, instance, normals, material: all views or none, and all when there are objects.
  bool geometry = !s.objects.empty();
  if (images) {
    for (const ViewRecord& v : s.views) geometry |= !v.depth_gt.empty() || !v.instance.empty();
  }
  for (size_t i = 0; i < s.views.size(); ++i) {
    const ViewRecord& v = s.views[i];
    const std::string g = ViewGroup(i);
    CheckIntrinsics(c, v.intrinsics, g);
    c.Pose(v.world_from_cam, g + "/world_from_cam");
    if (images) CheckViewRasters(c, s, v, g, geometry);
  }
}

}  // namespace bingrasp
