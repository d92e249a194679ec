// The labeler registry: a toy labeler added with one registration line is chosen by name in
// `annotate.labelers`, runs through AnnotateView like the built-in ones, and its map's class
// names are the ones the tallies and bingrasp-inspect (LabelMapClasses) show.
#include "annotate/labeler.h"

#include <gtest/gtest.h>

#include "annotate/annotate.h"
#include "annotate/test_scenes.h"
#include "formats/config.h"
#include "formats/error.h"
#include "formats/label_diff.h"
#include "formats/primitives.h"

namespace bingrasp {
namespace {

using testing_scenes::TestScene;
using testing_scenes::TopDownView;

// The toy labeler: labels/toy_hit is 1 where the pixel sees an object, else 0.
class ToyLabeler : public Labeler {
 public:
  void Label(const LabelContext& c, ViewRecord* view) const override {
    const SurfaceMap& s = *c.surface;
    Raster<uint8_t> hit(s.width, s.height, 1, 0);
    for (int v = 0; v < s.height; ++v) {
      for (int u = 0; u < s.width; ++u) {
        const uint32_t id = s.at(u, v).id;
        hit.at(u, v) = id != kHitNone && id < kHitBin ? 1 : 0;
      }
    }
    view->labels_u8["toy_hit"] = std::move(hit);
  }
};
std::unique_ptr<Labeler> MakeToyLabeler() { return std::make_unique<ToyLabeler>(); }
LabelerRegistration toy_registration{
    {"toy", "object or not", {{"toy_hit", {{0, "no_object"}, {1, "object"}}}}, MakeToyLabeler}};

TEST(LabelerRegistryTest, ToyLabelerRunsByNameAndNamesItsClasses) {
  EXPECT_EQ(LabelerNames(), (std::vector<std::string>{"suction", "finger", "region", "toy"}));
  const AnnotateOptions options =
      AnnotateOptions::FromConfig(ConfigMap::LoadString("labelers: [toy, region]\n", "a.yaml"));
  TestScene scene;
  scene.Add("ball", MakeSphere(0.03, 24, 48), 0.1, testing_scenes::Translation(0, 0, 0.03));
  const SceneGeometry& g = scene.Build();
  ViewRecord view = TopDownView({0, 0, 0.8}, 160, 120, 125.0);
  AnnotateView(g, GripperModel(), options, 2, &view);
  ASSERT_EQ(view.labels_u8.count("toy_hit"), 1u);
  EXPECT_EQ(view.labels_u8.count("region"), 1u);
  EXPECT_EQ(view.labels_u8.count("suction"), 0u);  // not chosen: not run
  long long objects = 0;
  for (uint8_t l : view.labels_u8.at("toy_hit").data) objects += l;
  EXPECT_GT(objects, 0);

  const std::vector<LabelClass> classes = LabelMapClasses("toy_hit");
  ASSERT_EQ(classes.size(), 2u);
  EXPECT_EQ(classes[1].name, "object");
  // formats' reports (label diffs, previews, dataset summaries) name its classes too.
  EXPECT_EQ(LabelClassName("labels/toy_hit", 1), "object");
  EXPECT_EQ(ClassNameOf(MapClasses("toy_hit"), 0), "no_object");
  LabelTally tally;
  tally.Add(view);
  const std::string summary = tally.Summary();
  EXPECT_NE(summary.find("toy_hit: no_object "), std::string::npos) << summary;
  EXPECT_NE(summary.find("region: interior "), std::string::npos) << summary;
}

TEST(LabelerRegistryTest, EachMapHasItsOwnLabelersClassNames) {
  EXPECT_EQ(LabelMapClasses("finger_push")[1].name, "push");
  EXPECT_EQ(LabelMapClasses("suction")[1].name, "success");
  EXPECT_EQ(LabelMapClasses("region")[2].name, "corner");
  EXPECT_TRUE(LabelMapClasses("finger_angles").empty());  // a bitmask, not classes
  EXPECT_THROW(RegisterLabeler({"toy2", "", {{"suction", {}}}, MakeToyLabeler}), WorkError);
}

TEST(LabelerRegistryTest, OldBoolKeysAreRefusedNamingTheList) {
  try {
    AnnotateOptions::FromConfig(ConfigMap::LoadString("stride: 1\nfinger: false\n", "a.yaml"));
    ADD_FAILURE() << "annotate.finger was accepted";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("a.yaml:2"), std::string::npos) << what;
    EXPECT_NE(what.find("annotate.labelers"), std::string::npos) << what;
  }
  EXPECT_THROW(AnnotateOptions::FromConfig(ConfigMap::LoadString("labelers: [sucktion]\n", "a")),
               InputError);
  EXPECT_THROW(
      AnnotateOptions::FromConfig(ConfigMap::LoadString("labelers: [region, region]\n", "a")),
      InputError);
}

}  // namespace
}  // namespace bingrasp
