// Every gen options struct (and the resolved config of a run): defaults pass Check, write -> read
// -> write is identical, and the drifts of issue #10 stay fixed.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "annotate/annotate.h"
#include "formats/error.h"
#include "formats/options_test_util.h"
#include "gen/camera_sampler.h"
#include "gen/physics.h"
#include "gen/render.h"
#include "gen/sensor.h"
#include "pipeline/pipeline.h"

namespace bingrasp {
namespace {

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no InputError)";
}

TEST(GenOptionTables, EveryStructRoundTrips) {
  ExpectOptionsRoundTrip<GenOptions>();
  ExpectOptionsRoundTrip<BinOptions>();
  ExpectOptionsRoundTrip<ObjectSamplingOptions>();
  ExpectOptionsRoundTrip<PhysicsOptions>();
  ExpectOptionsRoundTrip<CameraOptions>();
  ExpectOptionsRoundTrip<RenderOptions>();
  ExpectOptionsRoundTrip<SensorOptions>();
  GenOptions big;
  big.seed = UINT64_MAX;
  ExpectOptionsRoundTrip<GenOptions>(big);
  const SensorOptions kinect = SensorOptions::FromConfig(
      ConfigMap::LoadString("profile: kinect\nkinect:\n  max_range_m: 3.5\n", "sensor"));
  ExpectOptionsRoundTrip<SensorOptions>(kinect);
}

TEST(GenOptionTables, TheResolvedConfigReadsBackToTheSameText) {
  GenConfig config;
  config.dataset.seed = UINT64_MAX;  // was written as -1 and then refused
  const std::string yaml = config.ResolvedYaml();
  EXPECT_NE(yaml.find("seed: 18446744073709551615\n"), std::string::npos);
  // Integer ranges stay integers (dataset.json showed count: [5.0, 25.0]).
  EXPECT_NE(yaml.find("  count: [5, 25]\n"), std::string::npos) << yaml;
  EXPECT_NE(yaml.find("  lights: [1, 4]\n"), std::string::npos) << yaml;
  const GenConfig back = GenConfig::FromConfig(ConfigMap::LoadString(yaml, "resolved.yaml"));
  EXPECT_EQ(back.ResolvedYaml(), yaml);
}

TEST(GenOptionTables, ChecksOfStructsBuiltInCodeNameTheKey) {
  CameraOptions camera;
  camera.views = 0;
  EXPECT_EQ(ErrorOf([&] { camera.Check(); }),
            "camera.views: expected an integer in [1, 1000], got 0");
  SensorOptions sensor;
  sensor.profile = "l516";
  EXPECT_EQ(ErrorOf([&] { sensor.Check(); }),
            "sensor.profile: expected none, l515, d435 or kinect, got 'l516'");
  GenConfig config;
  config.dataset.jobs = -1;  // --jobs -1 was taken as "all cores"
  EXPECT_EQ(ErrorOf([&] { config.Check(); }),
            "dataset.jobs: expected an integer in [0, 4096], got -1");
}

TEST(GenOptionTables, EmptyBinsAreRefused) {
  // #16 item 11: count [0, 0] made scenes with nothing to label.
  const std::string e = ErrorOf([] {
    ObjectSamplingOptions::FromConfig(ConfigMap::LoadString("count: [0, 0]\n", "gen.yaml"));
  });
  EXPECT_NE(e.find("gen.yaml:1: key 'count': expected at least one object per scene"),
            std::string::npos)
      << e;
  EXPECT_NO_THROW(
      ObjectSamplingOptions::FromConfig(ConfigMap::LoadString("count: [0, 3]\n", "gen.yaml")));
}

TEST(GenOptionTables, QuotedNumbersAreRefusedWithAClearMessage) {
  const std::string e = ErrorOf([] {
    GenConfig::FromConfig(ConfigMap::LoadString("camera:\n  views: \"8\"\n", "gen.yaml"));
  });
  EXPECT_NE(e.find("gen.yaml:2: key 'camera.views': expected an integer, got the quoted text"),
            std::string::npos)
      << e;
}

TEST(GenOptionTables, ThePrincipalPointFollowsTheImageSizeUnlessGiven) {
  const CameraOptions c =
      CameraOptions::FromConfig(ConfigMap::LoadString("width_px: 320\nheight_px: 240\n", "c"));
  EXPECT_EQ(c.cx_px, 159.5);
  EXPECT_EQ(c.cy_px, 119.5);
  const CameraOptions given =
      CameraOptions::FromConfig(ConfigMap::LoadString("width_px: 320\ncx_px: 100\n", "c"));
  EXPECT_EQ(given.cx_px, 100.0);
}

// samples/gen.yaml documents every key with its default: it may not drift from the tables.
TEST(SampleConfig, HoldsEveryKeyWithItsDefault) {
  const ConfigMap root = ConfigMap::LoadFile("samples/gen.yaml");
  const GenConfig sample = GenConfig::FromConfig(root);
  ASSERT_TRUE(sample.annotate.has_value());
  const AnnotateOptions annotate = AnnotateOptions::FromConfig(*sample.annotate);
  root.Finish();
  GenConfig defaults;
  defaults.dataset.scenes = sample.dataset.scenes;
  EXPECT_EQ(sample.ResolvedYaml(), defaults.ResolvedYaml());
  ConfigWriter a, b;
  annotate.Write(&a);
  AnnotateOptions().Write(&b);
  EXPECT_EQ(a.Text(), b.Text());
  // Every key is written out in the sample (with its indentation), not left to the default.
  ConfigWriter annotate_section;
  annotate_section.BeginMap("annotate");
  AnnotateOptions().Write(&annotate_section);
  annotate_section.EndMap();
  std::ifstream in("samples/gen.yaml");
  const std::string text = "\n" + std::string(std::istreambuf_iterator<char>(in), {});
  std::istringstream lines(defaults.ResolvedYaml() + annotate_section.Text());
  for (std::string line; std::getline(lines, line);) {
    const std::string key = line.substr(0, line.find(':') + 1);
    if (key == "  jobs:") continue;
    EXPECT_NE(text.find("\n" + key), std::string::npos) << "samples/gen.yaml lacks " << key;
  }
}

}  // namespace
}  // namespace bingrasp
