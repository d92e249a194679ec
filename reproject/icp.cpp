// The one translation unit that includes PCL (its headers are slow to compile).
#include "reproject/icp.h"

#include <pcl/features/normal_3d.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <ctime>

#include "formats/config.h"
#include "formats/error.h"
#include "formats/options.h"

namespace bingrasp {

constexpr double kPi = 3.14159265358979323846;

namespace {

double ThreadCpuMs() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

// Open-addressing table from a packed cell key to an int (a cell's run, a voxel's slot).
class CellTable {
 public:
  static constexpr int64_t kEmpty = INT64_MIN;
  void Reset(size_t expected) {
    size_t cap = 16;
    while (cap < 2 * expected) cap *= 2;
    keys_.assign(cap, kEmpty);
    values_.assign(cap, -1);
    mask_ = cap - 1;
    shift_ = 64;
    for (size_t c = cap; c > 1; c /= 2) --shift_;
    size_ = 0;
  }
  // The value of `key`, or -1.
  int Find(int64_t key) const {
    for (size_t s = Slot(key);; s = (s + 1) & mask_) {
      if (keys_[s] == key) return values_[s];
      if (keys_[s] == kEmpty) return -1;
    }
  }
  // The value of `key`, inserting `value` if absent (then *inserted = true).
  int FindOrInsert(int64_t key, int value, bool* inserted) {
    if (2 * (size_ + 1) > keys_.size()) Grow();
    for (size_t s = Slot(key);; s = (s + 1) & mask_) {
      if (keys_[s] == key) {
        *inserted = false;
        return values_[s];
      }
      if (keys_[s] == kEmpty) {
        keys_[s] = key;
        values_[s] = value;
        ++size_;
        *inserted = true;
        return value;
      }
    }
  }

 private:
  size_t Slot(int64_t key) const {
    return static_cast<size_t>((static_cast<uint64_t>(key) * 0x9E3779B97F4A7C15ull) >> shift_);
  }
  void Grow() {
    std::vector<int64_t> keys = std::move(keys_);
    std::vector<int> values = std::move(values_);
    Reset(keys.size());
    bool inserted = false;
    for (size_t i = 0; i < keys.size(); ++i) {
      if (keys[i] != kEmpty) FindOrInsert(keys[i], values[i], &inserted);
    }
  }
  std::vector<int64_t> keys_;
  std::vector<int> values_;
  size_t mask_ = 0, size_ = 0;
  int shift_ = 64;
};

int64_t CellCoord(float v, float inv) { return static_cast<int64_t>(std::floor(v * inv)); }
int64_t PackCell(int64_t x, int64_t y, int64_t z) {
  return ((x + (1 << 20)) << 42) | ((y + (1 << 20)) << 21) | (z + (1 << 20));
}

// Uniform grid for fixed-radius neighbour queries (radius <= cell): the points sorted by cell
// and a hash table from a cell to its run. A query visits its own cell, then only those of
// the 26 neighbouring cells nearer than the radius (or the best distance so far); with
// `exhaustive` it scans all 27 (the reference the pruning is checked and benchmarked
// against). (PCL's FLANN trees enter an OpenMP region per query, which costs more than the
// search itself on a loaded machine.)
class PointGrid {
 public:
  void Build(const std::vector<Eigen::Vector3f>& pts, float cell, bool exhaustive = false) {
    cell_ = cell;
    inv_ = 1.0f / cell;
    exhaustive_ = exhaustive;
    std::vector<std::pair<int64_t, int>> keyed(pts.size());
    for (size_t i = 0; i < pts.size(); ++i) {
      keyed[i] = {PackCell(CellCoord(pts[i].x(), inv_), CellCoord(pts[i].y(), inv_),
                           CellCoord(pts[i].z(), inv_)),
                  static_cast<int>(i)};
    }
    std::sort(keyed.begin(), keyed.end());
    sorted_.resize(pts.size());
    index_.resize(pts.size());
    runs_.clear();
    table_.Reset(pts.size() / 4 + 1);
    bool inserted = false;
    for (size_t a = 0; a < keyed.size();) {
      size_t b = a;
      while (b < keyed.size() && keyed[b].first == keyed[a].first) ++b;
      table_.FindOrInsert(keyed[a].first, static_cast<int>(runs_.size()), &inserted);
      runs_.push_back({static_cast<int>(a), static_cast<int>(b)});
      a = b;
    }
    for (size_t i = 0; i < keyed.size(); ++i) {
      index_[i] = keyed[i].second;
      sorted_[i] = pts[keyed[i].second];
    }
  }
  float cell() const { return cell_; }
  // Calls f(index, squared distance) for every point within sqrt(radius_sq) <= cell of p (and
  // some farther ones).
  template <typename F>
  void ForWithin(const Eigen::Vector3f& p, float radius_sq, F&& f) const {
    Visit(
        p, [&](float gap_sq) { return gap_sq <= radius_sq; }, f);
  }
  // The nearest point within sqrt(max_sq) <= cell of p (-1 if none) and its squared distance.
  int Nearest(const Eigen::Vector3f& p, float max_sq, float* best_sq) const {
    int best = -1;
    float bsq = max_sq;
    Visit(
        p, [&](float gap_sq) { return gap_sq <= bsq; },
        [&](int i, float sq) {
          if (sq <= bsq) best = i, bsq = sq;
        });
    *best_sq = bsq;
    return best;
  }
  // Calls scan(index, squared distance) for the points of p's cell, then of those of the 26
  // neighbouring cells (faces, edges, corners) for which keep(squared distance from p to the
  // cell) holds at the time.
  template <typename Keep, typename Scan>
  void Visit(const Eigen::Vector3f& p, Keep&& keep, Scan&& scan) const {
    static constexpr int8_t kOrder[27][3] = {
        {0, 0, 0},   {-1, 0, 0},  {1, 0, 0},   {0, -1, 0}, {0, 1, 0},   {0, 0, -1},   {0, 0, 1},
        {-1, -1, 0}, {-1, 1, 0},  {1, -1, 0},  {1, 1, 0},  {-1, 0, -1}, {-1, 0, 1},   {1, 0, -1},
        {1, 0, 1},   {0, -1, -1}, {0, -1, 1},  {0, 1, -1}, {0, 1, 1},   {-1, -1, -1}, {-1, -1, 1},
        {-1, 1, -1}, {-1, 1, 1},  {1, -1, -1}, {1, -1, 1}, {1, 1, -1},  {1, 1, 1}};
    const float s[3] = {p.x() * inv_, p.y() * inv_, p.z() * inv_};
    int64_t c[3];
    float gap_sq[3][3];  // [axis][offset + 1]: squared distance to that neighbour's slab
    for (int a = 0; a < 3; ++a) {
      c[a] = static_cast<int64_t>(std::floor(s[a]));
      const float f = s[a] - static_cast<float>(c[a]);
      gap_sq[a][0] = f * f * cell_ * cell_;
      gap_sq[a][1] = 0;
      gap_sq[a][2] = (1 - f) * (1 - f) * cell_ * cell_;
    }
    for (const auto& o : kOrder) {
      if (!exhaustive_ && !keep(gap_sq[0][o[0] + 1] + gap_sq[1][o[1] + 1] + gap_sq[2][o[2] + 1]))
        continue;
      const int run = table_.Find(PackCell(c[0] + o[0], c[1] + o[1], c[2] + o[2]));
      if (run < 0) continue;
      for (int k = runs_[run].first; k < runs_[run].second; ++k)
        scan(index_[k], (sorted_[k] - p).squaredNorm());
    }
  }

 private:
  float cell_ = 1, inv_ = 1;
  bool exhaustive_ = false;
  CellTable table_;
  std::vector<std::pair<int, int>> runs_;
  std::vector<Eigen::Vector3f> sorted_;  // points in cell order
  std::vector<int> index_;               // their indices in the input
};

// Centroid of the points in every voxel, as PCL's VoxelGrid computes it (voxels at integer
// multiples of `voxel`, output ordered by voxel index x fastest), by a radix sort of the
// points' voxel indices instead of PCL's comparison sort (a fraction of its cost on 300k
// pixels).
std::vector<Eigen::Vector3f> VoxelCentroids(const std::vector<Eigen::Vector3f>& pts, double voxel) {
  if (pts.empty()) return {};
  const float inv = static_cast<float>(1.0 / voxel);
  Eigen::Vector3f lo = pts[0], hi = pts[0];
  for (const Eigen::Vector3f& p : pts) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  int64_t base[3], size[3];
  for (int a = 0; a < 3; ++a) {
    base[a] = static_cast<int64_t>(std::floor(lo[a] * inv));
    size[a] = static_cast<int64_t>(std::floor(hi[a] * inv)) - base[a] + 1;
  }
  auto index = [&](const Eigen::Vector3f& p) {
    return static_cast<uint64_t>(static_cast<int64_t>(std::floor(p.x() * inv)) - base[0]) +
           static_cast<uint64_t>(size[0]) *
               (static_cast<uint64_t>(static_cast<int64_t>(std::floor(p.y() * inv)) - base[1]) +
                static_cast<uint64_t>(size[1]) *
                    static_cast<uint64_t>(static_cast<int64_t>(std::floor(p.z() * inv)) - base[2]));
  };
  // (voxel index, point) pairs sorted by index: LSD radix sort, 16 bits a pass, only as
  // many passes as the largest index needs.
  // (Scratch kept per thread: fresh multi-MB buffers per frame cost their page faults.)
  const uint64_t cells = static_cast<uint64_t>(size[0]) * size[1] * size[2];
  thread_local std::vector<std::pair<uint64_t, int>> keyed, tmp;
  thread_local std::vector<size_t> start;
  const size_t n = pts.size();
  if (keyed.size() < n) keyed.resize(n), tmp.resize(n);  // only grown: no zero-filling
  for (size_t i = 0; i < n; ++i) keyed[i] = {index(pts[i]), static_cast<int>(i)};
  for (int shift = 0; shift < 64 && (cells - 1) >> shift; shift += 16) {
    start.assign(65537, 0);
    for (size_t i = 0; i < n; ++i) ++start[((keyed[i].first >> shift) & 0xffff) + 1];
    for (size_t b = 1; b < start.size(); ++b) start[b] += start[b - 1];
    for (size_t i = 0; i < n; ++i) tmp[start[(keyed[i].first >> shift) & 0xffff]++] = keyed[i];
    keyed.swap(tmp);
  }
  std::vector<Eigen::Vector3f> out;
  for (size_t a = 0; a < n;) {
    Eigen::Vector4f sum = Eigen::Vector4f::Zero();  // float sums, as PCL
    size_t b = a;
    for (; b < n && keyed[b].first == keyed[a].first; ++b) {
      sum.head<3>() += pts[keyed[b].second];
    }
    out.push_back(sum.head<3>() / static_cast<float>(b - a));
    a = b;
  }
  return out;
}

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
  IcpCloud::BuildTimes times;
};

namespace {

// Every pixel with depth, back-projected (metres, camera frame), into `pts`.
void PixelPoints(const DepthView& view, double max_depth_m, std::vector<Eigen::Vector3f>* out) {
  std::vector<Eigen::Vector3f>& pts = *out;
  pts.clear();
  const Raster<float>& d = *view.depth_m;
  const auto shared_rays = SharedPixelRays(view.intrinsics);
  const std::vector<Eigen::Vector2f>& rays = *shared_rays;
  pts.reserve(d.data.size());
  for (size_t i = 0; i < d.data.size(); ++i) {
    const float z = d.data[i];
    if (!(z > 0) || !std::isfinite(z) || (max_depth_m > 0 && z > max_depth_m)) continue;
    pts.emplace_back(rays[i].x() * z, rays[i].y() * z, z);
  }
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

// Statistical outlier removal (as PCL's StatisticalOutlierRemoval): a point whose mean
// distance to its k nearest neighbours exceeds the cloud's mean of that by more than `ratio`
// standard deviations is dropped. Neighbours are searched within 3 voxels (`grid`'s cell is at
// least that); a point with fewer than k there counts them at 3 voxels (isolated points are
// the outliers we want). Returns which points are kept.
std::vector<char> KeptAfterOutliers(const std::vector<Eigen::Vector3f>& pts, const PointGrid& grid,
                                    int k, double ratio, double voxel) {
  std::vector<char> kept(pts.size(), 1);
  if (ratio <= 0 || static_cast<int>(pts.size()) <= k) return kept;
  const float far = static_cast<float>(3 * voxel), far_sq = far * far;
  std::vector<double> mean(pts.size());
  std::vector<float> top(k);  // the k smallest squared distances so far, ascending
  for (size_t i = 0; i < pts.size(); ++i) {
    int have = 0;
    // Cells farther than the k-th nearest so far cannot hold one of the k nearest.
    grid.Visit(
        pts[i], [&](float gap_sq) { return gap_sq <= (have == k ? top[k - 1] : far_sq); },
        [&](int j, float sq) {
          if (j == static_cast<int>(i) || sq > far_sq || (have == k && sq >= top[k - 1])) return;
          int q = have < k ? have++ : k - 1;
          for (; q > 0 && top[q - 1] > sq; --q) top[q] = top[q - 1];
          top[q] = sq;
        });
    double s = (k - have) * static_cast<double>(far);
    for (int q = 0; q < have; ++q) s += std::sqrt(top[q]);
    mean[i] = s / k;
  }
  double m = 0, m2 = 0;
  for (double x : mean) m += x, m2 += x * x;
  m /= mean.size();
  const double sd = std::sqrt(std::max(0.0, m2 / mean.size() - m * m));
  const double limit = m + ratio * sd;
  for (size_t i = 0; i < pts.size(); ++i) kept[i] = mean[i] <= limit;
  return kept;
}

}  // namespace

IcpCloud::IcpCloud(const DepthView& view, const IcpOptions& options) : impl_(new Impl) {
  const double t0 = ThreadCpuMs();
  thread_local std::vector<Eigen::Vector3f> pixels;  // scratch, as in VoxelCentroids
  PixelPoints(view, options.max_depth_m, &pixels);
  impl_->valid_pixels = static_cast<int>(pixels.size());
  const double finest =
      *std::min_element(options.voxel_sizes_m.begin(), options.voxel_sizes_m.end());
  const double coarsest =
      *std::max_element(options.voxel_sizes_m.begin(), options.voxel_sizes_m.end());
  double fine_voxel = finest;
  std::vector<Eigen::Vector3f> fine = VoxelCentroids(pixels, fine_voxel);
  if (static_cast<int>(fine.size()) > options.max_points) {
    fine_voxel *= std::sqrt(double(fine.size()) / options.max_points);
    fine = VoxelCentroids(pixels, fine_voxel);
  }
  impl_->finest_voxel_m = fine_voxel;
  const double t1 = ThreadCpuMs();
  // One neighbour grid over the finest points serves the outlier test (3 voxels) and every
  // level's normals (the normal radius, at least the level's voxel).
  PointGrid near_grid;
  near_grid.Build(fine,
                  static_cast<float>(std::max(
                      {3 * fine_voxel, options.normal_radius_m, std::max(coarsest, fine_voxel)})),
                  options.exhaustive_search);
  const std::vector<char> kept = KeptAfterOutliers(fine, near_grid, options.outlier_neighbours,
                                                   options.outlier_std_ratio, fine_voxel);
  const double t2 = ThreadCpuMs();
  std::vector<Eigen::Vector3f> surface;
  surface.reserve(fine.size());
  pcl::PointCloud<pcl::PointXYZ> fine_cloud;  // for PCL's plane fit
  fine_cloud.reserve(fine.size());
  for (size_t i = 0; i < fine.size(); ++i) {
    fine_cloud.push_back(pcl::PointXYZ(fine[i].x(), fine[i].y(), fine[i].z()));
    if (kept[i]) surface.push_back(fine[i]);
  }
  impl_->levels.reserve(options.voxel_sizes_m.size());  // levels never move once placed
  for (double voxel : options.voxel_sizes_m) {
    Impl::Level level;
    level.voxel_m = std::max(voxel, fine_voxel);
    if (!impl_->levels.empty() && impl_->levels.back().voxel_m == level.voxel_m) {
      // Coarsened onto the previous level: the same points (RefinePose skips it).
      level.p = impl_->levels.back().p;
      level.n = impl_->levels.back().n;
    } else {
      const std::vector<Eigen::Vector3f> pts =
          voxel <= fine_voxel ? surface : VoxelCentroids(surface, voxel);
      // Normals: PCL's PCA plane fit (computePointNormal) of the surface points within the
      // radius, oriented towards the camera.
      const double radius = std::max(options.normal_radius_m, level.voxel_m);
      const float r2 = static_cast<float>(radius * radius);
      pcl::Indices near;
      for (const Eigen::Vector3f& p : pts) {
        near.clear();
        near_grid.ForWithin(p, r2, [&](int j, float sq) {
          if (sq <= r2 && kept[j]) near.push_back(j);
        });
        if (near.size() < 5) continue;
        Eigen::Vector4f plane;
        float curvature = 0;
        if (!pcl::computePointNormal(fine_cloud, near, plane, curvature)) continue;
        Eigen::Vector3f n = plane.head<3>();
        if (!n.allFinite() || !(n.squaredNorm() > 0.5f)) continue;
        if (n.dot(p) > 0) n = -n;
        level.p.push_back(p);
        level.n.push_back(n.normalized());
      }
    }
    level.grid.Build(level.p, static_cast<float>(options.correspondence_factor * level.voxel_m),
                     options.exhaustive_search);
    impl_->levels.push_back(std::move(level));
  }
  impl_->times = {t1 - t0, t2 - t1, ThreadCpuMs() - t2};
}

IcpCloud::~IcpCloud() = default;
IcpCloud::IcpCloud(IcpCloud&&) noexcept = default;
IcpCloud& IcpCloud::operator=(IcpCloud&&) noexcept = default;
size_t IcpCloud::levels() const { return impl_->levels.size(); }
int IcpCloud::points(size_t level) const { return static_cast<int>(impl_->levels[level].p.size()); }
int IcpCloud::valid_pixels() const { return impl_->valid_pixels; }
IcpCloud::BuildTimes IcpCloud::build_times() const { return impl_->times; }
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
  auto same_as_previous = [&](size_t k) {
    return k > 0 && ll[k].voxel_m == ll[k - 1].voxel_m && tl[k].voxel_m == tl[k - 1].voxel_m;
  };
  size_t last = ll.size() - 1;
  while (last > 0 && same_as_previous(last)) --last;
  for (size_t k = 0; k < ll.size(); ++k) {
    const double voxel = ll[k].voxel_m;
    if (same_as_previous(k)) continue;
    // Converged when a step moves less than this (rad, m): a coarse level only has to bring
    // the pose within reach of the next one (6 mdeg, 0.1 mm); the last level 1 mdeg, 20 um.
    const double step_limit = k == last ? 2e-5 : 1e-4;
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
      if (xi.head<3>().norm() < step_limit && xi.tail<3>().norm() < step_limit) break;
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
