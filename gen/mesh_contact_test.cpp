// Tests of MeasureMeshContacts against analytic answers (cubes in a bin).
#include "gen/mesh_contact.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "formats/primitives.h"

namespace bingrasp {
namespace {

TEST(MeshContactTest, ContactsOfCubesMeasureOverlapFloorWallAndGap) {
  SurfaceQuery cube(MakeBox({0.1, 0.1, 0.1}));
  BinRecord bin;
  bin.inner_size_m = {0.6, 0.4, 0.25};
  bin.world_from_bin.setIdentity();
  auto at = [&](double x, double y, double z) {
    PlacedSurface p;
    p.surface = &cube;
    p.world_from_mesh.setIdentity();
    p.world_from_mesh.topRightCorner<3, 1>() = Eigen::Vector3d(x, y, z);
    return p;
  };
  // A on the floor 0.5 mm deep; B stacked on A 2 mm into it; C 3 mm beyond the +x wall,
  // 1.5 mm above the floor and away from everything else.
  std::vector<PlacedSurface> objects = {at(0, 0, 0.0495), at(0.01, 0.01, 0.0495 + 0.098),
                                        at(0.3 + 0.003 - 0.05, 0.1, 0.0515)};
  MeshContacts c = MeasureMeshContacts(objects, bin, 0.02);
  EXPECT_NEAR(c.max_floor_m, 0.0005, 1e-6);
  EXPECT_NEAR(c.max_overlap_m, 0.002, 1e-6);
  EXPECT_NEAR(c.max_wall_m, 0.003, 1e-6);
  EXPECT_EQ(c.float_m[0], 0.0);
  EXPECT_EQ(c.float_m[1], 0.0);
  EXPECT_NEAR(c.float_m[2], 0.0, 1e-9);  // it is in the wall: touching
  // Lift C off the floor and pull it 4 mm from the wall: its gap is the 1.5 mm to the floor.
  objects[2] = at(0.3 - 0.004 - 0.05, 0.1, 0.0515);
  c = MeasureMeshContacts(objects, bin, 0.02);
  EXPECT_NEAR(c.float_m[2], 0.0015, 1e-6);
  EXPECT_NEAR(c.max_float_m, 0.0015, 1e-6);
  EXPECT_EQ(c.widest_float_object, 2);
}

BinRecord BigBin() {
  BinRecord bin;
  bin.inner_size_m = {4.0, 4.0, 2.0};
  bin.world_from_bin.setIdentity();
  return bin;
}

PlacedSurface At(const SurfaceQuery& s, const Eigen::Vector3d& p,
                 const Eigen::Matrix3d& r = Eigen::Matrix3d::Identity()) {
  PlacedSurface o;
  o.surface = &s;
  o.world_from_mesh.setIdentity();
  o.world_from_mesh.topLeftCorner<3, 3>() = r;
  o.world_from_mesh.topRightCorner<3, 1>() = p;
  return o;
}

// Two equal boxes side by side, overlapping by 3 mm: no vertex of one is inside the other
// (they all lie on or outside its faces), the deepest points are the overlapping faces.
TEST(MeshContactTest, EqualBoxesOverlappingThreeMillimetresReportThree) {
  for (double side : {0.1, 1.0}) {
    SurfaceQuery cube(MakeBox({side, side, side}));
    const double z = side / 2;  // on the floor
    std::vector<PlacedSurface> objects = {At(cube, {-side / 2, 0, z}),
                                          At(cube, {side / 2 - 0.003, 0, z})};
    MeshContacts c = MeasureMeshContacts(objects, BigBin());
    EXPECT_NEAR(c.max_overlap_m, 0.003, 1e-4) << side;
    EXPECT_NEAR(c.depth_m[0], 0.003, 1e-4) << side;
    EXPECT_NEAR(c.depth_m[1], 0.003, 1e-4) << side;
    EXPECT_NEAR(c.max_floor_m, 0.0, 1e-6) << side;
    EXPECT_EQ(c.max_float_m, 0.0) << side;
    // Shifted sideways too (no face edges shared): still 3 mm.
    objects[1] = At(cube, {side / 2 - 0.003, 0.013 * side, z + 0.021 * side});
    c = MeasureMeshContacts(objects, BigBin());
    EXPECT_NEAR(c.max_overlap_m, 0.003, 1e-4) << side;
  }
}

// An edge of a box turned 45 degrees about y pushed 3 mm into a face of another: the
// deepest points are on that edge (vertices), exactly 3 mm.
TEST(MeshContactTest, EdgeIntoAFaceReportsItsDepth) {
  SurfaceQuery cube(MakeBox({0.1, 0.1, 0.1}));
  const Eigen::Matrix3d turn =
      Eigen::AngleAxisd(M_PI / 4, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const double half_diagonal = 0.05 * std::sqrt(2.0);
  std::vector<PlacedSurface> objects = {At(cube, {0, 0, 0.05}),
                                        At(cube, {0.05 + half_diagonal - 0.003, 0.02, 0.05}, turn)};
  MeshContacts c = MeasureMeshContacts(objects, BigBin());
  EXPECT_NEAR(c.max_overlap_m, 0.003, 1e-4);
}

TEST(MeshContactTest, BoxOnTheFloorTouchesAndBoxAboveItFloats) {
  SurfaceQuery cube(MakeBox({0.1, 0.1, 0.1}));
  MeshContacts c = MeasureMeshContacts({At(cube, {0, 0, 0.05})}, BigBin());
  EXPECT_NEAR(c.max_floor_m, 0.0, 1e-6);
  EXPECT_NEAR(c.max_overlap_m, 0.0, 1e-9);
  EXPECT_NEAR(c.max_float_m, 0.0, 1e-6);
  c = MeasureMeshContacts({At(cube, {0, 0, 0.055})}, BigBin());
  EXPECT_NEAR(c.max_float_m, 0.005, 1e-5);
  EXPECT_NEAR(c.float_m[0], 0.005, 1e-5);
  EXPECT_EQ(c.max_floor_m, 0.0);
  // On top of another box, 5 mm above it: floats 5 mm; resting on it: 0.
  c = MeasureMeshContacts({At(cube, {0, 0, 0.05}), At(cube, {0.02, 0.01, 0.155})}, BigBin());
  EXPECT_NEAR(c.float_m[1], 0.005, 1e-5);
  EXPECT_NEAR(c.float_m[0], 0.0, 1e-6);
  c = MeasureMeshContacts({At(cube, {0, 0, 0.05}), At(cube, {0.02, 0.01, 0.15})}, BigBin());
  EXPECT_NEAR(c.float_m[1], 0.0, 1e-5);
  EXPECT_NEAR(c.max_overlap_m, 0.0, 1e-5);
}

// SeparateMeshes: a pile of cubes whose depths and gaps are known, and where each must go.
TEST(MeshSeparationTest, StackIsLiftedFloaterLoweredAndWallLetGo) {
  SurfaceQuery cube(MakeBox({0.1, 0.1, 0.1}));
  BinRecord bin;
  bin.inner_size_m = {0.6, 0.4, 0.25};
  bin.world_from_bin.setIdentity();
  // A 0.5 mm into the floor; B on A, 3 mm into it; C 6 mm above the floor, alone; D 2 mm
  // into the +x wall, on the floor.
  std::vector<PlacedSurface> objects = {
      At(cube, {0, 0, 0.0495}), At(cube, {0.01, 0.02, 0.0495 + 0.097}),
      At(cube, {-0.2, 0.1, 0.056}), At(cube, {0.3 + 0.002 - 0.05, -0.12, 0.05})};
  const double tol = 0.0005;
  const MeshSeparation sep = SeparateMeshes(&objects, bin, tol);
  EXPECT_TRUE(sep.converged);
  auto position = [&](int i) {
    return Eigen::Vector3d(objects[i].world_from_mesh.col(3).head<3>());
  };
  EXPECT_NEAR(position(0).z(), 0.05, 2e-5);                   // out of the floor, no farther
  EXPECT_NEAR(position(1).z() - position(0).z(), 0.1, 1e-4);  // resting on A
  EXPECT_NEAR(position(1).x(), 0.01, 1e-9);                   // straight up
  EXPECT_NEAR(position(1).y(), 0.02, 1e-9);
  EXPECT_NEAR(position(2).z(), 0.05, 1e-4);  // lowered onto the floor
  EXPECT_NEAR(position(3).x(), 0.25, 2e-5);  // out of the wall
  EXPECT_NEAR(position(3).z(), 0.05, 1e-9);
  const MeshContacts c = MeasureMeshContacts(objects, bin);
  EXPECT_LE(c.max_overlap_m, tol);
  EXPECT_LE(c.max_floor_m, tol);
  EXPECT_LE(c.max_wall_m, tol);
  EXPECT_LE(c.max_float_m, tol);
  EXPECT_EQ(sep.moved_objects, 4);
  EXPECT_NEAR(sep.max_shift_m, 0.006, 1e-4);  // C, lowered 6 mm (B rose 3.5)
}

// Side by side on the floor, 3 mm into each other: they part across gravity, half each;
// wedged against a wall, the other one takes it all. A turned box resting its edge 3 mm in
// a face is lifted out without turning.
TEST(MeshSeparationTest, SideBySidePartAndAnEdgeInAFaceRises) {
  SurfaceQuery cube(MakeBox({0.1, 0.1, 0.1}));
  const double tol = 0.0005;
  std::vector<PlacedSurface> objects = {At(cube, {-0.05, 0, 0.05}), At(cube, {0.047, 0, 0.05})};
  MeshSeparation sep = SeparateMeshes(&objects, BigBin(), tol);
  EXPECT_TRUE(sep.converged);
  MeshContacts c = MeasureMeshContacts(objects, BigBin());
  EXPECT_LE(c.max_overlap_m, tol);
  EXPECT_NEAR(objects[0].world_from_mesh(2, 3), 0.05, 1e-9);
  EXPECT_NEAR(objects[1].world_from_mesh(2, 3), 0.05, 1e-9);
  EXPECT_NEAR(objects[1].world_from_mesh(0, 3) - objects[0].world_from_mesh(0, 3), 0.1, 1e-3);

  BinRecord bin;
  bin.inner_size_m = {0.3, 0.3, 0.25};
  bin.world_from_bin.setIdentity();
  objects = {At(cube, {0.1, 0, 0.05}), At(cube, {0.003, 0.01, 0.05})};  // 0 against +x wall
  sep = SeparateMeshes(&objects, bin, tol);
  EXPECT_TRUE(sep.converged);
  c = MeasureMeshContacts(objects, bin);
  EXPECT_LE(c.max_overlap_m, tol);
  EXPECT_LE(c.max_wall_m, tol);

  const Eigen::Matrix3d turn =
      Eigen::AngleAxisd(M_PI / 4, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const double half_diagonal = 0.05 * std::sqrt(2.0);
  objects = {At(cube, {0, 0, 0.05}), At(cube, {0.01, 0, 0.1 + half_diagonal - 0.003}, turn)};
  sep = SeparateMeshes(&objects, BigBin(), tol);
  EXPECT_TRUE(sep.converged);
  EXPECT_NEAR(objects[1].world_from_mesh(2, 3), 0.1 + half_diagonal, 1e-4);
  const Eigen::Matrix3d r = objects[1].world_from_mesh.topLeftCorner<3, 3>();
  EXPECT_TRUE(r.isApprox(turn));
  c = MeasureMeshContacts(objects, BigBin());
  EXPECT_LE(c.max_overlap_m, tol);
  EXPECT_LE(c.max_float_m, tol);
}

}  // namespace
}  // namespace bingrasp
