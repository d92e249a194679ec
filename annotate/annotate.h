// Analytic per-pixel grasp labels of one rendered view, from the scene's exact geometry.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "annotate/annotate_options.h"
#include "annotate/gripper.h"
#include "annotate/surface_map.h"
#include "formats/scene.h"
#include "geometry/primary_cast.h"
#include "geometry/scene_geometry.h"

namespace bingrasp {

class SweepIndex;

// Runs the labelers of options.labelers on `view` (by default labels/suction,
// labels/suction_mode, scores/suction_seal, scores/suction_wrench, labels/finger,
// labels/finger_angles, labels/finger_push, scores/finger_width, scores/finger_depth and
// labels/region, replacing earlier ones).
// Also writes view->normals: the normal the labels use (SurfaceNormalAt, camera frame) at
// every hit pixel, so the stored map is the one behind the labels.
// `sweep_index`: the scene's (annotate/sweep.h), shared by its views; null builds one.
// `primary`: the view's render primary hits (moved from; null: cast again, identically).
// `seconds`: if given, each labeler's wall time is added under its name, and that of the
// surface map and the label normals under "normals".
void AnnotateView(const SceneGeometry& geometry, const GripperModel& gripper,
                  const AnnotateOptions& options, int threads, ViewRecord* view,
                  const SweepIndex* sweep_index = nullptr, PrimaryCast* primary = nullptr,
                  std::map<std::string, double>* seconds = nullptr);
// annotate.invalid_depth: ignore on a labelled view: object pixels without sensor depth get
// suction and finger label 255 (and no mode, angles or push). AnnotateView calls it.
void IgnoreInvalidDepth(ViewRecord* view);
// AnnotateView for every view of `scene` (geometry built once from it, reused per view); with
// threads > 1, views side by side, one thread each.
// `primaries`: one per view from RenderView (moved from), or null.
void AnnotateScene(const SceneGeometry& geometry, const GripperModel& gripper,
                   const AnnotateOptions& options, int threads, SceneRecord* scene,
                   std::vector<PrimaryCast>* primaries = nullptr,
                   std::map<std::string, double>* seconds = nullptr);
// As above, with the thread count asked for before each view (a run's idle cores may join;
// the labels do not depend on it). With more than one thread, the remaining views are
// labelled side by side, one thread each, as many as keep every thread busy to the end;
// the views left over (fewer than the threads) get all threads each.
void AnnotateScene(const SceneGeometry& geometry, const GripperModel& gripper,
                   const AnnotateOptions& options, const std::function<int()>& threads,
                   SceneRecord* scene, std::vector<PrimaryCast>* primaries = nullptr,
                   std::map<std::string, double>* seconds = nullptr);

// The labels/ attributes of a view labelled with `gripper` and `options` (kLabelAttrNames):
// both as resolved YAML, and the gripper text's sha256.
std::map<std::string, std::string> LabelProvenance(const GripperModel& gripper,
                                                   const AnnotateOptions& options);

}  // namespace bingrasp
