// How the render meshes of a settled scene touch: the deepest penetration of an object into
// another object, the floor or a wall, and how far each object floats away from everything
// else (an object resting on something floats 0). Measured on the render meshes themselves
// with closest-point and inside queries, so what Bullet's simplified shapes hide (hull
// approximations, margins, decomposition parts bridging cavities) shows up here.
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
  double max_overlap_m = 0.0;   // deepest surface point of an object inside another object
  double max_floor_m = 0.0;     // deepest vertex below the bin's inner floor
  double max_wall_m = 0.0;      // deepest vertex beyond an inner wall (below the wall top)
  double max_float_m = 0.0;     // largest per-object float (capped at the search distance)
  std::vector<double> depth_m;  // per object: deepest penetration into anything
  std::vector<double> float_m;  // per object: distance to the nearest other surface (objects,
                                // floor, walls), 0 if touching or penetrating, capped at the
                                // search distance
  // The worst objects, for messages: object indices (-1 = none).
  int deepest_object = -1;
  int widest_float_object = -1;
};

// Measures contacts of `objects` in the bin (floor at bin z = 0, walls at +-inner/2 up to
// the wall height). Floor and walls are exact (the deepest point of a mesh beyond a plane is
// a vertex). Object pairs use points sampled on the surfaces, no farther than
// `sample_spacing_m` apart on every triangle (at most 64 per edge), plus a local refinement
// around the deepest sample, so a depth is exact where the deepest points form a patch (face
// on face) and at most about half a spacing short where they are one point. Floating is
// searched up to `float_search_m`. Deterministic and single-threaded.
MeshContacts MeasureMeshContacts(const std::vector<PlacedSurface>& objects, const BinRecord& bin,
                                 double float_search_m = 0.02, double sample_spacing_m = 0.002);

}  // namespace bingrasp
