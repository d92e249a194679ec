// Analytic suction labels (labels/suction, labels/suction_mode, scores/suction_seal,
// scores/suction_wrench) from a view's SurfaceMap and the scene's exact geometry.
//
// A grasp at surface point p with unit outward normal n, approaching along a = -n (or
// vertically in the collision-avoidance mode), succeeds when all hold:
//  (a) reachable: angle(a, reference axis) <= suction.max_approach_angle_deg;
//  (b) seal: K = ring_points lip points at cup_radius r in the plane through p normal to a,
//      each projected onto the surface along a, land on the same object; with z_k their
//      heights above that cup plane, the lip deformation d = max z_k - min z_k (how far the
//      lip bends between the first and the last ring contact) <= seal_tolerance; inner rings
//      (radii r j / (inner_rings + 1)) land on the same object (no hole) and rise at most the
//      tolerance above the cup plane (no bump). Seal score = clamp(1 - m / (2 tol), 0, 1),
//      m = max(d, highest inner point), and 0 when a point misses the object or finds a
//      hole: the test passes exactly when the score is >= 0.5.
//  (c) wrench: rigid-ring vacuum model (a simplified Dex-Net 3.0 soft contact). Vacuum
//      force V = pressure pi r^2 along the cup axis; gravity F = m g at the centre of mass c,
//      torque about p: tau = (c - p) x F. With pull = the part of F pulling the object off
//      the cup and N = V - pull the net clamping force, the cup holds when pull <= V,
//      shear <= mu N (lip friction), peel torque |tau_t| <= r N (the ring hinges at its rim)
//      and torsion |tau_n| <= mu r N. u = the largest of these ratios; wrench score =
//      clamp(1 - u / 2, 0, 1): again >= 0.5 exactly when the wrench is held.
//  (d) collision: the gripper (s_out, f_open, f_dft) swept along a from standoff_m to
//      contact touches nothing: the solids each part sweeps (cup, rod, fingers, housing;
//      gripper.h frame, x = bin x projected on the cup plane), inset 0.1 mm on every face,
//      tested exactly against every triangle of the scene (annotate/sweep.h); the cup stops
//      seal_tolerance short of the cup plane (the seal test owns that slab).
// One rule for what lies over the lip: the seal test owns the slab up to seal_tolerance
// above the cup plane, the cup body (and so the collision test) everything above it. A
// foreign surface (another object, the bin) under a lip point within the slab fails the seal;
// one higher up (3 mm or 15 mm above the ring alike) is a collision of the cup: when the seal
// fails and the cup's swept solid meets anything but the target, the failure is (d), not (b),
// and the avoidance configuration is tried as for any collision (the seal score is then the
// plain configuration's, or the avoidance one's if that succeeds).
// If (a)-(c) hold but (d) fails, the collision-avoidance configuration is tried: vertical
// approach (bin -z), housing flat side (+y) towards the nearest bin wall, fingers turned by
// 90 deg about their own long axis (f_rot, width and thickness swap); (a)-(d) for that
// approach make a success of mode 2. Scores are those of the mode that decided the label.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

#include "annotate/annotate_options.h"
#include "annotate/gripper.h"
#include "annotate/surface_map.h"
#include "annotate/sweep.h"
#include "formats/scene.h"
#include "geometry/scene_geometry.h"

namespace bingrasp {

// Why a suction grasp failed (first failing check of the plain configuration, or of the
// avoidance one when plain failed only by collision).
enum class SuctionFailure : uint8_t {
  kNone = 0,
  kBackground,
  kReach,
  kSeal,
  kWrench,
  kCollision,
};

struct SuctionResult {
  uint8_t label = kLabelBackground;  // kLabelSuccess / kLabelFailure / kLabelBackground
  uint8_t mode = kSuctionModeNone;   // kSuctionModePlain / kSuctionModeAvoidance
  float seal_score = 0.0f;           // [0, 1], >= 0.5 when the seal holds
  float wrench_score = 0.0f;         // [0, 1], >= 0.5 when the wrench is held
  SuctionFailure failure = SuctionFailure::kBackground;
  bool plain_collision_free = false;  // (d) of the plain configuration (if reached)
};

// Per-scene suction evaluator: gripper sweep patterns are built once and reused for every
// pixel of every view. Evaluate() is const and thread-safe (each thread its own Scratch).
class SuctionEvaluator {
 public:
  // `index` (built from `geometry`, may be shared by every view of the scene): null builds
  // one for this evaluator.
  SuctionEvaluator(const SceneGeometry& geometry, const GripperModel& gripper,
                   const AnnotateOptions& options, const SweepIndex* index = nullptr);

  // The seal probe that broke the last seal of a configuration (a lip point or an inner
  // point, by index): the next pixel's seal tries it and its neighbours first, since
  // neighbouring pixels break on the same spot. Only the order changes, not the score.
  struct SealHint {
    enum Kind : uint8_t { kNone, kLip, kInner } kind = kNone;
    int index = 0;  // lip: k of the ring's K points (angle 2 pi k / K); inner: inner_disc_ index
  };
  struct Scratch {
    // The last colliding triangle of each sweep (sweep.h): neighbouring pixels meet it again.
    SweepHint cup_hint, plain_hint, avoidance_hint;
    SealHint plain_seal_hint, avoidance_seal_hint;
  };

  // Suction at world point p (on object `instance_id`) with unit outward normal n;
  // reference_approach_world is the unit "reachable" reference axis.
  SuctionResult Evaluate(const Eigen::Vector3d& p, const Eigen::Vector3d& n, uint32_t instance_id,
                         const Eigen::Vector3d& reference_approach_world, Scratch* scratch) const;

  // True when the grasp at p fails whatever its plain configuration's seal and cup: out of
  // reach or wrench not held, or the plain sweep collides and the avoidance configuration
  // fails (reach, wrench, sweep or its own seal). Evaluate() then gives a failure of mode
  // none; false says nothing. Skips the plain seal's rays, the bulk of Evaluate()'s cost.
  bool FailsWhateverTheSeal(const Eigen::Vector3d& p, const Eigen::Vector3d& n,
                            uint32_t instance_id, const Eigen::Vector3d& reference_approach_world,
                            Scratch* scratch) const;

  // Gripper-frame swept solids of the two configurations, exposed for tests.
  const std::vector<SweptPart>& plain_sweep() const { return plain_sweep_; }
  const std::vector<SweptPart>& avoidance_sweep() const { return avoidance_sweep_; }

  // The checks one at a time (for tests and diagnostics). `approach` is unit, into the
  // object. Seal returns the score and sets *ok.
  double SealScore(const Eigen::Vector3d& p, const Eigen::Vector3d& approach, uint32_t id, bool* ok,
                   SealHint* hint = nullptr) const;
  double WrenchScore(const Eigen::Vector3d& p, const Eigen::Vector3d& approach, uint32_t id,
                     bool* ok) const;
  // True when the gripper (world_from_gripper rotation columns x, y, z = approach) sweeping
  // to contact at p touches nothing.
  bool CollisionFree(const Eigen::Vector3d& p, const Eigen::Matrix3d& world_from_gripper,
                     const std::vector<SweptPart>& sweep, SweepHint* hint = nullptr) const;
  // Gripper orientations of the two configurations at p.
  Eigen::Matrix3d PlainFrame(const Eigen::Vector3d& approach) const;
  Eigen::Matrix3d AvoidanceFrame(const Eigen::Vector3d& p) const;

 private:
  const SceneGeometry& geometry_;
  GripperModel gripper_;
  AnnotateOptions options_;
  Eigen::Matrix3d world_from_bin_rot_;
  Eigen::Vector3d bin_origin_world_;
  std::vector<Eigen::Vector2d> ring_unit_;   // cos, sin of the lip ring, coarse ones first
  std::vector<int> ring_k_;                  // ring_unit_[i] is the ring's point ring_k_[i]
  std::vector<int> ring_pos_of_k_;           // and point k is ring_unit_[ring_pos_of_k_[k]]
  int coarse_ring_points_ = 0;               // the first these many form the early-out pass
  std::vector<Eigen::Vector2d> inner_disc_;  // inner ring samples, metres in the cup plane
  // Per object: +1 when its mesh winding is trusted (outward), 0 when not (hull fallback).
  // A seal ray that meets a trusted object's back face started inside it (the surface there
  // lies above the ray's start).
  std::vector<int> winding_trusted_;
  // Whether an approach (unit, into the object) lies within max_approach_angle_deg of the
  // reference axis.
  bool Reaches(const Eigen::Vector3d& approach, const Eigen::Vector3d& reference) const;
  // The collision-avoidance configuration at p (vertical, flat side to the nearest wall):
  // reach, wrench, sweep, then its seal. True when all hold; then *seal_score and
  // *wrench_score (when not null) get its scores.
  bool AvoidanceSucceeds(const Eigen::Vector3d& p, uint32_t id,
                         const Eigen::Vector3d& reference_approach_world, Scratch* scratch,
                         float* seal_score, float* wrench_score) const;
  double cos_max_approach_ = 1.0;  // cos of max_approach_angle_deg
  const SweepIndex* sweep_index_ = nullptr;
  std::unique_ptr<SweepIndex> owned_index_;
  std::vector<SweptPart> plain_sweep_;
  std::vector<SweptPart> avoidance_sweep_;
  std::vector<SweptPart> cup_sweep_;  // the cup of plain_sweep_ alone
};

// The outward unit normal at a primary hit (smoothed per AnnotateOptions), facing the ray.
Eigen::Vector3d SurfaceNormalAt(const SceneGeometry& geometry, const AnnotateOptions& options,
                                const RayHit& hit, const Eigen::Vector3d& ray_dir_world);

// Writes labels/suction, labels/suction_mode, scores/suction_seal, scores/suction_wrench.
// `index`: the scene's SweepIndex when the caller keeps one for all views (null: built here).
void LabelSuction(const SceneGeometry& geometry, const GripperModel& gripper,
                  const AnnotateOptions& options, const SurfaceMap& surface, int threads,
                  ViewRecord* view, const SweepIndex* index = nullptr);

}  // namespace bingrasp
