#include "annotate/annotate.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <memory>
#include <mutex>
#include <thread>

#include "annotate/finger.h"
#include "annotate/region.h"
#include "annotate/suction.h"
#include "annotate/sweep.h"
#include "formats/config.h"
#include "formats/error.h"
#include "formats/labels.h"
#include "formats/parallel.h"

namespace bingrasp {

AnnotateOptions AnnotateOptions::FromConfig(const ConfigMap& section) {
  AnnotateOptions o;
  section.Read("stride", &o.stride);
  section.Read("refine_step", &o.refine_step);
  if (section.Has("approach")) {
    const std::string a = section.GetString("approach");
    if (a == "camera_axis") {
      o.approach = ApproachReference::kCameraAxis;
    } else if (a == "world_down") {
      o.approach = ApproachReference::kWorldDown;
    } else {
      section.Fail("approach", "expected 'camera_axis' or 'world_down', got '" + a + "'");
    }
  }
  section.Read("region_edge_distance_m", &o.region_edge_distance_m);
  section.Read("region_corner_distance_m", &o.region_corner_distance_m);
  section.Read("suction", &o.suction);
  section.Read("finger", &o.finger);
  // Files made before the exact sweep (annotate/sweep.h) carry the old sweep-ray spacing:
  // accepted so they can be re-labelled, and unused.
  double unused_spacing_m = 0.0;
  section.Read("collision_spacing_m", &unused_spacing_m);
  section.Read("smooth_normals", &o.smooth_normals);
  section.Read("smooth_normal_max_deg", &o.smooth_normal_max_deg);
  if (section.Has("invalid_depth")) {
    const std::string p = section.GetString("invalid_depth");
    if (p == "keep") {
      o.invalid_depth = InvalidDepth::kKeep;
    } else if (p == "ignore") {
      o.invalid_depth = InvalidDepth::kIgnore;
    } else {
      section.Fail("invalid_depth", "expected 'keep' or 'ignore', got '" + p + "'");
    }
  }
  section.Finish();
  section.CheckRange("stride", o.stride, 1, 64);
  section.CheckRange("refine_step", o.refine_step, 1, 16);
  section.CheckRange("region_edge_distance_m", o.region_edge_distance_m, 0.0, 1.0);
  section.CheckRange("region_corner_distance_m", o.region_corner_distance_m, 0.0, 1.0);
  section.CheckRange("smooth_normal_max_deg", o.smooth_normal_max_deg, 0.0, 90.0);
  o.Check();
  return o;
}

void AnnotateOptions::Write(ConfigWriter* out) const {
  out->Set("stride", stride);
  out->Set("refine_step", refine_step);
  out->Set("approach", approach == ApproachReference::kCameraAxis ? "camera_axis" : "world_down");
  out->Set("region_edge_distance_m", region_edge_distance_m);
  out->Set("region_corner_distance_m", region_corner_distance_m);
  out->Set("suction", suction);
  out->Set("finger", finger);
  out->Set("smooth_normals", smooth_normals);
  out->Set("smooth_normal_max_deg", smooth_normal_max_deg);
  out->Set("invalid_depth", invalid_depth == InvalidDepth::kKeep ? "keep" : "ignore");
}

void AnnotateOptions::Check() const {
  auto fail = [](const std::string& key, const std::string& what) {
    throw InputError("annotate option '" + key + "': " + what);
  };
  if (stride < 1 || stride > 64) fail("stride", "expected an integer in [1, 64]");
  if (refine_step < 1 || refine_step > 16) fail("refine_step", "expected an integer in [1, 16]");
  if (!(region_edge_distance_m >= 0.0)) fail("region_edge_distance_m", "expected >= 0");
  if (!(region_corner_distance_m >= 0.0)) fail("region_corner_distance_m", "expected >= 0");
  if (!(smooth_normal_max_deg >= 0.0 && smooth_normal_max_deg <= 90.0)) {
    fail("smooth_normal_max_deg", "expected an angle in [0, 90] deg");
  }
}

SurfaceMap CastPrimary(const SceneGeometry& geometry, const CameraIntrinsics& intrinsics,
                       const Eigen::Matrix4d& world_from_cam, ApproachReference approach,
                       int threads) {
  if (intrinsics.width <= 0 || intrinsics.height <= 0) {
    throw InputError("CastPrimary: the view has no image size");
  }
  SurfaceMap map;
  map.width = intrinsics.width;
  map.height = intrinsics.height;
  map.world_from_cam = world_from_cam;
  map.intrinsics = intrinsics;
  const Eigen::Matrix3d world_from_cam_rot = world_from_cam.topLeftCorner<3, 3>();
  map.reference_approach_world = approach == ApproachReference::kCameraAxis
                                     ? Eigen::Vector3d(world_from_cam_rot.col(2).normalized())
                                     : Eigen::Vector3d(-Eigen::Vector3d::UnitZ());
  const size_t n = static_cast<size_t>(map.width) * map.height;
  map.hits.resize(n);
  map.point_world.assign(n, Eigen::Vector3f::Zero());
  const Eigen::Vector3f origin = world_from_cam.topRightCorner<3, 1>().cast<float>();
  ParallelRows(map.height, threads, [&](int row_begin, int row_end) {
    std::vector<Ray> rays;
    std::vector<RayHit> hits;
    for (int v = row_begin; v < row_end; ++v) {
      rays.clear();
      for (int u = 0; u < map.width; ++u) {
        const Eigen::Vector3d d_cam((u - intrinsics.cx()) / intrinsics.fx(),
                                    (v - intrinsics.cy()) / intrinsics.fy(), 1.0);
        Ray ray;
        ray.origin = origin;
        ray.dir = (world_from_cam_rot * d_cam).normalized().cast<float>();
        rays.push_back(ray);
      }
      geometry.raycast.IntersectMany(rays, &hits);
      for (int u = 0; u < map.width; ++u) {
        const size_t i = static_cast<size_t>(v) * map.width + u;
        map.hits[i] = hits[u];
        if (hits[u].hit()) map.point_world[i] = origin + hits[u].t * rays[u].dir;
      }
    }
  });
  return map;
}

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
                  const SweepIndex* sweep_index) {
  options.Check();
  const SurfaceMap surface =
      CastPrimary(geometry, view->intrinsics, view->world_from_cam, options.approach, threads);
  if (options.suction)
    LabelSuction(geometry, gripper, options, surface, threads, view, sweep_index);
  if (options.finger) LabelFinger(geometry, gripper, options, surface, threads, view);
  LabelRegion(geometry, options, surface, view);
  if (options.invalid_depth == AnnotateOptions::InvalidDepth::kIgnore) IgnoreInvalidDepth(view);
}

void AnnotateScene(const SceneGeometry& geometry, const GripperModel& gripper,
                   const AnnotateOptions& options, int threads, SceneRecord* scene) {
  std::unique_ptr<SweepIndex> index;
  if (options.suction && !scene->views.empty()) index = std::make_unique<SweepIndex>(geometry);
  for (ViewRecord& view : scene->views) {
    AnnotateView(geometry, gripper, options, threads, &view, index.get());
  }
}

}  // namespace bingrasp
