#include "annotate/suction.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "annotate/gripper_geometry.h"
#include "annotate/labeler.h"
#include "annotate/stride_fill.h"
#include "formats/parallel.h"

namespace bingrasp {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kGravity_m_s2 = 9.81;
constexpr int kCoarseRingPoints = 16;
constexpr int kHintProbes = 4;  // seal probes tried first around the last broken spot
// A refined pixel's verdict (LabelSuction): its SuctionFailure in the low bits, and whether
// the seal and the wrench scores reach 0.5.
constexpr int kFailureBits = 0x0f, kSealHolds = 0x10, kWrenchHolds = 0x20;

// Unit vector of `v` orthogonal to `n`, or of `fallback` when v is (nearly) parallel to n.
Eigen::Vector3d TangentOf(const Eigen::Vector3d& n, const Eigen::Vector3d& v,
                          const Eigen::Vector3d& fallback) {
  Eigen::Vector3d t = v - v.dot(n) * n;
  if (t.norm() < 1e-6) t = fallback - fallback.dot(n) * n;
  return t.normalized();
}

}  // namespace

Eigen::Vector3d SurfaceNormalAt(const SceneGeometry& geometry, const AnnotateOptions& options,
                                const RayHit& hit, const Eigen::Vector3d& ray_dir_world) {
  Eigen::Vector3d n = hit.normal_world.cast<double>();
  if (n.squaredNorm() < 1e-12) n = -ray_dir_world;
  n.normalize();
  if (n.dot(ray_dir_world) > 0) n = -n;  // open meshes: the side the camera sees
  if (!options.smooth_normals || hit.id == kHitNone || hit.id > geometry.objects.size()) {
    return n;
  }
  const ObjectGeometry& object = geometry.objects[hit.id - 1];
  if (object.asset == nullptr) return n;
  const TriangleMesh& mesh = object.asset->mesh;
  if (hit.prim >= mesh.triangles.size() || mesh.normals.size() != mesh.positions_m.size()) {
    return n;
  }
  const Eigen::Vector3i& tri = mesh.triangles[hit.prim];
  const double bu = hit.barycentric.x(), bv = hit.barycentric.y();
  const Eigen::Vector3d n_mesh = (1 - bu - bv) * mesh.normals[tri[0]].cast<double>() +
                                 bu * mesh.normals[tri[1]].cast<double>() +
                                 bv * mesh.normals[tri[2]].cast<double>();
  // Normals transform with the inverse transpose (uniform scale: the rotation suffices).
  Eigen::Vector3d smooth = object.normal_world_from_mesh * n_mesh;
  if (smooth.squaredNorm() < 1e-12) return n;
  smooth.normalize();
  if (smooth.dot(n) < std::cos(options.smooth_normal_max_deg * kPi / 180.0)) return n;
  return smooth;
}

SuctionEvaluator::SuctionEvaluator(const SceneGeometry& geometry, const GripperModel& gripper,
                                   const AnnotateOptions& options, const SweepIndex* index)
    : geometry_(geometry), gripper_(gripper), options_(options), sweep_index_(index) {
  world_from_bin_rot_ = geometry.bin.world_from_bin.topLeftCorner<3, 3>();
  cos_max_approach_ = std::cos(gripper.suction.max_approach_angle_deg * kPi / 180.0);
  bin_origin_world_ = geometry.bin.world_from_bin.topRightCorner<3, 1>();
  const int k_ring = gripper.suction.ring_points;
  // Coarse points (every k_ring / 16-th) first: most failing pixels fail on them.
  std::vector<char> used(k_ring, 0);
  const int coarse = std::min(kCoarseRingPoints, k_ring);
  for (int i = 0; i < coarse; ++i) {
    const int k = static_cast<int>(static_cast<long long>(i) * k_ring / coarse);
    used[k] = 1;
    ring_unit_.emplace_back(std::cos(2 * kPi * k / k_ring), std::sin(2 * kPi * k / k_ring));
    ring_k_.push_back(k);
  }
  coarse_ring_points_ = static_cast<int>(ring_unit_.size());
  for (int k = 0; k < k_ring; ++k) {
    if (!used[k]) {
      ring_unit_.emplace_back(std::cos(2 * kPi * k / k_ring), std::sin(2 * kPi * k / k_ring));
      ring_k_.push_back(k);
    }
  }
  ring_pos_of_k_.assign(k_ring, 0);
  for (int i = 0; i < k_ring; ++i) ring_pos_of_k_[ring_k_[i]] = i;
  const int inner = gripper.suction.inner_rings;
  for (int j = 1; j <= inner; ++j) {
    const double rj = gripper.suction.cup_radius_m * j / (inner + 1);
    const int n = std::max(6, (k_ring * j / (inner + 1) + 2) / 4);
    for (int i = 0; i < n; ++i) {
      // Offset by half a step so inner samples do not line up with the ring's.
      const double phi = 2 * kPi * (i + 0.5) / n;
      inner_disc_.emplace_back(rj * std::cos(phi), rj * std::sin(phi));
    }
  }
  for (const ObjectGeometry& object : geometry.objects) {
    // A closed mesh with positive volume has outward (counter-clockwise) triangles; the
    // convex-hull fallback says the winding cannot be trusted.
    const bool trusted = object.asset != nullptr &&
                         !object.asset->mass_properties.from_convex_hull &&
                         object.asset->mass_properties.volume_m3 > 0 &&
                         object.world_from_mesh.topLeftCorner<3, 3>().determinant() > 0;
    winding_trusted_.push_back(trusted ? 1 : 0);
  }
  if (sweep_index_ == nullptr) {
    owned_index_ = std::make_unique<SweepIndex>(geometry);
    sweep_index_ = owned_index_.get();
  }
  const std::unique_ptr<GripperGeometry> shape = MakeGripperGeometry(gripper);
  plain_sweep_ = shape->SuctionSweep(gripper, false, false);
  avoidance_sweep_ = shape->SuctionSweep(gripper, true, false);
  cup_sweep_ = shape->SuctionSweep(gripper, false, true);
}

bool SuctionEvaluator::Reaches(const Eigen::Vector3d& approach,
                               const Eigen::Vector3d& reference) const {
  return approach.dot(reference) >= cos_max_approach_ - 1e-12;
}

bool SuctionEvaluator::AvoidanceSucceeds(const Eigen::Vector3d& p, uint32_t id,
                                         const Eigen::Vector3d& reference_approach_world,
                                         Scratch* scratch, float* seal_score,
                                         float* wrench_score) const {
  const Eigen::Matrix3d frame = AvoidanceFrame(p);
  const Eigen::Vector3d down = frame.col(2);
  if (!Reaches(down, reference_approach_world)) return false;
  bool wrench_ok = false, seal_ok = false;
  const double wrench = WrenchScore(p, down, id, &wrench_ok);
  if (!wrench_ok) return false;
  // The sweep before the seal: it usually fails in clutter, and costs less than the seal's
  // rays.
  if (!CollisionFree(p, frame, avoidance_sweep_, &scratch->avoidance_hint)) return false;
  const double seal = SealScore(p, down, id, &seal_ok, &scratch->avoidance_seal_hint);
  if (!seal_ok) return false;
  if (seal_score != nullptr) *seal_score = static_cast<float>(seal);
  if (wrench_score != nullptr) *wrench_score = static_cast<float>(wrench);
  return true;
}

Eigen::Matrix3d SuctionEvaluator::PlainFrame(const Eigen::Vector3d& approach) const {
  const Eigen::Vector3d z = approach.normalized();
  const Eigen::Vector3d x = TangentOf(z, world_from_bin_rot_.col(0), world_from_bin_rot_.col(1));
  Eigen::Matrix3d r;
  r.col(0) = x;
  r.col(1) = z.cross(x);
  r.col(2) = z;
  return r;
}

Eigen::Matrix3d SuctionEvaluator::AvoidanceFrame(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d p_in_bin = world_from_bin_rot_.transpose() * (p - bin_origin_world_);
  const double hx = geometry_.bin.inner_size_m.x() / 2, hy = geometry_.bin.inner_size_m.y() / 2;
  // Distances to the +x, -x, +y, -y walls; ties go to the first (deterministic).
  const double d[4] = {hx - p_in_bin.x(), hx + p_in_bin.x(), hy - p_in_bin.y(), hy + p_in_bin.y()};
  const int best = static_cast<int>(std::min_element(d, d + 4) - d);
  Eigen::Vector3d wall_in_bin = Eigen::Vector3d::Zero();
  wall_in_bin[best / 2] = (best % 2 == 0) ? 1.0 : -1.0;
  Eigen::Matrix3d r;
  r.col(2) = -world_from_bin_rot_.col(2);
  r.col(1) = world_from_bin_rot_ * wall_in_bin;
  r.col(0) = r.col(1).cross(r.col(2));
  return r;
}

double SuctionEvaluator::SealScore(const Eigen::Vector3d& p, const Eigen::Vector3d& approach,
                                   uint32_t id, bool* ok, SealHint* hint) const {
  *ok = false;
  const SuctionCupModel& s = gripper_.suction;
  const double tol = s.seal_tolerance_m;
  const Eigen::Matrix3d frame = PlainFrame(approach);
  const Eigen::Vector3d t1 = frame.col(0), t2 = frame.col(1), up = -frame.col(2);
  // Rays start this far above the cup plane; a surface higher than that makes the ray start
  // inside the object (it then meets a back face) and fails the seal.
  const double start_m = 2 * tol + 0.002;
  const double lip_probe_m = 2 * start_m;                // down to start_m below the plane
  const double hole_probe_m = start_m + s.cup_radius_m;  // inner points: holes
  const Eigen::Vector3f dir = (-up).cast<float>();
  const double r = s.cup_radius_m;
  const bool object = id >= 1 && id <= geometry_.objects.size();
  const bool coherent = object && CoherentPackets(geometry_.objects[id - 1]);  // rays land on it
  const bool trusted = object && winding_trusted_[id - 1];
  // A pass casts its points in order, 16 to a packet, from start_m above the cup plane at
  // offset(i) in it, down to tmax; take(i, z) gets each point's height above the plane (+inf
  // for anything that breaks the seal: a miss, another object, the inside of this one) and
  // ends the pass by returning false.
  ProbePacket packet;
  ProbeHits hits;
  auto cast = [&](size_t count, auto offset, double tmax, auto take) {
    for (size_t first = 0; first < count; first += 16) {
      packet.count = static_cast<int>(std::min<size_t>(16, count - first));
      for (int k = 0; k < packet.count; ++k) {
        const Eigen::Vector2d q = offset(first + k);
        const Eigen::Vector3f o = (p + q.x() * t1 + q.y() * t2 + start_m * up).cast<float>();
        packet.x[k] = o.x();
        packet.y[k] = o.y();
        packet.z[k] = o.z();
      }
      geometry_.raycast.IntersectProbes(packet, dir, 0.0f, static_cast<float>(tmax), coherent,
                                        &hits);
      for (int k = 0; k < packet.count; ++k) {
        // The side comes from the mesh's own winding: a trusted one is outward and the
        // object's transform keeps it (determinant > 0).
        const bool inside = trusted && hits.back_face[k];
        const double z = hits.id[k] != id || !std::isfinite(hits.t[k]) || inside
                             ? std::numeric_limits<double>::infinity()
                             : start_m - hits.t[k];
        if (!take(first + k, z)) return false;
      }
    }
    return true;
  };
  double z_min = std::numeric_limits<double>::infinity();
  double z_max = -std::numeric_limits<double>::infinity();
  // The score is 0 once a point breaks the seal: a lip point that misses (or meets
  // another object, or the inside) or widens the lip's spread z_max - z_min to 2 tol (the
  // spread only grows), or an inner point that finds a hole. Points are given by position
  // in ring_unit_ (lip) or inner_disc_ (inner).
  auto breaks = [&](SealHint::Kind kind, int index) {
    if (hint != nullptr) *hint = {kind, index};
    return false;
  };
  // `pos(i)`: the position of the pass's i-th point.
  auto lip_pass = [&](size_t count, auto pos) {
    return cast(
        count, [&](size_t i) -> Eigen::Vector2d { return r * ring_unit_[pos(i)]; }, lip_probe_m,
        [&](size_t i, double z) {
          if (!std::isfinite(z)) return breaks(SealHint::kLip, ring_k_[pos(i)]);
          z_min = std::min(z_min, z);
          z_max = std::max(z_max, z);
          if (z_max - z_min >= 2 * tol) return breaks(SealHint::kLip, ring_k_[pos(i)]);
          return true;
        });
  };
  double m = 0.0;
  auto inner_pass = [&](size_t count, auto pos) {
    return cast(
        count, [&](size_t i) -> const Eigen::Vector2d& { return inner_disc_[pos(i)]; },
        hole_probe_m,
        [&](size_t i, double z) {
          if (!std::isfinite(z)) return breaks(SealHint::kInner, static_cast<int>(pos(i)));
          m = std::max(m, z);
          return true;
        });
  };
  auto in_order = [](size_t first) { return [first](size_t i) { return first + i; }; };
  // The spot that broke the previous seal, and its neighbours, first: a point that breaks
  // this seal too decides it, as the full scan below would. Otherwise the scan runs as
  // always (the lip heights kept here are those of rays it casts again, and the inner
  // heights are dropped), so the score does not depend on the hint.
  if (hint != nullptr && hint->kind != SealHint::kNone) {
    const bool lip = hint->kind == SealHint::kLip;
    const int n = lip ? static_cast<int>(ring_k_.size()) : static_cast<int>(inner_disc_.size());
    int probe[kHintProbes];
    const int count = std::min(kHintProbes, n);
    for (int j = 0; j < count; ++j) {
      const int index = ((hint->index + j - 1) % n + n) % n;
      probe[j] = lip ? ring_pos_of_k_[index] : index;
    }
    const auto probed = [&probe](size_t i) { return static_cast<size_t>(probe[i]); };
    if (!(lip ? lip_pass(count, probed) : inner_pass(count, probed))) return 0.0;
    m = 0.0;
    hint->kind = SealHint::kNone;
  }
  if (!lip_pass(coarse_ring_points_, in_order(0))) return 0.0;
  if (!lip_pass(ring_unit_.size() - coarse_ring_points_, in_order(coarse_ring_points_))) {
    return 0.0;
  }
  m = std::max(m, z_max - z_min);
  if (!inner_disc_.empty() && !inner_pass(inner_disc_.size(), in_order(0))) return 0.0;
  *ok = m <= tol;
  return std::clamp(1.0 - m / (2 * tol), 0.0, 1.0);
}

double SuctionEvaluator::WrenchScore(const Eigen::Vector3d& p, const Eigen::Vector3d& approach,
                                     uint32_t id, bool* ok) const {
  const SuctionCupModel& s = gripper_.suction;
  const ObjectGeometry& object = geometry_.objects[id - 1];
  const Eigen::Vector3d axis = -approach.normalized();  // out of the object, towards the cup
  const Eigen::Vector3d gravity_dir = -Eigen::Vector3d::UnitZ();  // world z is up
  const Eigen::Vector3d force = object.mass_kg * kGravity_m_s2 * gravity_dir;
  const Eigen::Vector3d torque = (object.com_in_world - p).cross(force);
  const double r = s.cup_radius_m;
  const double vacuum_n = s.vacuum_pressure_pa * kPi * r * r;
  const double pull_n = std::max(0.0, -force.dot(axis));
  const double shear_n = (force - force.dot(axis) * axis).norm();
  const double torsion_nm = std::abs(torque.dot(axis));
  const double peel_nm = (torque - torque.dot(axis) * axis).norm();
  const double clamp_n = vacuum_n - pull_n;
  auto ratio = [](double load, double limit) {
    if (load <= 0) return 0.0;
    return limit > 0 ? load / limit : std::numeric_limits<double>::infinity();
  };
  double u = ratio(pull_n, vacuum_n);
  u = std::max(u, ratio(shear_n, s.lip_friction * clamp_n));
  u = std::max(u, ratio(peel_nm, r * clamp_n));
  u = std::max(u, ratio(torsion_nm, s.lip_friction * r * clamp_n));
  *ok = u <= 1.0;
  return std::clamp(1.0 - u / 2, 0.0, 1.0);
}

bool SuctionEvaluator::CollisionFree(const Eigen::Vector3d& p,
                                     const Eigen::Matrix3d& world_from_gripper,
                                     const std::vector<SweptPart>& sweep, SweepHint* hint) const {
  return !sweep_index_->Collides(world_from_gripper, p, sweep, 0, hint);
}

SuctionResult SuctionEvaluator::Evaluate(const Eigen::Vector3d& p, const Eigen::Vector3d& n,
                                         uint32_t id,
                                         const Eigen::Vector3d& reference_approach_world,
                                         Scratch* scratch) const {
  SuctionResult result;
  if (id == kHitNone || id > geometry_.objects.size()) return result;
  result.label = kLabelFailure;
  const Eigen::Vector3d approach = -n.normalized();
  bool wrench_ok = false, seal_ok = false;
  result.wrench_score = static_cast<float>(WrenchScore(p, approach, id, &wrench_ok));
  result.seal_score =
      static_cast<float>(SealScore(p, approach, id, &seal_ok, &scratch->plain_seal_hint));
  if (!Reaches(approach, reference_approach_world)) {
    result.failure = SuctionFailure::kReach;
    return result;
  }
  // What lies over the lip (suction.h, "one rule"): inside the seal slab it fails the seal;
  // above it the cup body is there, so anything but the target is a collision of the plain
  // configuration, and the avoidance one is tried.
  bool cup_obstructed = false;
  if (!seal_ok) {
    cup_obstructed =
        sweep_index_->Collides(PlainFrame(approach), p, cup_sweep_, id, &scratch->cup_hint);
    if (!cup_obstructed) {
      result.failure = SuctionFailure::kSeal;
      return result;
    }
  }
  if (!wrench_ok) {
    result.failure = SuctionFailure::kWrench;
    return result;
  }
  if (!cup_obstructed &&
      CollisionFree(p, PlainFrame(approach), plain_sweep_, &scratch->plain_hint)) {
    result.label = kLabelSuccess;
    result.mode = kSuctionModePlain;
    result.failure = SuctionFailure::kNone;
    result.plain_collision_free = true;
    return result;
  }
  // The collision-avoidance configuration; failing leaves the plain collision verdict.
  result.failure = SuctionFailure::kCollision;
  if (!AvoidanceSucceeds(p, id, reference_approach_world, scratch, &result.seal_score,
                         &result.wrench_score)) {
    return result;
  }
  result.label = kLabelSuccess;
  result.mode = kSuctionModeAvoidance;
  result.failure = SuctionFailure::kNone;
  return result;
}

bool SuctionEvaluator::FailsWhateverTheSeal(const Eigen::Vector3d& p, const Eigen::Vector3d& n,
                                            uint32_t id,
                                            const Eigen::Vector3d& reference_approach_world,
                                            Scratch* scratch) const {
  if (id == kHitNone || id > geometry_.objects.size()) return false;
  // Evaluate()'s flow with the plain seal left open: reach and wrench fail it whatever the
  // seal says; past them, only a collision-free plain sweep (seal held) or the avoidance
  // configuration can succeed.
  const Eigen::Vector3d approach = -n.normalized();
  if (!Reaches(approach, reference_approach_world)) return true;
  bool wrench_ok = false;
  WrenchScore(p, approach, id, &wrench_ok);
  if (!wrench_ok) return true;
  if (CollisionFree(p, PlainFrame(approach), plain_sweep_, &scratch->plain_hint)) return false;
  return !AvoidanceSucceeds(p, id, reference_approach_world, scratch, nullptr, nullptr);
}

void LabelSuction(const SceneGeometry& geometry, const GripperModel& gripper,
                  const AnnotateOptions& options, const SurfaceMap& surface, int threads,
                  ViewRecord* view, const SweepIndex* index) {
  const int w = surface.width, h = surface.height;
  Raster<uint8_t> label(w, h, 1, kLabelBackground);
  Raster<uint8_t> mode(w, h, 1, kSuctionModeNone);
  Raster<float> seal(w, h, 1, 0.0f);
  Raster<float> wrench(w, h, 1, 0.0f);
  // Why each evaluated pixel came out as it did (failure reason, seal and wrench verdicts):
  // the refinement interpolates only between corners that agree in all of it, so that an
  // interpolated score never crosses 0.5 where the corners' verdicts do not.
  Raster<uint8_t> verdict(w, h, 1, 0);
  const SuctionEvaluator evaluator(geometry, gripper, options, index);
  const Eigen::Vector3d cam_centre = surface.world_from_cam.topRightCorner<3, 1>();
  const size_t num_objects = geometry.objects.size();
  auto is_object = [&](uint32_t id) { return id != kHitNone && id <= num_objects; };
  auto point_normal = [&](int u, int v, Eigen::Vector3d* p, Eigen::Vector3d* n) {
    *p = surface.point_world[static_cast<size_t>(v) * w + u].cast<double>();
    *n = SurfaceNormalAt(geometry, options, surface.at(u, v), (*p - cam_centre).normalized());
  };
  auto evaluate = [&](int u, int v, SuctionEvaluator::Scratch* scratch) {
    const RayHit& hit = surface.at(u, v);
    Eigen::Vector3d p, n;
    point_normal(u, v, &p, &n);
    const SuctionResult r =
        evaluator.Evaluate(p, n, hit.id, surface.reference_approach_world, scratch);
    label.at(u, v) = r.label;
    mode.at(u, v) = r.mode;
    seal.at(u, v) = r.seal_score;
    wrench.at(u, v) = r.wrench_score;
    verdict.at(u, v) =
        static_cast<uint8_t>(static_cast<int>(r.failure) | (r.seal_score >= 0.5f ? kSealHolds : 0) |
                             (r.wrench_score >= 0.5f ? kWrenchHolds : 0));
  };
  const int stride = std::max(1, options.stride);
  // With stride 1, refine_step > 1 evaluates a lattice first and then only the pixels
  // whose lattice corners disagree; stride > 1 is the quick look (blocks copy).
  const int step = stride > 1 ? stride : std::max(1, options.refine_step);
  const int lattice_rows = (h + step - 1) / step;
  ParallelRows(lattice_rows, threads, [&](int row_begin, int row_end) {
    SuctionEvaluator::Scratch scratch;
    for (int lr = row_begin; lr < row_end; ++lr) {
      const int v = lr * step;
      for (int u = 0; u < w; u += step) {
        if (is_object(surface.at(u, v).id)) evaluate(u, v, &scratch);
      }
    }
  });
  if (step == 1) {
    // Every pixel evaluated.
  } else if (stride > 1) {
    FillStrideBlocks(surface, stride, is_object, &label, [&](int u, int v, int su, int sv) {
      label.at(u, v) = label.at(su, sv);
      mode.at(u, v) = mode.at(su, sv);
      seal.at(u, v) = seal.at(su, sv);
      wrench.at(u, v) = wrench.at(su, sv);
    });
  } else {
    // Refinement: a pixel inside a lattice cell takes its corners' label and bilinear scores
    // when the four corners see the same object and agree in label, mode and verdict, and:
    //  - corners that failed (out of reach, wrench or collision; seal only with the wrench
    //    failing too): the pixel's own checks prove the failure (FailsWhateverTheSeal:
    //    reach, wrench, then the plain and avoidance sweeps; its plain seal is what it
    //    skips), and the lattice points of the eight neighbouring cells that see the object
    //    agree in the seal and wrench verdicts (so that an interpolated score stays on the
    //    side of 0.5 its neighbourhood is on);
    //  - other corners: those lattice points agree in label, mode and verdict as well (a
    //    verdict boundary one lattice step away can reach into the cell between its corners).
    // Where the corners and those lattice points all failed, on the same side of 0.5 in the
    // seal, but not for the same reason (or mode, or wrench verdict), the pixel's own proof
    // decides as above: its label and mode are then the exact ones, its wrench score is
    // computed at the pixel (it is analytic) and its seal score is the corners' bilinear one.
    // Any other pixel is evaluated exactly; so are cells whose corners failed the seal alone:
    // whether the cup is obstructed, and whether the avoidance configuration then fits and
    // seals, can change on a line one pixel wide that no lattice sees (all refine 2 vs 1
    // differences on the sample and YCB scenes were such lines; with these rules there were
    // none, tests/refine_test.sh). Reads lattice pixels only, so rows are independent.
    //
    // failures_around: true when the cell's four corners see object `id` and they and the lattice
    // points of the eight neighbouring cells that see it all failed, on the same side of 0.5 in the
    // seal, and not every corner failed the seal alone (a cell of seal failures is evaluated: a
    // pixel there seldom has the collision its proof needs).
    auto failures_around = [&](int u0, int v0, uint32_t id) {
      if (u0 + step >= w || v0 + step >= h) return false;
      const int seal_bit = verdict.at(u0, v0) & kSealHolds;
      bool seal_alone = true;
      for (int j = -1; j <= 2; ++j) {
        for (int i = -1; i <= 2; ++i) {
          const int cu = u0 + i * step, cv = v0 + j * step;
          if (cu < 0 || cv < 0 || cu >= w || cv >= h) continue;
          const bool corner = i >= 0 && i <= 1 && j >= 0 && j <= 1;
          if (surface.at(cu, cv).id != id) {
            if (corner) return false;
            continue;
          }
          const int vd = verdict.at(cu, cv);
          if (label.at(cu, cv) != kLabelFailure || (vd & kSealHolds) != seal_bit) return false;
          if (corner) {
            seal_alone = seal_alone &&
                         (vd & kFailureBits) == static_cast<int>(SuctionFailure::kSeal) &&
                         (vd & kWrenchHolds) != 0;
          }
        }
      }
      return !seal_alone;
    };
    ParallelRows(h, threads, [&](int row_begin, int row_end) {
      SuctionEvaluator::Scratch scratch;
      for (int v = row_begin; v < row_end; ++v) {
        const int v0 = v - v % step, v1 = v0 + step;
        for (int u = 0; u < w; ++u) {
          const int u0 = u - u % step, u1 = u0 + step;
          if (u0 == u && v0 == v) continue;
          const uint32_t id = surface.at(u, v).id;
          if (!is_object(id)) continue;
          const int corner_failure = verdict.at(u0, v0) & kFailureBits;
          const bool wrench_fails = (verdict.at(u0, v0) & kWrenchHolds) == 0;
          bool agree = u1 < w && v1 < h &&
                       (corner_failure != static_cast<int>(SuctionFailure::kSeal) || wrench_fails);
          const bool proven = label.at(u0, v0) == kLabelFailure;
          for (int j = -1; j <= 2 && agree; ++j) {
            for (int i = -1; i <= 2 && agree; ++i) {
              const int cu = u0 + i * step, cv = v0 + j * step;
              if (cu < 0 || cv < 0 || cu >= w || cv >= h) continue;
              const bool corner = i >= 0 && i <= 1 && j >= 0 && j <= 1;
              if (surface.at(cu, cv).id != id) {
                agree = !corner;
                continue;
              }
              if (proven && !corner) {
                const int scores = kSealHolds | kWrenchHolds;
                agree = (verdict.at(cu, cv) & scores) == (verdict.at(u0, v0) & scores);
                continue;
              }
              agree = label.at(cu, cv) == label.at(u0, v0) && mode.at(cu, cv) == mode.at(u0, v0) &&
                      verdict.at(cu, cv) == verdict.at(u0, v0);
            }
          }
          const float fu = static_cast<float>(u - u0) / step,
                      fv = static_cast<float>(v - v0) / step;
          auto lerp = [&](const Raster<float>& s) {
            return (1 - fv) * ((1 - fu) * s.at(u0, v0) + fu * s.at(u1, v0)) +
                   fv * ((1 - fu) * s.at(u0, v1) + fu * s.at(u1, v1));
          };
          bool proof_tried = false;
          Eigen::Vector3d p, n;
          if (agree && proven) {
            // The pixel's reach and wrench, then its sweeps; its plain seal is what it skips.
            point_normal(u, v, &p, &n);
            agree = evaluator.FailsWhateverTheSeal(p, n, id, surface.reference_approach_world,
                                                   &scratch);
            proof_tried = true;
          }
          if (!agree && !proof_tried && failures_around(u0, v0, id)) {
            // Failures all around, for different reasons: the pixel's own proof decides its
            // label; its wrench is computed, its plain seal interpolated (every lattice point
            // around is on the same side of 0.5).
            point_normal(u, v, &p, &n);
            if (evaluator.FailsWhateverTheSeal(p, n, id, surface.reference_approach_world,
                                               &scratch)) {
              bool wrench_ok = false;
              label.at(u, v) = kLabelFailure;
              mode.at(u, v) = kSuctionModeNone;
              seal.at(u, v) = lerp(seal);
              wrench.at(u, v) =
                  static_cast<float>(evaluator.WrenchScore(p, -n.normalized(), id, &wrench_ok));
              continue;
            }
          }
          if (!agree) {
            evaluate(u, v, &scratch);
            continue;
          }
          label.at(u, v) = label.at(u0, v0);
          mode.at(u, v) = mode.at(u0, v0);
          seal.at(u, v) = lerp(seal);
          wrench.at(u, v) = lerp(wrench);
        }
      }
    });
  }
  view->labels_u8["suction"] = std::move(label);
  view->labels_u8["suction_mode"] = std::move(mode);
  view->scores["suction_seal"] = std::move(seal);
  view->scores["suction_wrench"] = std::move(wrench);
}

namespace {

// The `suction` labeler (labeler.h): the scene's sweep index is shared by its views.
class SuctionLabeler : public Labeler {
 public:
  void Label(const LabelContext& c, ViewRecord* view) const override {
    LabelSuction(*c.geometry, *c.gripper, *c.options, *c.surface, c.threads, view, c.sweep_index);
  }
  bool uses_sweep_index() const override { return true; }
};

}  // namespace

std::unique_ptr<Labeler> MakeSuctionLabeler() { return std::make_unique<SuctionLabeler>(); }

}  // namespace bingrasp
