// Mesh-level penetration and floating measurement of a settled scene.
#include "gen/mesh_contact.h"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>

namespace bingrasp {
namespace {

// A point on an object's surface: where it is (world) and where on which triangle.
struct Sample {
  Eigen::Vector3f world;
  int triangle = 0;
  float b1 = 0, b2 = 0;  // barycentric weights of the triangle's 2nd and 3rd corners
};

struct Placed {
  std::vector<Eigen::Vector3f> world;  // vertices, world frame
  std::vector<Sample> samples;         // surface samples, world frame
  Eigen::AlignedBox3f box;             // of `world`
  Eigen::Matrix4f world_from_mesh;
  Eigen::Matrix4f mesh_from_world;
  float scale = 1.0f;  // world length per mesh length
};

Eigen::Vector3f OnTriangle(const Placed& p, const SurfaceQuery& s, int t, float b1, float b2) {
  const Eigen::Vector3i& tri = s.triangles()[t];
  return (1 - b1 - b2) * p.world[tri[0]] + b1 * p.world[tri[1]] + b2 * p.world[tri[2]];
}

Placed Place(const PlacedSurface& object, float spacing_m) {
  Placed p;
  p.world_from_mesh = object.world_from_mesh.cast<float>();
  const Eigen::Matrix4f& w = p.world_from_mesh;
  p.scale = w.topLeftCorner<3, 1>().norm();
  p.mesh_from_world = object.world_from_mesh.inverse().cast<float>();
  const SurfaceQuery& s = *object.surface;
  const auto& vertices = s.vertices();
  const auto& triangles = s.triangles();
  p.world.reserve(vertices.size());
  for (const auto& v : vertices) {
    p.world.push_back(w.topLeftCorner<3, 3>() * v + w.topRightCorner<3, 1>());
    p.box.extend(p.world.back());
  }
  // Every vertex once (on one of its triangles), then a barycentric grid on each triangle
  // without its corners (a small triangle gets its centroid).
  std::vector<int> vertex_seen(vertices.size(), 0);
  for (int t = 0; t < static_cast<int>(triangles.size()); ++t) {
    const Eigen::Vector3i& tri = triangles[t];
    for (int c = 0; c < 3; ++c) {
      if (vertex_seen[tri[c]]) continue;
      vertex_seen[tri[c]] = 1;
      p.samples.push_back({p.world[tri[c]], t, c == 1 ? 1.0f : 0.0f, c == 2 ? 1.0f : 0.0f});
    }
    const float longest = std::max({(p.world[tri[1]] - p.world[tri[0]]).norm(),
                                    (p.world[tri[2]] - p.world[tri[1]]).norm(),
                                    (p.world[tri[0]] - p.world[tri[2]]).norm()});
    const int n = std::clamp(static_cast<int>(std::ceil(longest / spacing_m)), 1, 64);
    if (n == 1) {
      const float third = 1.0f / 3.0f;
      p.samples.push_back({OnTriangle(p, s, t, third, third), t, third, third});
      continue;
    }
    for (int i = 0; i <= n; ++i) {
      for (int j = 0; i + j <= n; ++j) {
        if ((i == 0 && j == 0) || i == n || j == n) continue;  // corners
        const float b1 = static_cast<float>(i) / n, b2 = static_cast<float>(j) / n;
        p.samples.push_back({OnTriangle(p, s, t, b1, b2), t, b1, b2});
      }
    }
  }
  return p;
}

// Depth of a world point inside object j's mesh (0 if outside).
float DepthIn(const Placed& j, const SurfaceQuery& surface, const Eigen::Vector3f& v) {
  const Eigen::Vector3f q =
      j.mesh_from_world.topLeftCorner<3, 3>() * v + j.mesh_from_world.topRightCorner<3, 1>();
  if (!surface.Inside(q)) return 0.0f;
  const float d = surface.Distance(q, std::numeric_limits<float>::infinity());
  return std::isfinite(d) ? d * j.scale : 0.0f;
}

// Pattern search on the sample's triangle for a deeper point (the depth is continuous and,
// inside a convex region of j, concave along the triangle).
float Refine(const Placed& i, const SurfaceQuery& surface_i, const Placed& j,
             const SurfaceQuery& surface_j, const Sample& start, float depth, float step) {
  float b1 = start.b1, b2 = start.b2;
  static const float kDirs[6][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}, {1, -1}, {-1, 1}};
  for (int round = 0; round < 24 && step > 1e-4f; ++round) {
    bool improved = false;
    for (const auto& d : kDirs) {
      const float c1 = b1 + step * d[0], c2 = b2 + step * d[1];
      if (c1 < 0 || c2 < 0 || c1 + c2 > 1) continue;
      const float depth_c = DepthIn(j, surface_j, OnTriangle(i, surface_i, start.triangle, c1, c2));
      if (depth_c > depth) {
        depth = depth_c;
        b1 = c1;
        b2 = c2;
        improved = true;
      }
    }
    if (!improved) step *= 0.5f;
  }
  return depth;
}

}  // namespace

MeshContacts MeasureMeshContacts(const std::vector<PlacedSurface>& objects, const BinRecord& bin,
                                 double float_search_m, double sample_spacing_m) {
  const int n = static_cast<int>(objects.size());
  MeshContacts out;
  out.depth_m.assign(n, 0.0);
  out.float_m.assign(n, float_search_m);
  std::vector<Placed> placed;
  placed.reserve(n);
  for (const auto& o : objects) placed.push_back(Place(o, static_cast<float>(sample_spacing_m)));

  // Floor and walls, in the bin frame: exact on the vertices.
  const Eigen::Matrix4f bin_from_world = bin.world_from_bin.inverse().cast<float>();
  const float hx = 0.5f * static_cast<float>(bin.inner_size_m.x());
  const float hy = 0.5f * static_cast<float>(bin.inner_size_m.y());
  const float wall_h = static_cast<float>(bin.inner_size_m.z());
  for (int i = 0; i < n; ++i) {
    float floor_depth = 0.0f, wall_depth = 0.0f;
    float gap = static_cast<float>(float_search_m);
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
    out.float_m[i] = gap;
  }

  // Object pairs: surface samples of i against the surface of j (and, in its own turn, j's
  // against i's), for the pairs whose boxes come within the search distance.
  const float search = static_cast<float>(float_search_m);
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
      int deepest = -1;
      // Any distance between i and j bounds both floats: search up to the larger of the two.
      float gap = static_cast<float>(std::max(out.float_m[i], out.float_m[j]));
      for (int k = 0; k < static_cast<int>(placed[i].samples.size()); ++k) {
        const Eigen::Vector3f& v = placed[i].samples[k].world;
        if (!near_j.contains(v)) continue;
        const Eigen::Vector3f q = m.topLeftCorner<3, 3>() * v + m.topRightCorner<3, 1>();
        if (placed[j].box.contains(v) && surface.Inside(q)) {
          const float d = surface.Distance(q, std::numeric_limits<float>::infinity());
          if (std::isfinite(d) && d * s > overlap) {
            overlap = d * s;
            deepest = k;
          }
          gap = 0.0f;
        } else if (gap > 0.0f) {
          const float d = surface.Distance(q, gap / s);
          if (std::isfinite(d)) gap = std::min(gap, d * s);
        }
      }
      if (deepest >= 0) {
        const Sample& start = placed[i].samples[deepest];
        const Eigen::Vector3i& tri = objects[i].surface->triangles()[start.triangle];
        const float longest =
            std::max({(placed[i].world[tri[1]] - placed[i].world[tri[0]]).norm(),
                      (placed[i].world[tri[2]] - placed[i].world[tri[1]]).norm(),
                      (placed[i].world[tri[0]] - placed[i].world[tri[2]]).norm()});
        const int cells = std::clamp(
            static_cast<int>(std::ceil(longest / static_cast<float>(sample_spacing_m))), 1, 64);
        overlap = Refine(placed[i], *objects[i].surface, placed[j], surface, start, overlap,
                         0.5f / static_cast<float>(cells));
      }
      out.float_m[i] = std::min<double>(out.float_m[i], gap);
      out.float_m[j] = std::min<double>(out.float_m[j], gap);
      out.depth_m[i] = std::max<double>(out.depth_m[i], overlap);
      out.max_overlap_m = std::max<double>(out.max_overlap_m, overlap);
    }
  }
  for (int i = 0; i < n; ++i) {
    if (out.float_m[i] > out.max_float_m) {
      out.max_float_m = out.float_m[i];
      out.widest_float_object = i;
    }
    if (out.depth_m[i] > 0 &&
        (out.deepest_object < 0 || out.depth_m[i] > out.depth_m[out.deepest_object])) {
      out.deepest_object = i;
    }
  }
  return out;
}

}  // namespace bingrasp
