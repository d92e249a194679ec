// Mesh-level penetration and gap measurement of a settled scene.
#include "gen/mesh_contact.h"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>

namespace bingrasp {
namespace {

struct Placed {
  std::vector<Eigen::Vector3f> world;  // vertices, world frame
  Eigen::AlignedBox3f box;             // of `world`
  Eigen::Matrix4f mesh_from_world;
  float scale = 1.0f;  // world length per mesh length
};

Placed Place(const PlacedSurface& object) {
  Placed p;
  const Eigen::Matrix4f w = object.world_from_mesh.cast<float>();
  p.scale = w.topLeftCorner<3, 1>().norm();
  p.mesh_from_world = object.world_from_mesh.inverse().cast<float>();
  const auto& vertices = object.surface->vertices();
  p.world.reserve(vertices.size());
  for (const auto& v : vertices) {
    p.world.push_back(w.topLeftCorner<3, 3>() * v + w.topRightCorner<3, 1>());
    p.box.extend(p.world.back());
  }
  return p;
}

}  // namespace

MeshContacts MeasureMeshContacts(const std::vector<PlacedSurface>& objects, const BinRecord& bin,
                                 double gap_search_m) {
  const int n = static_cast<int>(objects.size());
  MeshContacts out;
  out.depth_m.assign(n, 0.0);
  out.gap_m.assign(n, gap_search_m);
  std::vector<Placed> placed;
  placed.reserve(n);
  for (const auto& o : objects) placed.push_back(Place(o));

  // Floor and walls, in the bin frame.
  const Eigen::Matrix4f bin_from_world = bin.world_from_bin.inverse().cast<float>();
  const float hx = 0.5f * static_cast<float>(bin.inner_size_m.x());
  const float hy = 0.5f * static_cast<float>(bin.inner_size_m.y());
  const float wall_h = static_cast<float>(bin.inner_size_m.z());
  for (int i = 0; i < n; ++i) {
    float floor_depth = 0.0f, wall_depth = 0.0f;
    float gap = static_cast<float>(gap_search_m);
    for (const auto& v : placed[i].world) {
      const Eigen::Vector3f b =
          bin_from_world.topLeftCorner<3, 3>() * v + bin_from_world.topRightCorner<3, 1>();
      floor_depth = std::max(floor_depth, -b.z());
      gap = std::min(gap, std::max(0.0f, b.z()));
      if (b.z() < wall_h) {
        const float beyond = std::max(std::abs(b.x()) - hx, std::abs(b.y()) - hy);
        wall_depth = std::max(wall_depth, beyond);
        gap = std::min(gap, std::max(0.0f, -beyond));
      }
    }
    out.max_floor_m = std::max<double>(out.max_floor_m, floor_depth);
    out.max_wall_m = std::max<double>(out.max_wall_m, wall_depth);
    out.depth_m[i] = std::max(floor_depth, wall_depth);
    out.gap_m[i] = gap;
  }

  // Object pairs: vertices of i against the surface of j (and, in its own turn, j's against
  // i's), for the pairs whose boxes come within the search distance.
  const float search = static_cast<float>(gap_search_m);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      if (i == j) continue;
      Eigen::AlignedBox3f near_j = placed[j].box;
      near_j.min().array() -= search;
      near_j.max().array() += search;
      if (!near_j.intersects(placed[i].box)) continue;
      const SurfaceQuery& surface = *objects[j].surface;
      const Eigen::Matrix4f& m = placed[j].mesh_from_world;
      const float s = placed[j].scale;
      float overlap = 0.0f;
      // Any distance between i and j bounds both gaps: search up to the larger of the two.
      float gap = static_cast<float>(std::max(out.gap_m[i], out.gap_m[j]));
      for (const auto& v : placed[i].world) {
        if (!near_j.contains(v)) continue;
        const Eigen::Vector3f q = m.topLeftCorner<3, 3>() * v + m.topRightCorner<3, 1>();
        if (surface.Inside(q)) {
          const float d = surface.Distance(q, std::numeric_limits<float>::infinity());
          if (std::isfinite(d)) overlap = std::max(overlap, d * s);
          gap = 0.0f;
        } else if (gap > 0.0f) {
          const float d = surface.Distance(q, gap / s);
          if (std::isfinite(d)) gap = std::min(gap, d * s);
        }
      }
      out.gap_m[i] = std::min<double>(out.gap_m[i], gap);
      out.gap_m[j] = std::min<double>(out.gap_m[j], gap);
      out.depth_m[i] = std::max<double>(out.depth_m[i], overlap);
      out.max_overlap_m = std::max<double>(out.max_overlap_m, overlap);
    }
  }
  for (int i = 0; i < n; ++i) {
    if (out.gap_m[i] > out.max_gap_m) {
      out.max_gap_m = out.gap_m[i];
      out.widest_gap_object = i;
    }
    if (out.depth_m[i] > 0 &&
        (out.deepest_object < 0 || out.depth_m[i] > out.depth_m[out.deepest_object])) {
      out.deepest_object = i;
    }
  }
  return out;
}

}  // namespace bingrasp
