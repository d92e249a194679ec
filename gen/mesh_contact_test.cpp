// Tests of MeasureMeshContacts against analytic answers (cubes in a bin).
#include "gen/mesh_contact.h"

#include <gtest/gtest.h>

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
  EXPECT_EQ(c.gap_m[0], 0.0);
  EXPECT_EQ(c.gap_m[1], 0.0);
  EXPECT_NEAR(c.gap_m[2], 0.0, 1e-9);  // it is in the wall: touching
  // Lift C off the floor and pull it 4 mm from the wall: its gap is the 1.5 mm to the floor.
  objects[2] = at(0.3 - 0.004 - 0.05, 0.1, 0.0515);
  c = MeasureMeshContacts(objects, bin, 0.02);
  EXPECT_NEAR(c.gap_m[2], 0.0015, 1e-6);
  EXPECT_NEAR(c.max_gap_m, 0.0015, 1e-6);
  EXPECT_EQ(c.widest_gap_object, 2);
}

}  // namespace
}  // namespace bingrasp
