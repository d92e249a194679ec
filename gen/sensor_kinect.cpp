// Sensor profile `kinect`: Kinect v1, Nguyen, Izadi, Lovell 2012 ("Modeling Kinect sensor
// noise for improved 3D reconstruction and tracking"): axial
// sigma_z = 0.0012 + 0.0019 (z - 0.4)^2 m (+ 0.0001/sqrt(z) th^2/(pi/2 - th)^2 for
// th > 60 deg), lateral sigma_L = 0.8 + 0.035 th/(pi/2 - th) pixels.
#include <cmath>

#include "formats/options.h"
#include "gen/render_parallel.h"
#include "gen/sensor.h"
#include "gen/sensor_profile.h"

namespace bingrasp {
namespace {

class KinectProfile : public SensorProfileBase<KinectProfile> {
 public:
  double axial_a_m = 0.0012;           // Nguyen 2012, eq. for 10 < th < 60 deg
  double axial_b_m = 0.0019;           // per (z - z0)^2, metres per m^2
  double axial_z0_m = 0.4;             // metres
  double lateral_a_px = 0.8;           // Nguyen 2012 lateral model, pixels
  double lateral_b_px = 0.035;         // pixels
  double transparent_hole_prob = 0.8;  // structured light rarely decodes glass
  double min_range_m = 0.4;            // Kinect v1 near limit used by Nguyen, metres
  double max_range_m = 4.0;            // metres

  void Declare(OptionTable* t) override {
    t->Add("axial_a_m", &axial_a_m, "Nguyen 2012 axial noise constant").Range(0, 0.1);
    t->Add("axial_b_m", &axial_b_m, "per (z - z0)^2, metres per m^2").Range(0, 0.1);
    t->Add("axial_z0_m", &axial_z0_m, "z0").Range(0, 10);
    t->Add("lateral_a_px", &lateral_a_px, "Nguyen 2012 lateral model").Range(0, 20);
    t->Add("lateral_b_px", &lateral_b_px, "lateral growth with incidence").Range(0, 5);
    t->Add("transparent_hole_prob", &transparent_hole_prob, "structured light rarely decodes glass")
        .Range(0, 1);
    DeclareRangeLimits(t, &min_range_m, &max_range_m, "near limit used by Nguyen", "maximum range");
  }

  void Apply(const SensorFrame& frame, Raster<float>* depth) const override {
    const SensorView view = BeginSensorView(frame, transparent_hole_prob, depth);
    const int W = view.width, H = view.height;
    const PixelRays& rays = view.rays;
    const Raster<float>& seen = view.seen;
    ParallelFor(SensorBands(H), frame.threads, [&](int b) {
      PixelRng rng = BandRng(frame, b);
      for (int v = b * kSensorBandRows; v < std::min(H, (b + 1) * kSensorBandRows); ++v) {
        for (int u = 0; u < W; ++u) {
          const double nu = rng.Normal(), nv = rng.Normal(), nz = rng.Normal();
          if (seen.at(u, v) <= 0) {
            depth->at(u, v) = 0;
            continue;
          }
          const double theta = std::min(std::acos(CosIncidence(rays, *view.in.normals, u, v)),
                                        89.0 * kSensorDegToRad);
          const double tan_like = theta / (M_PI / 2 - theta);
          // Lateral noise: the depth is sampled from a jittered pixel (edges go ragged).
          const double sigma_l = lateral_a_px + lateral_b_px * tan_like;
          const int us = std::clamp(u + static_cast<int>(std::lround(nu * sigma_l)), 0, W - 1);
          const int vs = std::clamp(v + static_cast<int>(std::lround(nv * sigma_l)), 0, H - 1);
          double z = seen.at(us, vs);
          if (z <= 0) {
            depth->at(u, v) = 0;
            continue;
          }
          double sigma = axial_a_m + axial_b_m * (z - axial_z0_m) * (z - axial_z0_m);
          if (theta > 60.0 * kSensorDegToRad) sigma += 0.0001 / std::sqrt(z) * tan_like * tan_like;
          z += nz * sigma;
          depth->at(u, v) = (z < min_range_m || z > max_range_m) ? 0.0f : float(z);
        }
      }
    });
  }
};

}  // namespace

std::unique_ptr<SensorProfile> MakeKinectProfile() { return std::make_unique<KinectProfile>(); }

}  // namespace bingrasp
