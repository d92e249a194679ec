#include "annotate/annotate.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <exception>
#include <memory>
#include <mutex>
#include <thread>

#include "annotate/finger.h"
#include "annotate/labeler.h"
#include "annotate/region.h"
#include "annotate/suction.h"
#include "annotate/sweep.h"
#include "formats/config.h"
#include "formats/error.h"
#include "formats/labels.h"
#include "formats/mesh.h"
#include "formats/options.h"
#include "formats/parallel.h"

namespace bingrasp {

namespace {

// view->normals: the normal the labels use at every hit pixel, camera frame.
void StoreLabelNormals(const SceneGeometry& geometry, const AnnotateOptions& options,
                       const SurfaceMap& surface, ViewRecord* view) {
  const int w = surface.width, h = surface.height;
  view->normals = Raster<float>(w, h, 3, 0.0f);
  const Eigen::Vector3d cam_centre = surface.world_from_cam.topRightCorner<3, 1>();
  const Eigen::Matrix3d cam_from_world_rot =
      surface.world_from_cam.topLeftCorner<3, 3>().transpose();
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const RayHit& hit = surface.at(u, v);
      if (!hit.hit()) continue;
      const Eigen::Vector3d p = surface.point_world[static_cast<size_t>(v) * w + u].cast<double>();
      const Eigen::Vector3d n = cam_from_world_rot * SurfaceNormalAt(geometry, options, hit,
                                                                     (p - cam_centre).normalized());
      for (int k = 0; k < 3; ++k) view->normals.at(u, v, k) = static_cast<float>(n[k]);
    }
  }
}

}  // namespace

// annotate.invalid_depth: ignore (annotate.h).
void IgnoreInvalidDepth(ViewRecord* view) {
  const Raster<float>& depth = view->depth;
  if (depth.empty()) return;  // no sensor depth in this view: nothing to judge by
  auto map_u8 = [&](const char* name) -> Raster<uint8_t>* {
    auto it = view->labels_u8.find(name);
    if (it == view->labels_u8.end()) return nullptr;
    if (it->second.data.size() != depth.data.size()) {
      throw WorkError(std::string("labels/") + name + " and depth differ in size");
    }
    return &it->second;
  };
  Raster<uint8_t>* suction = map_u8("suction");
  Raster<uint8_t>* mode = map_u8("suction_mode");
  Raster<uint8_t>* finger = map_u8("finger");
  Raster<uint8_t>* push = map_u8("finger_push");
  auto angles = view->labels_u16.find("finger_angles");
  Raster<uint16_t>* bits = angles == view->labels_u16.end() ? nullptr : &angles->second;
  if (bits != nullptr && bits->data.size() != depth.data.size()) {
    throw WorkError("labels/finger_angles and depth differ in size");
  }
  auto labelled = [](uint8_t l) { return l == kLabelSuccess || l == kLabelFailure; };
  for (size_t i = 0; i < depth.data.size(); ++i) {
    if (depth.data[i] > 0.0f) continue;
    if (suction != nullptr && labelled(suction->data[i])) {
      suction->data[i] = kLabelIgnore;
      if (mode != nullptr) mode->data[i] = kSuctionModeNone;
    }
    if (finger != nullptr && labelled(finger->data[i])) {
      finger->data[i] = kLabelIgnore;
      if (bits != nullptr) bits->data[i] = 0;
      if (push != nullptr) push->data[i] = 0;
    }
  }
}

void AnnotateView(const SceneGeometry& geometry, const GripperModel& gripper,
                  const AnnotateOptions& options, int threads, ViewRecord* view,
                  const SweepIndex* sweep_index, PrimaryCast* primary,
                  std::map<std::string, double>* seconds) {
  options.Check();
  auto t0 = std::chrono::steady_clock::now();
  auto lap = [&](const std::string& name) {
    const auto t1 = std::chrono::steady_clock::now();
    if (seconds != nullptr) (*seconds)[name] += std::chrono::duration<double>(t1 - t0).count();
    t0 = t1;
  };
  const SurfaceMap surface = primary != nullptr
                                 ? SurfaceFromPrimary(std::move(*primary), view->intrinsics,
                                                      view->world_from_cam, options.approach)
                                 : CastPrimary(geometry, view->intrinsics, view->world_from_cam,
                                               options.approach, threads);
  StoreLabelNormals(geometry, options, surface, view);
  lap("normals");
  LabelContext context;
  context.geometry = &geometry;
  context.gripper = &gripper;
  context.options = &options;
  context.surface = &surface;
  context.threads = threads;
  context.sweep_index = sweep_index;
  for (const std::string& name : options.labelers) {
    const std::unique_ptr<Labeler> labeler = MakeLabeler(name);
    if (!labeler) throw InputError("annotate.labelers: no labeler is named '" + name + "'");
    labeler->Label(context, view);
    lap(name);
  }
  if (options.invalid_depth == AnnotateOptions::InvalidDepth::kIgnore) IgnoreInvalidDepth(view);
  view->labels_attrs = LabelProvenance(gripper, options);
}

void AnnotateScene(const SceneGeometry& geometry, const GripperModel& gripper,
                   const AnnotateOptions& options, int threads, SceneRecord* scene,
                   std::vector<PrimaryCast>* primaries, std::map<std::string, double>* seconds) {
  AnnotateScene(
      geometry, gripper, options, [threads] { return threads; }, scene, primaries, seconds);
}

void AnnotateScene(const SceneGeometry& geometry, const GripperModel& gripper,
                   const AnnotateOptions& options, const std::function<int()>& threads,
                   SceneRecord* scene, std::vector<PrimaryCast>* primaries,
                   std::map<std::string, double>* seconds) {
  if (primaries != nullptr && primaries->size() != scene->views.size()) {
    throw WorkError("annotate: " + std::to_string(primaries->size()) + " primary casts for " +
                    std::to_string(scene->views.size()) + " views");
  }
  std::unique_ptr<SweepIndex> index;
  bool shared_sweep = false;
  for (const std::string& name : options.labelers) {
    const std::unique_ptr<Labeler> labeler = MakeLabeler(name);
    shared_sweep = shared_sweep || (labeler && labeler->uses_sweep_index());
  }
  if (shared_sweep && !scene->views.empty()) index = std::make_unique<SweepIndex>(geometry);
  const size_t num_views = scene->views.size();
  auto label = [&](size_t k, int view_threads, std::map<std::string, double>* view_seconds) {
    AnnotateView(geometry, gripper, options, view_threads, &scene->views[k], index.get(),
                 primaries != nullptr ? &(*primaries)[k] : nullptr, view_seconds);
  };
  for (size_t k = 0; k < num_views;) {
    const int n = std::max(1, threads());
    // Several threads: whole views side by side, one thread each, as many as keep them all
    // busy to the end (one view's stages on all of them idle some in their serial parts and
    // at the ends of their parallel loops); the views left over get every thread each.
    const size_t remaining = num_views - k;
    const size_t side_by_side = n > 1 ? remaining - remaining % n : 0;
    if (side_by_side == 0) {
      label(k++, n, seconds);
      continue;
    }
    const int count = static_cast<int>(side_by_side);
    std::vector<std::map<std::string, double>> view_seconds(count);
    ParallelFor(count, n, [&](int i) { label(k + i, 1, &view_seconds[i]); });
    if (seconds != nullptr) {
      for (const auto& one : view_seconds) {
        for (const auto& [name, s] : one) (*seconds)[name] += s;
      }
    }
    k += side_by_side;
  }
}

std::map<std::string, std::string> LabelProvenance(const GripperModel& gripper,
                                                   const AnnotateOptions& options) {
  ConfigWriter annotate, gripper_yaml;
  options.Write(&annotate);
  gripper.Write(&gripper_yaml);
  return {{"annotate", annotate.Text()},
          {"gripper", gripper_yaml.Text()},
          {"gripper_sha256", Sha256Hex(gripper_yaml.Text())}};
}

}  // namespace bingrasp
