#include "annotate/region.h"

#include <gtest/gtest.h>

#include "annotate/annotate.h"
#include "annotate/test_scenes.h"

namespace bingrasp {
namespace {

using testing_scenes::TestScene;
using testing_scenes::TopDownView;

TEST(Region, PointsAreTaggedByTheirDistanceToTheWalls) {
  BinRecord bin;  // 0.4 x 0.3 inner, walls 0.01 thick
  AnnotateOptions o;
  o.region_edge_distance_m = 0.05;
  o.region_corner_distance_m = 0.08;
  EXPECT_EQ(RegionOfPoint(bin, o, {0.0, 0.0, 0.0}), kRegionInterior);
  EXPECT_EQ(RegionOfPoint(bin, o, {0.149, 0.0, 0.1}), kRegionInterior);   // 51 mm from +x
  EXPECT_EQ(RegionOfPoint(bin, o, {0.151, 0.0, 0.1}), kRegionEdge);       // 49 mm from +x
  EXPECT_EQ(RegionOfPoint(bin, o, {0.0, -0.101, 0.0}), kRegionEdge);      // 49 mm from -y
  EXPECT_EQ(RegionOfPoint(bin, o, {-0.13, 0.08, 0.0}), kRegionCorner);    // 70 mm from both
  EXPECT_EQ(RegionOfPoint(bin, o, {-0.13, 0.06, 0.0}), kRegionInterior);  // 70 and 90 mm
  EXPECT_EQ(RegionOfPoint(bin, o, {-0.16, 0.06, 0.0}), kRegionEdge);      // 40 and 90 mm
  EXPECT_EQ(RegionOfPoint(bin, o, {0.205, 0.0, 0.25}), kRegionEdge);      // on the wall top
  EXPECT_EQ(RegionOfPoint(bin, o, {0.3, 0.0, -0.01}), kLabelIgnore);      // table outside
  // A rotated and shifted bin: distances are taken in the bin frame.
  bin.world_from_bin.topLeftCorner<3, 3>() << 0, -1, 0, 1, 0, 0, 0, 0, 1;  // 90 deg about z
  bin.world_from_bin.topRightCorner<3, 1>() << 1.0, 2.0, 0.0;
  EXPECT_EQ(RegionOfPoint(bin, o, {1.0, 2.151, 0.0}), kRegionEdge);  // bin x = world y - 2
  EXPECT_EQ(RegionOfPoint(bin, o, {1.101, 2.0, 0.0}), kRegionEdge);  // bin y = -(world x - 1)
  EXPECT_EQ(RegionOfPoint(bin, o, {1.099, 2.0, 0.0}), kRegionInterior);
}

TEST(Region, EmptyBinViewMatchesTheRuleAtEveryFloorPixel) {
  TestScene scene;
  const SceneGeometry& g = scene.Build();
  const ViewRecord view0 = TopDownView({0, 0, 0.8}, 320, 240, 250.0);  // table visible too
  ViewRecord view = view0;
  AnnotateOptions options;
  options.labelers = {"suction", "region"};
  AnnotateView(g, GripperModel(), options, 2, &view);
  const SurfaceMap surface =
      CastPrimary(g, view.intrinsics, view.world_from_cam, options.approach, 2);
  const Raster<uint8_t>& region = view.labels_u8.at("region");
  const Raster<uint8_t>& suction = view.labels_u8.at("suction");
  int counts[3] = {0, 0, 0}, ignored = 0, wrong = 0, not_background = 0;
  for (int v = 0; v < surface.height; ++v) {
    for (int u = 0; u < surface.width; ++u) {
      not_background += suction.at(u, v) != kLabelBackground;
      const Eigen::Vector3f p = surface.point_world[v * surface.width + u];
      if (surface.at(u, v).id != kHitBin || std::abs(p.z()) > 1e-5) {
        ignored += region.at(u, v) == kLabelIgnore;
        continue;
      }
      // Floor pixel: the rule by hand.
      const double dx = 0.2 - std::abs(p.x()), dy = 0.15 - std::abs(p.y());
      const uint8_t expected = (dx <= 0.08 && dy <= 0.08)   ? kRegionCorner
                               : (std::min(dx, dy) <= 0.05) ? kRegionEdge
                                                            : kRegionInterior;
      wrong += region.at(u, v) != expected;
      ++counts[expected];
    }
  }
  EXPECT_GT(counts[kRegionInterior], 1000);
  EXPECT_GT(counts[kRegionEdge], 1000);
  EXPECT_GT(counts[kRegionCorner], 500);
  EXPECT_GT(ignored, 1000);  // table beyond the bin
  EXPECT_EQ(wrong, 0);
  EXPECT_EQ(not_background, 0);  // the bin floor and table are suction background
}

}  // namespace
}  // namespace bingrasp
