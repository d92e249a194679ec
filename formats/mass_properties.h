// Volume, centre of mass and inertia of a closed triangle surface (divergence theorem).
#pragma once

#include <Eigen/Core>
#include <string>

#include "formats/mesh.h"

namespace bingrasp {

struct MassProperties {
  double volume_m3 = 0.0;
  Eigen::Vector3d com_in_object = Eigen::Vector3d::Zero();  // metres, mesh frame
  // Inertia tensor about the centre of mass, in the mesh frame's axes, for unit density
  // (kg m^2 per kg/m^3); multiply by density (= mass / volume) for a real body.
  Eigen::Matrix3d inertia_per_density_at_com = Eigen::Matrix3d::Zero();
  bool from_convex_hull = false;  // the surface was open: computed from its convex hull
  double surface_area_m2 = 0.0;   // of the mesh's own triangles (not the hull's)
  Eigen::Matrix3d InertiaAtCom(double mass_kg) const {
    return inertia_per_density_at_com * (mass_kg / volume_m3);
  }
};

// Computes mass properties. For an open or non-manifold surface (or a non-positive volume)
// falls back to the convex hull of the vertices and appends a warning to `warning`.
MassProperties ComputeMassProperties(const TriangleMesh& mesh, std::string* warning = nullptr);

// Convex hull of a point set as a closed triangle mesh (outward normals).
TriangleMesh ConvexHullMesh(const std::vector<Eigen::Vector3f>& points);

}  // namespace bingrasp
