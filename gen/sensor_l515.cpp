// Sensor profile `l515`: Intel RealSense L515 (the paper's camera; scanning MEMS lidar, time
// of flight): axial noise sigma(z) = sigma_base_m + sigma_per_m * z, flying (mixed) pixels at
// depth edges, dropout at grazing incidence and on dark or specular surfaces, 0.25 mm depth
// unit (the L515's 4000 units per metre).
#include <cmath>

#include "formats/labels.h"
#include "formats/options.h"
#include "gen/render_parallel.h"
#include "gen/sensor.h"
#include "gen/sensor_profile.h"

namespace bingrasp {
namespace {

class L515Profile : public SensorProfileBase<L515Profile> {
 public:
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

  void Declare(OptionTable* t) override {
    t->Add("sigma_base_m", &sigma_base_m, "axial noise at z = 0").Range(0, 0.05);
    t->Add("sigma_per_m", &sigma_per_m, "axial noise growth per metre of depth").Range(0, 0.05);
    t->Add("edge_threshold_m", &edge_threshold_m, "neighbour depth jump that makes an edge")
        .Range(1e-4, 1);
    t->Add("flying_pixel_prob", &flying_pixel_prob, "chance an edge pixel mixes both returns")
        .Range(0, 1);
    t->Add("grazing_start_deg", &grazing_start_deg, "incidence where dropout starts").Range(0, 90);
    t->Add("dark_albedo", &dark_albedo, "linear albedo under which returns get weak").Range(0, 1);
    t->Add("dark_dropout_prob", &dark_dropout_prob, "dropout chance on a black surface")
        .Range(0, 1);
    t->Add("specular_dropout_prob", &specular_dropout_prob, "dropout chance on metal").Range(0, 1);
    t->Add("transparent_hole_prob", &transparent_hole_prob,
           "share of transparent pixels with no return")
        .Range(0, 1);
    t->Add("quantisation_m", &quantisation_m, "depth unit (L515: 4000 units/m)").Range(0, 0.1);
    DeclareRangeLimits(t, &min_range_m, &max_range_m, "datasheet minimum range",
                       "datasheet maximum range");
  }

  void Apply(const SensorFrame& frame, Raster<float>* depth) const override {
    const SensorView view = BeginSensorView(frame, transparent_hole_prob, depth);
    const SensorInputs& in = view.in;
    const int W = view.width, H = view.height;
    const PixelRays& rays = view.rays;
    const Raster<float>& seen = view.seen;
    const double start_rad = grazing_start_deg * kSensorDegToRad, cos_start = std::cos(start_rad);
    ParallelFor(SensorBands(H), frame.threads, [&](int b) {
      PixelRng rng = BandRng(frame, b);
      for (int v = b * kSensorBandRows; v < std::min(H, (b + 1) * kSensorBandRows); ++v) {
        for (int u = 0; u < W; ++u) {
          // Draws depend only on this band's inputs, so the sequence is fixed per band.
          double z = seen.at(u, v);
          if (z <= 0) {
            depth->at(u, v) = 0;
            continue;
          }
          const double n = rng.Normal();
          // Flying pixels: the beam footprint straddles an edge and the time of flight
          // mixes both returns, giving a depth between them.
          float far_neighbour = 0, jump = static_cast<float>(edge_threshold_m);
          const int du[4] = {1, -1, 0, 0}, dv[4] = {0, 0, 1, -1};
          for (int k = 0; k < 4; ++k) {
            const int uu = u + du[k], vv = v + dv[k];
            if (uu < 0 || vv < 0 || uu >= W || vv >= H) continue;
            const float zn = seen.at(uu, vv);
            if (zn > 0 && std::abs(zn - static_cast<float>(z)) > jump) {
              jump = std::abs(zn - static_cast<float>(z));
              far_neighbour = zn;
            }
          }
          if (far_neighbour > 0 && rng.Uniform01() < flying_pixel_prob) {
            z = z + (far_neighbour - z) * rng.Uniform01();
          }
          // Dropout: weak returns at grazing incidence, on dark and on mirror-like surfaces.
          double keep =
              1.0 - GrazingDropout(CosIncidence(rays, *in.normals, u, v), start_rad, cos_start);
          const double albedo = in.albedo ? in.albedo->at(u, v) : 1.0;
          if (albedo < dark_albedo) {
            keep *= 1.0 - dark_dropout_prob * (1.0 - albedo / dark_albedo);
          }
          if (in.material &&
              in.material->at(u, v) == static_cast<uint8_t>(MaterialClass::kMetallic)) {
            keep *= 1.0 - specular_dropout_prob;
          }
          if (keep < 1.0 && rng.Uniform01() >= keep) {
            depth->at(u, v) = 0;
            continue;
          }
          z += n * (sigma_base_m + sigma_per_m * z);
          if (quantisation_m > 0) z = std::round(z / quantisation_m) * quantisation_m;
          depth->at(u, v) = (z < min_range_m || z > max_range_m) ? 0.0f : float(z);
        }
      }
    });
  }
};

}  // namespace

std::unique_ptr<SensorProfile> MakeL515Profile() { return std::make_unique<L515Profile>(); }

}  // namespace bingrasp
