// How the render meshes of a settled scene touch: the deepest penetration of an object into
// another object, the floor or a wall, and the gap between each object and everything else
// (an object resting on something has a gap of zero). Measured on vertices of the render
// meshes with closest-point and inside queries, so what Bullet's simplified shapes hide
// (hull approximations, margins, decomposition parts bridging cavities) shows up here.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "formats/scene.h"
#include "geometry/surface_query.h"

namespace bingrasp {

// One object at its pose: world_from_mesh is rigid times a uniform scale (scale jitter).
struct PlacedSurface {
  const SurfaceQuery* surface = nullptr;
  Eigen::Matrix4d world_from_mesh = Eigen::Matrix4d::Identity();
};

struct MeshContacts {
  double max_overlap_m = 0.0;   // deepest vertex of an object inside another object
  double max_floor_m = 0.0;     // deepest vertex below the bin's inner floor
  double max_wall_m = 0.0;      // deepest vertex beyond an inner wall (below the wall top)
  double max_gap_m = 0.0;       // largest per-object gap (capped at the search distance)
  std::vector<double> depth_m;  // per object: deepest penetration into anything
  std::vector<double> gap_m;    // per object: distance to the nearest other surface, 0 if
                                // touching or penetrating, capped at the search distance
  // Penetration and gap of the worst objects, for messages: object indices (-1 = none).
  int deepest_object = -1;
  int widest_gap_object = -1;
};

// Measures contacts of `objects` in the bin (floor at bin z = 0, walls at +-inner/2 up to
// the wall height). Gaps are searched up to `gap_search_m`.
MeshContacts MeasureMeshContacts(const std::vector<PlacedSurface>& objects, const BinRecord& bin,
                                 double gap_search_m = 0.02);

}  // namespace bingrasp
