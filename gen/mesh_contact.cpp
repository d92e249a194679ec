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

// Grid cells along the longest edge of triangle `tri` (world vertices `world`): its samples
// are no farther than `spacing_m` apart (at most 64 per edge).
int CellsOf(const std::vector<Eigen::Vector3f>& world, const Eigen::Vector3i& tri,
            float spacing_m) {
  const float longest =
      std::max({(world[tri[1]] - world[tri[0]]).norm(), (world[tri[2]] - world[tri[1]]).norm(),
                (world[tri[0]] - world[tri[2]]).norm()});
  return std::clamp(static_cast<int>(std::ceil(longest / spacing_m)), 1, 64);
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
  // without its corners (a small triangle gets its centroid): n + 1 points along each edge.
  std::vector<int> cells(triangles.size());
  size_t total = vertices.size();
  for (size_t t = 0; t < triangles.size(); ++t) {
    const int n = CellsOf(p.world, triangles[t], spacing_m);
    cells[t] = n;
    total += n == 1 ? 1 : static_cast<size_t>((n + 1) * (n + 2) / 2 - 3);
  }
  p.samples.reserve(total);
  std::vector<int> vertex_seen(vertices.size(), 0);
  for (int t = 0; t < static_cast<int>(triangles.size()); ++t) {
    const Eigen::Vector3i& tri = triangles[t];
    for (int c = 0; c < 3; ++c) {
      if (vertex_seen[tri[c]]) continue;
      vertex_seen[tri[c]] = 1;
      p.samples.push_back({p.world[tri[c]], t, c == 1 ? 1.0f : 0.0f, c == 2 ? 1.0f : 0.0f});
    }
    const int n = cells[t];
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
             const SurfaceQuery& surface_j, const Sample& start, float depth, float step,
             Eigen::Vector3f* deepest) {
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
  *deepest = OnTriangle(i, surface_i, start.triangle, b1, b2);
  return depth;
}

// Object i's surface against object j's: the deepest point of i inside j (refined on its
// triangle) and the smallest sampled distance, searched up to `gap_cap`.
struct PairContact {
  float overlap = 0.0f;                               // depth of the deepest point of i inside j
  Eigen::Vector3f deepest = Eigen::Vector3f::Zero();  // that point (world)
  Eigen::Vector3f exit = Eigen::Vector3f::Zero();     // j's surface point nearest to it
  float gap = 0.0f;                                   // 0 when overlapping
  float lift = 0.0f;  // with `up`: how far i must move along up for its samples to leave j
};

PairContact MeasurePair(const Placed& pi, const SurfaceQuery& surface_i, const Placed& pj,
                        const SurfaceQuery& surface, float search, float gap_cap, float spacing,
                        const Eigen::Vector3f* up = nullptr) {
  PairContact out;
  out.gap = gap_cap;
  Eigen::AlignedBox3f near_j = pj.box;
  near_j.min().array() -= search;
  near_j.max().array() += search;
  if (!near_j.intersects(pi.box)) return out;
  const Eigen::Matrix4f& m = pj.mesh_from_world;
  const float s = pj.scale;
  int deepest = -1;
  for (int k = 0; k < static_cast<int>(pi.samples.size()); ++k) {
    const Eigen::Vector3f& v = pi.samples[k].world;
    if (!near_j.contains(v)) continue;
    const Eigen::Vector3f q = m.topLeftCorner<3, 3>() * v + m.topRightCorner<3, 1>();
    if (pj.box.contains(v) && surface.Inside(q)) {
      const float d = surface.Distance(q, std::numeric_limits<float>::infinity());
      if (std::isfinite(d) && d * s > out.overlap) {
        out.overlap = d * s;
        deepest = k;
      }
      out.gap = 0.0f;
      if (up) {  // the way out of j along `up`: its first crossing from inside
        const Eigen::Vector3f dir = (m.topLeftCorner<3, 3>() * *up).normalized();
        const float t = surface.FirstHit(q, dir, 0.0f, std::numeric_limits<float>::infinity());
        out.lift = std::max(out.lift, std::isfinite(t) ? t * s : 1e30f);
      }
    } else if (out.gap > 0.0f) {
      const float d = surface.Distance(q, out.gap / s);
      if (std::isfinite(d)) out.gap = std::min(out.gap, d * s);
    }
  }
  if (deepest < 0) return out;
  const Sample& start = pi.samples[deepest];
  const int cells = CellsOf(pi.world, surface_i.triangles()[start.triangle], spacing);
  out.overlap = Refine(pi, surface_i, pj, surface, start, out.overlap,
                       0.5f / static_cast<float>(cells), &out.deepest);
  Eigen::Vector3f closest;
  const Eigen::Vector3f q = m.topLeftCorner<3, 3>() * out.deepest + m.topRightCorner<3, 1>();
  if (std::isfinite(surface.Distance(q, std::numeric_limits<float>::infinity(), &closest))) {
    out.exit = pj.world_from_mesh.topLeftCorner<3, 3>() * closest +
               pj.world_from_mesh.topRightCorner<3, 1>();
  } else {
    out.exit = out.deepest;
  }
  return out;
}

// The bin's inner box in the bin frame, for the floor and the walls.
struct BinBox {
  explicit BinBox(const BinRecord& bin)
      : bin_from_world(bin.world_from_bin.inverse().cast<float>()),
        hx(0.5f * static_cast<float>(bin.inner_size_m.x())),
        hy(0.5f * static_cast<float>(bin.inner_size_m.y())),
        wall_h(static_cast<float>(bin.inner_size_m.z())) {}
  Eigen::Vector3f InBin(const Eigen::Vector3f& world) const {
    return bin_from_world.topLeftCorner<3, 3>() * world + bin_from_world.topRightCorner<3, 1>();
  }
  Eigen::Matrix4f bin_from_world;
  float hx, hy, wall_h;
};

// How an object's vertices meet the floor and the walls (exact: the deepest point of a mesh
// beyond a plane is a vertex).
struct BinClearance {
  float below = 0.0f;                                        // deepest vertex under the floor
  float x_hi = 0.0f, x_lo = 0.0f, y_hi = 0.0f, y_lo = 0.0f;  // past the +x, -x, +y, -y walls
  float gap = 0.0f;  // nearest vertex to the floor or a wall (0 if past one), capped
  float wall() const { return std::max({x_hi, x_lo, y_hi, y_lo}); }
};

BinClearance MeasureBin(const Placed& p, const BinBox& box, float gap_cap) {
  BinClearance c;
  c.gap = gap_cap;
  for (const auto& v : p.world) {
    const Eigen::Vector3f b = box.InBin(v);
    c.below = std::max(c.below, -b.z());
    c.gap = std::min(c.gap, std::max(0.0f, b.z()));
    if (b.z() >= box.wall_h) continue;  // above the walls
    c.x_hi = std::max(c.x_hi, b.x() - box.hx);
    c.x_lo = std::max(c.x_lo, -box.hx - b.x());
    c.y_hi = std::max(c.y_hi, b.y() - box.hy);
    c.y_lo = std::max(c.y_lo, -box.hy - b.y());
    c.gap = std::min(c.gap,
                     std::max(0.0f, std::min(box.hx - std::abs(b.x()), box.hy - std::abs(b.y()))));
  }
  return c;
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
  const BinBox box(bin);
  for (int i = 0; i < n; ++i) {
    const BinClearance c = MeasureBin(placed[i], box, static_cast<float>(float_search_m));
    out.max_floor_m = std::max<double>(out.max_floor_m, c.below);
    out.max_wall_m = std::max<double>(out.max_wall_m, c.wall());
    out.depth_m[i] = std::max(c.below, c.wall());
    out.float_m[i] = c.gap;
  }

  // Object pairs: surface samples of i against the surface of j (and, in its own turn, j's
  // against i's), for the pairs whose boxes come within the search distance.
  const float search = static_cast<float>(float_search_m);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      if (i == j) continue;
      // Any distance between i and j bounds both floats: search up to the larger of the two.
      const float gap_cap = static_cast<float>(std::max(out.float_m[i], out.float_m[j]));
      const PairContact c =
          MeasurePair(placed[i], *objects[i].surface, placed[j], *objects[j].surface, search,
                      gap_cap, static_cast<float>(sample_spacing_m));
      const float overlap = c.overlap, gap = c.gap;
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

namespace {

void Translate(Placed* p, const Eigen::Vector3f& t) {
  for (auto& v : p->world) v += t;
  for (auto& sample : p->samples) sample.world += t;
  p->box.translate(t);
  p->world_from_mesh.topRightCorner<3, 1>() += t;
  p->mesh_from_world.topRightCorner<3, 1>() -= p->mesh_from_world.topLeftCorner<3, 3>() * t;
}

}  // namespace

MeshSeparation SeparateMeshes(std::vector<PlacedSurface>* objects, const BinRecord& bin,
                              double tolerance_m, double max_shift_m, int max_passes,
                              double float_search_m, double sample_spacing_m) {
  const int n = static_cast<int>(objects->size());
  const float spacing = static_cast<float>(sample_spacing_m);
  const float tol = static_cast<float>(tolerance_m);
  const float search = static_cast<float>(float_search_m);
  std::vector<Placed> placed;
  placed.reserve(n);
  for (const auto& o : *objects) placed.push_back(Place(o, spacing));
  std::vector<Eigen::Vector3f> shift(n, Eigen::Vector3f::Zero());
  const BinBox box(bin);
  const Eigen::Matrix3f bin_axes = bin.world_from_bin.topLeftCorner<3, 3>().cast<float>();
  const Eigen::Vector3f up = bin_axes.col(2), down = -up;
  auto move = [&](int i, const Eigen::Vector3f& t) {
    Translate(&placed[i], t);
    shift[i] += t;
  };
  // Pair moves stop at max_shift_m from where the simulation left an object: farther, and
  // it would no longer be the pile the simulation made (the overlap stays, and is reported).
  auto may_move = [&](int i, const Eigen::Vector3f& t) {
    return (shift[i] + t).norm() <= static_cast<float>(max_shift_m);
  };
  // Floor and walls, exact on the vertices; true if it moved.
  auto push_out_of_bin = [&](int i) {
    const BinClearance c = MeasureBin(placed[i], box, 0.0f);
    Eigen::Vector3f t_in_bin(0, 0, 0);
    if (c.below > tol) t_in_bin.z() = c.below;
    if (c.x_hi > tol || c.x_lo > tol) t_in_bin.x() = c.x_lo - c.x_hi;
    if (c.y_hi > tol || c.y_lo > tol) t_in_bin.y() = c.y_lo - c.y_hi;
    if (t_in_bin.isZero()) return false;
    move(i, bin_axes * t_in_bin);
    return true;
  };
  // Bottom object first: the ones under it have been placed when it comes.
  auto order = [&]() {
    std::vector<int> ids(n);
    for (int i = 0; i < n; ++i) ids[i] = i;
    std::vector<float> bottom(n);
    for (int i = 0; i < n; ++i) bottom[i] = placed[i].box.min().z();
    std::stable_sort(ids.begin(), ids.end(), [&](int a, int b) { return bottom[a] < bottom[b]; });
    return ids;
  };
  auto centre_height = [&](int i) { return box.InBin(placed[i].box.center()).z(); };

  // Straight down from i's samples to the floor or the first object surface (capped at
  // `limit`), and whether anything (walls included) is within the tolerance of i.
  auto drop_distance = [&](int i, float limit) {
    float drop = limit;
    for (const auto& sample : placed[i].samples) {
      drop = std::min(drop, box.InBin(sample.world).z());
    }
    const Placed& pi = placed[i];
    for (int j = 0; j < n && drop > 0.0f; ++j) {
      const Placed& pj = placed[j];
      if (j == i || pj.box.min().z() > pi.box.max().z()) continue;
      Eigen::AlignedBox2f j_xy(pj.box.min().head<2>(), pj.box.max().head<2>());
      if (!j_xy.intersects(Eigen::AlignedBox2f(pi.box.min().head<2>(), pi.box.max().head<2>()))) {
        continue;
      }
      const SurfaceQuery& sj = *(*objects)[j].surface;
      const Eigen::Matrix3f r = pj.mesh_from_world.topLeftCorner<3, 3>();
      const Eigen::Vector3f down_in_j = (r * down).normalized();
      for (const auto& sample : pi.samples) {
        if (!j_xy.contains(sample.world.head<2>()) || sample.world.z() < pj.box.min().z()) continue;
        const Eigen::Vector3f q = r * sample.world + pj.mesh_from_world.topRightCorner<3, 1>();
        const float t = sj.FirstHit(q, down_in_j, 0.0f, drop / pj.scale);
        if (std::isfinite(t)) drop = std::min(drop, t * pj.scale);
      }
    }
    return std::max(0.0f, drop);
  };
  auto floats = [&](int i) {
    float gap = MeasureBin(placed[i], box, search).gap;
    for (int j = 0; j < n && gap > tol; ++j) {
      if (j == i) continue;
      gap = std::min(gap, MeasurePair(placed[i], *(*objects)[i].surface, placed[j],
                                      *(*objects)[j].surface, search, gap, spacing)
                              .gap);
    }
    return gap > tol;
  };

  MeshSeparation out;
  std::vector<char> moved(n, 1);  // what this pass must re-measure: all, then what moved
  for (int pass = 0; pass < max_passes; ++pass) {
    out.passes = pass + 1;
    std::vector<char> moved_now(n, 0);
    const std::vector<int> ids = order();
    for (size_t k = 0; k < ids.size(); ++k) {
      const int i = ids[k];
      if (push_out_of_bin(i)) moved_now[i] = 1;
      for (size_t l = 0; l < k; ++l) {  // each pair once, with what lies lower
        const int j = ids[l];
        if (!(moved[i] || moved[j] || moved_now[i] || moved_now[j])) continue;
        const int upper = centre_height(i) >= centre_height(j) ? i : j;
        const int lower = upper == i ? j : i;
        const PairContact a = MeasurePair(placed[upper], *(*objects)[upper].surface, placed[lower],
                                          *(*objects)[lower].surface, 0.0f, 0.0f, spacing, &up);
        const PairContact b = MeasurePair(placed[lower], *(*objects)[lower].surface, placed[upper],
                                          *(*objects)[upper].surface, 0.0f, 0.0f, spacing, &down);
        const float depth = std::max(a.overlap, b.overlap);
        if (depth <= tol) continue;
        // Resting on it (rising 1.5x the depth and 0.5 mm at most frees it): the upper
        // object rises until every sample is out (2 % more, or rounding leaves the highest
        // point on the surface for the next pass to find).
        const float lift = std::max(a.lift, b.lift);
        if (lift <= 1.5f * depth + 0.0005f) {
          if (!may_move(upper, 1.02f * lift * up)) continue;
          move(upper, 1.02f * lift * up);
          moved_now[upper] = 1;
          continue;
        }
        // Side by side: both move apart along the deepest point's way out (along the line
        // between their box centres, across gravity, where that way is shorter than 0.3x the
        // depth), half the depth each; the floor and walls push back.
        Eigen::Vector3f apart = a.overlap >= b.overlap ? Eigen::Vector3f(a.exit - a.deepest)
                                                       : Eigen::Vector3f(b.deepest - b.exit);
        if (apart.norm() < 0.3f * depth) {
          apart = placed[upper].box.center() - placed[lower].box.center();
          apart -= apart.dot(up) * up;
        }
        const Eigen::Vector3f t = 0.51f * depth * apart.normalized();
        if (!may_move(upper, t) || !may_move(lower, -t)) continue;
        move(upper, t);
        move(lower, -t);
        push_out_of_bin(upper);
        push_out_of_bin(lower);
        moved_now[upper] = moved_now[lower] = 1;
      }
    }
    // Floating, checked where something moved: lowered onto the first surface below.
    for (int i : order()) {
      bool near_moved = moved[i] || moved_now[i];
      for (int j = 0; j < n && !near_moved; ++j) {
        Eigen::AlignedBox3f near_j = placed[j].box;
        near_j.min().array() -= search;
        near_j.max().array() += search;
        near_moved = (moved[j] || moved_now[j]) && near_j.intersects(placed[i].box);
      }
      if (!near_moved || !floats(i)) continue;
      const float drop = drop_distance(i, search);
      if (drop > tol && may_move(i, -drop * up)) {
        move(i, -drop * up);
        moved_now[i] = 1;
      }
    }
    bool any = false;
    for (int i = 0; i < n; ++i) any = any || moved_now[i];
    moved = moved_now;
    if (!any) {
      out.converged = true;
      break;
    }
  }
  for (int i = 0; i < n; ++i) {
    if (shift[i].isZero()) continue;
    (*objects)[i].world_from_mesh.topRightCorner<3, 1>() += shift[i].cast<double>();
    out.moved_objects++;
    out.max_shift_m = std::max<double>(out.max_shift_m, shift[i].norm());
  }
  return out;
}

}  // namespace bingrasp
