// Grasp rectangles from per-pixel finger labels, on an analytic view: a 20 px wide object.
#include "formats/finger_rects.h"

#include <gtest/gtest.h>

#include "formats/label_diff.h"
#include "formats/labels.h"

namespace bingrasp {
namespace {

// 60 x 40 view; object 1 covers u in [10, 29], v in [5, 34] at 0.5 m; every object pixel
// succeeds at bin 6 (theta 0: jaws close along +u), scores/finger_width 0.02 m.
ViewRecord BoxView() {
  ViewRecord v;
  v.intrinsics.width = 60;
  v.intrinsics.height = 40;
  v.intrinsics.K << 500, 0, 29.5, 0, 500, 19.5, 0, 0, 1;
  v.instance = Raster<uint16_t>(60, 40, 1, 0);
  v.depth_gt = Raster<float>(60, 40, 1, 0.8f);
  Raster<uint8_t> finger(60, 40, 1, kLabelBackground);
  Raster<uint16_t> bits(60, 40, 1, 0);
  Raster<float> width(60, 40, 1, 0);
  for (int y = 5; y < 35; ++y) {
    for (int x = 10; x < 30; ++x) {
      v.instance.at(x, y) = 1;
      v.depth_gt.at(x, y) = 0.5f;
      finger.at(x, y) = kLabelSuccess;
      bits.at(x, y) = 1 << 6;
      width.at(x, y) = 0.02f;
    }
  }
  v.labels_u8["finger"] = finger;
  v.labels_u16["finger_angles"] = bits;
  v.scores["finger_width"] = width;
  return v;
}

TEST(FingerRects, CentredOnTheContactMidpointNotThePixel) {
  FingerRectOptions opt;
  opt.nms_radius_px = 4;
  opt.max_per_object = 100;
  const auto rects = ExtractFingerRects(BoxView(), opt);
  ASSERT_FALSE(rects.empty());
  for (const auto& r : rects) {
    // The run along +u through any pixel of the box spans u = 10 .. 29: midpoint 19.5.
    EXPECT_NEAR(r.centre_u, 19.5, 0.51);
    EXPECT_DOUBLE_EQ(r.centre_v, r.grasp_v);
    EXPECT_EQ(r.bin, 6);
    EXPECT_NEAR(r.theta_rad, 0.0, 1e-12);
    EXPECT_NEAR(r.width_px, 0.02 * 500 / 0.5, 1e-3);  // 20 px
    EXPECT_NEAR(r.height_px, 0.02 * 500 / 0.5, 1e-3);
    EXPECT_EQ(r.instance, 1);
    EXPECT_GT(r.score, 0);
    EXPECT_LE(r.score, 1);
  }
  // NMS: kept centres of the object are at least the radius apart, best (full support) first.
  for (size_t i = 0; i < rects.size(); ++i) {
    for (size_t j = i + 1; j < rects.size(); ++j) {
      EXPECT_GE(
          std::hypot(rects[i].centre_u - rects[j].centre_u, rects[i].centre_v - rects[j].centre_v),
          4.0);
    }
  }
  EXPECT_DOUBLE_EQ(rects[0].score, 1.0);
  // Centres lie on one vertical line, so about 30 / 4 grasps survive.
  EXPECT_GE(rects.size(), 6u);
  EXPECT_LE(rects.size(), 8u);
}

TEST(FingerRects, NothingWithoutFingerLabels) {
  ViewRecord v = BoxView();
  v.labels_u16.clear();
  EXPECT_TRUE(ExtractFingerRects(v, {}).empty());
}

TEST(LabelDiff, CountsTransitionsPerClassAndScoreDifferences) {
  ViewRecord a = BoxView(), b = BoxView();
  b.labels_u8["finger"].at(12, 7) = kLabelFailure;
  b.labels_u8["finger"].at(13, 7) = kLabelFailure;
  b.labels_u8["finger"].at(0, 0) = kLabelIgnore;
  b.labels_u16["finger_angles"].at(12, 7) = 1 << 7;
  b.scores["finger_width"].at(20, 20) = 0.025f;
  DiffTolerance tol;
  ViewDiff d = DiffViewLabels(a, b, tol);
  EXPECT_FALSE(d.equal);
  ASSERT_EQ(d.maps.size(), 3u);
  const MapDiff& finger = d.maps[0];
  EXPECT_EQ(finger.name, "labels/finger");
  EXPECT_EQ(finger.changed_px, 3);
  EXPECT_EQ((finger.transitions.at({kLabelSuccess, kLabelFailure})), 2);
  EXPECT_EQ((finger.transitions.at({kLabelBackground, kLabelIgnore})), 1);
  const MapDiff& bits = d.maps[1];
  EXPECT_EQ(bits.changed_px, 1);
  EXPECT_EQ(bits.bin_changed[6], 1);
  EXPECT_EQ(bits.bin_changed[7], 1);
  const MapDiff& width = d.maps[2];
  EXPECT_NEAR(width.max_abs_diff, 0.005, 1e-6);
  EXPECT_EQ(width.max_u, 20);
  EXPECT_EQ(width.max_v, 20);
  // Within tolerances it is equal; a map on one side only never is.
  tol.score = 0.01;
  tol.label_px = 3;
  EXPECT_TRUE(DiffViewLabels(a, b, tol).equal);
  b.labels_u8["region"] = Raster<uint8_t>(60, 40, 1, 0);
  const ViewDiff extra = DiffViewLabels(a, b, tol);
  EXPECT_FALSE(extra.equal);
  EXPECT_EQ(extra.maps[1].problem, "only in B");
  // The diff image colours exactly the changed pixels of each differing map.
  const auto images = DiffImages(a, b, d);
  ASSERT_EQ(images.size(), 2u);  // finger and finger_angles
  EXPECT_EQ(images[0].first, "finger");
  EXPECT_EQ(images[0].second.width, 60);
  EXPECT_GT(images[0].second.height, 40);  // legend below
  EXPECT_NE(FormatViewDiff(d, false).find("success->failure 2"), std::string::npos);
}

}  // namespace
}  // namespace bingrasp
