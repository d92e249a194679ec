// The one translation unit that includes PCL (its headers are slow to compile).
#include "reproject/icp.h"

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/icp.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numeric>

#include "formats/config.h"
#include "formats/error.h"
#include "formats/options.h"

namespace bingrasp {

namespace {

constexpr double kPi = 3.14159265358979323846;

struct OrientedPoint {
  Eigen::Vector3f p;
  Eigen::Vector3f n;
};

// Points with normals from the depth grid, sampled every `stride` pixels; normals from the
// neighbours about 1.2 cm away (a wide base keeps depth quantisation from tilting them, which
// biases point-to-plane ICP), skipped across depth edges.
std::vector<OrientedPoint> GridCloud(const DepthView& view, int stride, double max_depth_m) {
  const Raster<float>& d = *view.depth_m;
  const std::vector<Eigen::Vector2f> rays = PixelRays(view.intrinsics);
  auto point = [&](int u, int v) -> Eigen::Vector3f {
    const float z = d.at(u, v);
    const Eigen::Vector2f& r = rays[static_cast<size_t>(v) * d.width + u];
    return {r.x() * z, r.y() * z, z};
  };
  std::vector<OrientedPoint> cloud;
  const double f = view.intrinsics.fx();
  for (int v = stride; v < d.height; v += stride) {
    for (int u = stride; u < d.width; u += stride) {
      const float z = d.at(u, v);
      if (!(z > 0) || (max_depth_m > 0 && z > max_depth_m)) continue;
      const int s = std::clamp(static_cast<int>(std::lround(0.012 * f / z)), 2, 8);
      if (u < s || v < s || u + s >= d.width || v + s >= d.height) continue;
      const float zr = d.at(u + s, v), zl = d.at(u - s, v), zd = d.at(u, v + s),
                  zu = d.at(u, v - s);
      // Neighbours on the same surface: within 5 % of the depth.
      const float lim = 0.05f * z;
      if (!(zr > 0 && zl > 0 && zd > 0 && zu > 0) || std::abs(zr - z) > lim ||
          std::abs(zl - z) > lim || std::abs(zd - z) > lim || std::abs(zu - z) > lim) {
        continue;
      }
      Eigen::Vector3f n =
          (point(u + s, v) - point(u - s, v)).cross(point(u, v + s) - point(u, v - s));
      const float len = n.norm();
      if (!(len > 0)) continue;
      n /= len;
      const Eigen::Vector3f p = point(u, v);
      if (n.dot(p) > 0) n = -n;
      cloud.push_back({p, n});
    }
  }
  return cloud;
}

// Voxel-grid average (deterministic: voxels in key order).
std::vector<OrientedPoint> VoxelDownsample(const std::vector<OrientedPoint>& in, double voxel_m) {
  std::vector<std::pair<int64_t, uint32_t>> keys(in.size());
  const double inv = 1.0 / voxel_m;
  for (size_t i = 0; i < in.size(); ++i) {
    const int64_t x = static_cast<int64_t>(std::floor(in[i].p.x() * inv)) + (1 << 20);
    const int64_t y = static_cast<int64_t>(std::floor(in[i].p.y() * inv)) + (1 << 20);
    const int64_t z = static_cast<int64_t>(std::floor(in[i].p.z() * inv)) + (1 << 20);
    keys[i] = {(x << 42) | (y << 21) | z, static_cast<uint32_t>(i)};
  }
  std::sort(keys.begin(), keys.end());
  std::vector<OrientedPoint> out;
  for (size_t a = 0; a < keys.size();) {
    size_t b = a;
    Eigen::Vector3d p = Eigen::Vector3d::Zero(), n = Eigen::Vector3d::Zero();
    for (; b < keys.size() && keys[b].first == keys[a].first; ++b) {
      p += in[keys[b].second].p.cast<double>();
      n += in[keys[b].second].n.cast<double>();
    }
    const double len = n.norm();
    if (len > 1e-6) out.push_back({(p / double(b - a)).cast<float>(), (n / len).cast<float>()});
    a = b;
  }
  return out;
}

pcl::PointCloud<pcl::PointNormal>::Ptr ToPcl(const std::vector<OrientedPoint>& pts) {
  pcl::PointCloud<pcl::PointNormal>::Ptr cloud(new pcl::PointCloud<pcl::PointNormal>);
  cloud->reserve(pts.size());
  for (const OrientedPoint& q : pts) {
    pcl::PointNormal pn;
    pn.x = q.p.x();
    pn.y = q.p.y();
    pn.z = q.p.z();
    pn.normal_x = q.n.x();
    pn.normal_y = q.n.y();
    pn.normal_z = q.n.z();
    pn.curvature = 0;
    cloud->push_back(pn);
  }
  return cloud;
}

}  // namespace

void IcpOptions::Declare(OptionTable* t) {
  t->Add("voxel_sizes_m", &voxel_sizes_m, "voxel sizes of the coarse-to-fine levels, largest first")
      .Range(1e-4, 1.0)
      .MinSize(1);
  t->Add("max_iterations", &max_iterations, "ICP iterations per level").Range(1, 1000);
  t->Add("correspondence_factor", &correspondence_factor,
         "max correspondence distance = factor x voxel size")
      .Above(0.0);
  t->Add("max_correction_m", &max_correction_m,
         "larger translation corrections are rejected (the given pose is kept)")
      .Above(0.0);
  t->Add("max_correction_deg", &max_correction_deg, "idem, rotation").Above(0.0);
  t->Add("min_points", &min_points, "fewer points on a level: ICP is not attempted").Range(0, 1e9);
  t->Add("max_depth_m", &max_depth_m, "points farther are dropped; 0 = keep all").Range(0, 1e3);
}

IcpOptions IcpOptions::FromConfig(const ConfigMap& c) { return ReadOptions<IcpOptions>(c); }
void IcpOptions::Write(ConfigWriter* w) const { WriteOptions(*this, w); }
void IcpOptions::Check() const { CheckOptions(*this, "icp"); }

IcpResult RefinePose(const DepthView& labelled, const DepthView& target,
                     const Eigen::Matrix4d& initial, const IcpOptions& options) {
  IcpResult res;
  res.labelled_from_target = initial;
  const std::vector<OrientedPoint> l_full = GridCloud(labelled, 3, options.max_depth_m);
  const std::vector<OrientedPoint> t_full = GridCloud(target, 3, options.max_depth_m);
  Eigen::Matrix4f guess = initial.cast<float>();
  res.attempted = true;
  res.converged = true;
  for (double voxel : options.voxel_sizes_m) {
    const std::vector<OrientedPoint> l_pts = VoxelDownsample(l_full, voxel);
    const std::vector<OrientedPoint> t_pts = VoxelDownsample(t_full, voxel);
    if (static_cast<int>(l_pts.size()) < options.min_points ||
        static_cast<int>(t_pts.size()) < options.min_points) {
      res.message = "too few points at voxel " + std::to_string(voxel) + " m";
      res.converged = false;
      break;
    }
    pcl::IterativeClosestPointWithNormals<pcl::PointNormal, pcl::PointNormal> icp;
    icp.setInputSource(ToPcl(t_pts));
    icp.setInputTarget(ToPcl(l_pts));
    icp.setMaxCorrespondenceDistance(options.correspondence_factor * voxel);
    icp.setMaximumIterations(options.max_iterations);
    icp.setTransformationEpsilon(1e-9);
    icp.setEuclideanFitnessEpsilon(1e-12);
    pcl::PointCloud<pcl::PointNormal> aligned;
    icp.align(aligned, guess);
    if (!icp.hasConverged()) {
      res.converged = false;
      res.message = "ICP did not converge at voxel " + std::to_string(voxel) + " m";
      break;
    }
    guess = icp.getFinalTransformation();
    res.rms_m = std::sqrt(icp.getFitnessScore(options.correspondence_factor * voxel));
    res.points = static_cast<int>(t_pts.size());
  }
  if (!res.converged) {
    if (res.message.empty()) res.message = "ICP did not converge";
    return res;
  }
  Eigen::Matrix4d refined = guess.cast<double>();
  // Re-orthonormalise the float rotation.
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(refined.topLeftCorner<3, 3>(),
                                        Eigen::ComputeFullU | Eigen::ComputeFullV);
  refined.topLeftCorner<3, 3>() = svd.matrixU() * svd.matrixV().transpose();
  const Eigen::Matrix4d correction = InverseRigid(initial) * refined;
  res.correction_m = correction.topRightCorner<3, 1>().norm();
  const double c = std::clamp((correction.topLeftCorner<3, 3>().trace() - 1) / 2, -1.0, 1.0);
  res.correction_deg = std::acos(c) * 180 / kPi;
  if (res.correction_m > options.max_correction_m ||
      res.correction_deg > options.max_correction_deg) {
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  "correction %.1f mm / %.2f deg exceeds the bound %.1f mm / %.2f deg; given "
                  "pose kept",
                  res.correction_m * 1000, res.correction_deg, options.max_correction_m * 1000,
                  options.max_correction_deg);
    res.message = buf;
    return res;
  }
  res.accepted = true;
  res.labelled_from_target = refined;
  return res;
}

}  // namespace bingrasp
