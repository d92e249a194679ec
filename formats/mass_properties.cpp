#include "formats/mass_properties.h"

extern "C" {
#include <libqhull_r/qhull_ra.h>
}

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <unordered_map>
#include <unordered_set>

namespace bingrasp {

namespace {

// Integrals of 1, x, y, z, x^2, y^2, z^2, xy, yz, zx over the solid bounded by the
// triangles (Eberly, "Polyhedral Mass Properties (Revisited)"), about `origin`.
struct Integrals {
  double v[10] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
};

inline void Subexpressions(double w0, double w1, double w2, double* f1, double* f2, double* f3,
                           double* g0, double* g1, double* g2) {
  const double temp0 = w0 + w1;
  *f1 = temp0 + w2;
  const double temp1 = w0 * w0;
  const double temp2 = temp1 + w1 * temp0;
  *f2 = temp2 + w2 * *f1;
  *f3 = w0 * temp1 + w1 * temp2 + w2 * *f2;
  *g0 = *f2 + w0 * (*f1 + w0);
  *g1 = *f2 + w1 * (*f1 + w1);
  *g2 = *f2 + w2 * (*f1 + w2);
}

// Over the triangles listed in `subset` (all when null).
Integrals Integrate(const TriangleMesh& mesh, const Eigen::Vector3d& origin,
                    const std::vector<int>* subset = nullptr) {
  Integrals in;
  const size_t n = subset ? subset->size() : mesh.triangles.size();
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector3i& t = mesh.triangles[subset ? (*subset)[i] : i];
    const Eigen::Vector3d p0 = mesh.positions_m[t[0]].cast<double>() - origin;
    const Eigen::Vector3d p1 = mesh.positions_m[t[1]].cast<double>() - origin;
    const Eigen::Vector3d p2 = mesh.positions_m[t[2]].cast<double>() - origin;
    const Eigen::Vector3d d = (p1 - p0).cross(p2 - p0);
    double f1x, f2x, f3x, g0x, g1x, g2x, f1y, f2y, f3y, g0y, g1y, g2y, f1z, f2z, f3z, g0z, g1z, g2z;
    Subexpressions(p0.x(), p1.x(), p2.x(), &f1x, &f2x, &f3x, &g0x, &g1x, &g2x);
    Subexpressions(p0.y(), p1.y(), p2.y(), &f1y, &f2y, &f3y, &g0y, &g1y, &g2y);
    Subexpressions(p0.z(), p1.z(), p2.z(), &f1z, &f2z, &f3z, &g0z, &g1z, &g2z);
    in.v[0] += d.x() * f1x;
    in.v[1] += d.x() * f2x;
    in.v[2] += d.y() * f2y;
    in.v[3] += d.z() * f2z;
    in.v[4] += d.x() * f3x;
    in.v[5] += d.y() * f3y;
    in.v[6] += d.z() * f3z;
    in.v[7] += d.x() * (p0.y() * g0x + p1.y() * g1x + p2.y() * g2x);
    in.v[8] += d.y() * (p0.z() * g0y + p1.z() * g1y + p2.z() * g2y);
    in.v[9] += d.z() * (p0.x() * g0z + p1.x() * g1z + p2.x() * g2z);
  }
  const double mult[10] = {1.0 / 6,  1.0 / 24, 1.0 / 24,  1.0 / 24,  1.0 / 60,
                           1.0 / 60, 1.0 / 60, 1.0 / 120, 1.0 / 120, 1.0 / 120};
  for (int i = 0; i < 10; ++i) in.v[i] *= mult[i];
  return in;
}

MassProperties FromIntegrals(const Integrals& in, const Eigen::Vector3d& origin) {
  MassProperties mp;
  const double vol = in.v[0];
  mp.volume_m3 = vol;
  if (!(std::abs(vol) > 0)) return mp;
  const Eigen::Vector3d c(in.v[1] / vol, in.v[2] / vol, in.v[3] / vol);
  Eigen::Matrix3d I;
  I(0, 0) = in.v[5] + in.v[6] - vol * (c.y() * c.y() + c.z() * c.z());
  I(1, 1) = in.v[4] + in.v[6] - vol * (c.z() * c.z() + c.x() * c.x());
  I(2, 2) = in.v[4] + in.v[5] - vol * (c.x() * c.x() + c.y() * c.y());
  I(0, 1) = I(1, 0) = -(in.v[7] - vol * c.x() * c.y());
  I(1, 2) = I(2, 1) = -(in.v[8] - vol * c.y() * c.z());
  I(0, 2) = I(2, 0) = -(in.v[9] - vol * c.z() * c.x());
  mp.com_in_object = c + origin;
  mp.inertia_per_density_at_com = I;
  return mp;
}

// Vertex index -> index of its exact position (-0 and +0 count as one), so that faces split
// at seams still share edges.
std::vector<int> WeldByPosition(const TriangleMesh& mesh) {
  struct PosHash {
    size_t operator()(const Eigen::Vector3f& p) const {
      uint64_t h = 0xCBF29CE484222325ULL;
      const unsigned char* b = reinterpret_cast<const unsigned char*>(p.data());
      for (int i = 0; i < 12; ++i) h = (h ^ b[i]) * 0x100000001B3ULL;
      return static_cast<size_t>(h);
    }
  };
  std::unordered_map<Eigen::Vector3f, int, PosHash> ids;
  std::vector<int> weld(mesh.positions_m.size());
  for (size_t i = 0; i < mesh.positions_m.size(); ++i) {
    Eigen::Vector3f p = mesh.positions_m[i];
    for (int k = 0; k < 3; ++k) {
      if (p[k] == 0.0f) p[k] = 0.0f;
    }
    weld[i] = ids.emplace(p, static_cast<int>(ids.size())).first->second;
  }
  return weld;
}

// True when every edge is used as often in one direction as in the other (by welded
// positions): the surface then bounds a solid and the divergence theorem is exact, even
// with non-manifold edges. Small slivers left by dropped zero-area triangles are tolerated
// when the surface's total area vector still vanishes.
bool IsClosedOriented(const TriangleMesh& mesh) {
  const std::vector<int> weld = WeldByPosition(mesh);
  std::unordered_map<uint64_t, int> balance;  // +1 for a->b with a<b, -1 for b->a
  balance.reserve(mesh.triangles.size() * 2);
  for (const auto& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      uint32_t a = weld[t[k]], b = weld[t[(k + 1) % 3]];
      if (a == b) continue;
      int sign = 1;
      if (a > b) {
        std::swap(a, b);
        sign = -1;
      }
      balance[(static_cast<uint64_t>(a) << 32) | b] += sign;
    }
  }
  size_t unbalanced = 0;
  for (const auto& [k, v] : balance) unbalanced += v != 0;
  if (unbalanced == 0) return true;
  if (unbalanced > std::max<size_t>(8, balance.size() / 1000)) return false;
  Eigen::Vector3d area_vector = Eigen::Vector3d::Zero();
  double area = 0;
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d a = mesh.positions_m[t[0]].cast<double>();
    const Eigen::Vector3d n = (mesh.positions_m[t[1]].cast<double>() - a)
                                  .cross(mesh.positions_m[t[2]].cast<double>() - a);
    area_vector += n;
    area += n.norm();
  }
  return area_vector.norm() <= 1e-6 * area;
}

// The triangles of each connected body (by welded positions), largest first.
std::vector<std::vector<int>> Bodies(const TriangleMesh& mesh) {
  const std::vector<int> weld = WeldByPosition(mesh);
  // Welded ids are handed out in order: their count is the largest plus one.
  std::vector<int> parent(weld.empty() ? 0 : *std::max_element(weld.begin(), weld.end()) + 1);
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  };
  for (const auto& t : mesh.triangles) {
    const int a = find(weld[t[0]]);
    parent[find(weld[t[1]])] = a;
    parent[find(weld[t[2]])] = a;
  }
  std::unordered_map<int, std::vector<int>> by_root;
  for (size_t f = 0; f < mesh.triangles.size(); ++f)
    by_root[find(weld[mesh.triangles[f][0]])].push_back(static_cast<int>(f));
  std::vector<std::vector<int>> bodies;
  for (auto& [root, tris] : by_root) bodies.push_back(std::move(tris));
  std::sort(bodies.begin(), bodies.end(), [](const auto& a, const auto& b) {
    return a.size() != b.size() ? a.size() > b.size() : a.front() < b.front();
  });
  return bodies;
}

// True when `p` lies inside the closed surface made of `tris` (ray parity along a direction
// no axis-aligned face contains).
bool Inside(const TriangleMesh& mesh, const std::vector<int>& tris, const Eigen::Vector3d& p) {
  const Eigen::Vector3d dir = Eigen::Vector3d(0.5773, 0.5779, 0.5768).normalized();
  int crossings = 0;
  for (int f : tris) {
    const Eigen::Vector3d a = mesh.positions_m[mesh.triangles[f][0]].cast<double>();
    const Eigen::Vector3d e1 = mesh.positions_m[mesh.triangles[f][1]].cast<double>() - a;
    const Eigen::Vector3d e2 = mesh.positions_m[mesh.triangles[f][2]].cast<double>() - a;
    const Eigen::Vector3d h = dir.cross(e2);
    const double det = e1.dot(h);
    if (std::abs(det) < 1e-30) continue;
    const Eigen::Vector3d s = p - a;
    const double u = s.dot(h) / det;
    if (u < 0 || u > 1) continue;
    const Eigen::Vector3d q = s.cross(e1);
    const double v = dir.dot(q) / det;
    if (v < 0 || u + v > 1) continue;
    if (e2.dot(q) / det > 0) ++crossings;
  }
  return crossings % 2 == 1;
}

// Integrals of a closed surface of several bodies: each body oriented outwards, then counted
// negative when it lies inside an odd number of others (a cavity), positive otherwise. A
// file with one body wound inwards thus still gets the sum of its bodies, not their difference.
Integrals IntegrateBodies(const TriangleMesh& mesh, const Eigen::Vector3d& origin,
                          int* reoriented) {
  const auto bodies = Bodies(mesh);
  *reoriented = 0;
  if (bodies.size() <= 1) return Integrate(mesh, origin);
  std::vector<Eigen::AlignedBox3d> boxes(bodies.size());
  std::vector<Integrals> parts(bodies.size());
  for (size_t b = 0; b < bodies.size(); ++b) {
    for (int f : bodies[b]) {
      for (int k = 0; k < 3; ++k)
        boxes[b].extend(mesh.positions_m[mesh.triangles[f][k]].cast<double>());
    }
    parts[b] = Integrate(mesh, origin, &bodies[b]);
    if (parts[b].v[0] < 0) {
      for (double& v : parts[b].v) v = -v;
      ++*reoriented;
    }
  }
  Integrals total;
  for (size_t b = 0; b < bodies.size(); ++b) {
    const Eigen::Vector3d probe = mesh.positions_m[mesh.triangles[bodies[b][0]][0]].cast<double>();
    int depth = 0;
    for (size_t o = 0; o < bodies.size(); ++o) {
      if (o != b && boxes[o].contains(boxes[b]) && Inside(mesh, bodies[o], probe)) ++depth;
    }
    const double sign = depth % 2 ? -1.0 : 1.0;
    for (int i = 0; i < 10; ++i) total.v[i] += sign * parts[b].v[i];
  }
  return total;
}

}  // namespace

namespace {

MassProperties SolidProperties(const TriangleMesh& mesh, std::string* warning) {
  auto warn = [&](const std::string& w) {
    if (warning) *warning += (warning->empty() ? "" : "; ") + w;
  };
  if (mesh.triangles.empty()) {
    warn("mesh has no triangles: no mass properties");
    return MassProperties();
  }
  Eigen::Vector3d origin = 0.5 * (mesh.bbox_min_m() + mesh.bbox_max_m()).cast<double>();
  if (IsClosedOriented(mesh)) {
    int reoriented = 0;
    Integrals in = IntegrateBodies(mesh, origin, &reoriented);
    if (reoriented > 0 && in.v[0] > 0) {
      warn(std::to_string(reoriented) +
           " closed body(ies) wound inwards (normals point in); each was reoriented");
    }
    if (in.v[0] < 0) {
      // A closed surface wound inwards: the same solid, with every integral negated.
      for (double& v : in.v) v = -v;
      warn("triangles are wound inwards (normals point in); used the reversed orientation");
    }
    if (in.v[0] > 0) return FromIntegrals(in, origin);
  }
  warn("surface is not closed: mass properties are those of its convex hull");
  const TriangleMesh hull = ConvexHullMesh(mesh.positions_m);
  MassProperties mp;
  if (!hull.triangles.empty()) mp = FromIntegrals(Integrate(hull, origin), origin);
  mp.from_convex_hull = true;
  if (!(mp.volume_m3 > 0)) {
    mp = MassProperties();
    mp.from_convex_hull = true;
    warn("the convex hull is flat: the mesh encloses no volume");
  }
  return mp;
}

}  // namespace

MassProperties ComputeMassProperties(const TriangleMesh& mesh, std::string* warning) {
  MassProperties mp = SolidProperties(mesh, warning);
  double twice_area = 0.0;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3d a = mesh.positions_m[t[0]].cast<double>();
    twice_area += (mesh.positions_m[t[1]].cast<double>() - a)
                      .cross(mesh.positions_m[t[2]].cast<double>() - a)
                      .norm();
  }
  mp.surface_area_m2 = twice_area / 2;
  return mp;
}

// qhull's hull (exact in double precision; Qt: triangulated facets), wound outwards.
// Empty when the points span no volume (qhull refuses a flat initial simplex).
TriangleMesh ConvexHullMesh(const std::vector<Eigen::Vector3f>& points) {
  TriangleMesh out;
  out.materials.emplace_back();
  out.materials.back().name = "hull";
  if (points.size() < 4) return out;
  std::vector<coordT> coords;
  coords.reserve(3 * points.size());
  for (const auto& p : points) coords.insert(coords.end(), {p.x(), p.y(), p.z()});
  qhT qh_storage;
  qhT* qh = &qh_storage;
  std::FILE* quiet = std::fopen("/dev/null", "w");  // qhull reports a flat input on errfile
  qh_zero(qh, quiet);
  char options[] = "qhull Qt";
  const int rc = qh_new_qhull(qh, 3, static_cast<int>(points.size()), coords.data(), False, options,
                              nullptr, quiet);
  if (rc == 0) {
    std::unordered_map<int, int> index_of;  // input point -> hull vertex
    facetT* facet;
    FORALLfacets {
      Eigen::Vector3i t;
      int k = 0;
      vertexT *vertex, **vertexp;
      FOREACHvertex_(facet->vertices) {
        if (k == 3) break;
        const int id = qh_pointid(qh, vertex->point);
        const auto [it, added] = index_of.emplace(id, static_cast<int>(out.positions_m.size()));
        if (added) out.positions_m.push_back(points[id]);
        t[k++] = it->second;
      }
      if (k != 3) continue;
      const Eigen::Vector3d a = out.positions_m[t[0]].cast<double>();
      const Eigen::Vector3d n = (out.positions_m[t[1]].cast<double>() - a)
                                    .cross(out.positions_m[t[2]].cast<double>() - a);
      if (n.dot(Eigen::Vector3d(facet->normal[0], facet->normal[1], facet->normal[2])) < 0)
        std::swap(t[1], t[2]);
      out.triangles.push_back(t);
    }
  }
  qh_freeqhull(qh, !qh_ALL);
  int curlong = 0, totlong = 0;
  qh_memfreeshort(qh, &curlong, &totlong);
  if (quiet) std::fclose(quiet);
  out.triangle_material.assign(out.triangles.size(), 0);
  out.normals.assign(out.positions_m.size(), Eigen::Vector3f::Zero());
  for (const auto& t : out.triangles) {
    const Eigen::Vector3f& a = out.positions_m[t[0]];
    const Eigen::Vector3f n = (out.positions_m[t[1]] - a).cross(out.positions_m[t[2]] - a);
    for (int k = 0; k < 3; ++k) out.normals[t[k]] += n;
  }
  for (auto& n : out.normals)
    n = n.norm() > 0 ? Eigen::Vector3f(n.normalized()) : Eigen::Vector3f::UnitZ();
  return out;
}

}  // namespace bingrasp
