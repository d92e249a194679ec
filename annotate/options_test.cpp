// annotate's options and the gripper file: one table each (round trip, checks, lines).
#include <gtest/gtest.h>

#include "annotate/annotate.h"
#include "annotate/gripper.h"
#include "formats/error.h"
#include "formats/options_test_util.h"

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

GripperModel ReadGripper(const ConfigMap& c) { return GripperFromConfig(c); }

TEST(AnnotateOptionTables, EveryStructRoundTrips) {
  ExpectOptionsRoundTrip<AnnotateOptions>();
  ExpectOptionsRoundTrip<FingerLabelOptions>();
  ExpectOptionsRoundTrip<GripperModel>(GripperModel(), ReadGripper);
  AnnotateOptions world;
  world.approach = ApproachReference::kWorldDown;
  world.stride = 3;
  world.finger_label.cell_m = 0.0005;
  ExpectOptionsRoundTrip<AnnotateOptions>(world);
  GripperModel wide;
  wide.suction.cup_radius_m = 0.015;
  wide.finger.grasp_depths_m = {0.01};
  ExpectOptionsRoundTrip<GripperModel>(wide, ReadGripper);
}

TEST(AnnotateOptionTables, FingerLabelOptionsAreReachableFromTheConfig) {
  // Was refused as an unknown key: the finger labeller's options had no config path.
  const AnnotateOptions o = AnnotateOptions::FromConfig(
      ConfigMap::LoadString("finger_label:\n  cell_m: 0.0005\n  max_grid_cells: 512\n", "a"));
  EXPECT_EQ(o.finger_label.cell_m, 0.0005);
  EXPECT_EQ(o.finger_label.max_grid_cells, 512);
  const std::string e = ErrorOf([] {
    AnnotateOptions::FromConfig(ConfigMap::LoadString("finger_label:\n  cell_m: 0\n", "a.yaml"));
  });
  EXPECT_NE(e.find("a.yaml:2: key 'finger_label.cell_m': expected a value in [1e-05, 0.02]"),
            std::string::npos)
      << e;
}

TEST(AnnotateOptionTables, StrideAndRegionDistancesAreCheckedOnce) {
  AnnotateOptions o;
  o.stride = 0;
  EXPECT_EQ(ErrorOf([&] { o.Check(); }), "annotate.stride: expected an integer in [1, 64], got 0");
  o = AnnotateOptions();
  o.region_edge_distance_m = 2.0;  // in code and from a file: the same [0, 1] m
  EXPECT_EQ(ErrorOf([&] { o.Check(); }),
            "annotate.region_edge_distance_m: expected a value in [0, 1], got 2");
  const std::string e = ErrorOf([] {
    AnnotateOptions::FromConfig(ConfigMap::LoadString("region_edge_distance_m: 2\n", "a.yaml"));
  });
  EXPECT_NE(e.find("a.yaml:1: key 'region_edge_distance_m': expected a value in [0, 1], got 2"),
            std::string::npos)
      << e;
}

const char* kGripper = R"(name: test-gripper
suction:
  cup_radius_m: 0.010
  ring_points: 72
  stroke_m: 0.040
finger:
  max_opening_m: 0.085
  length_m: 0.045
housing:
  size_y_m: 0.070
  flat_side_offset_m: 0.020
)";

TEST(GripperTable, RangeErrorsNameTheKeysOwnLine) {
  // #16 item 10: every error used to point at line 1 (the name:) of the gripper file.
  std::string text = kGripper;
  text.replace(text.find("ring_points: 72"), 15, "ring_points: 7");
  std::string e = ErrorOf([&] { GripperFromConfig(ConfigMap::LoadString(text, "g.yaml")); });
  EXPECT_NE(e.find("g.yaml:4: key 'suction.ring_points': expected an integer in [8, 1024], got 7"),
            std::string::npos)
      << e;
  text = kGripper;
  text.replace(text.find("flat_side_offset_m: 0.020"), 25, "flat_side_offset_m: 0.001");
  e = ErrorOf([&] { GripperFromConfig(ConfigMap::LoadString(text, "g.yaml")); });
  EXPECT_NE(e.find("g.yaml:11: key 'housing.flat_side_offset_m'"), std::string::npos) << e;
  text = kGripper;
  text.replace(text.find("length_m: 0.045"), 15, "length_m: 0.006");
  e = ErrorOf([&] { GripperFromConfig(ConfigMap::LoadString(text, "g.yaml")); });
  // The default grasp depths (to 30 mm) do not fit a 6 mm finger: the finger's rule.
  EXPECT_NE(e.find("key 'finger.grasp_depths_m': every depth must be within the finger length"),
            std::string::npos)
      << e;
}

TEST(GripperTable, AGripperWithoutItsFingerSectionIsRefused) {
  std::string text = kGripper;
  text.erase(text.find("finger:"), text.find("housing:") - text.find("finger:"));
  const std::string e = ErrorOf([&] { GripperFromConfig(ConfigMap::LoadString(text, "g.yaml")); });
  EXPECT_NE(e.find("key 'finger': missing"), std::string::npos) << e;
}

TEST(LabelProvenance, RecordsTheAnnotateOptionsAndTheWholeGripper) {
  AnnotateOptions o;
  o.stride = 2;
  const auto attrs = LabelProvenance(GripperModel(), o);
  ASSERT_EQ(attrs.size(), 3u);
  EXPECT_NE(attrs.at("annotate").find("stride: 2\n"), std::string::npos);
  const GripperModel back = GripperFromConfig(ConfigMap::LoadString(attrs.at("gripper"), "attr"));
  EXPECT_EQ(back.name, GripperModel().name);
  EXPECT_EQ(attrs.at("gripper_sha256").size(), 64u);
  GripperModel other;
  other.suction.cup_radius_m = 0.015;
  EXPECT_NE(LabelProvenance(other, o).at("gripper_sha256"), attrs.at("gripper_sha256"));
}

}  // namespace
}  // namespace bingrasp
