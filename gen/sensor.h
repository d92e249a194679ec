// Depth sensor faults: what a real RGB-D camera reports instead of the exact z-depth.
// The profiles (none, l515, d435, kinect) are a registry, one file each: gen/sensor_<name>.cpp
// holds the model, its parameters and their sources; gen/sensor_profile.h says how to add one.
// On transparent surfaces every profile but `none` sees through (the depth of what lies
// behind) or returns holes, in blobs, with the profile's transparent_hole_prob.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "formats/camera.h"
#include "formats/config.h"
#include "formats/scene.h"

namespace bingrasp {

class OptionTable;
class SensorProfile;

// Config section `sensor:` { profile: NAME, NAME: {...} }: only the chosen profile's block is
// read, checked and written; another profile's block is refused.
struct SensorOptions {
  std::string profile = "l515";  // the paper's camera

  SensorOptions();
  ~SensorOptions();
  SensorOptions(const SensorOptions& other);
  SensorOptions& operator=(const SensorOptions& other);
  SensorOptions(SensorOptions&&) noexcept;
  SensorOptions& operator=(SensorOptions&&) noexcept;

  // The chosen profile with its parameters (the block `sensor.<profile>:`): its defaults
  // until read or set, made afresh when `profile` changed. Throws InputError for a name no
  // profile has.
  SensorProfile& model();
  // A copy of model() (the defaults of `profile` when none was made for it yet).
  std::unique_ptr<SensorProfile> MakeModel() const;

  void Declare(OptionTable* table);  // the one declaration of every key (sensor.cpp)
  static SensorOptions FromConfig(const ConfigMap& config);
  void Write(ConfigWriter* writer) const;
  void Check() const;  // throws InputError naming the key
  // The keys of every profile's block (from the registry), for --help.
  static std::string Help(int indent);

 private:
  SensorProfile* ModelIfKnown();
  std::unique_ptr<SensorProfile> model_;  // of model_profile_
  std::string model_profile_;
};

// Per-pixel facts the fault models need, from the renderer (all H x W, camera frame).
struct SensorInputs {
  const Raster<float>* depth_gt = nullptr;      // first-surface z-depth, 0 none
  const Raster<float>* depth_behind = nullptr;  // first opaque surface behind transparent
                                                // ones (== depth_gt elsewhere), 0 none
  const Raster<uint8_t>* material = nullptr;    // MaterialClass, kMaterialNone elsewhere
  const Raster<float>* normals = nullptr;       // unit, camera frame, facing the camera
  const Raster<float>* albedo = nullptr;        // linear luminance of the surface colour
  const CameraIntrinsics* intrinsics = nullptr;
};

// Fills *depth (H x W). Randomness: one stream per band of rows,
// RandomStream(seed, scene_index, "sensor.view.<view>.band.<b>"), so the result does not
// depend on `threads`.
void ApplySensorFaults(const SensorOptions& options, const SensorInputs& in, uint64_t seed,
                       int64_t scene_index, int view_index, int threads, Raster<float>* depth);

}  // namespace bingrasp
