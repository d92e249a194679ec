// An independent check of how the render meshes of a settled scene rest, written from the
// geometry alone (no Embree, no code of gen): meshes are placed in the world from the scene's
// poses; a vertex is inside another mesh when the signed count of that mesh's triangles
// crossed by vertical rays up and down from it is nonzero in both directions (the winding
// number along each ray); its depth is the distance to that mesh's surface, and an object's
// gap is the distance from its vertices to the nearest other surface (other meshes, floor,
// walls), both found through a uniform grid of triangles.
#pragma once

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <unordered_map>
#include <vector>

#include "formats/assets.h"
#include "formats/scene.h"

namespace bingrasp {
namespace meshcheck {

using Vec = Eigen::Vector3d;

struct Placed {
  std::vector<Vec> v;              // world vertices
  std::vector<Eigen::Vector3i> t;  // triangles
  Vec lo = Vec::Constant(1e30), hi = Vec::Constant(-1e30);
};

// Distance from p to triangle abc: the foot of the perpendicular if it falls inside the
// triangle (barycentric test), else the nearest of the three edges.
inline double SegmentDistance(const Vec& p, const Vec& a, const Vec& b) {
  const Vec ab = b - a;
  const double len2 = ab.squaredNorm();
  double u = len2 > 0 ? (p - a).dot(ab) / len2 : 0.0;
  u = std::clamp(u, 0.0, 1.0);
  return (a + u * ab - p).norm();
}
inline double TriangleDistance(const Vec& p, const Vec& a, const Vec& b, const Vec& c) {
  const Vec n = (b - a).cross(c - a);
  const double n2 = n.squaredNorm();
  if (n2 > 0) {
    const double h = (p - a).dot(n) / n2;
    const Vec f = p - h * n;  // foot on the plane
    const double wa = (b - f).cross(c - f).dot(n), wb = (c - f).cross(a - f).dot(n),
                 wc = (a - f).cross(b - f).dot(n);
    if (wa >= 0 && wb >= 0 && wc >= 0) return std::abs(h) * std::sqrt(n2);
  }
  return std::min({SegmentDistance(p, a, b), SegmentDistance(p, b, c), SegmentDistance(p, c, a)});
}

// Triangles of one mesh bucketed by the cells their boxes touch.
class Grid {
 public:
  Grid(const Placed& m, double cell) : m_(m), cell_(cell) {
    for (int i = 0; i < static_cast<int>(m.t.size()); ++i) {
      Vec lo = m.v[m.t[i][0]], hi = lo;
      for (int k = 1; k < 3; ++k) {
        lo = lo.cwiseMin(m.v[m.t[i][k]]);
        hi = hi.cwiseMax(m.v[m.t[i][k]]);
      }
      const auto a = Key(lo), b = Key(hi);
      for (long x = a[0]; x <= b[0]; ++x)
        for (long y = a[1]; y <= b[1]; ++y)
          for (long z = a[2]; z <= b[2]; ++z) cells_[Hash({x, y, z})].push_back(i);
      // Columns for the vertical rays.
      for (long x = a[0]; x <= b[0]; ++x)
        for (long y = a[1]; y <= b[1]; ++y) columns_[Hash({x, y, 0})].push_back(i);
    }
  }
  // Distance to the surface if below `cell` (one ring of cells searched), else +inf.
  double Distance(const Vec& p) const {
    const auto k = Key(p);
    double best = std::numeric_limits<double>::infinity();
    for (long x = k[0] - 1; x <= k[0] + 1; ++x)
      for (long y = k[1] - 1; y <= k[1] + 1; ++y)
        for (long z = k[2] - 1; z <= k[2] + 1; ++z) {
          auto it = cells_.find(Hash({x, y, z}));
          if (it == cells_.end()) continue;
          for (int i : it->second) {
            const auto& t = m_.t[i];
            best = std::min(best, TriangleDistance(p, m_.v[t[0]], m_.v[t[1]], m_.v[t[2]]));
          }
        }
    return best <= cell_ ? best : std::numeric_limits<double>::infinity();
  }
  // Signed crossings of the vertical ray from p going up (dir +1) or down (-1).
  int Winding(const Vec& p, int dir) const {
    auto it = columns_.find(Hash({Key(p)[0], Key(p)[1], 0}));
    if (it == columns_.end()) return 0;
    int w = 0;
    for (int i : it->second) {
      const Vec &a = m_.v[m_.t[i][0]], &b = m_.v[m_.t[i][1]], &c = m_.v[m_.t[i][2]];
      // 2D point-in-triangle (xy) with edge functions, then the crossing height.
      auto edge = [&](const Vec& u, const Vec& v) {
        return (v.x() - u.x()) * (p.y() - u.y()) - (v.y() - u.y()) * (p.x() - u.x());
      };
      const double e0 = edge(a, b), e1 = edge(b, c), e2 = edge(c, a);
      const bool in = (e0 > 0 && e1 > 0 && e2 > 0) || (e0 < 0 && e1 < 0 && e2 < 0);
      if (!in) continue;
      const double s = e0 + e1 + e2;
      const double z = (e1 * a.z() + e2 * b.z() + e0 * c.z()) / s;
      if ((z - p.z()) * dir <= 0) continue;
      const double nz = (b - a).cross(c - a).z();
      w += nz > 0 ? 1 : -1;
    }
    return dir > 0 ? w : -w;
  }

 private:
  std::array<long, 3> Key(const Vec& p) const {
    return {static_cast<long>(std::floor(p.x() / cell_)),
            static_cast<long>(std::floor(p.y() / cell_)),
            static_cast<long>(std::floor(p.z() / cell_))};
  }
  static long Hash(const std::array<long, 3>& k) {
    return (k[0] * 73856093L) ^ (k[1] * 19349663L) ^ (k[2] * 83492791L);
  }
  const Placed& m_;
  double cell_;
  std::unordered_map<long, std::vector<int>> cells_, columns_;
};

struct Result {
  double overlap_m = 0;  // deepest vertex inside another object
  double floor_m = 0;    // deepest vertex below the inner floor
  double wall_m = 0;     // deepest vertex beyond an inner wall
  double gap_m = 0;      // largest distance of an object from everything else (capped)
  std::string worst_overlap, worst_gap;  // names, for messages
};

// `assets` must be the library the scene was made from (objects matched by name).
inline Result Check(const std::vector<SceneObject>& objects, const BinRecord& bin,
                    const AssetLibrary& assets, double cell_m = 0.004) {
  std::vector<Placed> placed;
  for (const auto& o : objects) {
    const Asset* asset = nullptr;
    for (const auto& a : assets.assets) {
      if (a.spec.name == o.name) asset = &a;
    }
    Placed p;
    const double jitter = o.scale / asset->spec.metres_per_unit;
    for (const auto& v : asset->mesh.positions_m) {
      Eigen::Vector4d w = o.world_from_object *
                          Eigen::Vector4d(jitter * v.x(), jitter * v.y(), jitter * v.z(), 1.0);
      p.v.push_back(w.head<3>());
      p.lo = p.lo.cwiseMin(p.v.back());
      p.hi = p.hi.cwiseMax(p.v.back());
    }
    p.t = asset->mesh.triangles;
    placed.push_back(std::move(p));
  }
  std::vector<Grid> grids;
  for (const auto& p : placed) grids.emplace_back(p, cell_m);
  const Eigen::Matrix4d bin_from_world = bin.world_from_bin.inverse();
  const Vec half = 0.5 * bin.inner_size_m;
  Result r;
  const size_t n = placed.size();
  std::vector<double> gap(n, cell_m);
  std::vector<std::vector<double>> pair(n, std::vector<double>(n, cell_m));
  for (size_t i = 0; i < n; ++i) {
    for (const Vec& v : placed[i].v) {
      const Vec b = (bin_from_world * v.homogeneous()).head<3>();
      r.floor_m = std::max(r.floor_m, -b.z());
      gap[i] = std::min(gap[i], std::max(0.0, b.z()));
      if (b.z() < bin.inner_size_m.z()) {
        const double beyond = std::max(std::abs(b.x()) - half.x(), std::abs(b.y()) - half.y());
        r.wall_m = std::max(r.wall_m, beyond);
        gap[i] = std::min(gap[i], std::max(0.0, -beyond));
      }
    }
    for (size_t j = 0; j < n; ++j) {
      if (i == j) continue;
      const Vec lo = placed[j].lo.array() - cell_m, hi = placed[j].hi.array() + cell_m;
      for (const Vec& v : placed[i].v) {
        if ((v.array() < lo.array()).any() || (v.array() > hi.array()).any()) continue;
        const double d = grids[j].Distance(v);
        const bool inside = grids[j].Winding(v, +1) != 0 && grids[j].Winding(v, -1) != 0;
        if (inside) {
          const double depth = std::isfinite(d) ? d : cell_m;
          if (depth > r.overlap_m) {
            r.overlap_m = depth;
            r.worst_overlap = objects[i].name + " in " + objects[j].name;
          }
          pair[i][j] = 0;
        } else if (std::isfinite(d)) {
          pair[i][j] = std::min(pair[i][j], d);
        }
      }
    }
  }
  // A distance between two objects bounds the gaps of both.
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = 0; j < n; ++j) {
      if (i != j) gap[i] = std::min({gap[i], pair[i][j], pair[j][i]});
    }
    if (gap[i] > r.gap_m) {
      r.gap_m = gap[i];
      r.worst_gap = objects[i].name;
    }
  }
  return r;
}

}  // namespace meshcheck
}  // namespace bingrasp
