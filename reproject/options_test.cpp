// reproject's options: one table each (ICP keys in SI), depth scale and angle-tag checks.
#include <gtest/gtest.h>

#include <cmath>

#include "formats/error.h"
#include "formats/options_test_util.h"
#include "formats/test_util.h"
#include "reproject/hand_label.h"
#include "reproject/reproject.h"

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

ReprojectOptions ReadReproject(const ConfigMap& c) {
  ReprojectOptions o;
  o.ReadConfig(c);
  return o;
}

// Check() of ReprojectOptions also wants the command line's inputs.
ReprojectOptions WithInputs(ReprojectOptions o) {
  o.capture_dir = "capture";
  o.label_specs = {"label.json"};
  o.out_dir = "out";
  return o;
}

TEST(ReprojectOptionTables, EveryStructRoundTrips) {
  ExpectOptionsRoundTrip<IcpOptions>();
  ExpectOptionsRoundTrip<PropagationOptions>();
  ReprojectOptions o = WithInputs(ReprojectOptions());
  o.refine = RefineMode::kPairwise;
  o.depth_scale = 4000;
  o.propagation.splat_missing_depth = true;
  ExpectOptionsRoundTrip<ReprojectOptions>(
      o, [](const ConfigMap& c) { return WithInputs(ReadReproject(c)); });
}

TEST(ReprojectOptionTables, IcpKeysAreInMetres) {
  const IcpOptions o =
      IcpOptions::FromConfig(ConfigMap::LoadString("max_correction_m: 0.02\n", "r.yaml"));
  EXPECT_EQ(o.max_correction_m, 0.02);
  const std::string e = ErrorOf(
      [] { IcpOptions::FromConfig(ConfigMap::LoadString("max_correction_mm: 10\n", "r.yaml")); });
  EXPECT_NE(e.find("unknown key 'max_correction_mm'"), std::string::npos) << e;
}

TEST(ReprojectOptionTables, AbsurdDepthScalesAreRefused) {
  // #16 item 11: --depth-scale nan and 1e-30 were accepted.
  for (const char* bad : {".nan", "1e-30", "-4000", "1e9"}) {
    ConfigMap c = ConfigMap::LoadString("", "(defaults)");
    c.Override(std::string("depth_scale=") + bad);
    const std::string e = ErrorOf([&] { ReadReproject(c); });
    EXPECT_NE(e.find("key 'depth_scale'"), std::string::npos) << bad << ": " << e;
  }
  ReprojectOptions o = WithInputs(ReprojectOptions());
  o.depth_scale = std::nan("");
  EXPECT_NE(ErrorOf([&] { o.Check(); }).find("depth_scale"), std::string::npos);
  o.depth_scale = 5000;
  EXPECT_NO_THROW(o.Check());
}

TEST(HandLabelTags, AnglesBeyondHalfATurnAreRefused) {
  testing_util::TempDir dir;
  const std::string path = dir.File("l.json");
  auto label_with = [&](const std::string& tag) {
    testing_util::WriteText(path, R"({"imagePath": "f.png", "imageHeight": 20, "imageWidth": 20,
      "shapes": [{"label": "finger_success+)" +
                                      tag + R"(", "points": [[2, 2], [8, 8]],
                  "shape_type": "rectangle"}]})");
    return ErrorOf([&] { ReadLabelMe(path, 20, 20, LabelMeOptions()); });
  };
  EXPECT_NE(label_with("finger_angle_1000").find("expected an angle in [-180, 180] degrees"),
            std::string::npos);
  EXPECT_EQ(label_with("finger_angle_-45"), "(no InputError)");
}

}  // namespace
}  // namespace bingrasp
