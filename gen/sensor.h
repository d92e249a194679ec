// Depth sensor faults: what a real RGB-D camera reports instead of the exact z-depth.
// Profiles and their sources (each parameter's default is documented in sensor.cpp and in
// docs of samples/gen.yaml's `sensor:` section):
//   none   depth == depth_gt, bit for bit.
//   l515   Intel RealSense L515 (the paper's camera; scanning MEMS lidar, time of flight):
//          axial noise sigma(z) = sigma_base_m + sigma_per_m * z, flying (mixed) pixels at
//          depth edges, dropout at grazing incidence and on dark or specular surfaces,
//          0.25 mm depth unit (the L515's 4000 units per metre).
//   d435   Intel RealSense D435 (active stereo): disparity d = f B / z with Gaussian
//          sub-pixel noise sigma_d (Intel's D400 tuning white paper: RMS depth error
//          = z^2 sigma_d / (f B), sigma_d ~ 0.08 px), disparity quantisation, and an
//          invalid band beside the left side of foreground edges where the second
//          imager is occluded (band width = the disparity jump).
//   kinect Kinect v1, Nguyen, Izadi, Lovell 2012 ("Modeling Kinect sensor noise for
//          improved 3D reconstruction and tracking"): axial
//          sigma_z = 0.0012 + 0.0019 (z - 0.4)^2 m (+ 0.0001/sqrt(z) th^2/(pi/2 - th)^2 for
//          th > 60 deg), lateral sigma_L = 0.8 + 0.035 th/(pi/2 - th) pixels.
// On transparent surfaces every profile but `none` sees through (the depth of what lies
// behind) or returns holes, in blobs, with the profile's transparent_hole_prob.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "formats/camera.h"
#include "formats/config.h"
#include "formats/scene.h"

namespace bingrasp {

struct L515Params {
  double sigma_base_m = 0.0005;        // axial noise at z = 0, metres
  double sigma_per_m = 0.0015;         // axial noise growth, metres per metre of depth
  double edge_threshold_m = 0.01;      // neighbour depth jump that makes an edge, metres
  double flying_pixel_prob = 0.5;      // chance an edge pixel mixes both returns
  double grazing_start_deg = 70.0;     // incidence angle where dropout starts, degrees
  double dark_albedo = 0.04;           // linear albedo under which returns get weak
  double dark_dropout_prob = 0.6;      // dropout chance on a black (albedo 0) surface
  double specular_dropout_prob = 0.3;  // dropout chance on metallic surfaces
  double transparent_hole_prob = 0.5;  // share of transparent pixels with no return
  double quantisation_m = 0.00025;     // depth unit, metres (4000 units/m)
  double min_range_m = 0.25;           // datasheet minimum range, metres
  double max_range_m = 9.0;            // datasheet maximum range, metres
};

struct D435Params {
  double baseline_m = 0.050;           // stereo baseline, metres (D435 datasheet)
  double focal_px = 0.0;               // disparity focal length, pixels; 0 = the view's fx
  double subpixel_sigma_px = 0.08;     // disparity noise, pixels (Intel tuning paper)
  double disparity_step_px = 0.125;    // effective disparity quantisation, pixels
  double grazing_start_deg = 75.0;     // matching fails beyond this incidence, degrees
  double transparent_hole_prob = 0.7;  // share of transparent pixels with no depth
  double min_range_m = 0.175;          // min-Z at 640x480 class resolutions, metres
  double max_range_m = 10.0;           // metres
};

struct KinectParams {
  double axial_a_m = 0.0012;           // Nguyen 2012, eq. for 10 < th < 60 deg
  double axial_b_m = 0.0019;           // per (z - z0)^2, metres per m^2
  double axial_z0_m = 0.4;             // metres
  double lateral_a_px = 0.8;           // Nguyen 2012 lateral model, pixels
  double lateral_b_px = 0.035;         // pixels
  double transparent_hole_prob = 0.8;  // structured light rarely decodes glass
  double min_range_m = 0.4;            // Kinect v1 near limit used by Nguyen, metres
  double max_range_m = 4.0;            // metres
};

class OptionTable;

// The profile names, in one place: none, l515, d435, kinect.
const std::vector<std::string>& SensorProfileNames();

// Config section `sensor:` { profile: none|l515|d435|kinect, l515: {...}, d435: {...},
// kinect: {...} } (every profile's block is optional and validated).
struct SensorOptions {
  std::string profile = "l515";  // the paper's camera
  L515Params l515;
  D435Params d435;
  KinectParams kinect;

  void Declare(OptionTable* table);  // the one declaration of every key (sensor.cpp)
  static SensorOptions FromConfig(const ConfigMap& config);
  void Write(ConfigWriter* writer) const;
  void Check() const;  // throws InputError naming the key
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
