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

void ParallelRows(int rows, int threads, const std::function<void(int, int)>& body) {
  if (rows <= 0) return;
  if (threads <= 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  // Small chunks balance rows of very different cost (objects vs. empty floor).
  const int chunk = 4;
  const int chunks = (rows + chunk - 1) / chunk;
  threads = std::min(threads, chunks);
  std::atomic<int> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto worker = [&]() {
    try {
      for (int c = next++; c < chunks; c = next++) {
        body(c * chunk, std::min(rows, (c + 1) * chunk));
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(error_mutex);
      if (!error) error = std::current_exception();
      next = chunks;
    }
  };
  if (threads == 1) {
    worker();
  } else {
    std::vector<std::thread> pool;
    for (int t = 0; t < threads; ++t) pool.emplace_back(worker);
    for (std::thread& t : pool) t.join();
  }
  if (error) std::rethrow_exception(error);
}

SurfaceMap SurfaceFromPrimary(PrimaryCast&& cast, const CameraIntrinsics& intrinsics,
                              const Eigen::Matrix4d& world_from_cam, ApproachReference approach) {
  if (cast.width != intrinsics.width || cast.height != intrinsics.height ||
      cast.hits.size() != static_cast<size_t>(cast.width) * cast.height ||
      cast.point_world.size() != cast.hits.size()) {
    throw WorkError("annotate: the primary hits do not match the view's image size");
  }
  SurfaceMap map;
  map.width = cast.width;
  map.height = cast.height;
  map.world_from_cam = world_from_cam;
  map.intrinsics = intrinsics;
  const Eigen::Matrix3d world_from_cam_rot = world_from_cam.topLeftCorner<3, 3>();
  map.reference_approach_world = approach == ApproachReference::kCameraAxis
                                     ? Eigen::Vector3d(world_from_cam_rot.col(2).normalized())
                                     : Eigen::Vector3d(-Eigen::Vector3d::UnitZ());
  map.hits = std::move(cast.hits);
  map.point_world = std::move(cast.point_world);
  return map;
}

SurfaceMap CastPrimary(const SceneGeometry& geometry, const CameraIntrinsics& intrinsics,
                       const Eigen::Matrix4d& world_from_cam, ApproachReference approach,
                       int threads) {
  if (intrinsics.width <= 0 || intrinsics.height <= 0) {
    throw InputError("CastPrimary: the view has no image size");
  }
  return SurfaceFromPrimary(CastPrimaryRays(geometry, intrinsics, world_from_cam, threads),
                            intrinsics, world_from_cam, approach);
}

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
                  const SweepIndex* sweep_index, PrimaryCast* primary) {
  options.Check();
  const SurfaceMap surface = primary != nullptr
                                 ? SurfaceFromPrimary(std::move(*primary), view->intrinsics,
                                                      view->world_from_cam, options.approach)
                                 : CastPrimary(geometry, view->intrinsics, view->world_from_cam,
                                               options.approach, threads);
  StoreLabelNormals(geometry, options, surface, view);
  if (options.suction)
    LabelSuction(geometry, gripper, options, surface, threads, view, sweep_index);
  if (options.finger) LabelFinger(geometry, gripper, options, surface, threads, view);
  LabelRegion(geometry, options, surface, view);
  if (options.invalid_depth == AnnotateOptions::InvalidDepth::kIgnore) IgnoreInvalidDepth(view);
}

void AnnotateScene(const SceneGeometry& geometry, const GripperModel& gripper,
                   const AnnotateOptions& options, int threads, SceneRecord* scene,
                   std::vector<PrimaryCast>* primaries) {
  if (primaries != nullptr && primaries->size() != scene->views.size()) {
    throw WorkError("annotate: " + std::to_string(primaries->size()) + " primary casts for " +
                    std::to_string(scene->views.size()) + " views");
  }
  std::unique_ptr<SweepIndex> index;
  if (options.suction && !scene->views.empty()) index = std::make_unique<SweepIndex>(geometry);
  for (size_t k = 0; k < scene->views.size(); ++k) {
    AnnotateView(geometry, gripper, options, threads, &scene->views[k], index.get(),
                 primaries != nullptr ? &(*primaries)[k] : nullptr);
  }
}

}  // namespace bingrasp
