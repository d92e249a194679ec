// The one translation unit that includes PCL (its headers are slow to compile).
#include "reproject/icp.h"

#include <pcl/features/normal_3d.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <unordered_map>

#include "formats/config.h"
#include "formats/error.h"
#include "formats/options.h"

namespace bingrasp {

constexpr double kPi = 3.14159265358979323846;

namespace {

// Uniform hash grid for fixed-radius neighbour queries: every point within `cell` of a query
// lies in the 27 cells around it. (PCL's FLANN trees enter an OpenMP region per query, which
// costs more than the search itself on a loaded machine.)
class PointGrid {
 public:
  void Build(const std::vector<Eigen::Vector3f>* pts, float cell) {
    pts_ = pts;
    cell_ = cell;
    inv_ = 1.0f / cell;
    order_.resize(pts->size());
    std::vector<std::pair<int64_t, int>> keyed(pts->size());
    for (size_t i = 0; i < pts->size(); ++i) keyed[i] = {Key((*pts)[i]), static_cast<int>(i)};
    std::sort(keyed.begin(), keyed.end());
    cells_.clear();
    cells_.reserve(keyed.size());
    for (size_t a = 0; a < keyed.size();) {
      size_t b = a;
      while (b < keyed.size() && keyed[b].first == keyed[a].first) ++b;
      cells_[keyed[a].first] = {static_cast<int>(a), static_cast<int>(b)};
      a = b;
    }
    for (size_t i = 0; i < keyed.size(); ++i) order_[i] = keyed[i].second;
  }
  float cell() const { return cell_; }
  // Calls f(index, squared distance) for every point within `cell` of p (and some farther).
  template <typename F>
  void ForNear(const Eigen::Vector3f& p, F&& f) const {
    const int64_t x = Coord(p.x()), y = Coord(p.y()), z = Coord(p.z());
    for (int64_t dx = -1; dx <= 1; ++dx) {
      for (int64_t dy = -1; dy <= 1; ++dy) {
        for (int64_t dz = -1; dz <= 1; ++dz) {
          const auto it = cells_.find(Pack(x + dx, y + dy, z + dz));
          if (it == cells_.end()) continue;
          for (int k = it->second.first; k < it->second.second; ++k) {
            const int i = order_[k];
            f(i, ((*pts_)[i] - p).squaredNorm());
          }
        }
      }
    }
  }
  int Nearest(const Eigen::Vector3f& p, float max_sq, float* best_sq) const {
    int best = -1;
    float bsq = max_sq;
    ForNear(p, [&](int i, float sq) {
      if (sq <= bsq) best = i, bsq = sq;
    });
    *best_sq = bsq;
    return best;
  }

 private:
  int64_t Coord(float v) const { return static_cast<int64_t>(std::floor(v * inv_)); }
  static int64_t Pack(int64_t x, int64_t y, int64_t z) {
    return ((x + (1 << 20)) << 42) | ((y + (1 << 20)) << 21) | (z + (1 << 20));
  }
  int64_t Key(const Eigen::Vector3f& p) const {
    return Pack(Coord(p.x()), Coord(p.y()), Coord(p.z()));
  }
  const std::vector<Eigen::Vector3f>* pts_ = nullptr;
  float cell_ = 1, inv_ = 1;
  std::unordered_map<int64_t, std::pair<int, int>> cells_;
  std::vector<int> order_;
};

}  // namespace

struct IcpCloud::Impl {
  struct Level {
    double voxel_m = 0;
    std::vector<Eigen::Vector3f> p, n;
    PointGrid grid;  // cell = the level's max correspondence distance
  };
  std::vector<Level> levels;  // options.voxel_sizes_m order (coarse first)
  int valid_pixels = 0;
  double finest_voxel_m = 0;
};

namespace {

using Cloud = pcl::PointCloud<pcl::PointXYZ>;

// Every pixel with depth, back-projected (metres, camera frame).
Cloud::Ptr PixelCloud(const DepthView& view, double max_depth_m, int* valid) {
  const Raster<float>& d = *view.depth_m;
  const std::vector<Eigen::Vector2f> rays = PixelRays(view.intrinsics);
  Cloud::Ptr cloud(new Cloud);
  cloud->reserve(d.data.size());
  for (size_t i = 0; i < d.data.size(); ++i) {
    const float z = d.data[i];
    if (!(z > 0) || !std::isfinite(z) || (max_depth_m > 0 && z > max_depth_m)) continue;
    cloud->push_back(pcl::PointXYZ(rays[i].x() * z, rays[i].y() * z, z));
  }
  *valid = static_cast<int>(cloud->size());
  return cloud;
}

Cloud::Ptr Voxelise(const Cloud::Ptr& in, double voxel_m) {
  Cloud::Ptr out(new Cloud);
  if (in->empty()) return out;
  pcl::VoxelGrid<pcl::PointXYZ> grid;
  grid.setInputCloud(in);
  grid.setLeafSize(static_cast<float>(voxel_m), static_cast<float>(voxel_m),
                   static_cast<float>(voxel_m));
  grid.filter(*out);
  return out;
}

// Twist (rotation w, translation v) -> rigid transform.
Eigen::Matrix4d ExpSe3(const Eigen::Matrix<double, 6, 1>& xi) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  const Eigen::Vector3d w = xi.head<3>();
  const double angle = w.norm();
  if (angle > 1e-12)
    m.topLeftCorner<3, 3>() = Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
  m.topRightCorner<3, 1>() = xi.tail<3>();
  return m;
}

struct LevelFit {
  int correspondences = 0;
  double sum_sq = 0;
  Eigen::Matrix<double, 6, 6> jtj = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> jtr = Eigen::Matrix<double, 6, 1>::Zero();
};

// Correspondences of `src` under `pose` in `dst` and the weighted point-to-plane normal
// equations (Cauchy weights of scale `sigma`; sigma 0 = unweighted).
LevelFit Associate(const IcpCloud::Impl::Level& dst, const IcpCloud::Impl::Level& src,
                   const Eigen::Matrix4d& pose, double max_dist, double sigma, size_t stride = 1) {
  LevelFit fit;
  const Eigen::Matrix3f r = pose.topLeftCorner<3, 3>().cast<float>();
  const Eigen::Vector3f t = pose.topRightCorner<3, 1>().cast<float>();
  const float max_sq = static_cast<float>(max_dist * max_dist);
  const float cos_normal = 0.5f;  // 60 deg
  for (size_t i = 0; i < src.p.size(); i += stride) {
    const Eigen::Vector3f p = r * src.p[i] + t;
    float sq = 0;
    const int k = dst.grid.Nearest(p, max_sq, &sq);
    if (k < 0) continue;
    const Eigen::Vector3f& n = dst.n[k];
    if (n.dot(r * src.n[i]) < cos_normal) continue;
    const double res = n.dot(p - dst.p[k]);
    ++fit.correspondences;
    fit.sum_sq += res * res;
    const double w = sigma > 0 ? 1.0 / (1.0 + (res * res) / (sigma * sigma)) : 1.0;
    Eigen::Matrix<double, 6, 1> j;
    j.head<3>() = p.cast<double>().cross(n.cast<double>());
    j.tail<3>() = n.cast<double>();
    fit.jtj.noalias() += w * j * j.transpose();
    fit.jtr.noalias() += w * res * j;
  }
  return fit;
}

}  // namespace

void IcpOptions::Declare(OptionTable* t) {
  t->Add("voxel_sizes_m", &voxel_sizes_m, "voxel sizes of the coarse-to-fine levels, largest first")
      .Range(1e-3, 1.0)
      .MinSize(1);
  t->Add("max_iterations", &max_iterations, "ICP iterations per level").Range(1, 1000);
  t->Add("correspondence_factor", &correspondence_factor,
         "max correspondence distance = factor x voxel size")
      .Range(0.1, 100.0);
  t->Add("normal_radius_m", &normal_radius_m,
         "normals: PCA of the finest level's points within this radius")
      .Range(1e-3, 1.0);
  t->Add("outlier_neighbours", &outlier_neighbours,
         "statistical outlier removal: neighbours per point")
      .Range(1, 100);
  t->Add("outlier_std_ratio", &outlier_std_ratio,
         "... drop points beyond mean + this x std of the neighbour distance; 0 = off")
      .Range(0.0, 100.0);
  t->Add("max_points", &max_points, "a level with more points is re-voxelised coarser")
      .Range(100, 1e8);
  t->Add("max_iteration_points", &max_iteration_points, "points per Gauss-Newton iteration at most")
      .Range(10, 1e8);
  t->Add("max_correction_m", &max_correction_m,
         "larger translation corrections are rejected (the given pose is kept)")
      .Above(0.0);
  t->Add("max_correction_deg", &max_correction_deg, "idem, rotation").Above(0.0);
  t->Add("min_points", &min_points, "fewer points on a level: ICP is not attempted").Range(3, 1e8);
  t->Add("max_depth_m", &max_depth_m, "points farther are dropped; 0 = keep all").Range(0, 1e3);
}

IcpOptions IcpOptions::FromConfig(const ConfigMap& c) { return ReadOptions<IcpOptions>(c); }
void IcpOptions::Write(ConfigWriter* w) const { WriteOptions(*this, w); }
void IcpOptions::Check() const { CheckOptions(*this, "icp"); }
namespace {

std::vector<Eigen::Vector3f> ToVectors(const Cloud& c) {
  std::vector<Eigen::Vector3f> v(c.size());
  for (size_t i = 0; i < c.size(); ++i) v[i] = {c[i].x, c[i].y, c[i].z};
  return v;
}

// Statistical outlier removal (as PCL's StatisticalOutlierRemoval): a point whose mean
// distance to its k nearest neighbours exceeds the cloud's mean of that by more than `ratio`
// standard deviations is dropped. Neighbours are searched within 3 voxels; a point with
// fewer than k there counts them at 3 voxels (isolated points are the outliers we want).
std::vector<Eigen::Vector3f> RemoveOutliers(const std::vector<Eigen::Vector3f>& pts, int k,
                                            double ratio, double voxel) {
  if (ratio <= 0 || static_cast<int>(pts.size()) <= k) return pts;
  PointGrid grid;
  grid.Build(&pts, static_cast<float>(3 * voxel));
  const float far = static_cast<float>(3 * voxel);
  std::vector<double> mean(pts.size());
  std::vector<float> d;
  for (size_t i = 0; i < pts.size(); ++i) {
    d.clear();
    grid.ForNear(pts[i], [&](int j, float sq) {
      if (j != static_cast<int>(i) && sq <= far * far) d.push_back(std::sqrt(sq));
    });
    while (static_cast<int>(d.size()) < k) d.push_back(far);
    std::partial_sort(d.begin(), d.begin() + k, d.end());
    double s = 0;
    for (int q = 0; q < k; ++q) s += d[q];
    mean[i] = s / k;
  }
  double m = 0, m2 = 0;
  for (double x : mean) m += x, m2 += x * x;
  m /= mean.size();
  const double sd = std::sqrt(std::max(0.0, m2 / mean.size() - m * m));
  const double limit = m + ratio * sd;
  std::vector<Eigen::Vector3f> kept;
  kept.reserve(pts.size());
  for (size_t i = 0; i < pts.size(); ++i) {
    if (mean[i] <= limit) kept.push_back(pts[i]);
  }
  return kept;
}

}  // namespace

IcpCloud::IcpCloud(const DepthView& view, const IcpOptions& options) : impl_(new Impl) {
  const Cloud::Ptr pixels = PixelCloud(view, options.max_depth_m, &impl_->valid_pixels);
  const double finest =
      *std::min_element(options.voxel_sizes_m.begin(), options.voxel_sizes_m.end());
  double fine_voxel = finest;
  Cloud::Ptr fine = Voxelise(pixels, fine_voxel);
  if (static_cast<int>(fine->size()) > options.max_points) {
    fine_voxel *= std::sqrt(double(fine->size()) / options.max_points);
    fine = Voxelise(pixels, fine_voxel);
  }
  impl_->finest_voxel_m = fine_voxel;
  const std::vector<Eigen::Vector3f> surface_pts = RemoveOutliers(
      ToVectors(*fine), options.outlier_neighbours, options.outlier_std_ratio, fine_voxel);
  impl_->levels.reserve(options.voxel_sizes_m.size());  // levels never move once placed
  Cloud::Ptr surface(new Cloud);
  for (const Eigen::Vector3f& p : surface_pts)
    surface->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  for (double voxel : options.voxel_sizes_m) {
    Impl::Level level;
    level.voxel_m = std::max(voxel, fine_voxel);
    if (!impl_->levels.empty() && impl_->levels.back().voxel_m == level.voxel_m) {
      // Coarsened onto the previous level: the same points (RefinePose skips it).
      level.p = impl_->levels.back().p;
      level.n = impl_->levels.back().n;
      impl_->levels.push_back(std::move(level));
      Impl::Level& placed = impl_->levels.back();
      placed.grid.Build(&placed.p,
                        static_cast<float>(options.correspondence_factor * placed.voxel_m));
      continue;
    }
    const Cloud::Ptr pts = voxel <= fine_voxel ? surface : Voxelise(surface, voxel);
    // Normals: PCL's PCA plane fit (computePointNormal) of the surface points within the
    // radius, oriented towards the camera.
    const double radius = std::max(options.normal_radius_m, level.voxel_m);
    PointGrid grid;
    grid.Build(&surface_pts, static_cast<float>(radius));
    const float r2 = static_cast<float>(radius * radius);
    pcl::Indices near;
    for (size_t i = 0; i < pts->size(); ++i) {
      const Eigen::Vector3f p((*pts)[i].x, (*pts)[i].y, (*pts)[i].z);
      near.clear();
      grid.ForNear(p, [&](int j, float sq) {
        if (sq <= r2) near.push_back(j);
      });
      if (near.size() < 5) continue;
      Eigen::Vector4f plane;
      float curvature = 0;
      if (!pcl::computePointNormal(*surface, near, plane, curvature)) continue;
      Eigen::Vector3f n = plane.head<3>();
      if (!n.allFinite() || !(n.squaredNorm() > 0.5f)) continue;
      if (n.dot(p) > 0) n = -n;
      level.p.push_back(p);
      level.n.push_back(n.normalized());
    }
    impl_->levels.push_back(std::move(level));
    // The grid points into the level's own vector: build it where the level lives.
    Impl::Level& placed = impl_->levels.back();
    placed.grid.Build(&placed.p,
                      static_cast<float>(options.correspondence_factor * placed.voxel_m));
  }
}

IcpCloud::~IcpCloud() = default;
IcpCloud::IcpCloud(IcpCloud&&) noexcept = default;
IcpCloud& IcpCloud::operator=(IcpCloud&&) noexcept = default;
size_t IcpCloud::levels() const { return impl_->levels.size(); }
int IcpCloud::points(size_t level) const { return static_cast<int>(impl_->levels[level].p.size()); }
int IcpCloud::valid_pixels() const { return impl_->valid_pixels; }
double IcpCloud::voxel_m(size_t level) const { return impl_->levels[level].voxel_m; }
void IcpCloud::LevelPoints(size_t level, std::vector<Eigen::Vector3f>* points,
                           std::vector<Eigen::Vector3f>* normals) const {
  *points = impl_->levels[level].p;
  *normals = impl_->levels[level].n;
}

double RotationDeg(const Eigen::Matrix4d& m) {
  const double c = std::clamp((m.topLeftCorner<3, 3>().trace() - 1) / 2, -1.0, 1.0);
  return std::acos(c) * 180 / kPi;
}

IcpResult RefinePose(const IcpCloud& labelled, const IcpCloud& target,
                     const Eigen::Matrix4d& initial, const IcpOptions& options) {
  IcpResult res;
  res.labelled_from_target = initial;
  res.refined = initial;
  res.attempted = true;
  const auto& ll = labelled.impl().levels;
  const auto& tl = target.impl().levels;
  if (ll.size() != tl.size() || ll.empty()) {
    res.message = "clouds prepared with different options";
    return res;
  }
  Eigen::Matrix4d pose = initial;
  for (size_t k = 0; k < ll.size(); ++k) {
    const double voxel = ll[k].voxel_m;
    if (k > 0 && ll[k].voxel_m == ll[k - 1].voxel_m && tl[k].voxel_m == tl[k - 1].voxel_m) continue;
    if (static_cast<int>(ll[k].p.size()) < options.min_points ||
        static_cast<int>(tl[k].p.size()) < options.min_points) {
      char buf[160];
      std::snprintf(buf, sizeof buf,
                    "too few points at voxel %.3f m (%zu labelled, %zu target; min_points %d)",
                    voxel, ll[k].p.size(), tl[k].p.size(), options.min_points);
      res.message = buf;
      return res;
    }
    const double max_dist = options.correspondence_factor * voxel;
    const size_t stride =
        (tl[k].p.size() + options.max_iteration_points - 1) / options.max_iteration_points;
    for (int it = 0; it < options.max_iterations; ++it) {
      const LevelFit fit =
          Associate(ll[k], tl[k], pose, max_dist, voxel, std::max<size_t>(1, stride));
      if (fit.correspondences < 6) {
        res.message =
            "ICP found fewer than 6 correspondences at voxel " + std::to_string(voxel) + " m";
        return res;
      }
      // Levenberg damping keeps directions the scene does not constrain (a plane's in-plane
      // shift) from wandering on noise.
      Eigen::Matrix<double, 6, 6> a = fit.jtj;
      a.diagonal().array() += 1e-6 * fit.jtj.trace() / 6 + 1e-12;
      const Eigen::Matrix<double, 6, 1> xi = a.ldlt().solve(-fit.jtr);
      if (!xi.allFinite()) {
        res.message = "ICP diverged (non-finite update)";
        return res;
      }
      pose = ExpSe3(xi) * pose;
      if (xi.head<3>().norm() < 1e-5 && xi.tail<3>().norm() < 1e-5) break;  // 0.6 mdeg, 10 um
    }
  }
  // Re-orthonormalise, then measure the final fit on the finest level (unweighted).
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(pose.topLeftCorner<3, 3>(),
                                        Eigen::ComputeFullU | Eigen::ComputeFullV);
  pose.topLeftCorner<3, 3>() = svd.matrixU() * svd.matrixV().transpose();
  const size_t fine =
      std::min_element(ll.begin(), ll.end(),
                       [](const auto& a, const auto& b) { return a.voxel_m < b.voxel_m; }) -
      ll.begin();
  const LevelFit final_fit =
      Associate(ll[fine], tl[fine], pose, options.correspondence_factor * ll[fine].voxel_m, 0);
  res.converged = true;
  res.refined = pose;
  res.points = static_cast<int>(tl[fine].p.size());
  res.labelled_points = static_cast<int>(ll[fine].p.size());
  res.finest_voxel_m = ll[fine].voxel_m;
  {
    const size_t stride =
        (tl[fine].p.size() + options.max_iteration_points - 1) / options.max_iteration_points;
    res.points_used =
        static_cast<int>((tl[fine].p.size() + stride - 1) / std::max<size_t>(1, stride));
  }
  res.correspondences = final_fit.correspondences;
  res.inlier_share = res.points ? double(res.correspondences) / res.points : 0.0;
  res.rms_m = res.correspondences ? std::sqrt(final_fit.sum_sq / res.correspondences) : 0.0;
  res.information = final_fit.jtj;
  const Eigen::Matrix4d correction = InverseRigid(initial) * pose;
  res.correction_m = correction.topRightCorner<3, 1>().norm();
  res.correction_deg = RotationDeg(correction);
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
  res.labelled_from_target = pose;
  return res;
}

IcpResult RefinePose(const DepthView& labelled, const DepthView& target,
                     const Eigen::Matrix4d& initial, const IcpOptions& options) {
  return RefinePose(IcpCloud(labelled, options), IcpCloud(target, options), initial, options);
}

}  // namespace bingrasp
