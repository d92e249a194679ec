#include "annotate/sweep.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace bingrasp {

namespace {

constexpr int kLeafTriangles = 4;
constexpr int kMaxParts = 32;  // part masks are 32-bit
constexpr int kStackDepth = 96;
// From this depth down the tree splits at the median (so depth <= kMaxSahDepth + log2 of the
// triangles, well inside the traversal's stack of kStackDepth).
constexpr int kMaxSahDepth = 40;

struct Box3 {
  Eigen::Vector3f min = Eigen::Vector3f::Constant(std::numeric_limits<float>::infinity());
  Eigen::Vector3f max = Eigen::Vector3f::Constant(-std::numeric_limits<float>::infinity());
  void Add(const Eigen::Vector3f& p) {
    min = min.cwiseMin(p);
    max = max.cwiseMax(p);
  }
  void Add(const Box3& b) {
    min = min.cwiseMin(b.min);
    max = max.cwiseMax(b.max);
  }
};

// 2D convex polygon (the clipped triangle projected onto the cross-section plane).
struct Polygon2 {
  std::array<Eigen::Vector2d, 8> q;
  int n = 0;
};

// Clips triangle abc to z0 <= z <= z1 and projects it onto xy.
Polygon2 ClipToSlab(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                    double z0, double z1) {
  std::array<Eigen::Vector3d, 8> in{a, b, c}, out;
  int n = 3;
  auto clip = [&](double bound, double sign) {  // keeps sign * (z - bound) <= 0
    int m = 0;
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector3d& p = in[i];
      const Eigen::Vector3d& q = in[(i + 1) % n];
      const double dp = sign * (p.z() - bound), dq = sign * (q.z() - bound);
      if (dp <= 0) out[m++] = p;
      if ((dp < 0 && dq > 0) || (dp > 0 && dq < 0)) out[m++] = p + (q - p) * (dp / (dp - dq));
    }
    n = m;
    in = out;
  };
  clip(z1, 1.0);
  if (n > 0) clip(z0, -1.0);
  Polygon2 poly;
  poly.n = n;
  for (int i = 0; i < n; ++i) poly.q[i] = in[i].head<2>();
  return poly;
}

bool PolygonMeetsBox(const Polygon2& poly, const Eigen::Vector2d& lo, const Eigen::Vector2d& hi) {
  Eigen::Vector2d pmin = poly.q[0], pmax = poly.q[0];
  for (int i = 1; i < poly.n; ++i) {
    pmin = pmin.cwiseMin(poly.q[i]);
    pmax = pmax.cwiseMax(poly.q[i]);
  }
  if ((pmin.array() > hi.array()).any() || (pmax.array() < lo.array()).any()) return false;
  // Separating axes: the box's (done above) and each polygon edge's normal.
  const Eigen::Vector2d centre = (lo + hi) / 2, half = (hi - lo) / 2;
  for (int i = 0; i < poly.n; ++i) {
    const Eigen::Vector2d e = poly.q[(i + 1) % poly.n] - poly.q[i];
    const Eigen::Vector2d nrm(-e.y(), e.x());
    if (nrm.squaredNorm() < 1e-30) continue;
    double smin = std::numeric_limits<double>::infinity(), smax = -smin;
    for (int k = 0; k < poly.n; ++k) {
      const double s = nrm.dot(poly.q[k]);
      smin = std::min(smin, s);
      smax = std::max(smax, s);
    }
    const double c = nrm.dot(centre);
    const double r = half.x() * std::abs(nrm.x()) + half.y() * std::abs(nrm.y());
    if (smin > c + r || smax < c - r) return false;
  }
  return true;
}

bool PolygonMeetsDisc(const Polygon2& poly, double radius) {
  const double r2 = radius * radius;
  bool all_left = true, all_right = true;
  for (int i = 0; i < poly.n; ++i) {
    const Eigen::Vector2d& p = poly.q[i];
    const Eigen::Vector2d e = poly.q[(i + 1) % poly.n] - p;
    // Distance from the origin to the edge segment.
    const double len2 = e.squaredNorm();
    const double t = len2 > 0 ? std::clamp(-p.dot(e) / len2, 0.0, 1.0) : 0.0;
    if ((p + t * e).squaredNorm() <= r2) return true;
    const double cross = e.x() * (-p.y()) - e.y() * (-p.x());
    all_left = all_left && cross >= 0;
    all_right = all_right && cross <= 0;
  }
  return poly.n >= 3 && (all_left || all_right);  // the origin inside the polygon
}

}  // namespace

bool TriangleMeetsPart(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                       const SweptPart& part) {
  const Eigen::Vector3d lo = a.cwiseMin(b).cwiseMin(c), hi = a.cwiseMax(b).cwiseMax(c);
  if (hi.z() < part.z0 || lo.z() > part.z1) return false;
  const bool box = part.shape == SweptPart::Shape::kBox;
  const Eigen::Vector2d part_lo = box ? part.min : Eigen::Vector2d(-part.radius, -part.radius);
  const Eigen::Vector2d part_hi = box ? part.max : Eigen::Vector2d(part.radius, part.radius);
  // Cheap exact shortcuts first: bounding boxes apart, or a vertex inside the solid.
  if (hi.x() < part_lo.x() || lo.x() > part_hi.x() || hi.y() < part_lo.y() ||
      lo.y() > part_hi.y()) {
    return false;
  }
  for (const Eigen::Vector3d* v : {&a, &b, &c}) {
    if (v->z() < part.z0 || v->z() > part.z1) continue;
    if (box ? (v->x() >= part_lo.x() && v->x() <= part_hi.x() && v->y() >= part_lo.y() &&
               v->y() <= part_hi.y())
            : v->head<2>().squaredNorm() <= part.radius * part.radius) {
      return true;
    }
  }
  const Polygon2 poly = ClipToSlab(a, b, c, part.z0, part.z1);
  if (poly.n == 0) return false;
  if (part.shape == SweptPart::Shape::kBox) return PolygonMeetsBox(poly, part.min, part.max);
  return PolygonMeetsDisc(poly, part.radius);
}

// A bounding volume hierarchy over one mesh's triangles (mesh frame, float).
struct SweepIndex::Tree {
  struct Node {
    Box3 box;
    int first = 0;  // leaf: first triangle; inner: left child (right = left + 1)
    int count = 0;  // leaf: triangles; 0 = inner node
  };
  std::vector<Node> nodes;
  std::vector<std::array<Eigen::Vector3f, 3>> triangles;
  Box3 bounds;
  int depth = 0;  // of the deepest leaf (root: 0)

  explicit Tree(const TriangleMesh& mesh) {
    const size_t n = mesh.triangles.size();
    std::vector<std::array<Eigen::Vector3f, 3>> tris;
    tris.reserve(n);
    for (const Eigen::Vector3i& t : mesh.triangles) {
      tris.push_back({mesh.positions_m[t[0]], mesh.positions_m[t[1]], mesh.positions_m[t[2]]});
    }
    std::vector<int> order(n);
    std::vector<Eigen::Vector3f> centroid(n);
    for (size_t i = 0; i < n; ++i) {
      order[i] = static_cast<int>(i);
      centroid[i] = (tris[i][0] + tris[i][1] + tris[i][2]) / 3.0f;
    }
    nodes.reserve(2 * n / kLeafTriangles + 2);
    nodes.emplace_back();
    Build(0, 0, static_cast<int>(n), 0, tris, centroid, &order);
    triangles.reserve(n);
    for (int i : order) triangles.push_back(tris[i]);
    bounds = nodes[0].box;
  }

  void Build(int node, int begin, int end, int depth,
             const std::vector<std::array<Eigen::Vector3f, 3>>& tris,
             const std::vector<Eigen::Vector3f>& centroid, std::vector<int>* order) {
    Box3 box, cbox;
    for (int i = begin; i < end; ++i) {
      for (const Eigen::Vector3f& p : tris[(*order)[i]]) box.Add(p);
      cbox.Add(centroid[(*order)[i]]);
    }
    nodes[node].box = box;
    this->depth = std::max(this->depth, depth);
    if (end - begin <= kLeafTriangles) {
      nodes[node].first = begin;
      nodes[node].count = end - begin;
      return;
    }
    // The split: binned surface-area heuristic over the centroids' widest axis (fewer nodes
    // overlap a query's prisms than with a median split); the median where the centroids
    // fall in one bin.
    int axis = 0;
    const Eigen::Vector3f extent = cbox.max - cbox.min;
    if (extent.y() > extent[axis]) axis = 1;
    if (extent.z() > extent[axis]) axis = 2;
    int mid = -1;
    if (extent[axis] > 0.0f && depth < kMaxSahDepth) {
      constexpr int kBins = 16;
      const float scale = kBins / extent[axis];
      auto bin_of = [&](int t) {
        return std::min(kBins - 1, static_cast<int>((centroid[t][axis] - cbox.min[axis]) * scale));
      };
      std::array<Box3, kBins> bin_box;
      std::array<int, kBins> bin_count{};
      for (int i = begin; i < end; ++i) {
        const int t = (*order)[i], b = bin_of(t);
        for (const Eigen::Vector3f& p : tris[t]) bin_box[b].Add(p);
        ++bin_count[b];
      }
      auto area = [](const Box3& b) {
        const Eigen::Vector3f d = (b.max - b.min).cwiseMax(0.0f);
        return d.x() * d.y() + d.y() * d.z() + d.z() * d.x();
      };
      // right_area[k], right_count[k]: bins k ... kBins - 1.
      std::array<float, kBins> right_area{};
      std::array<int, kBins> right_count{};
      Box3 acc;
      int count = 0;
      for (int k = kBins - 1; k > 0; --k) {
        acc.Add(bin_box[k]);
        count += bin_count[k];
        right_area[k] = area(acc);
        right_count[k] = count;
      }
      Box3 left_box;
      int left_count = 0, best_k = -1;
      float best_cost = std::numeric_limits<float>::infinity();
      for (int k = 1; k < kBins; ++k) {  // bins [0, k) left
        left_box.Add(bin_box[k - 1]);
        left_count += bin_count[k - 1];
        if (left_count == 0 || right_count[k] == 0) continue;
        const float cost = area(left_box) * left_count + right_area[k] * right_count[k];
        if (cost < best_cost) {
          best_cost = cost;
          best_k = k;
        }
      }
      if (best_k > 0) {
        mid = static_cast<int>(std::partition(order->begin() + begin, order->begin() + end,
                                              [&](int t) { return bin_of(t) < best_k; }) -
                               order->begin());
      }
    }
    if (mid <= begin || mid >= end) {
      mid = (begin + end) / 2;
      std::nth_element(order->begin() + begin, order->begin() + mid, order->begin() + end,
                       [&](int x, int y) { return centroid[x][axis] < centroid[y][axis]; });
    }
    const int left = static_cast<int>(nodes.size());
    nodes.emplace_back();
    nodes.emplace_back();
    nodes[node].first = left;
    nodes[node].count = 0;
    Build(left, begin, mid, depth + 1, tris, centroid, order);
    Build(left + 1, mid, end, depth + 1, tris, centroid, order);
  }
};

struct SweepIndex::Instance {
  uint32_t id = 0;  // instance id; 0 for the bin and table
  const Tree* tree = nullptr;
  Eigen::Matrix3d linear = Eigen::Matrix3d::Identity();  // world_from_mesh
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  // The tree's bounds in the world (a box holding the rotated box): a query whose parts'
  // world bounds are apart from it meets none of the instance's triangles.
  Eigen::Vector3d world_lo = Eigen::Vector3d::Zero(), world_hi = Eigen::Vector3d::Zero();

  void SetWorldBounds() {
    const Eigen::Vector3d lo = tree->bounds.min.cast<double>(),
                          hi = tree->bounds.max.cast<double>();
    const Eigen::Vector3d c = linear * ((lo + hi) * 0.5) + translation;
    const Eigen::Vector3d e = linear.cwiseAbs() * ((hi - lo) * 0.5);
    world_lo = c - e;
    world_hi = c + e;
  }
};

SweepIndex::SweepIndex(const SceneGeometry& geometry) {
  std::unordered_map<const TriangleMesh*, const Tree*> shared;
  for (const ObjectGeometry& object : geometry.objects) {
    if (object.asset == nullptr || object.asset->mesh.triangles.empty()) continue;
    const TriangleMesh* mesh = &object.asset->mesh;
    auto it = shared.find(mesh);
    if (it == shared.end()) {
      trees_.push_back(std::make_unique<Tree>(*mesh));
      it = shared.emplace(mesh, trees_.back().get()).first;
    }
    Instance instance;
    instance.id = object.instance_id;
    instance.tree = it->second;
    instance.linear = object.world_from_mesh.topLeftCorner<3, 3>();
    instance.translation = object.world_from_mesh.topRightCorner<3, 1>();
    instance.SetWorldBounds();
    instances_.push_back(instance);
  }
  // Bin and table: already in world coordinates.
  TriangleMesh world = BinMesh(geometry.bin);
  const TriangleMesh table = TableMesh(geometry.bin);
  const int offset = static_cast<int>(world.positions_m.size());
  world.positions_m.insert(world.positions_m.end(), table.positions_m.begin(),
                           table.positions_m.end());
  for (const Eigen::Vector3i& t : table.triangles) {
    world.triangles.push_back(t + Eigen::Vector3i::Constant(offset));
  }
  trees_.push_back(std::make_unique<Tree>(world));
  Instance statics;
  statics.tree = trees_.back().get();
  statics.SetWorldBounds();
  instances_.push_back(statics);
}

SweepIndex::~SweepIndex() = default;

int SweepIndex::MaxTreeDepth() const {
  int depth = 0;
  for (const auto& tree : trees_) depth = std::max(depth, tree->depth);
  return depth;
}

int SweepIndex::TraversalStackDepth() { return kStackDepth; }

bool SweepIndex::Collides(const Eigen::Matrix3d& world_from_gripper_rot,
                          const Eigen::Vector3d& gripper_origin_world,
                          const std::vector<SweptPart>& parts, uint32_t skip_instance_id,
                          SweepHint* hint) const {
  const int n_parts = std::min<int>(kMaxParts, static_cast<int>(parts.size()));
  std::array<Eigen::Vector3d, kMaxParts> part_lo, part_hi;
  for (int k = 0; k < n_parts; ++k) {
    const SweptPart& p = parts[k];
    if (p.shape == SweptPart::Shape::kBox) {
      part_lo[k] = Eigen::Vector3d(p.min.x(), p.min.y(), p.z0);
      part_hi[k] = Eigen::Vector3d(p.max.x(), p.max.y(), p.z1);
    } else {
      part_lo[k] = Eigen::Vector3d(-p.radius, -p.radius, p.z0);
      part_hi[k] = Eigen::Vector3d(p.radius, p.radius, p.z1);
    }
  }
  const uint32_t all = n_parts == 32 ? 0xFFFFFFFFu : ((1u << n_parts) - 1);
  const Eigen::Matrix3d gripper_from_world = world_from_gripper_rot.transpose();
  // All parts' bounds in the world (1 um wider than their rounding can move them): the
  // instances apart from them are skipped without a look at their trees.
  Eigen::Vector3d query_lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d query_hi = -query_lo;
  const Eigen::Matrix3d world_from_gripper_abs = world_from_gripper_rot.cwiseAbs();
  for (int k = 0; k < n_parts; ++k) {
    const Eigen::Vector3d c =
        world_from_gripper_rot * ((part_lo[k] + part_hi[k]) * 0.5) + gripper_origin_world;
    const Eigen::Vector3d e = world_from_gripper_abs * ((part_hi[k] - part_lo[k]) * 0.5) +
                              Eigen::Vector3d::Constant(1e-6);
    query_lo = query_lo.cwiseMin(c - e);
    query_hi = query_hi.cwiseMax(c + e);
  }
  // Mesh frame -> gripper frame of an instance: q = A v + t.
  auto to_gripper = [&](const Instance& inst, Eigen::Matrix3d* A, Eigen::Vector3d* t) {
    *A = gripper_from_world * inst.linear;
    *t = gripper_from_world * (inst.translation - gripper_origin_world);
  };
  // Whether triangle i of `tree` meets any part of `mask`.
  auto triangle_meets = [&](const Tree& tree, int i, const Eigen::Matrix3d& A,
                            const Eigen::Vector3d& t, uint32_t mask) {
    const auto& tri = tree.triangles[i];
    const Eigen::Vector3d a = A * tri[0].cast<double>() + t;
    const Eigen::Vector3d b = A * tri[1].cast<double>() + t;
    const Eigen::Vector3d c = A * tri[2].cast<double>() + t;
    for (int k = 0; k < n_parts; ++k) {
      if ((mask & (1u << k)) && TriangleMeetsPart(a, b, c, parts[k])) return true;
    }
    return false;
  };
  // The hinted triangle first: a hit there is the answer.
  if (hint != nullptr && hint->instance >= 0 &&
      hint->instance < static_cast<int>(instances_.size())) {
    const Instance& inst = instances_[hint->instance];
    if ((skip_instance_id == 0 || inst.id != skip_instance_id) && hint->triangle >= 0 &&
        hint->triangle < static_cast<int>(inst.tree->triangles.size())) {
      Eigen::Matrix3d A;
      Eigen::Vector3d t;
      to_gripper(inst, &A, &t);
      if (triangle_meets(*inst.tree, hint->triangle, A, t, all)) return true;
    }
  }
  for (size_t n = 0; n < instances_.size(); ++n) {
    const Instance& inst = instances_[n];
    if (skip_instance_id != 0 && inst.id == skip_instance_id) continue;
    if ((query_lo.array() > inst.world_hi.array()).any() ||
        (query_hi.array() < inst.world_lo.array()).any()) {
      continue;
    }
    Eigen::Matrix3d A;
    Eigen::Vector3d t;
    to_gripper(inst, &A, &t);
    const Eigen::Matrix3d A_abs = A.cwiseAbs();
    // Each part's bounds in the mesh frame (v = A^T (q - t)): a node box apart from them
    // misses the part, whatever the gripper frame says (the separating axes of the mesh
    // frame, tested before those of the gripper frame).
    std::array<Eigen::Vector3f, kMaxParts> mesh_lo, mesh_hi;
    uint32_t live = 0;
    const Eigen::Matrix3d At = A.transpose(), At_abs = A_abs.transpose();
    for (int k = 0; k < n_parts; ++k) {
      const Eigen::Vector3d c = At * ((part_lo[k] + part_hi[k]) * 0.5 - t);
      // (+1 um: the float bounds must not shrink by their rounding; the exact test decides.)
      const Eigen::Vector3d e =
          At_abs * ((part_hi[k] - part_lo[k]) * 0.5) + Eigen::Vector3d::Constant(1e-6);
      mesh_lo[k] = (c - e).cast<float>();
      mesh_hi[k] = (c + e).cast<float>();
      const Box3& root = inst.tree->bounds;
      if ((mesh_lo[k].array() <= root.max.array()).all() &&
          (mesh_hi[k].array() >= root.min.array()).all()) {
        live |= 1u << k;
      }
    }
    if (live == 0) continue;
    // Parts a node's box may touch: its box against the part's mesh-frame bounds, then its
    // bounds in the gripper frame (conservative) against the part.
    auto overlapping = [&](const Box3& box, uint32_t mask) {
      uint32_t near = 0;
      for (int k = 0; k < n_parts; ++k) {
        if ((mask & (1u << k)) && (box.min.array() <= mesh_hi[k].array()).all() &&
            (box.max.array() >= mesh_lo[k].array()).all()) {
          near |= 1u << k;
        }
      }
      if (near == 0) return near;
      const Eigen::Vector3d c = A * ((box.min + box.max) * 0.5f).cast<double>() + t;
      const Eigen::Vector3d e = A_abs * ((box.max - box.min) * 0.5f).cast<double>();
      const Eigen::Vector3d lo = c - e, hi = c + e;
      uint32_t out = 0;
      for (int k = 0; k < n_parts; ++k) {
        if (!(near & (1u << k))) continue;
        if ((lo.array() <= part_hi[k].array()).all() && (hi.array() >= part_lo[k].array()).all()) {
          out |= 1u << k;
        }
      }
      return out;
    };
    const Tree& tree = *inst.tree;
    if (tree.nodes.empty()) continue;
    std::array<std::pair<int, uint32_t>, kStackDepth> stack;
    int top = 0;
    const uint32_t root_mask = overlapping(tree.nodes[0].box, all & live);
    if (root_mask) stack[top++] = {0, root_mask};
    while (top > 0) {
      const auto [index, mask] = stack[--top];
      const Tree::Node& node = tree.nodes[index];
      if (node.count == 0) {
        for (int child = node.first; child <= node.first + 1; ++child) {
          const uint32_t m = overlapping(tree.nodes[child].box, mask);
          if (m && top < kStackDepth) stack[top++] = {child, m};
        }
        continue;
      }
      for (int i = node.first; i < node.first + node.count; ++i) {
        if (triangle_meets(tree, i, A, t, mask)) {
          if (hint != nullptr) *hint = {static_cast<int>(n), i};
          return true;
        }
      }
    }
  }
  return false;
}

}  // namespace bingrasp
