// Closest-point and inside/outside queries on one triangle mesh (an Embree BVH behind a
// pimpl): how far a point is from a render mesh's surface and whether it lies inside it.
// Physics uses them to measure penetration and gaps on the meshes that are rendered, not on
// the simplified collision shapes.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "formats/mesh.h"

namespace bingrasp {

class SurfaceQuery {
 public:
  // Builds the BVH of `mesh` (its own frame, metres). The mesh is copied (positions and
  // triangles only).
  explicit SurfaceQuery(const TriangleMesh& mesh);
  ~SurfaceQuery();
  SurfaceQuery(const SurfaceQuery&) = delete;
  SurfaceQuery& operator=(const SurfaceQuery&) = delete;

  // Distance from `p` to the nearest point of the surface, if it is below `max_distance_m`;
  // else +infinity. `closest` (optional) receives that point. Thread-safe.
  float Distance(const Eigen::Vector3f& p, float max_distance_m,
                 Eigen::Vector3f* closest = nullptr) const;
  // True if `p` lies inside the closed surface: parity of surface crossings along three
  // fixed, skew directions, majority vote (a ray through a shared edge or a small hole in a
  // scan flips one direction, not two). Thread-safe.
  bool Inside(const Eigen::Vector3f& p) const;
  // Distance along the unit direction `dir` from `origin` to the first surface crossing
  // beyond `t_min`, if below `t_max`; else +infinity. Thread-safe.
  float FirstHit(const Eigen::Vector3f& origin, const Eigen::Vector3f& dir, float t_min,
                 float t_max) const;

  // The mesh's vertices (its frame), triangles and bounding box.
  const std::vector<Eigen::Vector3f>& vertices() const;
  const std::vector<Eigen::Vector3i>& triangles() const;
  Eigen::Vector3f bbox_min_m() const;
  Eigen::Vector3f bbox_max_m() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace bingrasp
