// Collision models of assets: convex hulls, HACD decompositions and their disk cache.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wdeprecated-copy"
#include <HACD/hacdHACD.h>
#pragma GCC diagnostic pop
#include <LinearMath/btConvexHull.h>
#include <LinearMath/btConvexHullComputer.h>
#include <unistd.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <atomic>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <thread>
#include <unordered_map>

#include "formats/cli.h"
#include "formats/error.h"
#include "formats/random.h"
#include "gen/physics.h"
#include "geometry/surface_query.h"

namespace bingrasp {
namespace {

namespace fs = std::filesystem;
using Points = std::vector<Eigen::Vector3f>;

// Hull of `points` (btConvexHullComputer: exact, robust). `shrink_m` > 0 moves every face
// inwards (clamped to a quarter of the hull's inner radius so thin parts keep a body).
bool ComputeHull(const Points& points, double shrink_m, btConvexHullComputer* hull) {
  if (points.size() < 4) return false;
  hull->compute(points[0].data(), static_cast<int>(sizeof(Eigen::Vector3f)),
                static_cast<int>(points.size()), static_cast<btScalar>(shrink_m), 0.25f);
  return hull->vertices.size() >= 4;
}

// The hull's faces fanned into triangles (vertex indices of hull.vertices).
std::vector<Eigen::Vector3i> HullTriangles(const btConvexHullComputer& hull) {
  std::vector<Eigen::Vector3i> triangles;
  for (int f = 0; f < hull.faces.size(); ++f) {
    const btConvexHullComputer::Edge* first = &hull.edges[hull.faces[f]];
    const int a = first->getSourceVertex();
    for (const btConvexHullComputer::Edge* e = first->getNextEdgeOfFace();
         e->getTargetVertex() != a; e = e->getNextEdgeOfFace()) {
      triangles.emplace_back(a, e->getSourceVertex(), e->getTargetVertex());
    }
  }
  return triangles;
}

// How far the hull's surface stands off the mesh: the largest distance from points on the
// hull's faces (a barycentric grid on each triangle) to the mesh surface. About 0 for a
// convex object; the depth of the largest cavity the hull bridges otherwise.
// `outside_only`: points inside the object do not count (a part's faces inside the object
// border other parts, not air).
double HullGapM(const btConvexHullComputer& hull, const SurfaceQuery& surface,
                bool outside_only = false) {
  double gap = 0.0;
  for (const Eigen::Vector3i& t : HullTriangles(hull)) {
    const btVector3& a = hull.vertices[t[0]];
    const btVector3& b = hull.vertices[t[1]];
    const btVector3& c = hull.vertices[t[2]];
    constexpr int kSteps = 4;
    for (int i = 1; i < kSteps; ++i) {
      for (int j = 1; i + j < kSteps; ++j) {
        const btVector3 p = a + (b - a) * (static_cast<float>(i) / kSteps) +
                            (c - a) * (static_cast<float>(j) / kSteps);
        const Eigen::Vector3f q(p.x(), p.y(), p.z());
        if (outside_only && surface.Inside(q)) continue;
        const float d = surface.Distance(q, 1.0f);
        if (std::isfinite(d)) gap = std::max<double>(gap, d);
      }
    }
  }
  return gap;
}

double HullVolume(const btConvexHullComputer& hull) {
  double volume = 0.0;
  for (const Eigen::Vector3i& t : HullTriangles(hull)) {
    volume += hull.vertices[t[0]].dot(hull.vertices[t[1]].cross(hull.vertices[t[2]])) / 6.0;
  }
  return std::abs(volume);
}

Points HullVertices(const btConvexHullComputer& hull) {
  Points out;
  out.reserve(hull.vertices.size());
  for (int i = 0; i < hull.vertices.size(); ++i) {
    out.emplace_back(hull.vertices[i].x(), hull.vertices[i].y(), hull.vertices[i].z());
  }
  return out;
}

// At most `max_vertices` hull vertices of `points` (Bullet's HullLibrary keeps the extreme
// ones first, so the reduced hull is inscribed in the full one).
Points ReduceHull(const Points& points, int max_vertices) {
  if (static_cast<int>(points.size()) <= max_vertices) return points;
  std::vector<btVector3> in;
  in.reserve(points.size());
  for (const auto& p : points) in.emplace_back(p.x(), p.y(), p.z());
  HullDesc desc(QF_TRIANGLES, static_cast<unsigned>(in.size()), in.data(), sizeof(btVector3));
  desc.mMaxVertices = static_cast<unsigned>(max_vertices);
  desc.mMaxFaces = 4096;
  HullLibrary library;
  HullResult result;
  Points out;
  if (library.CreateConvexHull(desc, result) == QE_OK) {
    for (unsigned i = 0; i < result.mNumOutputVertices; ++i) {
      const btVector3& v = result.m_OutputVertices[i];
      out.emplace_back(v.x(), v.y(), v.z());
    }
  }
  library.ReleaseResult(result);
  if (out.size() < 4) {  // degenerate: keep an evenly spread subset
    out.clear();
    for (int i = 0; i < max_vertices; ++i) out.push_back(points[i * points.size() / max_vertices]);
  }
  return out;
}

// The distance (metres) by which the farthest of `points` lies outside the proxy Bullet
// simulates for `parts`: each part's hull grown by `margin_m`. Exact: distance to each hull
// surface, inside test, minus the margin.
double OutsideHullsM(const std::vector<Points>& parts, const std::vector<double>& margins_m,
                     const Points& points) {
  std::vector<std::unique_ptr<SurfaceQuery>> hulls;
  std::vector<double> hull_margins_m;
  for (size_t p = 0; p < parts.size(); ++p) {
    btConvexHullComputer hull;
    if (!ComputeHull(parts[p], 0.0, &hull)) continue;
    hull_margins_m.push_back(margins_m[p]);
    TriangleMesh hull_mesh;
    hull_mesh.positions_m = HullVertices(hull);
    hull_mesh.triangles = HullTriangles(hull);
    hulls.push_back(std::make_unique<SurfaceQuery>(hull_mesh));
  }
  double worst = 0.0;
  for (const auto& v : points) {
    double best = 1e30;
    for (size_t h = 0; h < hulls.size(); ++h) {
      if (hulls[h]->Inside(v)) {
        best = 0;
        break;
      }
      best = std::min<double>(best, hulls[h]->Distance(v, 1.0f) - hull_margins_m[h]);
    }
    worst = std::max(worst, best);
  }
  return worst;
}

// A convex part as Bullet simulates it: hull vertices shrunk by the margin it adds back.
struct Part {
  Points vertices;
  double margin_m = 0.0;
};

// A hull part for simulation. Its margin is collision_margin_m, or a half or a quarter of it
// where the margin would round the hull's sharp edges (a right angle loses 0.41x the margin,
// a thin wedge several times it) off by more than hull_tolerance_m. Its vertex count is the
// fewest (32, 64, ... up to hull_max_vertices) that leave no point of `points` more than
// hull_tolerance_m outside the simulated surface, or no more than 1.25x what the rounding
// alone leaves. The farthest point of a set from a convex body is a vertex of the set's
// hull, so only those vertices are measured.
Part MakePart(const Points& points, const PhysicsOptions& options) {
  btConvexHullComputer hull;
  if (!ComputeHull(points, 0.0, &hull)) return {};
  const Points hull_vertices = HullVertices(hull);
  // The hull shrunk by a margin, and what the margin's rounding alone leaves outside.
  auto shrink = [&](double margin_m, double* rounding_m) {
    btConvexHullComputer shrunk;
    Points out =
        ComputeHull(hull_vertices, margin_m, &shrunk) ? HullVertices(shrunk) : hull_vertices;
    *rounding_m = OutsideHullsM({out}, {margin_m}, hull_vertices);
    return out;
  };
  const double tolerance_m = options.hull_tolerance_m;
  double margin_m = options.collision_margin_m;
  double rounding_m = 0.0;
  Points shrunk = shrink(margin_m, &rounding_m);
  for (int halvings = 0; halvings < 2 && rounding_m > tolerance_m; ++halvings) {
    double thinner_rounding_m = 0.0;
    Points thinner = shrink(0.5 * margin_m, &thinner_rounding_m);
    if (thinner_rounding_m >= rounding_m) break;
    margin_m *= 0.5;
    shrunk = std::move(thinner);
    rounding_m = thinner_rounding_m;
  }
  // Reductions of the shrunk hull are inscribed in it: n vertices at most.
  const double enough_m = std::max(tolerance_m, 1.25 * rounding_m);
  const int cap = options.hull_max_vertices;
  for (int n = std::min(32, cap);; n = std::min(2 * n, cap)) {
    Part part{ReduceHull(shrunk, n), margin_m};
    if (n >= cap || static_cast<int>(shrunk.size()) <= n ||
        OutsideHullsM({part.vertices}, {margin_m}, hull_vertices) <= enough_m) {
      return part;
    }
  }
}

struct IndexedMesh {
  Points positions;
  std::vector<std::array<int, 3>> triangles;
  std::vector<int> vertex_of_input;  // input mesh vertex -> merged vertex
};

// Merges vertices that share a grid cell of size `cell_m` (0: exact duplicates only) and drops
// the triangles that collapse; the cheap simplification that keeps HACD's run time in check.
IndexedMesh ClusterVertices(const TriangleMesh& mesh, double cell_m) {
  struct KeyHash {
    size_t operator()(const std::array<int64_t, 3>& k) const {
      return static_cast<size_t>(k[0] * 73856093LL ^ k[1] * 19349663LL ^ k[2] * 83492791LL);
    }
  };
  std::unordered_map<std::array<int64_t, 3>, int, KeyHash> cell_index;
  std::vector<Eigen::Vector3d> sums;
  std::vector<int> counts;
  std::vector<int> remap(mesh.positions_m.size());
  for (size_t i = 0; i < mesh.positions_m.size(); ++i) {
    const Eigen::Vector3f& p = mesh.positions_m[i];
    std::array<int64_t, 3> key;
    for (int a = 0; a < 3; ++a) {
      if (cell_m > 0) {
        key[a] = static_cast<int64_t>(std::floor(p[a] / cell_m));
      } else {
        float v = p[a];
        uint32_t bits;
        std::memcpy(&bits, &v, sizeof(bits));
        key[a] = bits;
      }
    }
    auto [it, inserted] = cell_index.emplace(key, static_cast<int>(sums.size()));
    if (inserted) {
      sums.emplace_back(Eigen::Vector3d::Zero());
      counts.push_back(0);
    }
    sums[it->second] += p.cast<double>();
    counts[it->second] += 1;
    remap[i] = it->second;
  }
  IndexedMesh out;
  out.vertex_of_input = remap;
  out.positions.resize(sums.size());
  for (size_t i = 0; i < sums.size(); ++i) out.positions[i] = (sums[i] / counts[i]).cast<float>();
  std::set<std::array<int, 3>> seen;
  for (const auto& t : mesh.triangles) {
    std::array<int, 3> tri = {remap[t[0]], remap[t[1]], remap[t[2]]};
    if (tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2]) continue;
    std::array<int, 3> sorted = tri;
    std::sort(sorted.begin(), sorted.end());
    if (!seen.insert(sorted).second) continue;
    out.triangles.push_back(tri);
  }
  return out;
}

IndexedMesh SimplifyForDecomposition(const TriangleMesh& mesh, int max_triangles) {
  IndexedMesh welded = ClusterVertices(mesh, 0.0);
  if (static_cast<int>(welded.triangles.size()) <= max_triangles) return welded;
  Eigen::Vector3f extent = mesh.bbox_max_m() - mesh.bbox_min_m();
  double size_m = extent.maxCoeff();
  // Triangles grow about with the square of the grid resolution: shrink it until it fits.
  for (double cells = 128; cells >= 8; cells /= 1.25) {
    IndexedMesh simplified = ClusterVertices(mesh, size_m / cells);
    if (static_cast<int>(simplified.triangles.size()) <= max_triangles) return simplified;
  }
  return ClusterVertices(mesh, size_m / 8);
}

// How much air the hull of `points` fills: the largest distance from a point of its surface
// outside the mesh to the mesh (0: none).
double AirGapM(const Points& points, const SurfaceQuery& surface) {
  btConvexHullComputer hull;
  return ComputeHull(points, 0.0, &hull) ? HullGapM(hull, surface, /*outside_only=*/true) : 0.0;
}

// Cuts the parts that fill concave_min_gap_m or more of air, the worst first, until none
// does or there are decomposition_cavity_parts parts. HACD's parts are hulls of surface
// patches, and a patch that is convex on its own, like a cup's outer wall, has the whole cup
// as its hull: what lands in the cup's mouth rests on it. A cut halves a part's points along
// their widest principal axis; points within `overlap_m` of the cut go to both halves, so
// that their hulls overlap instead of leaving a crack.
void CutPartsFillingCavities(const SurfaceQuery& surface, const PhysicsOptions& options,
                             double overlap_m, std::vector<Points>* parts) {
  if (static_cast<int>(parts->size()) >= options.decomposition_cavity_parts) return;
  std::vector<double> gap(parts->size());
  for (size_t k = 0; k < parts->size(); ++k) gap[k] = AirGapM((*parts)[k], surface);
  while (!gap.empty() && static_cast<int>(parts->size()) < options.decomposition_cavity_parts) {
    const size_t worst = std::max_element(gap.begin(), gap.end()) - gap.begin();
    if (gap[worst] < options.concave_min_gap_m) return;
    const Points& points = (*parts)[worst];
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const Eigen::Vector3f& p : points) mean += p.cast<double>();
    mean /= static_cast<double>(points.size());
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (const Eigen::Vector3f& p : points) {
      const Eigen::Vector3d d = p.cast<double>() - mean;
      cov += d * d.transpose();
    }
    // The eigenvector of the largest eigenvalue (Eigen sorts them increasing).
    const Eigen::Matrix3d axes = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov).eigenvectors();
    const Eigen::Vector3d axis = axes.col(2);
    Points low, high;
    for (const Eigen::Vector3f& p : points) {
      const double along = (p.cast<double>() - mean).dot(axis);
      if (along <= overlap_m) low.push_back(p);
      if (along >= -overlap_m) high.push_back(p);
    }
    if (low.size() < 4 || high.size() < 4 || low.size() == points.size() ||
        high.size() == points.size()) {
      gap[worst] = 0.0;  // cannot be cut: keep it whole
      continue;
    }
    gap[worst] = AirGapM(low, surface);
    gap.push_back(AirGapM(high, surface));
    (*parts)[worst] = std::move(low);
    parts->push_back(std::move(high));
  }
}

std::vector<Part> Decompose(const TriangleMesh& mesh, const SurfaceQuery& surface,
                            const PhysicsOptions& options) {
  IndexedMesh simple = SimplifyForDecomposition(mesh, options.decomposition_max_triangles);
  std::vector<HACD::Vec3<HACD::Real>> points;
  points.reserve(simple.positions.size());
  for (const auto& p : simple.positions) points.emplace_back(p.x(), p.y(), p.z());
  std::vector<HACD::Vec3<long>> triangles;
  triangles.reserve(simple.triangles.size());
  for (const auto& t : simple.triangles) triangles.emplace_back(t[0], t[1], t[2]);
  HACD::HACD hacd;
  hacd.SetPoints(points.data());
  hacd.SetNPoints(points.size());
  hacd.SetTriangles(triangles.data());
  hacd.SetNTriangles(triangles.size());
  hacd.SetCompacityWeight(0.1);
  hacd.SetVolumeWeight(0.0);
  hacd.SetNClusters(static_cast<size_t>(options.decomposition_max_parts));
  hacd.SetNVerticesPerCH(static_cast<size_t>(std::min(options.hull_max_vertices, 64)));
  // Merging is driven by the cluster count alone: no concavity stop, so a decomposition has
  // exactly decomposition_max_parts parts unless the surface has fewer patches.
  hacd.SetConcavity(1e12);
  hacd.SetAddExtraDistPoints(false);
  hacd.SetAddNeighboursDistPoints(false);
  hacd.SetAddFacesPoints(false);
  std::vector<Part> parts;
  if (!hacd.Compute()) return parts;
  // Each part is the hull of the *input* vertices whose merged vertex lies on one of the
  // part's triangles: hulls of the simplified mesh lie up to a grid cell inside the surface
  // that is rendered, and a pile resting on them sinks into each other's render meshes.
  const size_t num_clusters = hacd.GetNClusters();
  const long* partition = hacd.GetPartition();
  std::vector<std::vector<int>> clusters_of_vertex(simple.positions.size());
  for (size_t t = 0; t < simple.triangles.size(); ++t) {
    const long c = partition[t];
    if (c < 0 || static_cast<size_t>(c) >= num_clusters) continue;
    for (int v : simple.triangles[t]) {
      auto& list = clusters_of_vertex[v];
      if (std::find(list.begin(), list.end(), c) == list.end()) list.push_back(static_cast<int>(c));
    }
  }
  // HACD's clusters are surface patches, and the hull of a patch on a rounded side is a thin
  // lens: parts like that leave the object hollow, and a neighbour's part slips inside (on
  // YCB scans, render meshes 10 mm into each other while Bullet saw no part deeper than
  // 2 mm in another). Each patch vertex also brings the point where a ray from it straight
  // into the mesh leaves it again: the part reaches through the object's thickness (a mug's
  // wall part still ends at the inner wall, its cavity stays open).
  const float reach = (mesh.bbox_max_m() - mesh.bbox_min_m()).norm();
  const float eps = 1e-5f * (1.0f + reach);
  std::vector<std::optional<Eigen::Vector3f>> through(mesh.positions_m.size());
  for (size_t i = 0; i < mesh.positions_m.size(); ++i) {
    const Eigen::Vector3f n = mesh.normals[i];
    if (!(n.squaredNorm() > 0.5f)) continue;
    const Eigen::Vector3f start = mesh.positions_m[i];
    const float t = surface.FirstHit(start, -n, eps, reach);
    // Only through the object itself: an inward normal would send the ray across a gap.
    if (std::isfinite(t) && surface.Inside(start - 0.5f * t * n)) through[i] = start - t * n;
  }
  std::vector<Points> members(num_clusters);
  for (size_t i = 0; i < mesh.positions_m.size(); ++i) {
    for (int c : clusters_of_vertex[simple.vertex_of_input[i]]) {
      members[c].push_back(mesh.positions_m[i]);
      if (through[i]) members[c].push_back(*through[i]);
    }
  }
  members.erase(std::remove_if(members.begin(), members.end(),
                               [](const Points& part) { return part.size() < 4; }),
                members.end());
  // Cut halves overlap by three margins: the margin's rounding at a half's cut edge lies
  // within the other half.
  CutPartsFillingCavities(surface, options, 3.0 * options.collision_margin_m, &members);
  for (const Points& part : members) {
    Part made = MakePart(part, options);
    if (made.vertices.size() >= 4) parts.push_back(std::move(made));
  }
  return parts;
}

// --- Disk cache ------------------------------------------------------------------------

// What a cache entry depends on besides the mesh (its sha256 names the entry).
std::string CacheParams(const Asset& asset, const PhysicsOptions& o, CollisionShape kind) {
  char text[384];
  if (kind == CollisionShape::kHull) {
    std::snprintf(text, sizeof(text),
                  "hull1 metres_per_unit=%.17g max_vertices=%d margin_m=%.17g "
                  "hull_tolerance_m=%.17g",
                  asset.spec.metres_per_unit, o.hull_max_vertices, o.collision_margin_m,
                  o.hull_tolerance_m);
  } else {
    std::snprintf(text, sizeof(text),
                  "hacd4 metres_per_unit=%.17g max_parts=%d cavity_parts=%d min_gap_m=%.17g "
                  "max_vertices=%d max_triangles=%d margin_m=%.17g hull_tolerance_m=%.17g",
                  asset.spec.metres_per_unit, o.decomposition_max_parts,
                  o.decomposition_cavity_parts, o.concave_min_gap_m, o.hull_max_vertices,
                  o.decomposition_max_triangles, o.collision_margin_m, o.hull_tolerance_m);
  }
  return text;
}

std::string CachePath(const std::string& dir, const Asset& asset, const std::string& params) {
  char hash[32];
  std::snprintf(hash, sizeof(hash), "%016" PRIx64, StableHash64(params));
  return (fs::path(dir) / (asset.sha256 + "-" + hash + ".hulls")).string();
}

constexpr const char* kCacheMagic = "bingrasp-collision-cache 2";

// Reads a cache entry; false if missing. A malformed entry sets *corrupt.
bool ReadCache(const std::string& path, const std::string& params, std::vector<Part>* parts,
               bool* corrupt) {
  std::ifstream in(path);
  if (!in) return false;
  *corrupt = true;
  std::string line;
  if (!std::getline(in, line) || line != kCacheMagic) return false;
  if (!std::getline(in, line) || line != "params " + params) return false;
  int num_parts = 0;
  if (!std::getline(in, line) || std::sscanf(line.c_str(), "parts %d", &num_parts) != 1 ||
      num_parts < 1 || num_parts > 10000) {
    return false;
  }
  parts->clear();
  for (int p = 0; p < num_parts; ++p) {
    int n = 0;
    Part part;
    if (!std::getline(in, line) ||
        std::sscanf(line.c_str(), "part %d %la", &n, &part.margin_m) != 2 || n < 4 || n > 100000 ||
        !(part.margin_m >= 0.0 && part.margin_m < 1.0)) {
      return false;
    }
    for (int i = 0; i < n; ++i) {
      if (!std::getline(in, line)) return false;
      char* end = nullptr;
      const char* s = line.c_str();
      Eigen::Vector3f v;
      for (int a = 0; a < 3; ++a) {
        v[a] = std::strtof(s, &end);
        if (end == s || !std::isfinite(v[a])) return false;
        s = end;
      }
      part.vertices.push_back(v);
    }
    parts->push_back(std::move(part));
  }
  if (!std::getline(in, line) || line != "end") return false;
  *corrupt = false;
  return true;
}

bool WriteCache(const std::string& path, const std::string& params,
                const std::vector<Part>& parts) {
  std::error_code ec;
  fs::create_directories(fs::path(path).parent_path(), ec);
  static std::atomic<uint64_t> counter{0};
  std::string tmp = path + ".tmp." + std::to_string(getpid()) + "." + std::to_string(counter++);
  {
    std::ofstream out(tmp);
    if (!out) return false;
    out << kCacheMagic << "\nparams " << params << "\nparts " << parts.size() << "\n";
    char buf[128];
    for (const auto& part : parts) {
      std::snprintf(buf, sizeof(buf), "part %zu %a\n", part.vertices.size(), part.margin_m);
      out << buf;
      for (const auto& v : part.vertices) {
        std::snprintf(buf, sizeof(buf), "%a %a %a\n", v.x(), v.y(), v.z());  // exact
        out << buf;
      }
    }
    out << "end\n";
    if (!out.flush()) {
      fs::remove(tmp, ec);
      return false;
    }
  }
  fs::rename(tmp, path, ec);
  if (ec) fs::remove(tmp, ec);
  return !ec;
}

// Body frame (COM, principal axes with det +1) and inertia per kilogram.
void SetBodyFrame(const Asset& asset, CollisionModel* model) {
  const MassProperties& mp = asset.mass_properties;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(mp.inertia_per_density_at_com);
  Eigen::Matrix3d axes = solver.eigenvectors();
  if (axes.determinant() < 0) axes.col(2) = -axes.col(2);
  Eigen::Vector3d moments = solver.eigenvalues() / std::max(mp.volume_m3, 1e-12);
  // Thin shells and sticks: keep every moment a sane fraction of the largest for stability.
  double floor_m2 = std::max(moments.maxCoeff(), 1e-12) * 0.02;
  model->principal_inertia_per_kg = moments.cwiseMax(floor_m2);
  model->object_from_body.setIdentity();
  model->object_from_body.topLeftCorner<3, 3>() = axes;
  model->object_from_body.topRightCorner<3, 1>() = mp.com_in_object;
}

void SetExtents(const PhysicsOptions& options, CollisionModel* model) {
  Eigen::Matrix3d axes = model->object_from_body.topLeftCorner<3, 3>();
  Eigen::Vector3d com = model->object_from_body.topRightCorner<3, 1>();
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e30), hi = -lo;
  double radius = 0.0;
  for (const auto& part : model->parts_in_object_m) {
    for (const auto& v : part) {
      Eigen::Vector3d p_in_body = axes.transpose() * (v.cast<double>() - com);
      lo = lo.cwiseMin(p_in_body);
      hi = hi.cwiseMax(p_in_body);
      radius = std::max(radius, p_in_body.norm());
    }
  }
  model->bounding_radius_m = radius;
  model->min_half_extent_m = 0.5 * (hi - lo).minCoeff();
  // Flat-sided: the proxy fills most of its principal box, and is no plate.
  Points all;
  for (const auto& part : model->parts_in_object_m) all.insert(all.end(), part.begin(), part.end());
  btConvexHullComputer hull;
  const double box_m3 = (hi - lo).prod();
  const double box_fill =
      ComputeHull(all, 0.0, &hull) && box_m3 > 0 ? std::min(1.0, HullVolume(hull) / box_m3) : 0.0;
  model->flat_sided =
      box_fill >= options.flat_sided_box_fill && (hi - lo).minCoeff() >= 0.1 * (hi - lo).maxCoeff();
}

}  // namespace

double MeshOutsideProxyM(const CollisionModel& model, const TriangleMesh& mesh) {
  return OutsideHullsM(model.parts_in_object_m, model.part_margin_m, mesh.positions_m);
}

CollisionLibrary CollisionLibrary::Build(const AssetLibrary& assets, const PhysicsOptions& options,
                                         int jobs, std::vector<std::string>* warnings) {
  CollisionLibrary library;
  library.models.resize(assets.assets.size());
  library.surfaces.resize(assets.assets.size());
  library.cache_dir = options.ResolvedCacheDir();
  std::mutex mutex;
  auto warn = [&](const std::string& text) {
    std::lock_guard<std::mutex> lock(mutex);
    if (warnings) warnings->push_back(text);
  };
  std::atomic<size_t> next{0};
  auto work = [&]() {
    for (size_t i = next++; i < assets.assets.size(); i = next++) {
      const Asset& asset = assets.assets[i];
      CollisionModel& model = library.models[i];
      auto surface = std::make_shared<const SurfaceQuery>(asset.mesh);
      SetBodyFrame(asset, &model);
      btConvexHullComputer full;
      double hull_volume = 0.0;
      if (ComputeHull(asset.mesh.positions_m, 0.0, &full)) hull_volume = HullVolume(full);
      model.volume_ratio = (asset.mass_properties.from_convex_hull || hull_volume <= 0.0)
                               ? 1.0
                               : std::min(1.0, asset.mass_properties.volume_m3 / hull_volume);
      CollisionShape kind = asset.spec.collision;
      if (kind == CollisionShape::kAuto) {
        // Concave, and with a cavity that can hold or hook something (large, or deep: a
        // hull over it would leave what rests in it floating): a bolt or a ring is concave
        // too, but as a hull it rests just as it would and settles far faster.
        const double missing_m3 = hull_volume - asset.mass_properties.volume_m3;
        kind = (model.volume_ratio < options.concave_volume_ratio &&
                (missing_m3 >= options.concave_min_missing_volume_m3 ||
                 HullGapM(full, *surface) >= options.concave_min_gap_m))
                   ? CollisionShape::kDecomposition
                   : CollisionShape::kHull;
      }
      model.kind = kind;
      // Hulls and decompositions both come from the cache when it has them.
      std::vector<Part> parts;
      auto cached = [&](CollisionShape shape, auto compute) {
        const std::string params = CacheParams(asset, options, shape);
        const std::string path = CachePath(library.cache_dir, asset, params);
        bool corrupt = false;
        if (ReadCache(path, params, &parts, &corrupt)) {
          model.from_cache = true;
          return;
        }
        if (corrupt) {
          warn("collision cache entry " + path + " of '" + asset.spec.name +
               "' is corrupt; recomputing it");
        }
        parts = compute();
        if (!parts.empty() && !WriteCache(path, params, parts)) {
          warn("cannot write the collision cache entry " + path);
        }
      };
      if (kind == CollisionShape::kDecomposition) {
        cached(kind, [&]() { return Decompose(asset.mesh, *surface, options); });
        if (parts.empty()) {
          warn("convex decomposition of '" + asset.spec.name + "' failed; using its convex hull");
          model.kind = CollisionShape::kHull;
        }
      }
      if (model.kind == CollisionShape::kHull) {
        cached(CollisionShape::kHull, [&]() {
          Part hull = MakePart(asset.mesh.positions_m, options);
          if (hull.vertices.size() < 4) {
            throw InputError("mesh " + asset.spec.mesh_abspath + " of '" + asset.spec.name +
                             "' is flat or degenerate: it has no convex hull with volume");
          }
          return std::vector<Part>{std::move(hull)};
        });
      }
      model.parts_in_object_m.clear();
      model.part_margin_m.clear();
      for (Part& part : parts) {
        model.parts_in_object_m.push_back(std::move(part.vertices));
        model.part_margin_m.push_back(part.margin_m);
      }
      SetExtents(options, &model);
      library.surfaces[i] = surface;
    }
  };
  int threads =
      std::max(1, std::min<int>(ResolveJobs(jobs), static_cast<int>(assets.assets.size())));
  std::vector<std::thread> pool;
  std::exception_ptr error;
  std::mutex error_mutex;
  for (int t = 0; t < threads; ++t) {
    pool.emplace_back([&]() {
      try {
        work();
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        next = assets.assets.size();
      }
    });
  }
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
  for (const auto& m : library.models) {
    if (m.kind == CollisionShape::kDecomposition) {
      if (m.from_cache) {
        library.num_from_cache++;
      } else {
        library.num_decomposed++;
      }
    }
  }
  return library;
}

}  // namespace bingrasp
