// The options of the analytic labels (config section `annotate:`), below the labelers.
#pragma once

#include <string>
#include <vector>

namespace bingrasp {

class ConfigMap;
class ConfigWriter;
class OptionTable;

// The reference axis for "reachable" (suction) and the top-down finger approach.
enum class ApproachReference { kCameraAxis, kWorldDown };

// Config section `annotate.finger_label`: the finger labeller's discretisation.
struct FingerLabelOptions {
  double cell_m = 0.001;                   // height-map cell along the grasp plane
  double level_quantum_m = 0.001;          // tip levels are rounded to this (exact-check cache key)
  double world_down_angle_step_deg = 3.0;  // rotated-grid spacing for world-down approach
  int max_grid_cells = 2048;               // per side; a coarser cell is used beyond it
  // With annotate.stride 1: evaluate every refine_step-th pixel first, then exactly every
  // pixel whose lattice cell and its neighbours disagree in any bin's verdict (success, tip
  // depth, push) or best bin; pixels inside agreeing cells copy it and interpolate the width.
  // 1 = every pixel exactly.
  int refine_step = 2;
  // Reuse exact contact checks between grasps of the same target that share the closing
  // line, both contact cells and the tip level (false: every check casts its own rays; the
  // same labels, slower: a way to check that).
  bool exact_cache = true;
  // labels/finger_push: the second pass over the pixels without a successful angle, bin walls
  // removed (about 45 % of the finger labels' time). false: no push pass, no finger_push map.
  bool push = true;

  void Declare(OptionTable* table);  // the one declaration of every key (annotate_options.cpp)
  static FingerLabelOptions FromConfig(const ConfigMap& section);
  void Write(ConfigWriter* out) const;
  void Check() const;  // throws InputError naming the field
};

// Config section `annotate:`.
struct AnnotateOptions {
  int stride = 1;  // label every stride-th pixel (1 = all); others copy their block's label
  // Speed-up with stride 1: evaluate every refine_step-th pixel (default 2) first, then exactly
  // every pixel whose cell corners disagree (object, label or mode); pixels inside agreeing cells
  // copy the label and interpolate the scores, a failure only where the pixel's own reach,
  // wrench and sweeps prove it (suction.cpp, LabelSuction). 1 = evaluate every pixel exactly.
  // Only features narrower than refine_step pixels that no corner sees can be missed.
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

  void Declare(OptionTable* table);  // the one declaration of every key (annotate_options.cpp)
  static AnnotateOptions FromConfig(const ConfigMap& section);  // section "annotate"
  void Write(ConfigWriter* out) const;
  void Check() const;
};

}  // namespace bingrasp
