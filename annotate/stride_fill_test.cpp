// The stride fill shared by the labelers: a pixel whose block corner sees another surface was
// never evaluated, so it is ignore (255) in labels/suction and labels/finger alike.
#include "annotate/stride_fill.h"

#include <gtest/gtest.h>

#include "annotate/annotate.h"
#include "annotate/test_scenes.h"
#include "formats/labels.h"
#include "formats/primitives.h"

namespace bingrasp {
namespace {

using namespace testing_scenes;

TEST(StrideFill, MismatchedCornerIsIgnoreInSuctionAndFinger) {
  TestScene scene;
  scene.Add("box", MakeBox(Eigen::Vector3d(0.06, 0.09, 0.05), Eigen::Vector3d(0, 0, 0.025)), 0.2,
            Eigen::Matrix4d::Identity());
  const SceneGeometry& geometry = scene.Build();
  const int stride = 4;
  AnnotateOptions options;
  options.stride = stride;
  ViewRecord view = TopDownView(Eigen::Vector3d(0.0, 0.0, 0.45), 161, 121, 200.0);
  AnnotateView(geometry, GripperModel(), options, 2, &view);
  const SurfaceMap surface =
      CastPrimary(geometry, view.intrinsics, view.world_from_cam, options.approach, 1);
  const Raster<uint8_t>& suction = view.labels_u8.at("suction");
  const Raster<uint8_t>& finger = view.labels_u8.at("finger");
  int mismatched = 0, copied = 0;
  for (int v = 0; v < surface.height; ++v) {
    for (int u = 0; u < surface.width; ++u) {
      const uint32_t id = surface.at(u, v).id;
      const int su = u - u % stride, sv = v - v % stride;
      if (id != 1 || (su == u && sv == v)) continue;
      if (surface.at(su, sv).id != id) {
        // The box's edge: the block corner sees the bin floor, the pixel sees the box.
        ++mismatched;
        EXPECT_EQ(suction.at(u, v), kLabelIgnore) << u << "," << v;
        EXPECT_EQ(finger.at(u, v), kLabelIgnore) << u << "," << v;
      } else {
        ++copied;
        EXPECT_EQ(suction.at(u, v), suction.at(su, sv)) << u << "," << v;
        EXPECT_EQ(finger.at(u, v), finger.at(su, sv)) << u << "," << v;
        EXPECT_NE(suction.at(u, v), kLabelIgnore);
      }
    }
  }
  // The box covers ~27 x 40 px: its left and top edge columns/rows are off the corner grid.
  EXPECT_GT(mismatched, 10);
  EXPECT_GT(copied, 100);
}

}  // namespace
}  // namespace bingrasp
