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

// What SeparateMeshes moved.
struct MeshSeparation {
  double max_shift_m = 0.0;  // longest total translation of one object
  int moved_objects = 0;
  int passes = 0;          // contact passes run (each re-measures what moved)
  bool converged = false;  // the last pass found nothing beyond the tolerance
};

// Moves the objects (translations of world_from_mesh only, no turns) until their render
// meshes rest on each other as the simulated proxies do on theirs: no object deeper than
// `tolerance_m` in the floor, a wall or another object, and none floating more than
// `tolerance_m` above what is under it. Each pass, bottom object first (lowest box bottom):
//  - floor and walls: the object is pushed out by its deepest vertex (exact);
//  - a pair, one resting on the other: the upper object (higher box centre) rises until
//    each overlapping sample has left the other mesh (rays straight up / down);
//  - a pair side by side (rising would take more than 1.5x the depth and 0.5 mm): both move
//    apart along the deepest point's way out of the other (its nearest surface point), half
//    the depth each, then the floor and walls push back;
//  - floating: an object farther than the tolerance from everything (floor, walls, objects)
//    is lowered straight down onto the first surface its samples meet below.
// Later passes re-measure only pairs with an object that moved. A pair move or a drop that
// would take an object more than `max_shift_m` from where it started is not made (that is
// no longer the pile the simulation made: the overlap or gap stays, and is measured), and a
// pile that needs more than max_passes is left as the last pass leaves it (converged
// false). Deterministic.
MeshSeparation SeparateMeshes(std::vector<PlacedSurface>* objects, const BinRecord& bin,
                              double tolerance_m = 0.0005, double max_shift_m = 0.02,
                              int max_passes = 20, double float_search_m = 0.02,
                              double sample_spacing_m = 0.002);

}  // namespace bingrasp
