// The sensor profile registry: a toy profile added with one file's worth of code and one
// registration line is chosen by name in a config, reads, checks and writes its own block,
// and runs through the renderer like the built-in ones.
#include <gtest/gtest.h>

#include "formats/config.h"
#include "formats/error.h"
#include "formats/options.h"
#include "gen/render.h"
#include "gen/render_test_util.h"
#include "gen/sensor.h"
#include "gen/sensor_profile.h"

namespace bingrasp {
namespace {

// The toy profile: every valid depth moved back by a constant offset.
class ToyProfile : public SensorProfileBase<ToyProfile> {
 public:
  double offset_m = 0.01;  // added to every valid depth, metres
  void Declare(OptionTable* t) override {
    t->Add("offset_m", &offset_m, "added to every valid depth").Range(0, 1);
  }
  void Apply(const SensorFrame& frame, Raster<float>* depth) const override {
    *depth = *frame.in->depth_gt;
    for (float& z : depth->data) z = z > 0 ? z + static_cast<float>(offset_m) : 0.0f;
  }
};
std::unique_ptr<SensorProfile> MakeToyProfile() { return std::make_unique<ToyProfile>(); }
SensorProfileRegistration toy_registration{{"toy", "constant depth offset", MakeToyProfile}};

TEST(SensorRegistryTest, ToyProfileIsChosenByNameAndRendered) {
  const std::vector<std::string> names = SensorProfileNames();
  ASSERT_EQ(names.back(), "toy");
  EXPECT_NE(SensorOptions::Help(0).find("offset_m: 0.01"), std::string::npos);

  const SensorOptions sensor = SensorOptions::FromConfig(
      ConfigMap::LoadString("profile: toy\ntoy:\n  offset_m: 0.25\n", "sensor.yaml"));
  ConfigWriter w;
  sensor.Write(&w);
  EXPECT_EQ(w.Text(), "profile: toy\ntoy:\n  offset_m: 0.25\n");
  // Its block is checked like any other; another profile's block is refused.
  EXPECT_THROW(SensorOptions::FromConfig(
                   ConfigMap::LoadString("profile: toy\ntoy:\n  offset_m: 7\n", "sensor.yaml")),
               InputError);
  EXPECT_THROW(SensorOptions::FromConfig(ConfigMap::LoadString(
                   "profile: toy\nl515:\n  sigma_base_m: 0.001\n", "sensor.yaml")),
               InputError);

  testing_util::TestScene scene;
  const int slab = scene.AddAsset(testing_util::FlatBox({3.0, 3.0, 0.02}), {0.8f, 0.8f, 0.8f});
  scene.AddObject(slab, testing_util::Translation(0, 0, 0.29));
  scene.Build();
  const RenderOptions options = testing_util::QuietOptions();
  ViewRecord view;
  RenderView(*scene.geometry, SampleAppearance(*scene.geometry, options, 5, 0),
             testing_util::DownView({0, 0, 0.9}), options, sensor, 5, 0, 0, 2, &view);
  ASSERT_FALSE(view.depth_gt.data.empty());
  int valid = 0;
  for (size_t i = 0; i < view.depth.data.size(); ++i) {
    if (view.depth_gt.data[i] <= 0) continue;
    ++valid;
    EXPECT_FLOAT_EQ(view.depth.data[i], view.depth_gt.data[i] + 0.25f);
  }
  EXPECT_GT(valid, 0);
}

}  // namespace
}  // namespace bingrasp
