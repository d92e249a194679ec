#include "gen/sensor.h"

#include <gtest/gtest.h>

#include <cmath>

#include "formats/config.h"
#include "formats/error.h"
#include "gen/render.h"
#include "gen/render_test_util.h"

namespace bingrasp {
namespace {

using testing_util::DownView;
using testing_util::FlatBox;
using testing_util::QuietOptions;
using testing_util::TestScene;
using testing_util::Translation;

struct Stats {
  double mean_error_m = 0, sigma_m = 0, valid_fraction = 0;
};

// Depth error statistics over the pixels of `instance_id` with a valid reading.
Stats ErrorStats(const ViewRecord& view, int instance_id) {
  double sum = 0, sum2 = 0;
  int n = 0, total = 0;
  for (size_t i = 0; i < view.depth.data.size(); ++i) {
    if (view.instance.data[i] != instance_id) continue;
    ++total;
    if (view.depth.data[i] <= 0) continue;
    const double e = view.depth.data[i] - view.depth_gt.data[i];
    sum += e;
    sum2 += e * e;
    ++n;
  }
  Stats s;
  s.valid_fraction = total ? static_cast<double>(n) / total : 0;
  s.mean_error_m = n ? sum / n : 0;
  s.sigma_m = n ? std::sqrt(std::max(0.0, sum2 / n - s.mean_error_m * s.mean_error_m)) : 0;
  return s;
}

// A bright plane 0.6 m below a camera looking straight down; optionally a box on it.
struct PlaneScene {
  TestScene scene;
  explicit PlaneScene(bool with_box, MaterialClass box_material = MaterialClass::kOther) {
    const int slab = scene.AddAsset(FlatBox({3.0, 3.0, 0.02}), {0.8f, 0.8f, 0.8f});
    scene.AddObject(slab, Translation(0, 0, 0.29));  // top at z = 0.3
    if (with_box) {
      const int box = scene.AddAsset(FlatBox({0.12, 0.12, 0.1}), {0.8f, 0.8f, 0.8f});
      scene.AddObject(box, Translation(0, 0, 0.355), box_material);  // top at z = 0.405
    }
    scene.Build();
  }
  ViewRecord Render(const SensorOptions& sensor, uint64_t seed = 5) {
    ViewRecord view;
    const RenderOptions options = QuietOptions();
    RenderView(*scene.geometry, SampleAppearance(*scene.geometry, options, seed, 0),
               DownView({0, 0, 0.9}), options, sensor, seed, 0, 0, 2, &view);
    return view;
  }
};

SensorOptions Profile(const std::string& name) {
  SensorOptions s;
  s.profile = name;
  return s;
}

// A parameter of the chosen profile, as the resolved config writes it.
double Param(const SensorOptions& s, const std::string& key) {
  ConfigWriter w;
  s.Write(&w);
  return ConfigMap::LoadString(w.Text(), "sensor").GetMap(s.profile).GetDouble(key);
}

TEST(SensorTest, NoneLeavesDepthEqualToGroundTruth) {
  PlaneScene plane(true, MaterialClass::kTransparent);
  const ViewRecord view = plane.Render(Profile("none"));
  EXPECT_EQ(view.depth.data, view.depth_gt.data);
}

TEST(SensorTest, L515PlaneNoiseMatchesItsModel) {
  PlaneScene plane(false);
  const SensorOptions s = Profile("l515");
  const Stats st = ErrorStats(plane.Render(s), 1);
  // Axial sigma at 0.6 m plus the rounding to 0.25 mm (uniform: step^2 / 12).
  const double sigma = std::hypot(Param(s, "sigma_base_m") + Param(s, "sigma_per_m") * 0.6,
                                  Param(s, "quantisation_m") / std::sqrt(12.0));
  EXPECT_NEAR(st.sigma_m, sigma, 0.05 * sigma);
  EXPECT_NEAR(st.mean_error_m, 0.0, 5e-5);
  EXPECT_GT(st.valid_fraction, 0.999);  // no grazing, dark or specular pixels here
}

TEST(SensorTest, D435PlaneNoiseMatchesStereoModel) {
  PlaneScene plane(false);
  const SensorOptions s = Profile("d435");
  const Stats st = ErrorStats(plane.Render(s), 1);
  // sigma_z = z^2 / (f B) * sigma_d, with the disparity step adding step^2 / 12.
  const double z = 0.6, fb = 615 * Param(s, "baseline_m");
  const double sigma =
      z * z / fb *
      std::hypot(Param(s, "subpixel_sigma_px"), Param(s, "disparity_step_px") / std::sqrt(12.0));
  EXPECT_NEAR(st.sigma_m, sigma, 0.1 * sigma);
  EXPECT_NEAR(st.mean_error_m, 0.0, 1e-4);
  EXPECT_GT(st.valid_fraction, 0.999);  // as above: nothing here to drop
}

TEST(SensorTest, KinectPlaneNoiseMatchesNguyen2012) {
  PlaneScene plane(false);
  const SensorOptions s = Profile("kinect");
  const Stats st = ErrorStats(plane.Render(s), 1);
  const double sigma = 0.0012 + 0.0019 * (0.6 - 0.4) * (0.6 - 0.4);
  EXPECT_NEAR(st.sigma_m, sigma, 0.05 * sigma);
  EXPECT_NEAR(st.mean_error_m, 0.0, 5e-5);
  EXPECT_GT(st.valid_fraction, 0.999);  // as above: nothing here to drop
}

TEST(SensorTest, L515FlyingPixelsOnlyAtEdges) {
  PlaneScene plane(true);
  const ViewRecord view = plane.Render(Profile("l515"));
  // Box top at 0.495 m, floor at 0.6 m: readings in between are mixed returns at the edge.
  int flying = 0, flying_off_edge = 0;
  for (int v = 1; v < 479; ++v) {
    for (int u = 1; u < 639; ++u) {
      const float z = view.depth.at(u, v);
      if (!(z > 0.51f && z < 0.59f)) continue;
      ++flying;
      bool edge = false;
      for (int dv = -1; dv <= 1; ++dv)
        for (int du = -1; du <= 1; ++du)
          edge |= view.instance.at(u + du, v + dv) != view.instance.at(u, v);
      flying_off_edge += !edge;
    }
  }
  // The box outline is ~4 x 148 px on each side of the edge; about half of them fly.
  EXPECT_GT(flying, 200);
  EXPECT_EQ(flying_off_edge, 0);
}

TEST(SensorTest, D435InvalidBandLeftOfForegroundEdges) {
  PlaneScene plane(true);
  const SensorOptions s = Profile("d435");
  const ViewRecord view = plane.Render(s);
  // Band width = disparity jump between floor (0.6 m) and box top (0.495 m), pixels.
  const double fb = 615 * Param(s, "baseline_m");
  const int band = static_cast<int>(std::floor(fb / 0.495 - fb / 0.6));
  const int v = 240;
  int left_edge = 0;
  while (left_edge < 640 && view.instance.at(left_edge, v) != 2) ++left_edge;
  ASSERT_LT(left_edge, 640);
  int invalid = 0;
  for (int u = left_edge - band + 1; u < left_edge; ++u) invalid += view.depth.at(u, v) == 0;
  EXPECT_GE(invalid, band - 2) << "band " << band;
  // Right of the box there is no such band (the occluded side is the left one).
  int right_edge = 639;
  while (right_edge > 0 && view.instance.at(right_edge, v) != 2) --right_edge;
  int invalid_right = 0;
  for (int u = right_edge + 2; u < right_edge + band; ++u)
    invalid_right += view.depth.at(u, v) == 0;
  EXPECT_EQ(invalid_right, 0);
}

TEST(SensorTest, TransparentSurfacesSeeThroughOrGiveHoles) {
  PlaneScene plane(true, MaterialClass::kTransparent);
  const ViewRecord view = plane.Render(Profile("l515"));
  int holes = 0, through = 0, on_glass = 0, glass = 0;
  for (size_t i = 0; i < view.depth.data.size(); ++i) {
    if (view.instance.data[i] != 2) continue;
    ++glass;
    const float z = view.depth.data[i];
    if (z == 0) ++holes;
    if (std::abs(z - 0.6f) < 0.01f) ++through;      // the floor behind
    if (std::abs(z - 0.495f) < 0.005f) ++on_glass;  // the glass top itself
  }
  EXPECT_GT(holes, glass / 10);
  EXPECT_GT(through, glass / 10);
  EXPECT_LT(on_glass, glass / 20);  // only flying pixels at the rim
}

TEST(SensorTest, UnknownProfileIsAnInputError) {
  SensorOptions s;
  s.profile = "l516";
  EXPECT_THROW(s.Check(), InputError);
}

}  // namespace
}  // namespace bingrasp
