#include "annotate/finger.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <memory>
#include <thread>
#include <unordered_map>
#include <vector>

#include "annotate/gripper_geometry.h"
#include "annotate/labeler.h"
#include "annotate/stride_fill.h"
#include "annotate/suction.h"  // SurfaceNormalAt
#include "annotate/sweep.h"
#include "formats/error.h"
#include "formats/labels.h"
#include "formats/parallel.h"
#include "formats/random.h"  // MixBits

namespace bingrasp {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr double kPi = 3.14159265358979323846;
constexpr double kGravity_m_s2 = 9.81;
// Owners of height-map cells besides instance ids: the bin's walls (bin hits above its
// inner floor) are told apart from its floor so that push candidates can ignore them.
constexpr uint16_t kOwnerNone = 0;
constexpr uint16_t kOwnerWall = 0xFFFD;
constexpr uint16_t kOwnerBinFloor = 0xFFFE;
constexpr uint16_t kOwnerTable = 0xFFFF;
constexpr double kWallAboveFloor_m = 0.001;
// Exact contact rays start this many cells outside the 2.5D contact cell.
constexpr double kRayLeadCells = 1.5;
// Pad rays start this close to the pad's edges and tip (the 0.1 mm contact tolerance of the
// suction sweep): a surface flush with the tip is contact, and nothing the pad meets is
// skipped.
constexpr double kPadInset_m = 1e-4;
constexpr int kPadColumns = 4;  // exact rays across the finger width ...
constexpr int kPadRows = 4;     // ... times heights: 16 = one Embree packet per side
static_assert(kPadColumns * kPadRows <= 16, "a side's pad rays must fit one ProbePacket");

using Clock = std::chrono::steady_clock;
double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// The scene seen along the approach axis a: cell (i, j) holds the depth along a (relative
// to the frame origin) of the first surface on the line through lateral point
// (x0 + (i + 1/2) h, y0 + (j + 1/2) h) in the (e1, e2) plane.
struct HeightMap {
  struct Cell {  // a cell's (column, row): max_grid_cells <= 16384 (+ margins) a side
    int16_t i = -1, j = -1;
  };
  Eigen::Vector3d e1, e2, a;
  double h = 0.001;
  double x0 = 0.0, y0 = 0.0;
  double start = 0.0;  // depth along a where the map's rays start (above everything)
  int nx = 0, ny = 0;
  std::vector<float> depth;
  std::vector<uint16_t> owner;

  // The closing direction c of a grid rotated by phi (RotatedMaps).
  Eigen::Vector3d Closing(double phi) const { return e1 * std::cos(phi) + e2 * std::sin(phi); }
  // Where cell `index`'s ray runs, in a grid rotated by (cos, sin) = (cs, sn): X along c, Y
  // along b.
  Eigen::Vector2d RotatedRay(const Cell& cell, double cs, double sn) const {
    const double x = x0 + (cell.i + 0.5) * h, y = y0 + (cell.j + 0.5) * h;
    return {x * cs + y * sn, -x * sn + y * cs};
  }
};

// A height map resampled on a grid rotated by phi: X along c = cos e1 + sin e2, Y along
// b = -sin e1 + cos e2. Rows run along X (the closing direction), so closing scans are
// contiguous. In push mode wall cells are free.
//
// A cell's value is the base map's ray at most sqrt(1/2) h from the cell centre (nearest
// cell), and a pixel lies anywhere in its cell, so a window of whole cells cannot be the
// jaw's exact footprint. Two windows bound it instead: the outer one holds every cell whose
// sample can lie inside the jaw's rectangle, the inner one only cells whose sample surely
// does. Nothing above the tip in the outer window: surely clear; something in the inner
// one: surely blocked; otherwise the exact swept-solid test decides (annotate/sweep.h).
struct RotatedMaps {
  double phi = 0.0;
  double cs = 1.0, sn = 0.0;  // cos and sin of phi
  double X0 = 0.0, Y0 = 0.0;
  int nx = 0, ny = 0;
  std::vector<float> depth;  // D
  std::vector<uint16_t> owner;
  std::vector<HeightMap::Cell> source;  // the base-map cell each value came from (i < 0: none)
  // Half-sizes in cells, about the cell holding the jaw's centre: across the jaw width
  // (rows, along Y) and across its thickness (columns, along X); inner < 0: empty.
  int rows_out = 0, rows_in = 0, cols_out = 0, cols_in = 0;
  std::vector<float> width_out, width_in;          // min of D over the rows of each window
  std::vector<float> footprint_out, footprint_in;  // ... and over its columns
  std::vector<float> scratch_a, scratch_b;
  // Push mode only: walls_before[(J) * (nx + 1) + I] = wall cells removed in rows < J and
  // columns < I (a summed-area table), so a window's wall count is four look-ups.
  std::vector<int32_t> walls_before;
  int WallsIn(int I0, int I1, int J0, int J1) const {  // inclusive, clipped to the grid
    I0 = std::max(I0, 0), J0 = std::max(J0, 0);
    I1 = std::min(I1, nx - 1), J1 = std::min(J1, ny - 1);
    if (I0 > I1 || J0 > J1) return 0;
    const size_t w = static_cast<size_t>(nx) + 1;
    return walls_before[(J1 + 1) * w + I1 + 1] - walls_before[J0 * w + I1 + 1] -
           walls_before[(J1 + 1) * w + I0] + walls_before[J0 * w + I0];
  }
};

// out = min over [i - r, i + r] along one axis of a nx x ny grid (outside counts as +inf),
// by doubling windows: log2(2r + 1) passes of contiguous, vectorisable minima.
void WindowMin(const std::vector<float>& in, int nx, int ny, int radius, bool along_x,
               std::vector<float>* out, std::vector<float>* sa, std::vector<float>* sb) {
  const size_t n = in.size();
  const int len = 2 * radius + 1;
  // cur[i] = min over [i, i + p - 1].
  sa->assign(in.begin(), in.end());
  sb->resize(n);
  std::vector<float>* cur = sa;
  std::vector<float>* nxt = sb;
  int p = 1;
  while (2 * p <= len) {
    float* dst = nxt->data();
    const float* src = cur->data();
    if (along_x) {
      for (int y = 0; y < ny; ++y) {
        const float* s = src + static_cast<size_t>(y) * nx;
        float* d = dst + static_cast<size_t>(y) * nx;
        for (int x = 0; x + p < nx; ++x) d[x] = std::min(s[x], s[x + p]);
        for (int x = std::max(0, nx - p); x < nx; ++x) d[x] = s[x];
      }
    } else {
      const size_t shift = static_cast<size_t>(p) * nx;
      const size_t limit = n > shift ? n - shift : 0;
      for (size_t i = 0; i < limit; ++i) dst[i] = std::min(src[i], src[i + shift]);
      for (size_t i = limit; i < n; ++i) dst[i] = src[i];
    }
    std::swap(cur, nxt);
    p *= 2;
  }
  // Window [i - r, i + r] = [i - r, i - r + p - 1] u [i + r - p + 1, i + r]; windows
  // that leave the grid scan the input directly (only r cells at each border).
  out->resize(n);
  const float* c = cur->data();
  float* o = out->data();
  if (along_x) {
    for (int y = 0; y < ny; ++y) {
      const float* s = c + static_cast<size_t>(y) * nx;
      const float* raw = in.data() + static_cast<size_t>(y) * nx;
      float* d = o + static_cast<size_t>(y) * nx;
      for (int x = 0; x < nx; ++x) {
        const int lo = x - radius;
        if (lo >= 0 && x + radius < nx) {
          d[x] = std::min(s[lo], s[x + radius - p + 1]);
        } else {
          float m = kInf;
          for (int q = std::max(0, lo); q <= std::min(nx - 1, x + radius); ++q) {
            m = std::min(m, raw[q]);
          }
          d[x] = m;
        }
      }
    }
  } else {
    for (int y = 0; y < ny; ++y) {
      float* d = o + static_cast<size_t>(y) * nx;
      const int lo = y - radius;
      if (lo >= 0 && y + radius < ny) {
        const float* a = c + static_cast<size_t>(lo) * nx;
        const float* b = c + static_cast<size_t>(y + radius - p + 1) * nx;
        for (int x = 0; x < nx; ++x) d[x] = std::min(a[x], b[x]);
      } else {
        for (int x = 0; x < nx; ++x) d[x] = kInf;
        for (int q = std::max(0, lo); q <= std::min(ny - 1, y + radius); ++q) {
          const float* s = in.data() + static_cast<size_t>(q) * nx;
          for (int x = 0; x < nx; ++x) d[x] = std::min(d[x], s[x]);
        }
      }
    }
  }
}

// Bounds of everything that can stop a finger, along a (so rays start above it all).
double MinDepthAlong(const SceneGeometry& geometry, const Eigen::Vector3d& a) {
  double lo = std::numeric_limits<double>::infinity();
  auto add_box = [&](const Eigen::Vector3d& mn, const Eigen::Vector3d& mx,
                     const Eigen::Matrix4d& world_from_box) {
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3d p((c & 1) ? mx.x() : mn.x(), (c & 2) ? mx.y() : mn.y(),
                              (c & 4) ? mx.z() : mn.z());
      const Eigen::Vector3d w = (world_from_box * p.homogeneous()).head<3>();
      lo = std::min(lo, w.dot(a));
    }
  };
  for (const ObjectGeometry& object : geometry.objects) {
    if (object.asset == nullptr || object.asset->mesh.positions_m.empty()) continue;
    add_box(object.asset->mesh.bbox_min_m().cast<double>(),
            object.asset->mesh.bbox_max_m().cast<double>(), object.world_from_mesh);
  }
  const BinRecord& bin = geometry.bin;
  const double t = bin.wall_thickness_m;
  add_box(Eigen::Vector3d(-bin.inner_size_m.x() / 2 - t, -bin.inner_size_m.y() / 2 - t, -t),
          Eigen::Vector3d(bin.inner_size_m.x() / 2 + t, bin.inner_size_m.y() / 2 + t,
                          bin.inner_size_m.z()),
          bin.world_from_bin);
  return lo;
}

struct PixelTask {
  int slot;  // index into the object-pixel list
  int bin;   // angle bin k
};

// Outer and inner window half-sizes (cells, about the centre's cell) for a jaw extent of
// `half_m` on either side of its centre, cell h, samples up to `error_m` from cell centres.
int OuterCells(double half_m, double error_m, double h) {
  return static_cast<int>(std::ceil((half_m + error_m) / h + 0.5 - 1e-9));
}
int InnerCells(double half_m, double error_m, double h) {
  return static_cast<int>(std::floor((half_m - error_m) / h - 0.5 + 1e-9));
}

struct AngleTask {
  double phi = 0.0;  // closing direction's angle in the (e1, e2) plane
  std::vector<PixelTask> items;
  // The rotated grid's extent (rotated-grid X, Y of the task's pixels, m): that of every
  // object pixel of the view the task holds, also when only some of them are evaluated, so
  // that a pixel's verdict does not depend on which others are evaluated with it.
  double X0 = 0.0, X1 = 0.0, Y0 = 0.0, Y1 = 0.0;
};

struct ObjectPixel {
  int u = 0, v = 0;
  uint16_t id = 0;
  Eigen::Vector3d p_world = Eigen::Vector3d::Zero();
  double x = 0.0, y = 0.0, depth = 0.0;  // in the height map's frame
};

// What one (pixel, angle) came to.
struct BinResult {
  float width_m = 0.0f;
  float depth_m = 0.0f;
  float quality = -1.0f;  // min |n . c| of the two contacts; < 0 = no success
  bool push = false;
};

struct ExactResult {
  bool ok = false;
  float width_m = 0.0f;
  float quality = -1.0f;
  double contact_X[2] = {0.0, 0.0};  // each jaw's first contact, rotated-grid X (m)
};

// What an exact check's rays and verdict depend on within one task (one rotated grid): the
// closing line J, the two contact cells, the tip level in quanta (with the maps they fix the
// rays and the 2.5D contacts' tops), whether only target hits count, and the target, whose
// hits are contacts (pixels of two objects can share everything else).
struct ExactKey {
  int32_t J = 0, xl = 0, xr = 0;
  int64_t level_q = 0;
  uint16_t target = 0;
  bool target_hits_only = false;
  bool operator==(const ExactKey& o) const {
    return J == o.J && xl == o.xl && xr == o.xr && level_q == o.level_q && target == o.target &&
           target_hits_only == o.target_hits_only;
  }
};
struct ExactKeyHash {
  size_t operator()(const ExactKey& k) const {
    uint64_t h = MixBits((static_cast<uint64_t>(static_cast<uint32_t>(k.J)) << 32) ^
                         static_cast<uint32_t>(k.xl));
    h = MixBits(h ^ (static_cast<uint64_t>(static_cast<uint32_t>(k.xr)) << 32) ^
                static_cast<uint64_t>(k.level_q));
    return static_cast<size_t>(
        MixBits(h ^ (static_cast<uint64_t>(k.target) << 1) ^ (k.target_hits_only ? 1u : 0u)));
  }
};

class FingerLabeler {
 public:
  FingerLabeler(const SceneGeometry& geometry, const GripperModel& gripper,
                const AnnotateOptions& annotate_options, const FingerLabelOptions& options,
                const SurfaceMap& surface, const SweepIndex* index)
      : geometry_(geometry),
        finger_(gripper.finger),
        jaws_(MakeGripperGeometry(gripper)->Jaws(gripper)),
        annotate_options_(annotate_options),
        options_(options),
        surface_(surface) {
    bin_from_world_ = geometry.bin.world_from_bin.inverse();
    cos_friction_ = std::cos(std::atan(finger_.friction));
    for (double d : finger_.grasp_depths_m) {
      if (d > 0.0 && d <= jaws_.length_m) depths_.push_back(d);
    }
    std::sort(depths_.rbegin(), depths_.rend());  // deepest first
    depths_.erase(std::unique(depths_.begin(), depths_.end()), depths_.end());
    if (index == nullptr) {
      owned_index_ = std::make_unique<SweepIndex>(geometry);
      index = owned_index_.get();
    }
    sweep_index_ = index;
    holds_.assign(geometry.objects.size() + 1, false);
    for (const ObjectGeometry& object : geometry.objects) {
      if (object.instance_id < holds_.size()) {
        holds_[object.instance_id] =
            2.0 * finger_.friction * finger_.grip_force_n >= object.mass_kg * kGravity_m_s2;
      }
    }
  }

  void Run(int threads, int stride, ViewRecord* view, FingerLabelStats* stats);

 private:
  bool IsObject(uint32_t id) const { return id >= 1 && id <= geometry_.objects.size(); }
  // Where (pixel slot, angle bin) is in the results: bin-major, so that an angle's task
  // reads and writes its pixels' results contiguously.
  size_t ResultIndex(size_t slot, int bin) const {
    return static_cast<size_t>(bin) * pixels_.size() + slot;
  }
  uint16_t OwnerOf(const RayHit& hit, const Eigen::Vector3d& p_world) const {
    if (!hit.hit()) return kOwnerNone;
    if (hit.id == kHitTable) return kOwnerTable;
    if (hit.id == kHitBin) {
      const double z_bin = (bin_from_world_ * p_world.homogeneous()).z();
      return z_bin > kWallAboveFloor_m ? kOwnerWall : kOwnerBinFloor;
    }
    return static_cast<uint16_t>(hit.id);
  }
  void CollectPixels();
  void BuildHeightMap(int threads, FingerLabelStats* stats);
  void BuildTasks();
  void SetExtents();  // every task's grid extent, from all its items
  void Rotate(const AngleTask& task, bool push, RotatedMaps* r) const;
  // One task's items into `results`. refine_step > 1: the items of lattice pixels first, then
  // each other item copies its lattice cell's verdict where the cell and its neighbours agree
  // (CopyFromLattice), or is evaluated.
  void Evaluate(const AngleTask& task, bool push, const RotatedMaps& r,
                std::vector<BinResult>* results, FingerLabelStats* stats) const;
  struct EvaluateScratch;
  void EvaluateItem(const PixelTask& item, double phi, bool push, const RotatedMaps& r,
                    EvaluateScratch* scratch, std::vector<BinResult>* results,
                    FingerLabelStats* stats) const;
  // `codes`: the task's lattice verdicts by lattice cell (Evaluate); `cell_agrees`: by
  // (lattice cell, bin), -1 undecided, else whether the cell agrees.
  bool CopyFromLattice(const PixelTask& item, bool push, int step,
                       const std::vector<uint32_t>& codes, std::vector<int8_t>* cell_agrees,
                       std::vector<BinResult>* results) const;
  // `target_hits_only`: each ray's first target hit counts, whatever it passes on the way (an
  // exact sweep then decides about the other surfaces).
  ExactResult ExactCheck(const RotatedMaps& r, double Y, int xl, int xr, double level, double top_l,
                         double top_r, uint16_t target, bool push, bool target_hits_only,
                         FingerLabelStats* stats, int* first_side = nullptr) const;
  // Exact swept-solid tests at pixel `px`, closing along the grid's c (angle phi), tip `d`
  // below the surface point: the open fingers descending to the tip touch nothing; the
  // pads closing from the open jaws to the contacts meet nothing but the target.
  // `hint`: the caller's last colliding triangle of this sweep (sweep.h).
  bool FingersDescendClear(const ObjectPixel& px, double phi, double d, SweepHint* hint) const;
  // One open finger's footprint near its edge, from the samples themselves, for every tip
  // level at once: a sample above the tip inside the finger's exact rectangle blocks it; one
  // outside within a cell of it may stand for an intrusion between samples (the exact test
  // decides). `inside` and `near`: the shallowest depth of each kind, `near` counting both
  // (+inf: none at or above deepest_tip).
  struct FootprintSamples {
    float inside = kInf, near = kInf;
  };
  FootprintSamples ScanFootprint(const RotatedMaps& r, double X, double Y, int J, int I_centre,
                                 double side, float deepest_tip) const;
  bool PadsCloseOnTargetOnly(const ObjectPixel& px, double phi, double d, double X,
                             const ExactResult& exact, SweepHint* hint) const;
  template <typename Keep>
  RayHit IntersectKeeping(Ray ray, int attempts, float step, Keep keep) const;
  RayHit IntersectSkippingWalls(const Ray& ray) const;

  const SceneGeometry& geometry_;
  std::unique_ptr<SweepIndex> owned_index_;
  const SweepIndex* sweep_index_ = nullptr;
  FingerModel finger_;                // friction, grip force, grasp depths, min opening
  JawShape jaws_;                     // the jaws' shape, from the gripper type's geometry
  AnnotateOptions annotate_options_;  // normal smoothing, as for suction
  FingerLabelOptions options_;
  const SurfaceMap& surface_;
  Eigen::Matrix4d bin_from_world_;
  double cos_friction_ = 1.0;
  std::vector<double> depths_;
  std::vector<bool> holds_;  // by instance id: the grip holds the weight
  std::vector<ObjectPixel> pixels_;
  std::vector<int> slot_of_;         // by pixel (v * width + u): index into pixels_, or -1
  std::vector<uint16_t> id_of_;      // by pixel: the object's instance id, 0 = none
  std::vector<uint8_t> on_lattice_;  // by slot: evaluated first (refine_step_ > 1)
  int cells_x_ = 0, cells_y_ = 0;    // lattice cells across and down the image
  int refine_step_ = 1;
  HeightMap map_;
  std::vector<AngleTask> tasks_;
};

void FingerLabeler::CollectPixels() {
  for (int v = 0; v < surface_.height; ++v) {
    for (int u = 0; u < surface_.width; ++u) {
      const RayHit& hit = surface_.at(u, v);
      if (!IsObject(hit.id)) continue;
      ObjectPixel p;
      p.u = u;
      p.v = v;
      p.id = static_cast<uint16_t>(hit.id);
      p.p_world = surface_.point_world[static_cast<size_t>(v) * surface_.width + u].cast<double>();
      pixels_.push_back(p);
    }
  }
}

void FingerLabeler::BuildHeightMap(int threads, FingerLabelStats* stats) {
  const auto t0 = Clock::now();
  HeightMap& m = map_;
  m.a = surface_.reference_approach_world.normalized();
  const Eigen::Matrix3d world_from_cam_rot = surface_.world_from_cam.topLeftCorner<3, 3>();
  // Lateral axes follow the image's u and v as closely as the plane allows.
  Eigen::Vector3d e1 = world_from_cam_rot.col(0);
  e1 -= e1.dot(m.a) * m.a;
  if (e1.norm() < 1e-6) {
    e1 = world_from_cam_rot.col(1);
    e1 -= e1.dot(m.a) * m.a;
  }
  m.e1 = e1.normalized();
  m.e2 = m.a.cross(m.e1);

  double xmin = std::numeric_limits<double>::infinity(), xmax = -xmin, ymin = xmin, ymax = -xmin;
  for (ObjectPixel& p : pixels_) {
    p.x = p.p_world.dot(m.e1);
    p.y = p.p_world.dot(m.e2);
    p.depth = p.p_world.dot(m.a);
    xmin = std::min(xmin, p.x);
    xmax = std::max(xmax, p.x);
    ymin = std::min(ymin, p.y);
    ymax = std::max(ymax, p.y);
  }
  const double reach = std::hypot(jaws_.max_opening_m / 2 + jaws_.thickness_m, jaws_.width_m / 2);
  m.h = options_.cell_m;
  const double margin = reach + 4 * m.h;
  const double span = std::max(xmax - xmin, ymax - ymin) + 2 * margin + 8 * options_.cell_m;
  m.h = std::max(m.h, span / options_.max_grid_cells);
  const double margin_h = reach + 4 * m.h;
  m.x0 = xmin - margin_h;
  m.y0 = ymin - margin_h;
  m.nx = static_cast<int>(std::ceil((xmax - xmin + 2 * margin_h) / m.h));
  m.ny = static_cast<int>(std::ceil((ymax - ymin + 2 * margin_h) / m.h));
  const size_t n = static_cast<size_t>(m.nx) * m.ny;
  m.depth.assign(n, kInf);
  m.owner.assign(n, kOwnerNone);

  const double start = MinDepthAlong(geometry_, m.a) - 0.05;
  m.start = start;
  const double az = m.a.z();
  const double table_z = geometry_.table_z_m;
  std::atomic<int> next_row{0};
  ParallelFor(threads, threads, [&](int) {
    std::vector<Ray> rays(m.nx);
    std::vector<RayHit> hits;
    for (int j = next_row++; j < m.ny; j = next_row++) {
      const double y = m.y0 + (j + 0.5) * m.h;
      for (int i = 0; i < m.nx; ++i) {
        const double x = m.x0 + (i + 0.5) * m.h;
        rays[i].origin = (m.e1 * x + m.e2 * y + m.a * start).cast<float>();
        rays[i].dir = m.a.cast<float>();
        rays[i].tmin = 0.0f;
        rays[i].tmax = std::numeric_limits<float>::infinity();
      }
      geometry_.raycast.IntersectMany(rays, &hits);
      for (int i = 0; i < m.nx; ++i) {
        const size_t idx = static_cast<size_t>(j) * m.nx + i;
        const double x = m.x0 + (i + 0.5) * m.h;
        double depth = std::numeric_limits<double>::infinity();
        uint16_t owner = kOwnerNone;
        if (hits[i].hit()) {
          depth = start + hits[i].t;
          const Eigen::Vector3d p = m.e1 * x + m.e2 * y + m.a * depth;
          owner = OwnerOf(hits[i], p);
        }
        // Rays may start below a tilted table far out; the table plane is known exactly.
        if (az < -1e-9) {
          const Eigen::Vector3d lateral = m.e1 * x + m.e2 * y;
          const double table_depth = (table_z - lateral.z()) / az;
          if (table_depth < depth) {
            depth = table_depth;
            owner = kOwnerTable;
          }
        }
        m.depth[idx] = static_cast<float>(depth);
        m.owner[idx] = owner;
      }
    }
  });
  if (stats != nullptr) {
    stats->height_map_rays += static_cast<int64_t>(n);
    stats->height_map_ms += MsSince(t0);
  }
}

void FingerLabeler::BuildTasks() {
  const Eigen::Matrix3d world_from_cam_rot = surface_.world_from_cam.topLeftCorner<3, 3>();
  const Eigen::Vector3d cam_axis_world = world_from_cam_rot.col(2);
  // Camera-axis approach (or a camera looking along the approach): the closing direction of
  // a bin is the same at every pixel, so one rotated grid per bin is exact.
  const bool uniform = std::abs(cam_axis_world.dot(map_.a)) > 1.0 - 1e-9;
  if (uniform) {
    for (int k = 0; k < kNumAngleBins; ++k) {
      const Eigen::Vector3d c =
          FingerClosingDirection(surface_.intrinsics, surface_.world_from_cam,
                                 Eigen::Vector3d(0, 0, 1), AngleBinCentreRad(k), map_.a);
      AngleTask task;
      task.phi = std::atan2(c.dot(map_.e2), c.dot(map_.e1));
      task.items.reserve(pixels_.size());
      for (int s = 0; s < static_cast<int>(pixels_.size()); ++s) task.items.push_back({s, k});
      tasks_.push_back(std::move(task));
    }
    SetExtents();
    return;
  }
  const double step = options_.world_down_angle_step_deg * kPi / 180.0;
  const int n_rot = std::max(1, static_cast<int>(std::lround(kPi / step)));
  const double q = kPi / n_rot;
  std::vector<AngleTask> by_rotation(n_rot);
  for (int r = 0; r < n_rot; ++r) by_rotation[r].phi = -kPi / 2 + q * r;
  const Eigen::Matrix4d cam_from_world = surface_.world_from_cam.inverse();
  for (int s = 0; s < static_cast<int>(pixels_.size()); ++s) {
    const Eigen::Vector3d p_in_cam = (cam_from_world * pixels_[s].p_world.homogeneous()).head<3>();
    for (int k = 0; k < kNumAngleBins; ++k) {
      const Eigen::Vector3d c = FingerClosingDirection(surface_.intrinsics, surface_.world_from_cam,
                                                       p_in_cam, AngleBinCentreRad(k), map_.a);
      const double phi = WrapGraspAngleRad(std::atan2(c.dot(map_.e2), c.dot(map_.e1)));
      int r = static_cast<int>(std::lround((phi + kPi / 2) / q)) % n_rot;
      by_rotation[r].items.push_back({s, k});
    }
  }
  for (AngleTask& t : by_rotation) {
    if (!t.items.empty()) tasks_.push_back(std::move(t));
  }
  SetExtents();
}

void FingerLabeler::SetExtents() {
  for (AngleTask& task : tasks_) {
    const double cs = std::cos(task.phi), sn = std::sin(task.phi);
    task.X0 = task.Y0 = std::numeric_limits<double>::infinity();
    task.X1 = task.Y1 = -task.X0;
    for (const PixelTask& item : task.items) {
      const ObjectPixel& px = pixels_[item.slot];
      const double X = px.x * cs + px.y * sn, Y = -px.x * sn + px.y * cs;
      task.X0 = std::min(task.X0, X);
      task.X1 = std::max(task.X1, X);
      task.Y0 = std::min(task.Y0, Y);
      task.Y1 = std::max(task.Y1, Y);
    }
  }
}

void FingerLabeler::Rotate(const AngleTask& task, bool push, RotatedMaps* r) const {
  const HeightMap& m = map_;
  const double cs = std::cos(task.phi), sn = std::sin(task.phi);
  // Only the part of the grid the grasps of the view's pixels can touch.
  double X0 = task.X0, X1 = task.X1, Y0 = task.Y0, Y1 = task.Y1;
  const double sample_error = std::sqrt(0.5) * m.h;
  r->rows_out = OuterCells(jaws_.width_m / 2, sample_error, m.h);
  r->rows_in = InnerCells(jaws_.width_m / 2, sample_error, m.h);
  r->cols_out = OuterCells(jaws_.thickness_m / 2, sample_error, m.h);
  r->cols_in = InnerCells(jaws_.thickness_m / 2, sample_error, m.h);
  const double reach_x = jaws_.max_opening_m / 2 + jaws_.thickness_m + (r->cols_out + 4) * m.h;
  const double reach_y = (r->rows_out + 4) * m.h;
  X0 -= reach_x;
  X1 += reach_x;
  Y0 -= reach_y;
  Y1 += reach_y;
  r->phi = task.phi;
  r->cs = cs;
  r->sn = sn;
  r->X0 = X0;
  r->Y0 = Y0;
  r->nx = static_cast<int>(std::ceil((X1 - X0) / m.h));
  r->ny = static_cast<int>(std::ceil((Y1 - Y0) / m.h));
  const size_t n = static_cast<size_t>(r->nx) * r->ny;
  r->depth.assign(n, kInf);
  r->owner.assign(n, kOwnerNone);
  r->source.assign(n, HeightMap::Cell{});
  const size_t sat_w = static_cast<size_t>(r->nx) + 1;
  if (push) r->walls_before.assign(sat_w * (r->ny + 1), 0);
  const double inv_h = 1.0 / m.h;
  for (int J = 0; J < r->ny; ++J) {
    const double Y = Y0 + (J + 0.5) * m.h;
    // Base-grid coordinates (in cells) move linearly along a row.
    double fi = ((X0 + 0.5 * m.h) * cs - Y * sn - m.x0) * inv_h;
    double fj = ((X0 + 0.5 * m.h) * sn + Y * cs - m.y0) * inv_h;
    float* depth_row = r->depth.data() + static_cast<size_t>(J) * r->nx;
    uint16_t* owner_row = r->owner.data() + static_cast<size_t>(J) * r->nx;
    HeightMap::Cell* source_row = r->source.data() + static_cast<size_t>(J) * r->nx;
    int32_t walls_in_row = 0;
    for (int I = 0; I < r->nx; ++I, fi += cs, fj += sn) {
      if (push) {
        r->walls_before[(J + 1) * sat_w + I] = r->walls_before[J * sat_w + I] + walls_in_row;
      }
      const int i = static_cast<int>(std::floor(fi));
      const int j = static_cast<int>(std::floor(fj));
      if (i < 0 || j < 0 || i >= m.nx || j >= m.ny) continue;
      const size_t src = static_cast<size_t>(j) * m.nx + i;
      const uint16_t owner = m.owner[src];
      if (push && owner == kOwnerWall) {
        ++walls_in_row;
        continue;
      }
      depth_row[I] = m.depth[src];
      owner_row[I] = owner;
      source_row[I] = {static_cast<int16_t>(i), static_cast<int16_t>(j)};
    }
    if (push) {
      r->walls_before[(J + 1) * sat_w + r->nx] = r->walls_before[J * sat_w + r->nx] + walls_in_row;
    }
  }
  WindowMin(r->depth, r->nx, r->ny, r->rows_out, false, &r->width_out, &r->scratch_a,
            &r->scratch_b);
  WindowMin(r->width_out, r->nx, r->ny, r->cols_out, true, &r->footprint_out, &r->scratch_a,
            &r->scratch_b);
  if (r->rows_in >= 0 && r->cols_in >= 0) {
    WindowMin(r->depth, r->nx, r->ny, r->rows_in, false, &r->width_in, &r->scratch_a,
              &r->scratch_b);
    WindowMin(r->width_in, r->nx, r->ny, r->cols_in, true, &r->footprint_in, &r->scratch_a,
              &r->scratch_b);
  } else {
    r->footprint_in.assign(n, kInf);  // no cell surely inside: never surely blocked
  }
}

FingerLabeler::FootprintSamples FingerLabeler::ScanFootprint(const RotatedMaps& r, double X,
                                                             double Y, int J, int I_centre,
                                                             double side, float deepest_tip) const {
  const HeightMap& m = map_;
  const double inner = jaws_.max_opening_m / 2, outer = inner + jaws_.thickness_m;
  const double half_w = jaws_.width_m / 2;
  FootprintSamples result;
  const size_t centre_row = static_cast<size_t>(J) * r.nx;
  // The inner window's cells surely lie inside the rectangle: their shallowest depth is
  // footprint_in, and only the ring around them needs the exact test.
  const bool has_inner = r.rows_in >= 0 && r.cols_in >= 0;
  if (has_inner && r.footprint_in[centre_row + I_centre] <= deepest_tip) {
    result.inside = result.near = r.footprint_in[centre_row + I_centre];
  }
  // Column by column: width_out holds each column's minimum over the window's rows, so a
  // column with nothing above the deepest tip (or above what is already inside) is skipped.
  for (int I = std::max(0, I_centre - r.cols_out); I <= std::min(r.nx - 1, I_centre + r.cols_out);
       ++I) {
    const float column_min = r.width_out[centre_row + I];
    if (column_min > deepest_tip || column_min >= result.inside) continue;
    const bool inner_column = has_inner && std::abs(I - I_centre) <= r.cols_in;
    for (int j = J - r.rows_out; j <= J + r.rows_out; ++j) {
      if (inner_column && j == J - r.rows_in) {
        j = J + r.rows_in;  // the inner window's rows of this column: counted above
        continue;
      }
      const size_t row = static_cast<size_t>(j) * r.nx;
      const float depth = r.depth[row + I];
      if (depth > deepest_tip || depth >= result.inside) continue;  // cannot matter
      const HeightMap::Cell& src = r.source[row + I];
      if (src.i < 0) continue;
      const Eigen::Vector2d ray = m.RotatedRay(src, r.cs, r.sn);
      const double out_along = side * (ray.x() - X);  // from the grasp axis outwards
      const double across = ray.y() - Y;
      const double ex = std::max({inner - out_along, out_along - outer, 0.0});
      const double ey = std::max(std::abs(across) - half_w, 0.0);
      if (ex == 0.0 && ey == 0.0) {
        result.inside = std::min(result.inside, depth);
        result.near = std::min(result.near, depth);
      } else if (ex * ex + ey * ey <= m.h * m.h) {
        result.near = std::min(result.near, depth);
      }
    }
  }
  return result;
}

bool FingerLabeler::FingersDescendClear(const ObjectPixel& px, double phi, double d,
                                        SweepHint* hint) const {
  const HeightMap& m = map_;
  const Eigen::Vector3d c = m.Closing(phi);
  Eigen::Matrix3d frame;
  frame << c, m.a.cross(c), m.a;
  const double inner = jaws_.max_opening_m / 2, outer = inner + jaws_.thickness_m;
  const double half_w = jaws_.width_m / 2, top = m.start - px.depth;
  std::vector<SweptPart> parts(2);
  parts[0].min = Eigen::Vector2d(-outer, -half_w);
  parts[0].max = Eigen::Vector2d(-inner, half_w);
  parts[1].min = Eigen::Vector2d(inner, -half_w);
  parts[1].max = Eigen::Vector2d(outer, half_w);
  for (SweptPart& part : parts) {
    part.z0 = top;
    part.z1 = d;
  }
  return !sweep_index_->Collides(frame, px.p_world, parts, 0, hint);
}

bool FingerLabeler::PadsCloseOnTargetOnly(const ObjectPixel& px, double phi, double d, double X,
                                          const ExactResult& exact, SweepHint* hint) const {
  const HeightMap& m = map_;
  const Eigen::Vector3d c = m.Closing(phi);
  // Prisms along c: x across the jaw width (b), y along the approach (a), z along c.
  Eigen::Matrix3d frame;
  frame << m.a.cross(c), m.a, c;
  const double inner = jaws_.max_opening_m / 2, half_w = jaws_.width_m / 2;
  std::vector<SweptPart> parts(2);
  for (SweptPart& part : parts) {
    part.min = Eigen::Vector2d(-half_w, d - jaws_.length_m);
    part.max = Eigen::Vector2d(half_w, d);
  }
  parts[0].z0 = -inner;
  parts[0].z1 = std::max(-inner, exact.contact_X[0] - X);
  parts[1].z0 = std::min(inner, exact.contact_X[1] - X);
  parts[1].z1 = inner;
  return !sweep_index_->Collides(frame, px.p_world, parts, px.id, hint);
}

// The ray's first hit that `keep` accepts, passing through the others (a few at most).
template <typename Keep>
RayHit FingerLabeler::IntersectKeeping(Ray ray, int attempts, float step, Keep keep) const {
  float travelled = 0.0f;
  for (int attempt = 0; attempt < attempts; ++attempt) {
    RayHit hit = geometry_.raycast.Intersect(ray);
    if (!hit.hit()) return hit;
    if (keep(hit, (ray.origin + hit.t * ray.dir).cast<double>())) {
      hit.t += travelled;
      return hit;
    }
    const float advance = hit.t + step;
    ray.origin += advance * ray.dir;
    travelled += advance;
    ray.tmax -= advance;
    if (ray.tmax <= 0.0f) break;
  }
  return RayHit();
}

RayHit FingerLabeler::IntersectSkippingWalls(const Ray& ray) const {
  return IntersectKeeping(ray, 6, 1e-4f, [&](const RayHit& hit, const Eigen::Vector3d& p) {
    return OwnerOf(hit, p) != kOwnerWall;
  });
}

ExactResult FingerLabeler::ExactCheck(const RotatedMaps& r, double Y, int xl, int xr, double level,
                                      double top_l, double top_r, uint16_t target, bool push,
                                      bool target_hits_only, FingerLabelStats* stats,
                                      int* first_side) const {
  const HeightMap& m = map_;
  const double cs = r.cs, sn = r.sn;
  const Eigen::Vector3d c = m.e1 * cs + m.e2 * sn;
  const Eigen::Vector3d b = -m.e1 * sn + m.e2 * cs;
  const double X_left = r.X0 + (xl - kRayLeadCells) * m.h;
  const double X_right = r.X0 + (xr + 1 + kRayLeadCells) * m.h;
  const double span = X_right - X_left;
  const double half_w = std::max(0.0, jaws_.width_m / 2 - kPadInset_m);
  if (stats != nullptr) stats->exact_checks += 1;
  ExactResult result;
  double t_side[2] = {0.0, 0.0};
  double q_side[2] = {0.0, 0.0};
  // One side at a time, 16 rays each (one Embree packet, coherent on coarse meshes:
  // CoherentPackets): a grid over the whole pad, kPadColumns across its width (edge to edge) x
  // kPadRows heights from the tip up to the top of the 2.5D contact (or the pad's end). The first
  // side that fails ends the check. `first_side`: the side that failed the caller's last check
  // goes first (neighbouring checks fail on the same side); either order gives this result.
  const int first = first_side != nullptr ? *first_side : 0;
  for (int turn = 0; turn < 2; ++turn) {
    const int side = turn == 0 ? first : 1 - first;
    const double top = side == 0 ? top_l : top_r;
    const double lo = level - kPadInset_m;
    const double hi = std::min(lo, std::max(top, level - jaws_.length_m) + kPadInset_m);
    const double X = side == 0 ? X_left : X_right;
    const Eigen::Vector3d dir = side == 0 ? c : Eigen::Vector3d(-c);
    const Eigen::Vector3f dir_f = dir.cast<float>();
    const float tmax = static_cast<float>(span);
    ProbePacket packet;
    packet.count = kPadRows * kPadColumns;
    for (int li = 0; li < kPadRows; ++li) {
      const double lv = lo + (hi - lo) * li / (kPadRows - 1);
      for (int bi = 0; bi < kPadColumns; ++bi) {
        const double bo = -half_w + 2 * half_w * bi / (kPadColumns - 1);
        const Eigen::Vector3f o = (c * X + b * (Y + bo) + m.a * lv).cast<float>();
        const int k = li * kPadColumns + bi;
        packet.x[k] = o.x();
        packet.y[k] = o.y();
        packet.z[k] = o.z();
      }
    }
    const bool coherent = CoherentPackets(geometry_.objects[target - 1]);
    ProbeHits hits;
    geometry_.raycast.IntersectProbes(packet, dir_f, 0.0f, tmax, coherent, &hits,
                                      target_hits_only ? target : 0);
    // The nearest hit (the first of equal ones); in push mode a ray that starts in or meets a
    // wall goes on through it.
    RayHit best;  // no hit yet
    for (int k = 0; k < packet.count; ++k) {
      if (hits.id[k] == kHitNone) continue;
      RayHit hit;  // the whole hit, made only where it is needed
      const bool bin = push && hits.id[k] == kHitBin;
      if (bin) {
        hit = hits.Full(k, dir_f);
        Ray ray;
        ray.origin = {packet.x[k], packet.y[k], packet.z[k]};
        ray.dir = dir_f;
        ray.tmax = tmax;
        if (OwnerOf(hit, (ray.origin + hit.t * ray.dir).cast<double>()) == kOwnerWall) {
          hit = IntersectSkippingWalls(ray);
          if (!hit.hit()) continue;
        }
      }
      const float t = bin ? hit.t : hits.t[k];
      if (!best.hit() || t < best.t) best = bin ? hit : hits.Full(k, dir_f);
    }
    if (stats != nullptr) stats->exact_rays += packet.count;
    auto fails = [&] {
      if (first_side != nullptr) *first_side = side;
      return result;
    };
    if (!best.hit() || best.id != target) return fails();
    t_side[side] = best.t;
    const Eigen::Vector3d n = SurfaceNormalAt(geometry_, annotate_options_, best, dir);
    q_side[side] = std::abs(n.dot(c));
    if (q_side[side] < cos_friction_) {
      if (stats != nullptr) stats->exact_normal_fails += 1;
      return fails();
    }
  }
  const double width = span - t_side[0] - t_side[1];
  result.contact_X[0] = X_left + t_side[0];
  result.contact_X[1] = X_right - t_side[1];
  result.width_m = static_cast<float>(width);
  result.quality = static_cast<float>(std::min(q_side[0], q_side[1]));
  result.ok = width >= finger_.min_opening_m && width <= jaws_.max_opening_m;
  return result;
}

struct FingerLabeler::EvaluateScratch {
  std::unordered_map<ExactKey, ExactResult, ExactKeyHash> cache;  // the task's exact checks
  SweepHint descend_hint, closing_hint;
  int failing_side = 0;  // the jaw side that failed the last exact check (ExactCheck)
};

void FingerLabeler::Evaluate(const AngleTask& task, bool push, const RotatedMaps& r,
                             std::vector<BinResult>* results, FingerLabelStats* stats) const {
  EvaluateScratch scratch;
  scratch.cache.reserve(4096);
  const int step = refine_step_;
  for (const PixelTask& item : task.items) {
    if (step == 1 || on_lattice_[item.slot]) {
      EvaluateItem(item, task.phi, push, r, &scratch, results, stats);
    }
  }
  if (step == 1) return;
  // The lattice's verdicts of this task, by lattice cell: (id, bin + 1, verdict), 0 = none.
  thread_local std::vector<uint32_t> codes;
  codes.assign(static_cast<size_t>(cells_x_) * cells_y_, 0);
  for (const PixelTask& item : task.items) {
    if (!on_lattice_[item.slot]) continue;
    const ObjectPixel& px = pixels_[item.slot];
    const BinResult& br = (*results)[ResultIndex(item.slot, item.bin)];
    uint32_t verdict = 1;  // failure (first pass) or no push (push pass)
    if (push) {
      verdict += br.push ? 1 : 0;
    } else if (br.quality >= 0.0f) {
      verdict = 2;
      while (verdict - 2 < depths_.size() &&
             static_cast<float>(depths_[verdict - 2]) != br.depth_m) {
        ++verdict;
      }
    }
    codes[static_cast<size_t>(px.v / step) * cells_x_ + px.u / step] =
        (static_cast<uint32_t>(px.id) << 16) | (static_cast<uint32_t>(item.bin + 1) << 8) | verdict;
  }
  // Each lattice cell's agreement per bin, decided once for the pixels inside it.
  thread_local std::vector<int8_t> cell_agrees;
  cell_agrees.assign(static_cast<size_t>(cells_x_) * cells_y_ * kNumAngleBins, -1);
  for (const PixelTask& item : task.items) {
    if (on_lattice_[item.slot]) continue;
    if (CopyFromLattice(item, push, step, codes, &cell_agrees, results)) {
      if (stats != nullptr) stats->lattice_copies += 1;
      continue;
    }
    EvaluateItem(item, task.phi, push, r, &scratch, results, stats);
  }
}

void FingerLabeler::EvaluateItem(const PixelTask& item, double phi, bool push, const RotatedMaps& r,
                                 EvaluateScratch* scratch, std::vector<BinResult>* results,
                                 FingerLabelStats* stats) const {
  const HeightMap& m = map_;
  const double h = m.h;
  const double cs = r.cs, sn = r.sn;
  const double half_open_cells = jaws_.max_opening_m / (2 * h);
  const double footprint_cells = (jaws_.max_opening_m + jaws_.thickness_m) / (2 * h);
  const double quantum = options_.level_quantum_m;
  const int rows_out = r.rows_out;
  const double half_w = jaws_.width_m / 2;
  const int nx = r.nx, ny = r.ny;
  const ObjectPixel& px = pixels_[item.slot];
  BinResult& out = (*results)[ResultIndex(item.slot, item.bin)];
  if (stats != nullptr) stats->candidates += 1;
  if (!holds_[px.id]) return;
  const double X = px.x * cs + px.y * sn, Y = -px.x * sn + px.y * cs;
  const double Xc = (X - r.X0) / h, Yc = (Y - r.Y0) / h;
  const int J = static_cast<int>(std::floor(Yc));
  const int I_fl = static_cast<int>(std::floor(Xc - footprint_cells));
  const int I_fr = static_cast<int>(std::floor(Xc + footprint_cells));
  if (J - rows_out < 0 || J + rows_out >= ny || I_fl < 0 || I_fr >= nx) return;  // off map
  const int I_lo = static_cast<int>(std::ceil(Xc - half_open_cells - 0.5));
  const int I_hi = static_cast<int>(std::floor(Xc + half_open_cells - 0.5));
  const size_t row0 = static_cast<size_t>(J) * nx;
  // Push: only where the walls removed from the maps lie under the gripper's reach (the
  // fingers' windows and the closing line between them); elsewhere the maps are the
  // first pass's, and so is the verdict.
  if (push) {
    if (stats != nullptr) stats->push_candidates += 1;
    if (r.WallsIn(I_fl - r.cols_out, I_fr + r.cols_out, J - rows_out, J + rows_out) == 0) {
      if (stats != nullptr) stats->push_no_wall += 1;
      return;
    }
  }
  int scan_lo = I_lo, scan_hi = I_hi;
  // Each finger's footprint samples, scanned once (at the first depth that needs them).
  const float deepest_tip = static_cast<float>(px.depth + depths_.front());
  bool scanned[2] = {false, false};
  FootprintSamples samples[2];
  bool swept_clear = false;  // the exact sweep found both fingers clear to a deeper tip
  for (double d : depths_) {
    const double tip = px.depth + d;
    const int64_t level_q = std::llround(tip / quantum);
    const double level = level_q * quantum;
    const float lv = static_cast<float>(level);
    // (a) both open fingers descend to the tip without touching anything.
    const float tip_f = static_cast<float>(tip);
    const bool clear_l = r.footprint_out[row0 + I_fl] > tip_f;
    const bool clear_r = r.footprint_out[row0 + I_fr] > tip_f;
    if (!clear_l || !clear_r) {
      if (r.footprint_in[row0 + I_fl] <= tip_f || r.footprint_in[row0 + I_fr] <= tip_f) {
        continue;  // surely blocked
      }
      // Something near a footprint's edge: the samples with the exact rectangle, then,
      // where a sample is within a cell of it, the exact swept-solid test (push
      // candidates, whose walls are removed from the maps, count as blocked there).
      bool near = false, blocked = false;
      for (int side = 0; side < 2 && !blocked; ++side) {
        if (side == 0 ? clear_l : clear_r) continue;
        if (!scanned[side]) {
          samples[side] = ScanFootprint(r, X, Y, J, side == 0 ? I_fl : I_fr, side == 0 ? -1.0 : 1.0,
                                        deepest_tip);
          scanned[side] = true;
        }
        blocked = samples[side].inside <= tip_f;
        near = near || samples[side].near <= tip_f;
      }
      if (blocked) continue;
      if (near && !swept_clear) {  // clear to a deeper tip is clear to this one
        if (push) continue;
        if (stats != nullptr) stats->clearance_sweeps += 1;
        if (!FingersDescendClear(px, phi, d, &scratch->descend_hint)) continue;
        swept_clear = true;
      }
    }
    if (stats != nullptr) stats->clearance_passed += 1;
    // (b) the first occupied cells from each jaw (2.5D contacts) over the outer window, so
    // that nothing the pads can meet is passed over.
    // Levels fall from depth to depth, so the contacts only move inwards: each scan
    // starts where the previous one stopped.
    const float* row = r.width_out.data() + row0;
    int xl = -1, xr = -1;
    for (int I = scan_lo; I <= scan_hi; ++I) {
      if (row[I] < lv) {
        xl = I;
        break;
      }
    }
    if (xl < 0) break;  // nothing between the jaws at this level, nor higher up
    for (int I = scan_hi; I >= xl; --I) {
      if (row[I] < lv) {
        xr = I;
        break;
      }
    }
    scan_lo = xl;
    scan_hi = xr;
    // Whose they are: all the target's, or another surface near or on the pads.
    double top[2] = {kInf, kInf};
    bool foreign = false, surely_foreign = false;
    for (int side = 0; side < 2; ++side) {
      const int I = side == 0 ? xl : xr;
      bool target_here = false, foreign_inside = false;
      for (int j = J - rows_out; j <= J + rows_out; ++j) {
        const size_t idx = static_cast<size_t>(j) * nx + I;
        const float dv = r.depth[idx];
        if (dv >= lv) continue;
        top[side] = std::min<double>(top[side], dv);
        if (r.owner[idx] == px.id) {
          target_here = true;
          continue;
        }
        // Another surface: where its sample lies across the pad (exactly).
        const HeightMap::Cell& src = r.source[idx];
        if (src.i < 0) continue;
        const double across = std::abs(m.RotatedRay(src, cs, sn).y() - Y);
        if (across > half_w + h) continue;  // beside the pad, more than a cell away
        foreign = true;
        foreign_inside = foreign_inside || across <= half_w;
      }
      surely_foreign = surely_foreign || (foreign_inside && !target_here);
    }
    if (surely_foreign) continue;
    // (b, c) exact contacts, cached per closing line, contact cells, tip level and target
    // (ExactKey). With another surface near the pads, the rays find the target's contacts
    // (passing other surfaces) and the pads' exact sweep to them, at this pixel's own
    // position, must meet nothing but the target.
    const bool target_hits_only = foreign && !push;
    const ExactKey key{J, xl, xr, level_q, px.id, target_hits_only};
    auto it = options_.exact_cache ? scratch->cache.find(key) : scratch->cache.end();
    ExactResult exact;
    if (it != scratch->cache.end()) {
      exact = it->second;
      if (stats != nullptr) stats->cache_hits += 1;
    } else {
      exact = ExactCheck(r, r.Y0 + (J + 0.5) * h, xl, xr, level, top[0], top[1], px.id, push,
                         target_hits_only, stats, &scratch->failing_side);
      if (options_.exact_cache) scratch->cache.emplace(key, exact);
    }
    if (exact.ok && foreign && !push) {
      if (stats != nullptr) stats->closing_sweeps += 1;
      if (!PadsCloseOnTargetOnly(px, phi, d, X, exact, &scratch->closing_hint)) continue;
    }
    if (!exact.ok) continue;
    if (push) {
      out.push = true;
    } else {
      out.width_m = exact.width_m;
      out.depth_m = static_cast<float>(d);
      out.quality = exact.quality;
    }
    break;  // deepest success found
  }
}

bool FingerLabeler::CopyFromLattice(const PixelTask& item, bool push, int step,
                                    const std::vector<uint32_t>& codes,
                                    std::vector<int8_t>* cell_agrees,
                                    std::vector<BinResult>* results) const {
  const int w = surface_.width, h = surface_.height;
  const ObjectPixel& px = pixels_[item.slot];
  const int u0 = px.u - px.u % step, v0 = px.v - px.v % step, u1 = u0 + step, v1 = v0 + step;
  if (u1 >= w || v1 >= h) return false;
  const int k = item.bin;
  const int cu0 = u0 / step, cv0 = v0 / step;
  auto code_at = [&](int cu, int cv) { return codes[static_cast<size_t>(cv) * cells_x_ + cu]; };
  // The corner's verdict, if this task evaluated the same bin there on the same object.
  const uint32_t code00 = code_at(cu0, cv0);
  if ((code00 >> 8) != ((static_cast<uint32_t>(px.id) << 8) | static_cast<uint32_t>(k + 1))) {
    return false;
  }
  int8_t& agrees = (*cell_agrees)[(static_cast<size_t>(k) * cells_y_ + cv0) * cells_x_ + cu0];
  if (agrees < 0) {
    // The four corners must see the object; they and the lattice points of the eight
    // neighbouring cells that see it must agree (a lattice point of the object that this task
    // did not evaluate, or not in this bin, does not): a verdict boundary one lattice step
    // away can reach into this cell between its corners.
    agrees = 1;
    for (int j = -1; j <= 2 && agrees; ++j) {
      for (int i = -1; i <= 2 && agrees; ++i) {
        const int cu = cu0 + i, cv = cv0 + j;
        if (cu < 0 || cv < 0 || cu * step >= w || cv * step >= h) continue;
        const bool corner = i >= 0 && i <= 1 && j >= 0 && j <= 1;
        if (id_of_[static_cast<size_t>(cv * step) * w + cu * step] != px.id) {
          if (corner) agrees = 0;
          continue;
        }
        if (code_at(cu, cv) != code00) agrees = 0;
      }
    }
  }
  if (!agrees) return false;
  auto lattice = [&](int u, int v) -> const BinResult& {
    return (*results)[ResultIndex(slot_of_[static_cast<size_t>(v) * w + u], k)];
  };
  const BinResult* c00 = &lattice(u0, v0);
  BinResult& out = (*results)[ResultIndex(item.slot, k)];
  if (push) {
    out.push = c00->push;
    return true;
  }
  if (c00->quality < 0.0f) return true;  // a failure, as the result starts
  const BinResult& c10 = lattice(u1, v0);
  const BinResult& c01 = lattice(u0, v1);
  const BinResult& c11 = lattice(u1, v1);
  const float fu = static_cast<float>(px.u - u0) / step, fv = static_cast<float>(px.v - v0) / step;
  auto lerp = [&](float a00, float a10, float a01, float a11) {
    return (1 - fv) * ((1 - fu) * a00 + fu * a10) + fv * ((1 - fu) * a01 + fu * a11);
  };
  out.width_m = lerp(c00->width_m, c10.width_m, c01.width_m, c11.width_m);
  out.quality = lerp(c00->quality, c10.quality, c01.quality, c11.quality);
  out.depth_m = c00->depth_m;
  return true;
}

void FingerLabeler::Run(int threads, int stride_option, ViewRecord* view, FingerLabelStats* stats) {
  const auto t0 = Clock::now();
  const int w = surface_.width, hgt = surface_.height;
  Raster<uint8_t> label(w, hgt, 1, kLabelBackground);
  Raster<uint16_t> angles(w, hgt, 1, 0);
  Raster<uint8_t> push(w, hgt, 1, 0);
  Raster<float> width(w, hgt, 1, 0.0f), depth(w, hgt, 1, 0.0f), angle(w, hgt, 1, 0.0f);
  const int stride = std::max(1, stride_option);
  // Every object pixel: the maps are laid out over all of them, whichever are evaluated.
  CollectPixels();
  if (!pixels_.empty() && !depths_.empty()) {
    BuildHeightMap(threads, stats);
    BuildTasks();
    refine_step_ = stride > 1 ? 1 : std::max(1, options_.refine_step);
    slot_of_.assign(static_cast<size_t>(w) * hgt, -1);
    id_of_.assign(static_cast<size_t>(w) * hgt, 0);
    on_lattice_.resize(pixels_.size());
    for (size_t s = 0; s < pixels_.size(); ++s) {
      const ObjectPixel& px = pixels_[s];
      slot_of_[static_cast<size_t>(px.v) * w + px.u] = static_cast<int>(s);
      id_of_[static_cast<size_t>(px.v) * w + px.u] = px.id;
      on_lattice_[s] = px.u % refine_step_ == 0 && px.v % refine_step_ == 0;
    }
    cells_x_ = (w + refine_step_ - 1) / refine_step_;
    cells_y_ = (hgt + refine_step_ - 1) / refine_step_;
    auto evaluated = [&](int s) {
      return stride == 1 || (pixels_[s].u % stride == 0 && pixels_[s].v % stride == 0);
    };
    if (stride > 1) {  // only the stride's lattice (the others copy their block below)
      for (AngleTask& task : tasks_) {
        task.items.erase(
            std::remove_if(task.items.begin(), task.items.end(),
                           [&](const PixelTask& item) { return !evaluated(item.slot); }),
            task.items.end());
      }
    }
    // Reused view after view by the calling thread (tens of MB: fresh ones cost their page
    // faults every view); a reference, so the workers below write into this thread's one.
    thread_local std::vector<BinResult> results_buffer;
    std::vector<BinResult>& results = results_buffer;
    results.assign(pixels_.size() * kNumAngleBins, BinResult{});
    std::vector<FingerLabelStats> worker_stats(threads);
    auto run_tasks = [&](const std::vector<AngleTask>& tasks, bool push) {
      std::atomic<size_t> next_task{0};
      ParallelFor(threads, threads, [&](int worker) {
        thread_local RotatedMaps maps;  // reused task after task, view after view
        FingerLabelStats* ws = &worker_stats[worker];
        for (size_t t = next_task++; t < tasks.size(); t = next_task++) {
          if (tasks[t].items.empty()) continue;
          const auto r0 = Clock::now();
          Rotate(tasks[t], push, &maps);
          ws->rotate_filter_ms += MsSince(r0);
          const auto e0 = Clock::now();
          Evaluate(tasks[t], push, maps, &results, ws);
          ws->evaluate_ms += MsSince(e0);
        }
      });
    };
    run_tasks(tasks_, false);
    if (options_.push) {
      const auto push_t0 = Clock::now();
      int64_t first_pass_exact_checks = 0;
      for (const FingerLabelStats& s : worker_stats) first_pass_exact_checks += s.exact_checks;
      // Push candidates: only pixels without any success, once more with the walls removed.
      std::vector<bool> failed(pixels_.size(), true);
      for (size_t s = 0; s < pixels_.size(); ++s) {
        for (int k = 0; k < kNumAngleBins; ++k) {
          if (results[ResultIndex(s, k)].quality >= 0.0f) failed[s] = false;
        }
      }
      for (AngleTask& task : tasks_) {
        task.items.erase(std::remove_if(task.items.begin(), task.items.end(),
                                        [&](const PixelTask& item) { return !failed[item.slot]; }),
                         task.items.end());
      }
      run_tasks(tasks_, true);
      if (stats != nullptr) {
        stats->push_ms += MsSince(push_t0);
        for (const FingerLabelStats& s : worker_stats) stats->push_exact_checks += s.exact_checks;
        stats->push_exact_checks -= first_pass_exact_checks;
      }
    }
    if (stats != nullptr) {
      for (const FingerLabelStats& s : worker_stats) {
        stats->candidates += s.candidates;
        stats->lattice_copies += s.lattice_copies;
        stats->clearance_passed += s.clearance_passed;
        stats->exact_checks += s.exact_checks;
        stats->exact_rays += s.exact_rays;
        stats->cache_hits += s.cache_hits;
        stats->clearance_sweeps += s.clearance_sweeps;
        stats->closing_sweeps += s.closing_sweeps;
        stats->exact_normal_fails += s.exact_normal_fails;
        stats->push_candidates += s.push_candidates;
        stats->push_no_wall += s.push_no_wall;
        stats->rotate_filter_ms += s.rotate_filter_ms;
        stats->evaluate_ms += s.evaluate_ms;
      }
    }
    for (size_t s = 0; s < pixels_.size(); ++s) {
      if (!evaluated(static_cast<int>(s))) continue;
      const ObjectPixel& px = pixels_[s];
      uint16_t bits = 0;
      int best = -1;
      bool any_push = false;
      for (int k = 0; k < kNumAngleBins; ++k) {
        const BinResult& br = results[ResultIndex(s, k)];
        any_push = any_push || br.push;
        if (br.quality < 0.0f) continue;
        bits |= static_cast<uint16_t>(1u << k);
        if (best < 0 || br.quality > results[ResultIndex(s, best)].quality) best = k;
      }
      angles.at(px.u, px.v) = bits;
      label.at(px.u, px.v) = bits != 0 ? kLabelSuccess : kLabelFailure;
      push.at(px.u, px.v) = bits == 0 && any_push ? 1 : 0;
      if (best >= 0) {
        const BinResult& br = results[ResultIndex(s, best)];
        width.at(px.u, px.v) = br.width_m;
        depth.at(px.u, px.v) = br.depth_m;
        angle.at(px.u, px.v) = static_cast<float>(AngleBinCentreRad(best));
      }
    }
  }
  FillStrideBlocks(
      surface_, stride, [&](uint32_t id) { return IsObject(id); }, &label,
      [&](int u, int v, int su, int sv) {
        label.at(u, v) = label.at(su, sv);
        angles.at(u, v) = angles.at(su, sv);
        push.at(u, v) = push.at(su, sv);
        width.at(u, v) = width.at(su, sv);
        depth.at(u, v) = depth.at(su, sv);
        angle.at(u, v) = angle.at(su, sv);
      });
  view->labels_u8["finger"] = std::move(label);
  view->labels_u16["finger_angles"] = std::move(angles);
  if (options_.push) {
    view->labels_u8["finger_push"] = std::move(push);
  } else {
    view->labels_u8.erase("finger_push");  // none of an earlier labelling either
  }
  view->scores["finger_width"] = std::move(width);
  view->scores["finger_depth"] = std::move(depth);
  view->scores["finger_angle"] = std::move(angle);
  if (stats != nullptr) stats->total_ms += MsSince(t0);
}

}  // namespace

Eigen::Vector3d FingerClosingDirection(const CameraIntrinsics& intrinsics,
                                       const Eigen::Matrix4d& world_from_cam,
                                       const Eigen::Vector3d& p_in_cam, double theta_rad,
                                       const Eigen::Vector3d& approach_world) {
  const Eigen::Matrix3d world_from_cam_rot = world_from_cam.topLeftCorner<3, 3>();
  const Eigen::Vector3d a = (world_from_cam_rot.transpose() * approach_world).normalized();
  // Back-projected image direction: the plane through the camera centre, p and this
  // direction holds every 3D direction whose image at p runs along theta.
  const Eigen::Vector3d dir_in_cam =
      intrinsics.K.inverse() * Eigen::Vector3d(std::cos(theta_rad), std::sin(theta_rad), 0.0);
  const Eigen::Vector3d plane_normal = p_in_cam.cross(dir_in_cam);
  Eigen::Vector3d c = plane_normal.cross(a);
  if (c.norm() < 1e-12) c = dir_in_cam - dir_in_cam.dot(a) * a;  // plane contains a
  c.normalize();
  if (c.dot(dir_in_cam) < 0.0) c = -c;
  return world_from_cam_rot * c;
}

void LabelFinger(const SceneGeometry& geometry, const GripperModel& gripper,
                 const AnnotateOptions& options, const FingerLabelOptions& finger_options,
                 const SurfaceMap& surface, int threads, ViewRecord* view, FingerLabelStats* stats,
                 const SweepIndex* sweep_index) {
  finger_options.Check();
  if (surface.width <= 0 || surface.height <= 0 ||
      surface.hits.size() != static_cast<size_t>(surface.width) * surface.height) {
    throw InputError("LabelFinger: the surface map has no pixels or the wrong size");
  }
  FingerLabeler labeler(geometry, gripper, options, finger_options, surface, sweep_index);
  labeler.Run(ResolveThreads(threads), options.stride, view, stats);
}

void LabelFinger(const SceneGeometry& geometry, const GripperModel& gripper,
                 const AnnotateOptions& options, const SurfaceMap& surface, int threads,
                 ViewRecord* view, const SweepIndex* sweep_index) {
  LabelFinger(geometry, gripper, options, options.finger_label, surface, threads, view, nullptr,
              sweep_index);
}

namespace {

// The `finger` labeler (labeler.h).
class FingerMapsLabeler : public Labeler {
 public:
  void Label(const LabelContext& c, ViewRecord* view) const override {
    LabelFinger(*c.geometry, *c.gripper, *c.options, *c.surface, c.threads, view, c.sweep_index);
  }
  bool uses_sweep_index() const override { return true; }
};

}  // namespace

std::unique_ptr<Labeler> MakeFingerLabeler() { return std::make_unique<FingerMapsLabeler>(); }

}  // namespace bingrasp
