#include "gen/sensor.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <string>

#include "formats/error.h"
#include "formats/labels.h"
#include "formats/options.h"
#include "formats/random.h"
#include "gen/render_parallel.h"

namespace bingrasp {
namespace {

constexpr double kDegToRad = M_PI / 180.0;
constexpr int kBandRows = 16;

void DeclareL515(OptionTable* t, L515Params* p) {
  t->Add("sigma_base_m", &p->sigma_base_m, "axial noise at z = 0").Range(0, 0.05);
  t->Add("sigma_per_m", &p->sigma_per_m, "axial noise growth per metre of depth").Range(0, 0.05);
  t->Add("edge_threshold_m", &p->edge_threshold_m, "neighbour depth jump that makes an edge")
      .Range(1e-4, 1);
  t->Add("flying_pixel_prob", &p->flying_pixel_prob, "chance an edge pixel mixes both returns")
      .Range(0, 1);
  t->Add("grazing_start_deg", &p->grazing_start_deg, "incidence where dropout starts").Range(0, 90);
  t->Add("dark_albedo", &p->dark_albedo, "linear albedo under which returns get weak").Range(0, 1);
  t->Add("dark_dropout_prob", &p->dark_dropout_prob, "dropout chance on a black surface")
      .Range(0, 1);
  t->Add("specular_dropout_prob", &p->specular_dropout_prob, "dropout chance on metal").Range(0, 1);
  t->Add("transparent_hole_prob", &p->transparent_hole_prob,
         "share of transparent pixels with no return")
      .Range(0, 1);
  t->Add("quantisation_m", &p->quantisation_m, "depth unit (L515: 4000 units/m)").Range(0, 0.1);
  t->Add("min_range_m", &p->min_range_m, "datasheet minimum range").Range(0, 100);
  t->Add("max_range_m", &p->max_range_m, "datasheet maximum range").Range(0, 100);
  t->Rule(
      "min_range_m", [p] { return p->min_range_m < p->max_range_m; }, "must be below max_range_m");
}

void DeclareD435(OptionTable* t, D435Params* p) {
  t->Add("baseline_m", &p->baseline_m, "stereo baseline (D435 datasheet)").Range(1e-3, 1);
  t->Add("focal_px", &p->focal_px, "disparity focal length; 0 = the view's fx").Range(0, 1e5);
  t->Add("subpixel_sigma_px", &p->subpixel_sigma_px, "disparity noise (Intel tuning paper)")
      .Range(0, 5);
  t->Add("disparity_step_px", &p->disparity_step_px, "effective disparity quantisation")
      .Range(0, 4);
  t->Add("grazing_start_deg", &p->grazing_start_deg, "matching fails beyond this incidence")
      .Range(0, 90);
  t->Add("transparent_hole_prob", &p->transparent_hole_prob,
         "share of transparent pixels with no depth")
      .Range(0, 1);
  t->Add("min_range_m", &p->min_range_m, "min-Z at 640x480 class resolutions").Range(0, 100);
  t->Add("max_range_m", &p->max_range_m, "maximum range").Range(0, 100);
  t->Rule(
      "min_range_m", [p] { return p->min_range_m < p->max_range_m; }, "must be below max_range_m");
}

void DeclareKinect(OptionTable* t, KinectParams* p) {
  t->Add("axial_a_m", &p->axial_a_m, "Nguyen 2012 axial noise constant").Range(0, 0.1);
  t->Add("axial_b_m", &p->axial_b_m, "per (z - z0)^2, metres per m^2").Range(0, 0.1);
  t->Add("axial_z0_m", &p->axial_z0_m, "z0").Range(0, 10);
  t->Add("lateral_a_px", &p->lateral_a_px, "Nguyen 2012 lateral model").Range(0, 20);
  t->Add("lateral_b_px", &p->lateral_b_px, "lateral growth with incidence").Range(0, 5);
  t->Add("transparent_hole_prob", &p->transparent_hole_prob,
         "structured light rarely decodes glass")
      .Range(0, 1);
  t->Add("min_range_m", &p->min_range_m, "near limit used by Nguyen").Range(0, 100);
  t->Add("max_range_m", &p->max_range_m, "maximum range").Range(0, 100);
  t->Rule(
      "min_range_m", [p] { return p->min_range_m < p->max_range_m; }, "must be below max_range_m");
}

// Transparent pixels: holes in blobs (value noise on a 12 px lattice, keyed per view) so a
// glass looks like a real capture: patches seen through, patches missing.
bool TransparentHole(uint64_t key, int u, int v, double prob) {
  if (prob <= 0) return false;
  if (prob >= 1) return true;
  return ValueNoise2(key, u / 12.0f, v / 12.0f) < prob;
}

// The normalised image coordinates of each column and row, computed once per view.
struct PixelRays {
  std::vector<double> x, y;
  PixelRays(const CameraIntrinsics& K, int W, int H) : x(W), y(H) {
    for (int u = 0; u < W; ++u) x[u] = (u - K.cx()) / K.fx();
    for (int v = 0; v < H; ++v) y[v] = (v - K.cy()) / K.fy();
  }
};

// Cosine of the incidence angle between the pixel's ray and the surface normal.
inline double CosIncidence(const PixelRays& K, const Raster<float>& normals, int u, int v) {
  const double x = K.x[u], y = K.y[v];
  const double dot = normals.at(u, v, 0) * x + normals.at(u, v, 1) * y + normals.at(u, v, 2);
  return std::min(1.0, std::abs(dot) / std::sqrt(x * x + y * y + 1.0));
}

double IncidenceRad(const PixelRays& K, const Raster<float>& normals, int u, int v) {
  return std::acos(CosIncidence(K, normals, u, v));
}

// Dropout chance growing linearly from 0 at `start_rad` to 1 at grazing (90 deg).
// cos_start = cos(start_rad), hoisted out of the per-pixel loops by the callers.
double GrazingDropout(double cos_theta, double start_rad, double cos_start) {
  if (cos_theta >= cos_start) return 0.0;
  return std::min(1.0, (std::acos(cos_theta) - start_rad) / (M_PI / 2 - start_rad));
}

}  // namespace

const std::vector<std::string>& SensorProfileNames() {
  static const std::vector<std::string> names = {"none", "l515", "d435", "kinect"};
  return names;
}

void SensorOptions::Declare(OptionTable* t) {
  t->Add("profile", &profile, "depth sensor model (none: depth == depth_gt)")
      .Choices(SensorProfileNames());
  DeclareL515(&t->Section("l515", "Intel RealSense L515 (lidar)"), &l515);
  DeclareD435(&t->Section("d435", "Intel RealSense D435 (active stereo)"), &d435);
  DeclareKinect(&t->Section("kinect", "Kinect v1 (Nguyen 2012)"), &kinect);
}

SensorOptions SensorOptions::FromConfig(const ConfigMap& c) {
  return ReadOptions<SensorOptions>(c);
}
void SensorOptions::Write(ConfigWriter* w) const { WriteOptions(*this, w); }
void SensorOptions::Check() const { CheckOptions(*this, "sensor"); }

void ApplySensorFaults(const SensorOptions& o, const SensorInputs& in, uint64_t seed,
                       int64_t scene_index, int view_index, int threads, Raster<float>* depth) {
  const Raster<float>& gt = *in.depth_gt;
  const int W = gt.width, H = gt.height;
  if (o.profile == "none") {
    *depth = gt;
    return;
  }
  ResetRaster<float>(depth, W, H, 1, 0.0f);
  const CameraIntrinsics& K = *in.intrinsics;
  const PixelRays rays(K, W, H);
  const Raster<float>& behind = in.depth_behind ? *in.depth_behind : gt;
  const uint64_t view_key =
      HashKey(seed, scene_index, view_index, static_cast<int64_t>(StableHash64(o.profile)));
  auto is_transparent = [&](int u, int v) {
    return in.material &&
           in.material->at(u, v) == static_cast<uint8_t>(MaterialClass::kTransparent);
  };
  // What the sensor's signal comes from: see through glass, or nothing there.
  double hole_prob = o.profile == "l515"   ? o.l515.transparent_hole_prob
                     : o.profile == "d435" ? o.d435.transparent_hole_prob
                                           : o.kinect.transparent_hole_prob;
  const int bands = (H + kBandRows - 1) / kBandRows;
  thread_local Raster<float> caller_seen;  // reused view after view; a reference, so the
  Raster<float>& seen = caller_seen;       // workers use the caller's, not their own
  ResetRaster<float>(&seen, W, H, 1, 0.0f);
  ParallelFor(bands, threads, [&](int b) {
    for (int v = b * kBandRows; v < std::min(H, (b + 1) * kBandRows); ++v) {
      for (int u = 0; u < W; ++u) {
        float z = gt.at(u, v);
        if (z > 0 && is_transparent(u, v)) {
          z = TransparentHole(view_key, u, v, hole_prob) ? 0.0f : behind.at(u, v);
        }
        seen.at(u, v) = z;
      }
    }
  });
  const std::string prefix = "sensor.view." + std::to_string(view_index) + ".band.";

  if (o.profile == "l515") {
    const L515Params& p = o.l515;
    const double start_rad = p.grazing_start_deg * kDegToRad, cos_start = std::cos(start_rad);
    ParallelFor(bands, threads, [&](int b) {
      PixelRng rng(RandomStream(seed, scene_index, prefix + std::to_string(b)).NextU64());
      for (int v = b * kBandRows; v < std::min(H, (b + 1) * kBandRows); ++v) {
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
          float far_neighbour = 0, jump = static_cast<float>(p.edge_threshold_m);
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
          if (far_neighbour > 0 && rng.Uniform01() < p.flying_pixel_prob) {
            z = z + (far_neighbour - z) * rng.Uniform01();
          }
          // Dropout: weak returns at grazing incidence, on dark and on mirror-like surfaces.
          double keep =
              1.0 - GrazingDropout(CosIncidence(rays, *in.normals, u, v), start_rad, cos_start);
          const double albedo = in.albedo ? in.albedo->at(u, v) : 1.0;
          if (albedo < p.dark_albedo) {
            keep *= 1.0 - p.dark_dropout_prob * (1.0 - albedo / p.dark_albedo);
          }
          if (in.material &&
              in.material->at(u, v) == static_cast<uint8_t>(MaterialClass::kMetallic)) {
            keep *= 1.0 - p.specular_dropout_prob;
          }
          if (keep < 1.0 && rng.Uniform01() >= keep) {
            depth->at(u, v) = 0;
            continue;
          }
          z += n * (p.sigma_base_m + p.sigma_per_m * z);
          if (p.quantisation_m > 0) z = std::round(z / p.quantisation_m) * p.quantisation_m;
          depth->at(u, v) = (z < p.min_range_m || z > p.max_range_m) ? 0.0f : float(z);
        }
      }
    });
  } else if (o.profile == "d435") {
    const D435Params& p = o.d435;
    const double start_rad = p.grazing_start_deg * kDegToRad, cos_start = std::cos(start_rad);
    const double fb = (p.focal_px > 0 ? p.focal_px : K.fx()) * p.baseline_m;  // px * m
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
    ParallelFor(bands, threads, [&](int b) {
      PixelRng rng(RandomStream(seed, scene_index, prefix + std::to_string(b)).NextU64());
      for (int v = b * kBandRows; v < std::min(H, (b + 1) * kBandRows); ++v) {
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
          double d = fb / z + n * p.subpixel_sigma_px;
          if (p.disparity_step_px > 0)
            d = std::round(d / p.disparity_step_px) * p.disparity_step_px;
          const double zs = d > 0 ? fb / d : 0.0;
          depth->at(u, v) = (zs < p.min_range_m || zs > p.max_range_m) ? 0.0f : float(zs);
        }
      }
    });
  } else {  // kinect
    const KinectParams& p = o.kinect;
    ParallelFor(bands, threads, [&](int b) {
      PixelRng rng(RandomStream(seed, scene_index, prefix + std::to_string(b)).NextU64());
      for (int v = b * kBandRows; v < std::min(H, (b + 1) * kBandRows); ++v) {
        for (int u = 0; u < W; ++u) {
          const double nu = rng.Normal(), nv = rng.Normal(), nz = rng.Normal();
          if (seen.at(u, v) <= 0) {
            depth->at(u, v) = 0;
            continue;
          }
          const double theta = std::min(IncidenceRad(rays, *in.normals, u, v), 89.0 * kDegToRad);
          const double tan_like = theta / (M_PI / 2 - theta);
          // Lateral noise: the depth is sampled from a jittered pixel (edges go ragged).
          const double sigma_l = p.lateral_a_px + p.lateral_b_px * tan_like;
          const int us = std::clamp(u + static_cast<int>(std::lround(nu * sigma_l)), 0, W - 1);
          const int vs = std::clamp(v + static_cast<int>(std::lround(nv * sigma_l)), 0, H - 1);
          double z = seen.at(us, vs);
          if (z <= 0) {
            depth->at(u, v) = 0;
            continue;
          }
          double sigma = p.axial_a_m + p.axial_b_m * (z - p.axial_z0_m) * (z - p.axial_z0_m);
          if (theta > 60.0 * kDegToRad) sigma += 0.0001 / std::sqrt(z) * tan_like * tan_like;
          z += nz * sigma;
          depth->at(u, v) = (z < p.min_range_m || z > p.max_range_m) ? 0.0f : float(z);
        }
      }
    });
  }
}

}  // namespace bingrasp
