// The sensor profile registry and the helpers profiles share (see sensor_profile.h for how
// to add a profile).
#include "gen/sensor_profile.h"

#include "formats/labels.h"
#include "formats/options.h"
#include "formats/registry.h"
#include "gen/render_parallel.h"
#include "gen/sensor.h"

namespace bingrasp {
namespace {

NamedRegistry<SensorProfileInfo>& Registry() {
  // One line per built-in profile, in the order help and errors list them.
  static NamedRegistry<SensorProfileInfo> registry(
      "sensor profile", {
                            {"none", "no faults: depth == depth_gt, bit for bit", MakeNoneProfile},
                            {"l515", "Intel RealSense L515 (lidar)", MakeL515Profile},
                            {"d435", "Intel RealSense D435 (active stereo)", MakeD435Profile},
                            {"kinect", "Kinect v1 (Nguyen 2012)", MakeKinectProfile},
                        });
  return registry;
}

// Transparent pixels: holes in blobs (value noise on a 12 px lattice, keyed per view) so a
// glass looks like a real capture: patches seen through, patches missing.
bool TransparentHole(uint64_t key, int u, int v, double prob) {
  if (prob <= 0) return false;
  if (prob >= 1) return true;
  return ValueNoise2(key, u / 12.0f, v / 12.0f) < prob;
}

}  // namespace

std::vector<SensorProfileInfo> SensorProfiles() { return Registry().All(); }
std::vector<std::string> SensorProfileNames() { return Registry().Names(); }
void RegisterSensorProfile(const SensorProfileInfo& info) { Registry().Add(info); }

std::unique_ptr<SensorProfile> MakeSensorProfile(const std::string& name) {
  const auto info = Registry().Find(name);
  return info ? info->make() : nullptr;
}

std::string SensorProfileDescription(const std::string& name) {
  const auto info = Registry().Find(name);
  return info ? info->description : "";
}

void DeclareRangeLimits(OptionTable* t, double* min_range_m, double* max_range_m,
                        const std::string& min_doc, const std::string& max_doc) {
  t->Add("min_range_m", min_range_m, min_doc).Range(0, 100);
  t->Add("max_range_m", max_range_m, max_doc).Range(0, 100);
  t->Rule(
      "min_range_m", [min_range_m, max_range_m] { return *min_range_m < *max_range_m; },
      "must be below max_range_m");
}

PixelRng BandRng(const SensorFrame& frame, int band) {
  return PixelRng(RandomStream(frame.seed, frame.scene_index,
                               "sensor.view." + std::to_string(frame.view_index) + ".band." +
                                   std::to_string(band))
                      .NextU64());
}

PixelRays::PixelRays(const CameraIntrinsics& K, int W, int H) : x(W), y(H) {
  for (int u = 0; u < W; ++u) x[u] = (u - K.cx()) / K.fx();
  for (int v = 0; v < H; ++v) y[v] = (v - K.cy()) / K.fy();
}

const Raster<float>& SeenDepth(const SensorFrame& frame, double hole_prob) {
  const SensorInputs& in = *frame.in;
  const Raster<float>& gt = *in.depth_gt;
  const int W = gt.width, H = gt.height;
  const Raster<float>& behind = in.depth_behind ? *in.depth_behind : gt;
  const uint64_t view_key = HashKey(frame.seed, frame.scene_index, frame.view_index,
                                    static_cast<int64_t>(StableHash64(frame.profile)));
  auto is_transparent = [&](int u, int v) {
    return in.material &&
           in.material->at(u, v) == static_cast<uint8_t>(MaterialClass::kTransparent);
  };
  thread_local Raster<float> caller_seen;  // reused view after view; a reference, so the
  Raster<float>& seen = caller_seen;       // workers use the caller's, not their own
  SizeRaster<float>(&seen, W, H, 1);       // every pixel written below
  ParallelFor(SensorBands(H), frame.threads, [&](int b) {
    for (int v = b * kSensorBandRows; v < std::min(H, (b + 1) * kSensorBandRows); ++v) {
      for (int u = 0; u < W; ++u) {
        float z = gt.at(u, v);
        if (z > 0 && is_transparent(u, v)) {
          z = TransparentHole(view_key, u, v, hole_prob) ? 0.0f : behind.at(u, v);
        }
        seen.at(u, v) = z;
      }
    }
  });
  return seen;
}

SensorView BeginSensorView(const SensorFrame& frame, double hole_prob, Raster<float>* depth) {
  const SensorInputs& in = *frame.in;
  const int W = in.depth_gt->width, H = in.depth_gt->height;
  ResetRaster<float>(depth, W, H, 1, 0.0f);
  return SensorView{in, W, H, PixelRays(*in.intrinsics, W, H), SeenDepth(frame, hole_prob)};
}

}  // namespace bingrasp
