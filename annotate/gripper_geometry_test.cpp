// The gripper type registry: a toy gripper type added with one registration line is chosen by
// `type:` in a gripper file and its swept shapes decide the labels, with no change to
// suction.cpp or finger.cpp.
#include "annotate/gripper_geometry.h"

#include <gtest/gtest.h>

#include "annotate/annotate.h"
#include "annotate/gripper.h"
#include "annotate/test_scenes.h"
#include "formats/cli.h"
#include "formats/config.h"
#include "formats/error.h"
#include "formats/primitives.h"

namespace bingrasp {
namespace {

using testing_scenes::TestScene;
using testing_scenes::TopDownView;

// The toy type: a housing so wide (2 m) that every suction approach into the bin hits a wall.
class ToyWideGeometry : public GripperGeometry {
 public:
  std::vector<SweptPart> SuctionSweep(const GripperModel& g, bool fingers_rotated,
                                      bool cup_only) const override {
    std::vector<SweptPart> parts =
        MakeRecGripperGeometry()->SuctionSweep(g, fingers_rotated, cup_only);
    if (cup_only) return parts;
    SweptPart housing;
    housing.min = Eigen::Vector2d(-1.0, -1.0);
    housing.max = Eigen::Vector2d(1.0, 1.0);
    housing.z0 = -(g.suction.stroke_m + g.finger.length_m) - 0.1 - g.suction.standoff_m;
    housing.z1 = -(g.suction.stroke_m + g.finger.length_m);
    parts.push_back(housing);
    return parts;
  }
  JawShape Jaws(const GripperModel& g) const override { return MakeRecGripperGeometry()->Jaws(g); }
};
std::unique_ptr<GripperGeometry> MakeToyWide() { return std::make_unique<ToyWideGeometry>(); }
GripperTypeRegistration toy_registration{{"toy_wide", "a 2 m wide housing", MakeToyWide}};

long long SuctionSuccesses(const GripperModel& gripper) {
  TestScene scene;
  scene.Add("ball", MakeSphere(0.03, 24, 48), 0.1, testing_scenes::Translation(0, 0, 0.03));
  const SceneGeometry& g = scene.Build();
  ViewRecord view = TopDownView({0, 0, 0.8}, 160, 120, 125.0);
  AnnotateOptions options;
  options.labelers = {"suction", "finger"};
  AnnotateView(g, gripper, options, 2, &view);
  long long n = 0;
  for (uint8_t l : view.labels_u8.at("suction").data) n += l == 1;
  return n;
}

TEST(GripperTypeRegistryTest, ToyTypeIsChosenByTypeKeyAndShapesTheLabels) {
  EXPECT_EQ(GripperTypeNames(), (std::vector<std::string>{"rec", "toy_wide"}));
  ConfigMap root = ConfigMap::LoadFile(DefaultSamplePath("gripper.yaml"));
  const GripperModel rec = GripperFromConfig(root);
  EXPECT_EQ(rec.type, "rec");
  root.Override("type=toy_wide");
  const GripperModel toy = GripperFromConfig(root);
  ASSERT_EQ(toy.type, "toy_wide");
  ConfigWriter w;
  toy.Write(&w);
  EXPECT_NE(w.Text().find("type: toy_wide\n"), std::string::npos);  // recorded with labels
  EXPECT_GT(SuctionSuccesses(rec), 0);
  EXPECT_EQ(SuctionSuccesses(toy), 0);  // its housing meets the bin walls everywhere

  GripperModel unknown;
  unknown.type = "octopus";
  EXPECT_THROW(unknown.Check(), InputError);
}

}  // namespace
}  // namespace bingrasp
