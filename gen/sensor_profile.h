// Sensor profiles: what a depth camera reports instead of the exact z-depth.
//
// How to add a sensor profile (one file + one registry line):
//   1. Write gen/sensor_<name>.cpp holding a class derived from SensorProfile: its
//      parameters as fields with defaults (every name with its unit), Declare() listing them
//      (formats/options.h), and Apply(), which fills the depth map from the frame (use
//      SeenDepth() for the see-through/holes pass on glass, BandRng() for per-band random
//      streams, so the output does not depend on the thread count); and a factory
//        std::unique_ptr<SensorProfile> MakeNameProfile();
//      declared at the end of this header.
//   2. Add one line to the built-in table in gen/sensor_profile.cpp:
//        {"name", "one line saying what it models", MakeNameProfile},
//   Code outside the library (a plug-in, a test) registers with one static line instead:
//        static SensorProfileRegistration reg{{"name", "what it models", MakeNameProfile}};
// The config then takes `sensor: {profile: name, name: {...}}`: only the chosen profile's
// block is read, checked and written to the resolved config; another profile's block is
// refused. The profile names in --help and in errors come from this registry.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "formats/camera.h"
#include "formats/random.h"
#include "formats/scene.h"

namespace bingrasp {

class OptionTable;
struct SensorInputs;

// One view's inputs to a profile, with the keys of its random streams.
struct SensorFrame {
  const SensorInputs* in = nullptr;
  std::string profile;  // the profile's name (keys the transparent-hole noise)
  uint64_t seed = 0;
  int64_t scene_index = 0;
  int view_index = 0;
  int threads = 1;
};

class SensorProfile {
 public:
  virtual ~SensorProfile() = default;
  virtual std::unique_ptr<SensorProfile> Clone() const = 0;
  // The keys of the profile's block `sensor.<name>:` (none: declares nothing).
  virtual void Declare(OptionTable* table) = 0;
  virtual bool has_parameters() const { return true; }
  // Fills *depth (the size of frame.in->depth_gt).
  virtual void Apply(const SensorFrame& frame, Raster<float>* depth) const = 0;
};

// Derive from this (CRTP) to get Clone() from the copy constructor.
template <typename Derived>
class SensorProfileBase : public SensorProfile {
 public:
  std::unique_ptr<SensorProfile> Clone() const override {
    return std::make_unique<Derived>(static_cast<const Derived&>(*this));
  }
};

using SensorProfileFactory = std::unique_ptr<SensorProfile> (*)();

struct SensorProfileInfo {
  std::string name;
  std::string description;
  SensorProfileFactory make = nullptr;
};

// Built-in profiles (none, l515, d435, kinect) and any registered since, in that order.
std::vector<SensorProfileInfo> SensorProfiles();
// Their names, in the same order.
std::vector<std::string> SensorProfileNames();
// Adds a profile; throws WorkError if the name is taken.
void RegisterSensorProfile(const SensorProfileInfo& info);
struct SensorProfileRegistration {
  explicit SensorProfileRegistration(const SensorProfileInfo& info) { RegisterSensorProfile(info); }
};
// The profile `name` with its defaults, or null when no profile has that name.
std::unique_ptr<SensorProfile> MakeSensorProfile(const std::string& name);
// The description of profile `name` ("" when unknown).
std::string SensorProfileDescription(const std::string& name);

// ---- shared helpers for profiles ----
// Declares min_range_m and max_range_m (metres, min below max): depth outside is 0.
void DeclareRangeLimits(OptionTable* table, double* min_range_m, double* max_range_m,
                        const std::string& min_doc, const std::string& max_doc);
constexpr int kSensorBandRows = 16;  // rows per random stream band
constexpr double kSensorDegToRad = M_PI / 180.0;
inline int SensorBands(int height) { return (height + kSensorBandRows - 1) / kSensorBandRows; }
// The generator of band b: RandomStream(seed, scene_index, "sensor.view.<view>.band.<b>").
PixelRng BandRng(const SensorFrame& frame, int band);
// What the sensor's signal comes from, per pixel: depth_gt, except on transparent pixels,
// which see through (depth_behind) or are holes (0) in blobs with `hole_prob`. The result
// lives until the calling thread's next call.
const Raster<float>& SeenDepth(const SensorFrame& frame, double hole_prob);
// The normalised image coordinates of each column and row, computed once per view.
struct PixelRays {
  std::vector<double> x, y;
  PixelRays(const CameraIntrinsics& K, int W, int H);
};
// What every faulty profile starts a view with: the image size, the pixel rays, the seen
// depth (SeenDepth with `hole_prob`), and *depth reset to zeros of that size.
struct SensorView {
  const SensorInputs& in;
  int width, height;
  PixelRays rays;
  const Raster<float>& seen;
};
SensorView BeginSensorView(const SensorFrame& frame, double hole_prob, Raster<float>* depth);
// Cosine of the incidence angle between the pixel's ray and the surface normal.
inline double CosIncidence(const PixelRays& rays, const Raster<float>& normals, int u, int v) {
  const double x = rays.x[u], y = rays.y[v];
  const double dot = normals.at(u, v, 0) * x + normals.at(u, v, 1) * y + normals.at(u, v, 2);
  return std::min(1.0, std::abs(dot) / std::sqrt(x * x + y * y + 1.0));
}
// Dropout chance growing linearly from 0 at `start_rad` to 1 at grazing (90 deg);
// cos_start = cos(start_rad), hoisted out of the per-pixel loops by the callers.
inline double GrazingDropout(double cos_theta, double start_rad, double cos_start) {
  if (cos_theta >= cos_start) return 0.0;
  return std::min(1.0, (std::acos(cos_theta) - start_rad) / (M_PI / 2 - start_rad));
}

// ---- the built-in profiles (sensor_profile.cpp lists them) ----
std::unique_ptr<SensorProfile> MakeNoneProfile();
std::unique_ptr<SensorProfile> MakeL515Profile();
std::unique_ptr<SensorProfile> MakeD435Profile();
std::unique_ptr<SensorProfile> MakeKinectProfile();

}  // namespace bingrasp
