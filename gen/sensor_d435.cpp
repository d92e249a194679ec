// Sensor profile `d435`: Intel RealSense D435 (active stereo): disparity d = f B / z with
// Gaussian sub-pixel noise sigma_d (Intel's D400 tuning white paper: RMS depth error
// = z^2 sigma_d / (f B), sigma_d ~ 0.08 px), disparity quantisation, and an invalid band
// beside the left side of foreground edges where the second imager is occluded (band width
// = the disparity jump).
#include <cmath>

#include "formats/options.h"
#include "gen/render_parallel.h"
#include "gen/sensor.h"
#include "gen/sensor_profile.h"

namespace bingrasp {
namespace {

class D435Profile : public SensorProfileBase<D435Profile> {
 public:
  double baseline_m = 0.050;           // stereo baseline, metres (D435 datasheet)
  double focal_px = 0.0;               // disparity focal length, pixels; 0 = the view's fx
  double subpixel_sigma_px = 0.08;     // disparity noise, pixels (Intel tuning paper)
  double disparity_step_px = 0.125;    // effective disparity quantisation, pixels
  double grazing_start_deg = 75.0;     // matching fails beyond this incidence, degrees
  double transparent_hole_prob = 0.7;  // share of transparent pixels with no depth
  double min_range_m = 0.175;          // min-Z at 640x480 class resolutions, metres
  double max_range_m = 10.0;           // metres

  void Declare(OptionTable* t) override {
    t->Add("baseline_m", &baseline_m, "stereo baseline (D435 datasheet)").Range(1e-3, 1);
    t->Add("focal_px", &focal_px, "disparity focal length; 0 = the view's fx").Range(0, 1e5);
    t->Add("subpixel_sigma_px", &subpixel_sigma_px, "disparity noise (Intel tuning paper)")
        .Range(0, 5);
    t->Add("disparity_step_px", &disparity_step_px, "effective disparity quantisation").Range(0, 4);
    t->Add("grazing_start_deg", &grazing_start_deg, "matching fails beyond this incidence")
        .Range(0, 90);
    t->Add("transparent_hole_prob", &transparent_hole_prob,
           "share of transparent pixels with no depth")
        .Range(0, 1);
    DeclareRangeLimits(t, &min_range_m, &max_range_m, "min-Z at 640x480 class resolutions",
                       "maximum range");
  }

  void Apply(const SensorFrame& frame, Raster<float>* depth) const override {
    const SensorView view = BeginSensorView(frame, transparent_hole_prob, depth);
    const SensorInputs& in = view.in;
    const int W = view.width, H = view.height;
    const CameraIntrinsics& K = *in.intrinsics;
    const PixelRays& rays = view.rays;
    const Raster<float>& seen = view.seen;
    const double start_rad = grazing_start_deg * kSensorDegToRad, cos_start = std::cos(start_rad);
    const double fb = (focal_px > 0 ? focal_px : K.fx()) * baseline_m;  // px * m
    // Occlusion band: depth is referenced to the left imager; a background pixel at u is
    // hidden from the right imager if a nearer pixel at u + k has disparity >= d(u) + k.
    thread_local Raster<uint8_t> caller_occluded;
    Raster<uint8_t>& occluded = caller_occluded;
    ResetRaster<uint8_t>(&occluded, W, H, 1, 0);
    for (int v = 0; v < H; ++v) {
      double reach = -1e30;  // max over k >= 1 of d(u + k) - k
      for (int u = W - 1; u >= 0; --u) {
        const float z = seen.at(u, v);
        const double d = z > 0 ? fb / z : 0.0;
        if (z > 0 && reach > d + 0.5) occluded.at(u, v) = 1;
        reach = std::max(reach, d) - 1.0;
      }
    }
    ParallelFor(SensorBands(H), frame.threads, [&](int b) {
      PixelRng rng = BandRng(frame, b);
      for (int v = b * kSensorBandRows; v < std::min(H, (b + 1) * kSensorBandRows); ++v) {
        for (int u = 0; u < W; ++u) {
          const double n = rng.Normal(), r_drop = rng.Uniform01();
          const float z = seen.at(u, v);
          if (z <= 0 || occluded.at(u, v)) {
            depth->at(u, v) = 0;
            continue;
          }
          if (r_drop <
              GrazingDropout(CosIncidence(rays, *in.normals, u, v), start_rad, cos_start)) {
            depth->at(u, v) = 0;
            continue;
          }
          double d = fb / z + n * subpixel_sigma_px;
          if (disparity_step_px > 0) d = std::round(d / disparity_step_px) * disparity_step_px;
          const double zs = d > 0 ? fb / d : 0.0;
          depth->at(u, v) = (zs < min_range_m || zs > max_range_m) ? 0.0f : float(zs);
        }
      }
    });
  }
};

}  // namespace

std::unique_ptr<SensorProfile> MakeD435Profile() { return std::make_unique<D435Profile>(); }

}  // namespace bingrasp
