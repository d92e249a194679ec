// The annotate options' one declaration of every key (annotate_options.h).
#include "annotate/annotate_options.h"

#include <string>

#include "annotate/labeler.h"
#include "formats/config.h"
#include "formats/options.h"

namespace bingrasp {

void FingerLabelOptions::Declare(OptionTable* t) {
  t->Add("cell_m", &cell_m, "height-map cell along the grasp plane").Range(1e-5, 0.02);
  t->Add("level_quantum_m", &level_quantum_m,
         "tip levels are rounded to this (exact-check cache key)")
      .Above(0.0, 0.005);
  t->Add("world_down_angle_step_deg", &world_down_angle_step_deg,
         "rotated-grid spacing for the world-down approach")
      .Range(0.25, 15.0);
  t->Add("max_grid_cells", &max_grid_cells, "height-map cells per side; coarser beyond it")
      .Range(64, 16384);
  t->Add("refine_step", &refine_step,
         "with stride 1: evaluate every refine_step-th pixel, then exactly wherever the lattice "
         "around a cell disagrees in any bin's verdict (1 = every pixel exactly)")
      .Range(1, 16);
  t->Add("exact_cache", &exact_cache,
         "reuse exact contact checks between grasps of the same target that share the closing "
         "line, both contact cells and the tip level (false: the same labels, slower)");
  t->Add("push", &push,
         "label finger_push: a second pass, walls removed, over the pixels without a successful "
         "angle (false: no labels/finger_push map; the other finger labels are the same)");
}

FingerLabelOptions FingerLabelOptions::FromConfig(const ConfigMap& c) {
  return ReadOptions<FingerLabelOptions>(c);
}
void FingerLabelOptions::Write(ConfigWriter* w) const { WriteOptions(*this, w); }
void FingerLabelOptions::Check() const { CheckOptions(*this, "annotate.finger_label"); }

void AnnotateOptions::Declare(OptionTable* t) {
  t->Add("stride", &stride, "label every stride-th pixel (1 = all); others copy their block's")
      .Range(1, 64);
  t->Add("refine_step", &refine_step,
         "with stride 1: evaluate every refine_step-th pixel, then exactly wherever the "
         "lattice around a cell disagrees or failed the seal, or the pixel's own checks do not "
         "prove its corners' failure (1 = every pixel exactly)")
      .Range(1, 16);
  t->AddEnum("approach", &approach,
             {{"camera_axis", ApproachReference::kCameraAxis},
              {"world_down", ApproachReference::kWorldDown}},
             "reference axis for reachable suction and the top-down finger approach");
  t->Add("region_edge_distance_m", &region_edge_distance_m,
         "labels/region: edge if this close to a wall")
      .Range(0.0, 1.0);
  t->Add("region_corner_distance_m", &region_corner_distance_m,
         "labels/region: corner if this close to two walls")
      .Range(0.0, 1.0);
  t->Add("labelers", &labelers, "the labelers to run, each writing its own label maps")
      .Choices(LabelerNames())
      .MinSize(1);
  for (const char* old_key : {"suction", "finger"}) {
    t->Refuse(old_key, std::string("replaced by annotate.labelers: the list of labelers to run ") +
                           "(e.g. labelers: [suction, finger, region]; leave one out to skip it)");
  }
  // Files made before the exact sweep (annotate/sweep.h) carry the old sweep-ray spacing:
  // accepted so they can be re-labelled, and unused.
  t->Obsolete("collision_spacing_m", "sweep-ray spacing before the exact sweep (ignored)");
  t->Add("smooth_normals", &smooth_normals,
         "interpolate vertex normals where they agree with the face within "
         "smooth_normal_max_deg");
  t->Add("smooth_normal_max_deg", &smooth_normal_max_deg, "see smooth_normals").Range(0.0, 90.0);
  t->AddEnum("invalid_depth", &invalid_depth,
             {{"keep", InvalidDepth::kKeep}, {"ignore", InvalidDepth::kIgnore}},
             "object pixels without sensor depth: keep their labels, or ignore them (255)");
  finger_label.Declare(&t->Section("finger_label", "finger labeller discretisation"));
}

AnnotateOptions AnnotateOptions::FromConfig(const ConfigMap& c) {
  return ReadOptions<AnnotateOptions>(c);
}
void AnnotateOptions::Write(ConfigWriter* w) const { WriteOptions(*this, w); }
void AnnotateOptions::Check() const { CheckOptions(*this, "annotate"); }

}  // namespace bingrasp
