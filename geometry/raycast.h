// Ray queries against a scene of triangle meshes. Embree stays inside (pimpl), as in
// Open3D's RaycastingScene. Meshes are built once per asset and shared read-only;
// a RaycastScene instances them at object poses.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include "formats/mesh.h"

namespace bingrasp {

// Ids a hit reports: object instances carry their instance_id (object row + 1).
constexpr uint32_t kHitNone = 0;
constexpr uint32_t kHitBin = 0xFFFE;    // bin floor and walls
constexpr uint32_t kHitTable = 0xFFFF;  // table plane under the bin

struct Ray {
  Eigen::Vector3f origin = Eigen::Vector3f::Zero();  // world, metres
  Eigen::Vector3f dir = Eigen::Vector3f::UnitZ();    // world, unit length
  float tmin = 0.0f;                                 // metres along dir
  float tmax = std::numeric_limits<float>::infinity();
};

// a . b and m b for 3-vectors in plain floats, in Eigen's order of operations (x + (y + z)):
// the same bits as the Eigen expressions, without the partial SIMD copies those compile to
// in per-ray and per-pixel loops (they stall on store forwarding).
inline float Dot3(float ax, float ay, float az, float bx, float by, float bz) {
  return ax * bx + (ay * by + az * bz);
}
inline float Dot3(const Eigen::Vector3f& a, float bx, float by, float bz) {
  return Dot3(a.x(), a.y(), a.z(), bx, by, bz);
}
inline void Mul3(const Eigen::Matrix3f& m, float x, float y, float z, float out[3]) {
  for (int k = 0; k < 3; ++k) out[k] = Dot3(m(k, 0), m(k, 1), m(k, 2), x, y, z);
}

struct RayHit {
  float t = std::numeric_limits<float>::infinity();  // metres along the ray; inf = miss
  uint32_t id = kHitNone;
  uint32_t prim = 0;                                       // triangle index in its mesh
  Eigen::Vector2f barycentric = Eigen::Vector2f::Zero();   // Embree u, v
  Eigen::Vector3f normal_world = Eigen::Vector3f::Zero();  // unit geometric normal, world
  // The triangle was met from its back: its counter-clockwise normal (v1 - v0) x (v2 - v0)
  // pointed along the ray (normal_world is turned to face the ray either way).
  bool back_face = false;
  bool hit() const { return id != kHitNone; }
};

// Up to 16 rays of one direction and range from origins given coordinate by coordinate: a
// probe pattern (a suction cup's seal points), cast as one packet (RaycastScene::
// IntersectProbes).
struct ProbePacket {
  int count = 0;              // rays 0 .. count - 1, count <= 16
  float x[16], y[16], z[16];  // origins, world (m)
};
// What a probe needs of each hit: as RayHit's t, id and back_face; Full() makes the whole
// RayHit of a ray (what IntersectMany reports for it).
struct ProbeHits {
  float t[16];
  uint32_t id[16];
  bool back_face[16];
  uint32_t prim[16];
  float u[16], v[16];
  float ng_x[16], ng_y[16], ng_z[16];  // the counter-clockwise normal, world, not unit
  RayHit Full(int k, const Eigen::Vector3f& dir) const;
};

// One Embree device per process (thread-safe). Errors from Embree throw WorkError.
class RaycastDevice {
 public:
  RaycastDevice();
  ~RaycastDevice();
  RaycastDevice(const RaycastDevice&) = delete;
  RaycastDevice& operator=(const RaycastDevice&) = delete;
  struct Impl;
  Impl* impl() const { return impl_.get(); }

 private:
  std::unique_ptr<Impl> impl_;
};

// An asset's triangles in its own frame (metres), committed once and shared read-only. Only
// Embree's copy of the vertices and indices is kept: the mesh (and its textures) is not.
class RaycastMesh {
 public:
  RaycastMesh(const RaycastDevice& device, const TriangleMesh& mesh);
  ~RaycastMesh();
  RaycastMesh(const RaycastMesh&) = delete;
  RaycastMesh& operator=(const RaycastMesh&) = delete;
  struct Impl;
  Impl* impl() const { return impl_.get(); }

 private:
  std::unique_ptr<Impl> impl_;
};

// A scene: instances of RaycastMeshes plus static triangles. Queries are const and
// thread-safe after Commit().
class RaycastScene {
 public:
  explicit RaycastScene(const RaycastDevice& device);
  ~RaycastScene();
  RaycastScene(RaycastScene&&) noexcept;
  RaycastScene& operator=(RaycastScene&&) noexcept;

  // An instance of `mesh`; world_from_mesh may carry a uniform scale (scale jitter).
  void AddInstance(const RaycastMesh& mesh, const Eigen::Matrix4d& world_from_mesh, uint32_t id);
  // Triangles already in world coordinates (bin, table), owned by the scene.
  void AddTriangles(const TriangleMesh& mesh_in_world, uint32_t id);
  void Commit();

  // Nearest hit of one ray.
  RayHit Intersect(const Ray& ray) const;
  // True if anything lies on the ray within [tmin, tmax].
  bool Occluded(const Ray& ray) const;
  // Many rays at once through 16-wide packets; hits->size() becomes rays.size(). Equals
  // Intersect() ray by ray (tested). Single-threaded: callers split work across threads.
  // `coherent`: Embree's flag for packets of neighbouring rays (a tile of pixels); false
  // traces each packet as incoherent rays, faster where its rays part in the hierarchy
  // (CoherentPackets, scene_geometry.h). On a YCB scene the coherent path differed from
  // Intersect() on 2 of millions of short rays (a tie between two triangles, one missed
  // hit); the incoherent path matched it on every ray compared.
  void IntersectMany(const std::vector<Ray>& rays, std::vector<RayHit>* hits,
                     bool coherent = true) const;
  // As IntersectMany, but each ray's first hit on the instances of `id` (AddInstance),
  // passing through everything else, however much lies in front (no hit: no such
  // instance on the ray). A hit is the very hit IntersectMany reports when nothing else
  // is in front (the same instance transforms, in a scene of their own).
  void IntersectManyOnly(uint32_t id, const std::vector<Ray>& rays, std::vector<RayHit>* hits,
                         bool coherent = true) const;
  void OccludedMany(const std::vector<Ray>& rays, std::vector<uint8_t>* occluded) const;
  // The packet IntersectMany casts for these rays (so the same hits), reporting t, id and
  // side, and the rest only on demand (ProbeHits::Full): for patterns of many short probes.
  // `only_id` > 0: IntersectManyOnly's hits on the instances of that id instead.
  void IntersectProbes(const ProbePacket& rays, const Eigen::Vector3f& dir, float tmin, float tmax,
                       bool coherent, ProbeHits* hits, uint32_t only_id = 0) const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace bingrasp
