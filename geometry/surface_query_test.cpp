// Tests of SurfaceQuery against analytic answers (a box, a sphere).
#include "geometry/surface_query.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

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

// Distance() skips the BVH where the bounding box alone is beyond the radius: whatever the
// radius, it answers as the unbounded query does (the same point, bit for bit, when it is
// within the radius; +inf otherwise), also for points facing a box face, where the box is
// the surface itself and the radius is within float rounding of the distance.
TEST(SurfaceQueryTest, BoundedDistanceIsTheUnboundedOneWithinTheRadius) {
  const float inf = std::numeric_limits<float>::infinity();
  SurfaceQuery box(MakeBox({0.2, 0.1, 0.05}));
  SurfaceQuery sphere(MakeSphere(0.05, 24, 48));
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> coord(-0.2f, 0.2f), scale(0.5f, 1.5f);
  int within = 0, beyond = 0;
  for (const SurfaceQuery* s : {&box, &sphere}) {
    for (int k = 0; k < 2000; ++k) {
      Eigen::Vector3f p(coord(rng), coord(rng), coord(rng));
      if (k % 4 == 0) p = {0.1f + std::abs(coord(rng)), 0.3f * coord(rng), 0.1f * coord(rng)};
      Eigen::Vector3f closest_all, closest;
      const float d = s->Distance(p, inf, &closest_all);
      ASSERT_TRUE(std::isfinite(d));
      for (float r : {d * scale(rng), std::nextafter(d, inf), d, std::nextafter(d, 0.0f)}) {
        const float got = s->Distance(p, r, &closest);
        if (d < r) {
          ++within;
          EXPECT_EQ(got, d) << p.transpose() << " r " << r;
          EXPECT_EQ(closest, closest_all);
        } else {
          ++beyond;
          EXPECT_TRUE(std::isinf(got)) << p.transpose() << " r " << r << " got " << got;
        }
      }
    }
  }
  EXPECT_GT(within, 4000);
  EXPECT_GT(beyond, 4000);
}

}  // namespace
}  // namespace bingrasp
