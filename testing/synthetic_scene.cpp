#include "testing/synthetic_scene.h"

#include <Eigen/Geometry>
#include <cmath>
#include <limits>

#include "formats/labels.h"

namespace bingrasp {

SyntheticScene SyntheticScene::Default() {
  SyntheticScene s;
  SyntheticBox a;
  a.centre_m = {-0.12, -0.06};
  a.size_m = {0.16, 0.07, 0.06};
  a.yaw_rad = 0.3;
  SyntheticBox b;
  b.centre_m = {0.10, -0.08};
  b.size_m = {0.09, 0.09, 0.12};
  b.yaw_rad = -0.5;
  b.finger_success = false;
  SyntheticBox c;
  c.centre_m = {0.02, 0.12};
  c.size_m = {0.2, 0.05, 0.04};
  c.yaw_rad = 1.1;
  SyntheticBox d;
  d.centre_m = {-0.15, 0.15};
  d.size_m = {0.06, 0.06, 0.09};
  d.yaw_rad = 0.0;
  s.boxes = {a, b, c, d};
  return s;
}

Eigen::Matrix4d LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, double roll_rad) {
  const Eigen::Vector3d z = (target - eye).normalized();
  Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ());
  if (x.norm() < 1e-9) x = Eigen::Vector3d::UnitX();
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.block<3, 1>(0, 0) = x;
  m.block<3, 1>(0, 1) = y;
  m.block<3, 1>(0, 2) = z;
  m.block<3, 1>(0, 3) = eye;
  Eigen::Matrix4d roll = Eigen::Matrix4d::Identity();
  roll.topLeftCorner<3, 3>() =
      Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return m * roll;
}

CameraIntrinsics SyntheticIntrinsics(int width, int height) {
  CameraIntrinsics in;
  in.width = width;
  in.height = height;
  const double f = 525.0 * width / 640.0;
  in.K << f, 0, (width - 1) / 2.0, 0, f, (height - 1) / 2.0, 0, 0, 1;
  return in;
}

double RaycastSynthetic(const SyntheticScene& scene, const Eigen::Vector3d& o,
                        const Eigen::Vector3d& d, int* surface) {
  double best = std::numeric_limits<double>::infinity();
  *surface = -1;
  if (d.z() < -1e-12) {
    const double t = -o.z() / d.z();
    const Eigen::Vector3d p = o + t * d;
    if (t > 0 && std::abs(p.x()) <= scene.floor_half_size_m &&
        std::abs(p.y()) <= scene.floor_half_size_m) {
      best = t;
      *surface = 0;
    }
  }
  for (size_t b = 0; b < scene.boxes.size(); ++b) {
    const SyntheticBox& box = scene.boxes[b];
    const double c = std::cos(box.yaw_rad), s = std::sin(box.yaw_rad);
    // Ray in the box frame (origin at the floor centre of the box, z up).
    const Eigen::Vector3d rel(o.x() - box.centre_m.x(), o.y() - box.centre_m.y(), o.z());
    const Eigen::Vector3d lo(c * rel.x() + s * rel.y(), -s * rel.x() + c * rel.y(), rel.z());
    const Eigen::Vector3d ld(c * d.x() + s * d.y(), -s * d.x() + c * d.y(), d.z());
    const Eigen::Vector3d mn(-box.size_m.x() / 2, -box.size_m.y() / 2, 0);
    const Eigen::Vector3d mx(box.size_m.x() / 2, box.size_m.y() / 2, box.size_m.z());
    double t_near = -std::numeric_limits<double>::infinity();
    double t_far = std::numeric_limits<double>::infinity();
    int face = -1;
    bool miss = false;
    for (int a = 0; a < 3 && !miss; ++a) {
      if (std::abs(ld[a]) < 1e-15) {
        if (lo[a] < mn[a] || lo[a] > mx[a]) miss = true;
        continue;
      }
      double t0 = (mn[a] - lo[a]) / ld[a], t1 = (mx[a] - lo[a]) / ld[a];
      int f0 = 2 * a, f1 = 2 * a + 1;  // -axis face, +axis face
      if (t0 > t1) {
        std::swap(t0, t1);
        std::swap(f0, f1);
      }
      if (t0 > t_near) {
        t_near = t0;
        face = f0;
      }
      t_far = std::min(t_far, t1);
    }
    if (miss || t_near > t_far || t_near <= 0 || face < 0) continue;
    if (t_near < best) {
      best = t_near;
      *surface = 1 + 6 * static_cast<int>(b) + face;
    }
  }
  return best;
}

SyntheticView RenderSyntheticView(const SyntheticScene& scene, const CameraIntrinsics& in,
                                  const Eigen::Matrix4d& world_from_cam) {
  SyntheticView v;
  v.intrinsics = in;
  v.world_from_cam = world_from_cam;
  const int w = in.width, h = in.height;
  v.depth_m = Raster<float>(w, h);
  v.surface = Raster<int16_t>(w, h, 1, -1);
  v.labels.suction = Raster<uint8_t>(w, h, 1, kLabelIgnore);
  v.labels.finger = Raster<uint8_t>(w, h, 1, kLabelIgnore);
  v.labels.finger_angles = Raster<uint16_t>(w, h, 1, 0);
  const Eigen::Matrix3d r = world_from_cam.topLeftCorner<3, 3>();
  const Eigen::Vector3d o = world_from_cam.topRightCorner<3, 1>();
  const Eigen::Matrix4d cam_from_world = world_from_cam.inverse();
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const Eigen::Vector3d ray_cam((x - in.cx()) / in.fx(), (y - in.cy()) / in.fy(), 1.0);
      const Eigen::Vector3d dir = r * ray_cam;
      const double len = dir.norm();
      int surface;
      const double t = RaycastSynthetic(scene, o, dir / len, &surface);
      if (surface < 0) continue;
      // t is along the unit ray; z-depth = t / |ray_cam| (ray_cam has z = 1).
      v.depth_m.at(x, y) = static_cast<float>(t / len);
      v.surface.at(x, y) = static_cast<int16_t>(surface);
      if (surface == 0) {
        v.labels.suction.at(x, y) = kLabelBackground;
        v.labels.finger.at(x, y) = kLabelBackground;
        continue;
      }
      const int b = (surface - 1) / 6, face = (surface - 1) % 6;
      const SyntheticBox& box = scene.boxes[b];
      v.labels.suction.at(x, y) = face == 5 ? kLabelSuccess : kLabelFailure;
      v.labels.finger.at(x, y) = box.finger_success ? kLabelSuccess : kLabelFailure;
      if (box.finger_success && face == 5) {
        const Eigen::Vector3d p_w = o + (t / len) * dir;
        const Eigen::Vector3d axis_w(-std::sin(box.yaw_rad), std::cos(box.yaw_rad), 0);
        const Eigen::Vector3d p0 = (cam_from_world * p_w.homogeneous()).head<3>();
        const Eigen::Vector3d p1 =
            (cam_from_world * (p_w + 0.005 * axis_w).homogeneous()).head<3>();
        const Eigen::Vector2d q0 = in.Project(p0), q1 = in.Project(p1);
        const double theta = std::atan2(q1.y() - q0.y(), q1.x() - q0.x());
        v.labels.finger_angles.at(x, y) = static_cast<uint16_t>(1u << AngleBinOfRad(theta));
      }
    }
  }
  return v;
}

}  // namespace bingrasp
