// Tests of SurfaceQuery against analytic answers (a box, a sphere).
#include "geometry/surface_query.h"

#include <gtest/gtest.h>

#include <cmath>

#include "formats/primitives.h"

namespace bingrasp {
namespace {

TEST(SurfaceQueryTest, DistanceAndInsideOfABoxAndASphere) {
  SurfaceQuery box(MakeBox({0.2, 0.1, 0.05}));
  EXPECT_NEAR(box.Distance({0, 0, 0.125f}, 1.0f), 0.1f, 1e-6);  // above the top face
  EXPECT_NEAR(box.Distance({0.09f, 0, 0}, 1.0f), 0.01f, 1e-6);  // inside, near +x
  EXPECT_NEAR(box.Distance({0.13f, 0.09f, 0}, 1.0f), std::hypot(0.03f, 0.04f), 1e-6);  // edge
  EXPECT_TRUE(std::isinf(box.Distance({0, 0, 0.125f}, 0.05f)));  // beyond the radius
  EXPECT_TRUE(box.Inside({0, 0, 0}));
  EXPECT_TRUE(box.Inside({0.099f, 0.049f, 0.024f}));
  EXPECT_FALSE(box.Inside({0.101f, 0, 0}));
  EXPECT_FALSE(box.Inside({0, 0, 0.026f}));
  SurfaceQuery sphere(MakeSphere(0.05, 64, 128));
  for (float r : {0.0f, 0.02f, 0.049f, 0.051f, 0.08f}) {
    const Eigen::Vector3f p = r * Eigen::Vector3f(0.6f, -0.48f, 0.64f);
    EXPECT_EQ(sphere.Inside(p), r < 0.05f) << r;
    EXPECT_NEAR(sphere.Distance(p, 1.0f), std::abs(0.05f - r), 2e-4) << r;
  }
}

}  // namespace
}  // namespace bingrasp
