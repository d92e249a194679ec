#include "formats/mass_properties.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "formats/primitives.h"
#include "formats/random.h"

namespace bingrasp {
namespace {

constexpr double kPi = 3.14159265358979323846;

void ExpectMatrixNear(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b, double tol) {
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c)
      EXPECT_NEAR(a(r, c), b(r, c), tol) << "at (" << r << ", " << c << ")";
  }
}

TEST(MassProperties, BoxMatchesClosedForm) {
  const Eigen::Vector3d size(0.3, 0.2, 0.1), centre(0.05, -0.02, 0.4);
  const MassProperties mp = ComputeMassProperties(MakeBox(size, centre));
  const double v = size.prod();
  EXPECT_FALSE(mp.from_convex_hull);
  // Positions are float32: agreement to ~1e-7 relative is exact for this purpose.
  EXPECT_NEAR(mp.volume_m3, v, 1e-6 * v);
  EXPECT_NEAR((mp.com_in_object - centre).norm(), 0, 1e-7);
  Eigen::Matrix3d expected = Eigen::Matrix3d::Zero();
  expected(0, 0) = v * (size.y() * size.y() + size.z() * size.z()) / 12;
  expected(1, 1) = v * (size.x() * size.x() + size.z() * size.z()) / 12;
  expected(2, 2) = v * (size.x() * size.x() + size.y() * size.y()) / 12;
  ExpectMatrixNear(mp.inertia_per_density_at_com, expected, 1e-6 * expected.maxCoeff());
  // A 2 kg box: I = m (b^2 + c^2) / 12.
  EXPECT_NEAR(mp.InertiaAtCom(2.0)(0, 0), 2.0 * (0.04 + 0.01) / 12, 1e-9);
  // Surface: 2 (ab + bc + ca) = 2 (0.06 + 0.02 + 0.03) = 0.22 m^2.
  EXPECT_NEAR(mp.surface_area_m2, 0.22, 1e-7);
}

TEST(MassProperties, RotatedBoxInertiaRotates) {
  const Eigen::Vector3d size(0.3, 0.2, 0.1);
  TriangleMesh box = MakeBox(size);
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = R;
  T.topRightCorner<3, 1>() = Eigen::Vector3d(1, 2, 3);
  TransformMesh(&box, T);
  const MassProperties mp = ComputeMassProperties(box);
  const double v = size.prod();
  const Eigen::Matrix3d body =
      Eigen::Vector3d(v * (0.04 + 0.01) / 12, v * (0.09 + 0.01) / 12, v * (0.09 + 0.04) / 12)
          .asDiagonal();
  ExpectMatrixNear(mp.inertia_per_density_at_com, R * body * R.transpose(), 1e-6 * body.maxCoeff());
  EXPECT_NEAR((mp.com_in_object - Eigen::Vector3d(1, 2, 3)).norm(), 0, 1e-6);
}

TEST(MassProperties, SphereMatchesClosedForm) {
  const double r = 0.05;
  const MassProperties mp = ComputeMassProperties(MakeSphere(r, 96, 192));
  const double v = 4.0 / 3.0 * kPi * r * r * r;
  // A polyhedral sphere converges to the smooth one as the square of the facet size.
  EXPECT_NEAR(mp.volume_m3, v, 2e-3 * v);
  EXPECT_NEAR(mp.com_in_object.norm(), 0, 1e-6 * r);
  const double i = 0.4 * v * r * r;  // 2/5 m r^2 per density
  ExpectMatrixNear(mp.inertia_per_density_at_com, i * Eigen::Matrix3d::Identity(), 4e-3 * i);
  EXPECT_NEAR(mp.surface_area_m2, 4 * kPi * r * r, 2e-3 * 4 * kPi * r * r);
}

TEST(MassProperties, CylinderAndHollowVessel) {
  const double r = 0.04, h = 0.12;
  const MassProperties cyl = ComputeMassProperties(MakeCylinder(r, h, 256));
  const double v = kPi * r * r * h;
  EXPECT_NEAR(cyl.volume_m3, v, 1e-3 * v);
  EXPECT_NEAR(cyl.com_in_object.z(), h / 2, 1e-6);
  EXPECT_NEAR(cyl.inertia_per_density_at_com(2, 2), 0.5 * v * r * r, 2e-3 * 0.5 * v * r * r);
  // A cup: outer cylinder minus inner cylinder above the floor.
  const double ro = 0.04, ri = 0.035, floor = 0.01;
  const MassProperties cup = ComputeMassProperties(
      MakeLathe({{0, 0}, {ro, 0}, {ro, h}, {ri, h}, {ri, floor}, {0, floor}}, 256));
  const double v_cup = kPi * ro * ro * h - kPi * ri * ri * (h - floor);
  EXPECT_FALSE(cup.from_convex_hull);
  EXPECT_NEAR(cup.volume_m3, v_cup, 2e-3 * v_cup);
}

TEST(MassProperties, InwardWoundClosedMeshIsFlipped) {
  TriangleMesh box = MakeBox({0.1, 0.1, 0.1});
  for (auto& t : box.triangles) std::swap(t[1], t[2]);
  std::string warning;
  const MassProperties mp = ComputeMassProperties(box, &warning);
  EXPECT_NEAR(mp.volume_m3, 1e-3, 1e-9);
  EXPECT_FALSE(mp.from_convex_hull);
  EXPECT_FALSE(warning.empty());
}

TEST(MassProperties, OpenMeshFallsBackToConvexHull) {
  TriangleMesh box = MakeBox({0.2, 0.1, 0.1});
  box.triangles.pop_back();  // a hole
  box.triangle_material.pop_back();
  std::string warning;
  const MassProperties mp = ComputeMassProperties(box, &warning);
  EXPECT_TRUE(mp.from_convex_hull);
  EXPECT_NE(warning.find("convex hull"), std::string::npos);
  EXPECT_NEAR(mp.volume_m3, 0.002, 1e-9);
  EXPECT_NEAR(mp.inertia_per_density_at_com(0, 0), 0.002 * (0.01 + 0.01) / 12, 1e-10);
  // The area is the mesh's own (the hull's would be the whole box's 0.1 m^2): one
  // triangle of a 0.1 x 0.1 or 0.2 x 0.1 face is missing.
  EXPECT_LT(mp.surface_area_m2, 0.1 - 0.005 + 1e-9);
  EXPECT_GT(mp.surface_area_m2, 0.1 - 0.01 - 1e-9);
}

TEST(ConvexHull, CubeCornersAndInteriorPoints) {
  RandomStream rng(1, 0, "hull test");
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < 2000; ++i) {
    pts.emplace_back(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1));
  }
  for (int c = 0; c < 8; ++c) pts.emplace_back(c & 1 ? 1 : -1, c & 2 ? 1 : -1, c & 4 ? 1 : -1);
  // Points on the faces too: coplanar input is the hard case for incremental hulls.
  for (int i = 0; i < 500; ++i) pts.emplace_back(1.0f, rng.Uniform(-1, 1), rng.Uniform(-1, 1));
  const TriangleMesh hull = ConvexHullMesh(pts);
  int boundary = -1, nonmanifold = -1;
  CountEdgeTopology(hull, &boundary, &nonmanifold);
  EXPECT_EQ(boundary, 0);
  EXPECT_EQ(nonmanifold, 0);
  const MassProperties mp = ComputeMassProperties(hull);
  EXPECT_FALSE(mp.from_convex_hull);
  EXPECT_NEAR(mp.volume_m3, 8.0, 1e-5);
}

TEST(ConvexHull, ContainsEveryPointAndApproachesSphere) {
  RandomStream rng(2, 0, "hull sphere");
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < 5000; ++i) {
    Eigen::Vector3d p(rng.Normal(), rng.Normal(), rng.Normal());
    pts.push_back((0.1 * p.normalized()).cast<float>());
  }
  const TriangleMesh hull = ConvexHullMesh(pts);
  const MassProperties mp = ComputeMassProperties(hull);
  const double v = 4.0 / 3.0 * kPi * 1e-3;
  EXPECT_LT(mp.volume_m3, v);
  EXPECT_GT(mp.volume_m3, 0.98 * v);
  // Every input point lies inside or on every face plane.
  for (const auto& t : hull.triangles) {
    const Eigen::Vector3d a = hull.positions_m[t[0]].cast<double>();
    const Eigen::Vector3d n = (hull.positions_m[t[1]].cast<double>() - a)
                                  .cross(hull.positions_m[t[2]].cast<double>() - a)
                                  .normalized();
    for (int i = 0; i < 5000; i += 7) EXPECT_LE(n.dot(pts[i].cast<double>() - a), 1e-6);
  }
}

TEST(ConvexHull, FlatInputGivesEmptyHull) {
  std::vector<Eigen::Vector3f> pts = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {0.5f, 0.5f, 0}};
  EXPECT_TRUE(ConvexHullMesh(pts).triangles.empty());
}

}  // namespace
}  // namespace bingrasp
