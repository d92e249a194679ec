// Analytic per-pixel grasp labels of one rendered view, from the scene's exact geometry.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "annotate/gripper.h"
#include "formats/parallel.h"  // ParallelRows, used by every labeler
#include "formats/scene.h"
#include "geometry/primary_cast.h"
#include "geometry/scene_geometry.h"

namespace bingrasp {

class ConfigMap;
class ConfigWriter;
class SweepIndex;

// The reference axis for "reachable" (suction) and the top-down finger approach.
enum class ApproachReference { kCameraAxis, kWorldDown };

class OptionTable;

// Config section `annotate.finger_label`: the finger labeller's discretisation.
struct FingerLabelOptions {
  double cell_m = 0.001;                   // height-map cell along the grasp plane
  double level_quantum_m = 0.001;          // tip levels are rounded to this (exact-check cache key)
  double world_down_angle_step_deg = 3.0;  // rotated-grid spacing for world-down approach
  int max_grid_cells = 2048;               // per side; a coarser cell is used beyond it

  void Declare(OptionTable* table);  // the one declaration of every key (annotate.cpp)
  static FingerLabelOptions FromConfig(const ConfigMap& section);
  void Write(ConfigWriter* out) const;
  void Check() const;  // throws InputError naming the field
};

// Config section `annotate:`.
struct AnnotateOptions {
  int stride = 1;  // label every stride-th pixel (1 = all); others copy their block's label
  // Speed-up with stride 1: evaluate every refine_step-th pixel (default 2) first, then exactly
  // every pixel whose cell corners disagree (object, label or mode); pixels inside agreeing cells
  // copy the label and interpolate the scores. 1 = evaluate every pixel exactly. Only
  // features narrower than refine_step pixels that no corner sees can be missed.
  int refine_step = 2;
  ApproachReference approach = ApproachReference::kCameraAxis;
  double region_edge_distance_m = 0.05;    // labels/region: edge if this close to a wall
  double region_corner_distance_m = 0.08;  // corner if this close to two walls
  // The labelers to run, by name (annotate/labeler.h: suction, finger, region, and any
  // registered since); each writes its own maps.
  std::vector<std::string> labelers{"suction", "finger", "region"};
  // Interpolate the mesh's vertex normals at the hit (barycentric) instead of the flat
  // triangle normal, where the two agree within smooth_normal_max_deg (so hard edges of
  // boxes keep their face normal). Curved tessellated objects then get their true normal.
  bool smooth_normals = true;
  double smooth_normal_max_deg = 30.0;
  // Object pixels where the simulated sensor reports no depth (view.depth == 0: glass, metal,
  // shadows): `keep` labels them from the exact geometry like every other pixel (a network
  // then learns grasps where its input has holes); `ignore` makes their suction and finger
  // labels 255 (no finger angles, no suction mode, no push) so that training skips them.
  // Recorded with the other options in the scene's config.
  enum class InvalidDepth { kKeep, kIgnore };
  InvalidDepth invalid_depth = InvalidDepth::kKeep;
  FingerLabelOptions finger_label;

  void Declare(OptionTable* table);  // the one declaration of every key (annotate.cpp)
  static AnnotateOptions FromConfig(const ConfigMap& section);  // section "annotate"
  void Write(ConfigWriter* out) const;
  void Check() const;
};

// What lies under every pixel of a view, from exact geometry: the renderer's primary hits
// (gen/render.h PrimaryCast, shared with the rendered instance and depth_gt maps, or cast
// again by the same code, bit-identical), so a label is 0 exactly where instance is 0.
struct SurfaceMap {
  int width = 0;
  int height = 0;
  std::vector<RayHit> hits;                  // row-major, one per pixel
  std::vector<Eigen::Vector3f> point_world;  // hit points (undefined where !hit)
  Eigen::Matrix4d world_from_cam = Eigen::Matrix4d::Identity();
  CameraIntrinsics intrinsics;
  // Unit approach direction for top-down grasps in world (camera axis or world down).
  Eigen::Vector3d reference_approach_world = -Eigen::Vector3d::UnitZ();
  const RayHit& at(int u, int v) const { return hits[static_cast<size_t>(v) * width + u]; }
};
SurfaceMap CastPrimary(const SceneGeometry& geometry, const CameraIntrinsics& intrinsics,
                       const Eigen::Matrix4d& world_from_cam, ApproachReference approach,
                       int threads);
// The SurfaceMap of a view from the primary hits its render cast (moved from `cast`).
SurfaceMap SurfaceFromPrimary(PrimaryCast&& cast, const CameraIntrinsics& intrinsics,
                              const Eigen::Matrix4d& world_from_cam, ApproachReference approach);

// Runs the labelers of options.labelers on `view` (by default labels/suction,
// labels/suction_mode, scores/suction_seal, scores/suction_wrench, labels/finger,
// labels/finger_angles, labels/finger_push, scores/finger_width, scores/finger_depth and
// labels/region, replacing earlier ones).
// Also writes view->normals: the normal the labels use (SurfaceNormalAt, camera frame) at
// every hit pixel, so the stored map is the one behind the labels.
// `sweep_index`: the scene's (annotate/sweep.h), shared by its views; null builds one.
// `primary`: the view's render primary hits (moved from; null: cast again, identically).
void AnnotateView(const SceneGeometry& geometry, const GripperModel& gripper,
                  const AnnotateOptions& options, int threads, ViewRecord* view,
                  const SweepIndex* sweep_index = nullptr, PrimaryCast* primary = nullptr);
// annotate.invalid_depth: ignore on a labelled view: object pixels without sensor depth get
// suction and finger label 255 (and no mode, angles or push). AnnotateView calls it.
void IgnoreInvalidDepth(ViewRecord* view);
// AnnotateView for every view of `scene` (geometry built once from it, reused per view).
// `primaries`: one per view from RenderView (moved from), or null.
void AnnotateScene(const SceneGeometry& geometry, const GripperModel& gripper,
                   const AnnotateOptions& options, int threads, SceneRecord* scene,
                   std::vector<PrimaryCast>* primaries = nullptr);

// The labels/ attributes of a view labelled with `gripper` and `options` (kLabelAttrNames):
// both as resolved YAML, and the gripper text's sha256.
std::map<std::string, std::string> LabelProvenance(const GripperModel& gripper,
                                                   const AnnotateOptions& options);

}  // namespace bingrasp
