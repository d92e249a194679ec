// Analytic two-finger grasp labels: labels/finger, labels/finger_angles (12 angle bins),
// labels/finger_push, scores/finger_width, scores/finger_depth, scores/finger_angle.
//
// A grasp at object pixel p (surface point s) and angle bin k approaches along the unit
// reference axis a (camera optical axis or world down). The jaws close along c_k: the unit
// direction perpendicular to a whose image at s runs along theta_k (DESIGN.md: from +u
// towards +v); b = a x c_k. At depth d (FingerModel::grasp_depths_m, at most length_m) the
// fingertips lie d below s along a. The grasp succeeds at (p, k) if, at some depth:
//  (a) clearance: each open finger (thickness along c, width along b, footprint centred
//      max_opening/2 + thickness/2 from the grasp axis) descends along a to its tip without
//      touching anything: the first surface met along a anywhere in its footprint (objects,
//      the target itself, bin, table) lies below the tip;
//  (b) contacts: closing from both sides, the first surface each jaw meets is the target,
//      and the width between the two contacts lies in [min_opening, max_opening];
//  (c) antipodal: each contact's surface normal (smoothed as for suction, AnnotateOptions)
//      is within atan(friction) of c_k;
//  (d) weight: 2 friction grip_force >= m g. No torque condition is added: gravity's
//      torque about the line through the contacts is resisted by pad friction over the
//      contact patch, which this point-contact model does not resolve (users can add one
//      from the objects' centre of mass and scores/finger_width).
// Depths are tried deepest first; the deepest that succeeds is the one reported.
//
// How it is computed (constant work per pixel and angle, exact rays for survivors):
//  1. a height map of the scene along a: one ray per cell (FingerLabelOptions::cell_m) on a
//     grid in the plane perpendicular to a, covering every object pixel plus the gripper's
//     reach; a cell holds the depth along a of the first surface (and who it is);
//  2. per angle, the map resampled in a grid rotated to (c_k, b) (nearest cell), then
//     separable sliding minima over two windows per jaw: an outer one holding every cell
//     whose sample can lie inside the jaw's exact rectangle, an inner one only cells whose
//     sample surely does. (a) is look-ups: nothing above the tip in the outer window is
//     clear, something in the inner one blocked; between them the samples are tested
//     against the exact rectangle, and where one lies within a cell of it the exact swept
//     solids of the two fingers (annotate/sweep.h) decide. (b) is a scan along the closing
//     line from each jaw to the first occupied cell of the outer window (the 2.5D contact);
//     if another surface shares that cell column, the rays of 3. find the target's
//     contacts and the exact sweep of the pads up to them must meet nothing else.
//     Guarantee: the jaws' footprint is exact; obstacles at least one cell (cell_m) across
//     are seen (thinner ones can fall between the height map's rays);
//  3. exact rays (Embree) from just outside each 2.5D contact along +-c_k, on a grid over
//     the whole finger pad (4 across its width, edge to edge, x 4 heights from the tip to
//     the top of the 2.5D contact; 0.1 mm inside the pad's edges), give the exact first contacts,
//     their normals and the width. Results are cached per (closing line, contact cells,
//     tip level quantised to level_quantum_m, target), so flat tops cost a few rays per row
//     (FingerLabelOptions::exact_cache false: no cache, the same labels).
// World-down approach with a tilted camera: c_k differs between pixels; the rotated grids
// are then built every world_down_angle_step_deg and each (p, k) uses the nearest one.
//
// Refinement (FingerLabelOptions::refine_step, default 2): each angle's task evaluates the
// pixels of a lattice of that step first; every other (pixel, bin) copies its lattice cell's
// verdict (success and tip depth, or push; width and quality bilinear over the corners) when
// the cell's four corners see the same object and they and the lattice points of the eight
// neighbouring cells that see it agree in that bin, and is evaluated otherwise. The maps and
// rotated grids are laid out over every object pixel of the view, whichever are evaluated, so
// an evaluated pixel's verdict is that of refine_step 1 exactly (and a stride's corners too).
//
// Push (labels/finger_push = 1): an object pixel with no successful angle where some angle
// succeeds once bin-wall cells (bin hits above its inner floor) are removed from the
// clearance test (a) and from the closing scan (b): the paper's push-toward-the-centre case.
// Only (pixel, angle) pairs with a wall cell under the gripper's reach (both fingers' outer
// windows and the closing line between them) are tried again: elsewhere no cell is removed,
// so nothing changes (before, the second pass also passed pixels 90 mm from any wall,
// through its plainer handling of a neighbour near the pads). FingerLabelOptions::push false
// skips this pass and writes no labels/finger_push.
#pragma once

#include <cstdint>

#include "annotate/annotate_options.h"
#include "annotate/gripper.h"
#include "annotate/surface_map.h"
#include "formats/scene.h"
#include "geometry/scene_geometry.h"

namespace bingrasp {

class ConfigMap;
class ConfigWriter;
class SweepIndex;

// FingerLabelOptions: annotate.h (config section annotate.finger_label).

// Counters of one LabelFinger call (for benchmarks and --profile).
struct FingerLabelStats {
  int64_t height_map_rays = 0;
  int64_t candidates = 0;        // (pixel, angle) pairs evaluated
  int64_t lattice_copies = 0;    // (pixel, angle) pairs copied from an agreeing lattice cell
  int64_t clearance_passed = 0;  // (pixel, angle, depth) triples passing (a)
  int64_t exact_checks = 0;      // cache misses: exact ray checks run
  int64_t exact_rays = 0;
  int64_t cache_hits = 0;
  int64_t clearance_sweeps = 0;    // exact swept-solid tests of (a) near the footprint's edge
  int64_t closing_sweeps = 0;      // exact pad sweeps where another surface is near the pads
  int64_t exact_normal_fails = 0;  // exact checks failed by a contact normal off the cone
  int64_t push_candidates = 0;     // (pixel, angle) pairs of the push pass (in `candidates`) ...
  int64_t push_no_wall = 0;        // ... of which no wall cell lies under the gripper's reach
  int64_t push_exact_checks = 0;   // exact checks of the push pass (in `exact_checks`)
  double height_map_ms = 0.0;
  double rotate_filter_ms = 0.0;  // summed over worker threads
  double evaluate_ms = 0.0;       // summed over worker threads
  double push_ms = 0.0;           // the push pass (wall time, in total_ms)
  double total_ms = 0.0;
};

// Writes labels/finger, labels/finger_angles, labels/finger_push, scores/finger_width (m),
// scores/finger_depth (m) and scores/finger_angle (rad, the best bin's centre) into `view`.
// The best angle is the one whose worse contact normal is closest to c_k. Pixels without a
// success have width, depth and angle 0. Deterministic whatever `threads` is.
// `sweep_index`: the scene's (annotate/sweep.h), shared by its views; null builds one.
void LabelFinger(const SceneGeometry& geometry, const GripperModel& gripper,
                 const AnnotateOptions& options, const SurfaceMap& surface, int threads,
                 ViewRecord* view, const SweepIndex* sweep_index = nullptr);
void LabelFinger(const SceneGeometry& geometry, const GripperModel& gripper,
                 const AnnotateOptions& options, const FingerLabelOptions& finger_options,
                 const SurfaceMap& surface, int threads, ViewRecord* view,
                 FingerLabelStats* stats = nullptr, const SweepIndex* sweep_index = nullptr);

// Unit closing direction (world) for image angle theta_rad at pixel (u, v) whose surface
// point is p_in_cam, for grasps approaching along approach_world (unit).
Eigen::Vector3d FingerClosingDirection(const CameraIntrinsics& intrinsics,
                                       const Eigen::Matrix4d& world_from_cam,
                                       const Eigen::Vector3d& p_in_cam, double theta_rad,
                                       const Eigen::Vector3d& approach_world);

// Draws, for up to max_grasps objects (the pixel of each with the most successful angles,
// objects with the most first), the best grasp as in the paper's figures: a line across the
// contact width along scores/finger_angle with a jaw bar (finger width) at each end, over
// view.rgb (grey if absent). Needs the labels LabelFinger writes and depth_gt (or depth);
// without them the image is returned undrawn. finger_width_m sizes the jaw bars.
void DrawFingerGraspPreview(const ViewRecord& view, int max_grasps, Raster<uint8_t>* rgb_out,
                            double finger_width_m = 0.020);

}  // namespace bingrasp
