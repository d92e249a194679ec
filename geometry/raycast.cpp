// Embree 3 behind the RaycastDevice / RaycastMesh / RaycastScene pimpls.
//
// Error policy: the device's error callback records Embree's message in a thread-local
// string, and every API call is followed by Check(), which reads (and clears) the
// thread's error code and throws WorkError with the message. Throwing from inside the
// callback would unwind through Embree's C frames, so the callback only records.
#include "geometry/raycast.h"

#include <embree3/rtcore.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>
#include <string>

#include "formats/error.h"

namespace bingrasp {
namespace {

thread_local std::string g_embree_message;

void ErrorCallback(void* /*user*/, RTCError code, const char* message) {
  g_embree_message = message ? message : "";
}

const char* ErrorName(RTCError code) {
  switch (code) {
    case RTC_ERROR_NONE:
      return "none";
    case RTC_ERROR_UNKNOWN:
      return "unknown";
    case RTC_ERROR_INVALID_ARGUMENT:
      return "invalid argument";
    case RTC_ERROR_INVALID_OPERATION:
      return "invalid operation";
    case RTC_ERROR_OUT_OF_MEMORY:
      return "out of memory";
    case RTC_ERROR_UNSUPPORTED_CPU:
      return "unsupported CPU";
    case RTC_ERROR_CANCELLED:
      return "cancelled";
  }
  return "?";
}

void Check(RTCDevice device, const char* what) {
  const RTCError code = rtcGetDeviceError(device);
  if (code != RTC_ERROR_NONE) {
    std::string message = std::string("Embree error in ") + what + ": " + ErrorName(code);
    if (!g_embree_message.empty()) message += " (" + g_embree_message + ")";
    g_embree_message.clear();
    throw WorkError(message);
  }
}

// Per top-level geometry: who it is and how its normals go to world.
struct GeomInfo {
  uint32_t id = kHitNone;
  bool instance = false;
  Eigen::Matrix3f normal_world_from_mesh = Eigen::Matrix3f::Identity();  // inverse-transpose
};

// RayHit's side and unit normal (facing the ray) from the world counter-clockwise normal n,
// in plain floats (Dot3, Mul3: raycast.h), once per ray.
inline void FillNormal(float (&n)[3], const Eigen::Vector3f& dir, RayHit* hit) {
  const float dx = dir.x(), dy = dir.y(), dz = dir.z();
  const float len = std::sqrt(Dot3(n[0], n[1], n[2], n[0], n[1], n[2]));
  // Embree's Ng is (v1 - v0) x (v2 - v0), the counter-clockwise normal.
  hit->back_face = Dot3(n[0], n[1], n[2], dx, dy, dz) > 0.0f;
  if (len > 0.0f) {
    for (float& c : n) c /= len;
  } else {
    n[0] = -dx, n[1] = -dy, n[2] = -dz;
  }
  if (Dot3(n[0], n[1], n[2], dx, dy, dz) > 0.0f) {
    for (float& c : n) c = -c;
  }
  hit->normal_world = {n[0], n[1], n[2]};
}

// The top-level geometry a hit belongs to: its instance, or itself.
inline const GeomInfo& HitGeom(const std::vector<GeomInfo>& geoms, unsigned geom_id,
                               unsigned inst_id) {
  return geoms[inst_id != RTC_INVALID_GEOMETRY_ID ? inst_id : geom_id];
}

// The hit's counter-clockwise normal Ng in the world: Embree 3 reports it in the instance's
// object space for instanced hits.
inline void WorldNormal(const GeomInfo& g, float ngx, float ngy, float ngz, float (&n)[3]) {
  n[0] = ngx, n[1] = ngy, n[2] = ngz;
  if (g.instance) Mul3(g.normal_world_from_mesh, ngx, ngy, ngz, n);
}

inline void FillHit(const std::vector<GeomInfo>& geoms, unsigned geom_id, unsigned inst_id,
                    unsigned prim_id, float t, float u, float v, float ngx, float ngy, float ngz,
                    const Eigen::Vector3f& dir, RayHit* hit) {
  const GeomInfo& g = HitGeom(geoms, geom_id, inst_id);
  hit->t = t;
  hit->id = g.id;
  hit->prim = prim_id;
  hit->barycentric = {u, v};
  float n[3];
  WorldNormal(g, ngx, ngy, ngz, n);
  FillNormal(n, dir, hit);
}

}  // namespace

RayHit ProbeHits::Full(int k, const Eigen::Vector3f& dir) const {
  RayHit hit;
  if (id[k] == kHitNone) return hit;
  hit.t = t[k];
  hit.id = id[k];
  hit.prim = prim[k];
  hit.barycentric = {u[k], v[k]};
  float n[3] = {ng_x[k], ng_y[k], ng_z[k]};
  FillNormal(n, dir, &hit);
  return hit;
}

// ---------------------------------------------------------------------------------------
struct RaycastDevice::Impl {
  RTCDevice device = nullptr;
};

RaycastDevice::RaycastDevice() : impl_(new Impl) {
  // BINGRASP_EMBREE_CONFIG is Embree's device configuration, e.g. "isa=sse2" to force an
  // instruction set (README: the bytes are the same on every ISA).
  const char* config = std::getenv("BINGRASP_EMBREE_CONFIG");
  impl_->device = rtcNewDevice(config && *config ? config : nullptr);
  if (!impl_->device) {
    throw WorkError(std::string("Embree: cannot create a device") +
                    (config && *config
                         ? std::string(" with BINGRASP_EMBREE_CONFIG='") + config + "'"
                         : std::string()) +
                    ": " + ErrorName(rtcGetDeviceError(nullptr)));
  }
  rtcSetDeviceErrorFunction(impl_->device, ErrorCallback, nullptr);
  Check(impl_->device, "rtcSetDeviceErrorFunction");
}

RaycastDevice::~RaycastDevice() {
  if (impl_ && impl_->device) rtcReleaseDevice(impl_->device);
}

// ---------------------------------------------------------------------------------------
struct RaycastMesh::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;  // one triangle geometry, committed (Embree holds its own copy
                             // of the vertices and indices; the mesh and its textures stay
                             // with the caller, held once)
};

namespace {

// A committed triangle geometry of `mesh`, transformed by world_from_mesh if given.
RTCGeometry MakeTriangleGeometry(RTCDevice device, const TriangleMesh& mesh,
                                 const Eigen::Matrix4d* world_from_mesh) {
  if (mesh.positions_m.empty() || mesh.triangles.empty()) {
    throw WorkError("raycast: a mesh without triangles cannot be added to a scene");
  }
  RTCGeometry geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  Check(device, "rtcNewGeometry(triangle)");
  auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0,
                                                               RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                                               mesh.positions_m.size()));
  Check(device, "rtcSetNewGeometryBuffer(vertex)");
  for (size_t i = 0; i < mesh.positions_m.size(); ++i) {
    Eigen::Vector3f p = mesh.positions_m[i];
    if (world_from_mesh) {
      p = (*world_from_mesh * p.cast<double>().homogeneous()).head<3>().cast<float>();
    }
    vertices[3 * i + 0] = p.x();
    vertices[3 * i + 1] = p.y();
    vertices[3 * i + 2] = p.z();
  }
  auto* indices = static_cast<unsigned*>(
      rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                              3 * sizeof(unsigned), mesh.triangles.size()));
  Check(device, "rtcSetNewGeometryBuffer(index)");
  const int n = static_cast<int>(mesh.positions_m.size());
  for (size_t i = 0; i < mesh.triangles.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      const int index = mesh.triangles[i][k];
      if (index < 0 || index >= n) {
        rtcReleaseGeometry(geom);
        throw WorkError("raycast: triangle " + std::to_string(i) + " has vertex index " +
                        std::to_string(index) + " outside [0, " + std::to_string(n) + ")");
      }
      indices[3 * i + k] = static_cast<unsigned>(index);
    }
  }
  rtcCommitGeometry(geom);
  Check(device, "rtcCommitGeometry(triangle)");
  return geom;
}

}  // namespace

RaycastMesh::RaycastMesh(const RaycastDevice& device, const TriangleMesh& mesh) : impl_(new Impl) {
  impl_->device = device.impl()->device;
  impl_->scene = rtcNewScene(impl_->device);
  Check(impl_->device, "rtcNewScene(mesh)");
  // Built once and shared by every scene of a run: worth a high-quality BVH.
  rtcSetSceneBuildQuality(impl_->scene, RTC_BUILD_QUALITY_HIGH);
  RTCGeometry geom = MakeTriangleGeometry(impl_->device, mesh, nullptr);
  rtcAttachGeometry(impl_->scene, geom);
  rtcReleaseGeometry(geom);
  Check(impl_->device, "rtcAttachGeometry(mesh)");
  rtcCommitScene(impl_->scene);
  Check(impl_->device, "rtcCommitScene(mesh)");
}

RaycastMesh::~RaycastMesh() {
  if (impl_ && impl_->scene) rtcReleaseScene(impl_->scene);
}

// ---------------------------------------------------------------------------------------
// A top-level Embree scene and who its geometries are.
struct TopScene {
  RTCScene scene = nullptr;
  std::vector<GeomInfo> geoms;  // indexed by top-level geometry id
};

struct RaycastScene::Impl {
  RTCDevice device = nullptr;
  TopScene all;
  // Per instance id, a scene of that id's instances alone (IntersectManyOnly): the same
  // instance transforms, so a hit on them is the same hit as in `all`.
  std::map<uint32_t, TopScene> only;
  bool committed = false;
  ~Impl() {
    if (all.scene) rtcReleaseScene(all.scene);
    for (auto& [id, top] : only) rtcReleaseScene(top.scene);
  }
};

RaycastScene::RaycastScene(const RaycastDevice& device) : impl_(new Impl) {
  impl_->device = device.impl()->device;
  impl_->all.scene = rtcNewScene(impl_->device);
  Check(impl_->device, "rtcNewScene");
}

RaycastScene::~RaycastScene() = default;
RaycastScene::RaycastScene(RaycastScene&&) noexcept = default;
RaycastScene& RaycastScene::operator=(RaycastScene&&) noexcept = default;

void RaycastScene::AddInstance(const RaycastMesh& mesh, const Eigen::Matrix4d& world_from_mesh,
                               uint32_t id) {
  if (impl_->committed) throw WorkError("raycast: AddInstance after Commit");
  if (!world_from_mesh.allFinite()) throw WorkError("raycast: instance pose is not finite");
  const Eigen::Matrix3d linear = world_from_mesh.topLeftCorner<3, 3>();
  if (std::abs(linear.determinant()) < 1e-18) {
    throw WorkError("raycast: instance pose is singular (zero scale?)");
  }
  float xfm[12];  // 3x4 row-major
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) xfm[4 * r + c] = static_cast<float>(world_from_mesh(r, c));
  GeomInfo info;
  info.id = id;
  info.instance = true;
  info.normal_world_from_mesh = linear.inverse().transpose().cast<float>();
  auto attach = [&](TopScene* top) {
    RTCGeometry geom = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_INSTANCE);
    Check(impl_->device, "rtcNewGeometry(instance)");
    rtcSetGeometryInstancedScene(geom, mesh.impl()->scene);
    rtcSetGeometryTransform(geom, 0, RTC_FORMAT_FLOAT3X4_ROW_MAJOR, xfm);
    rtcCommitGeometry(geom);
    Check(impl_->device, "rtcCommitGeometry(instance)");
    const unsigned geom_id = rtcAttachGeometry(top->scene, geom);
    rtcReleaseGeometry(geom);
    Check(impl_->device, "rtcAttachGeometry(instance)");
    if (top->geoms.size() <= geom_id) top->geoms.resize(geom_id + 1);
    top->geoms[geom_id] = info;
  };
  attach(&impl_->all);
  TopScene& only = impl_->only[id];
  if (only.scene == nullptr) {
    only.scene = rtcNewScene(impl_->device);
    Check(impl_->device, "rtcNewScene(instance id)");
  }
  attach(&only);
}

void RaycastScene::AddTriangles(const TriangleMesh& mesh_in_world, uint32_t id) {
  if (impl_->committed) throw WorkError("raycast: AddTriangles after Commit");
  RTCGeometry geom = MakeTriangleGeometry(impl_->device, mesh_in_world, nullptr);
  const unsigned geom_id = rtcAttachGeometry(impl_->all.scene, geom);
  rtcReleaseGeometry(geom);
  Check(impl_->device, "rtcAttachGeometry(triangles)");
  std::vector<GeomInfo>& geoms = impl_->all.geoms;
  if (geoms.size() <= geom_id) geoms.resize(geom_id + 1);
  geoms[geom_id].id = id;
  geoms[geom_id].instance = false;
}

void RaycastScene::Commit() {
  rtcCommitScene(impl_->all.scene);
  Check(impl_->device, "rtcCommitScene");
  for (auto& [id, top] : impl_->only) {
    rtcCommitScene(top.scene);
    Check(impl_->device, "rtcCommitScene(instance id)");
  }
  impl_->committed = true;
}

namespace {

void RequireCommitted(bool committed) {
  if (!committed) throw WorkError("raycast: query before Commit");
}

void SetRay1(const Ray& ray, RTCRay* r) {
  r->org_x = ray.origin.x();
  r->org_y = ray.origin.y();
  r->org_z = ray.origin.z();
  r->dir_x = ray.dir.x();
  r->dir_y = ray.dir.y();
  r->dir_z = ray.dir.z();
  r->tnear = ray.tmin;
  r->tfar = ray.tmax;
  r->time = 0.0f;
  r->mask = 0xFFFFFFFFu;
  r->id = 0;
  r->flags = 0;
}

template <typename Ray16>
void SetRay16(const Ray& ray, int k, Ray16* r) {
  r->org_x[k] = ray.origin.x();
  r->org_y[k] = ray.origin.y();
  r->org_z[k] = ray.origin.z();
  r->dir_x[k] = ray.dir.x();
  r->dir_y[k] = ray.dir.y();
  r->dir_z[k] = ray.dir.z();
  r->tnear[k] = ray.tmin;
  r->tfar[k] = ray.tmax;
  r->time[k] = 0.0f;
  r->mask[k] = 0xFFFFFFFFu;
  r->id[k] = static_cast<unsigned>(k);
  r->flags[k] = 0;
}

}  // namespace

RayHit RaycastScene::Intersect(const Ray& ray) const {
  RequireCommitted(impl_->committed);
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rh;
  SetRay1(ray, &rh.ray);
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->all.scene, &context, &rh);
  Check(impl_->device, "rtcIntersect1");
  RayHit hit;
  if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) {
    FillHit(impl_->all.geoms, rh.hit.geomID, rh.hit.instID[0], rh.hit.primID, rh.ray.tfar, rh.hit.u,
            rh.hit.v, rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z, ray.dir, &hit);
  }
  return hit;
}

bool RaycastScene::Occluded(const Ray& ray) const {
  RequireCommitted(impl_->committed);
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRay r;
  SetRay1(ray, &r);
  rtcOccluded1(impl_->all.scene, &context, &r);
  Check(impl_->device, "rtcOccluded1");
  return r.tfar < 0.0f;  // Embree sets tfar = -inf on an occluded ray
}

namespace {

// Lane k of a packet query: `ray`, or idle (nullptr); no hit yet either way.
void SetLane16(const Ray* ray, int k, RTCRayHit16* rh, int* valid) {
  valid[k] = ray != nullptr ? -1 : 0;
  if (ray != nullptr) SetRay16(*ray, k, &rh->ray);
  rh->hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
  rh->hit.primID[k] = RTC_INVALID_GEOMETRY_ID;
  rh->hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
}

// A packet query's context: Embree's coherent or incoherent traversal.
RTCIntersectContext PacketContext(bool coherent) {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags =
      coherent ? RTC_INTERSECT_CONTEXT_FLAG_COHERENT : RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
  return context;
}

void IntersectPackets(RTCDevice device, const TopScene& top, const std::vector<Ray>& rays,
                      std::vector<RayHit>* hits, bool coherent) {
  hits->resize(rays.size());  // every element is overwritten below
  RTCIntersectContext context = PacketContext(coherent);
  alignas(64) RTCRayHit16 rh;
  alignas(64) int valid[16];
  for (size_t start = 0; start < rays.size(); start += 16) {
    const int count = static_cast<int>(std::min<size_t>(16, rays.size() - start));
    for (int k = 0; k < 16; ++k) SetLane16(k < count ? &rays[start + k] : nullptr, k, &rh, valid);
    rtcIntersect16(valid, top.scene, &context, &rh);
    for (int k = 0; k < count; ++k) {
      if (rh.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID) {
        (*hits)[start + k] = RayHit();
        continue;
      }
      FillHit(top.geoms, rh.hit.geomID[k], rh.hit.instID[0][k], rh.hit.primID[k], rh.ray.tfar[k],
              rh.hit.u[k], rh.hit.v[k], rh.hit.Ng_x[k], rh.hit.Ng_y[k], rh.hit.Ng_z[k],
              rays[start + k].dir, &(*hits)[start + k]);
    }
  }
  Check(device, "rtcIntersect16");
}

}  // namespace

void RaycastScene::IntersectMany(const std::vector<Ray>& rays, std::vector<RayHit>* hits,
                                 bool coherent) const {
  RequireCommitted(impl_->committed);
  IntersectPackets(impl_->device, impl_->all, rays, hits, coherent);
}

void RaycastScene::IntersectManyOnly(uint32_t id, const std::vector<Ray>& rays,
                                     std::vector<RayHit>* hits, bool coherent) const {
  RequireCommitted(impl_->committed);
  const auto it = impl_->only.find(id);
  if (it == impl_->only.end()) {
    hits->assign(rays.size(), RayHit());  // no instance has this id: nothing to meet
    return;
  }
  IntersectPackets(impl_->device, it->second, rays, hits, coherent);
}

void RaycastScene::IntersectProbes(const ProbePacket& rays, const Eigen::Vector3f& dir, float tmin,
                                   float tmax, bool coherent, ProbeHits* hits,
                                   uint32_t only_id) const {
  RequireCommitted(impl_->committed);
  if (rays.count < 0 || rays.count > 16) {
    throw WorkError("raycast: a probe packet holds 0 to 16 rays");
  }
  auto miss = [hits](int k) {
    hits->t[k] = std::numeric_limits<float>::infinity();
    hits->id[k] = kHitNone;
    hits->back_face[k] = false;
  };
  const TopScene* top = &impl_->all;
  if (only_id != 0) {
    const auto it = impl_->only.find(only_id);
    if (it == impl_->only.end()) {  // no instance has this id: nothing to meet
      for (int k = 0; k < rays.count; ++k) miss(k);
      return;
    }
    top = &it->second;
  }
  RTCIntersectContext context = PacketContext(coherent);
  alignas(64) RTCRayHit16 rh;
  alignas(64) int valid[16];
  // The lanes IntersectPackets sets for these rays.
  Ray ray;
  ray.dir = dir;
  ray.tmin = tmin;
  ray.tmax = tmax;
  for (int k = 0; k < 16; ++k) {
    if (k < rays.count) ray.origin = {rays.x[k], rays.y[k], rays.z[k]};
    SetLane16(k < rays.count ? &ray : nullptr, k, &rh, valid);
  }
  rtcIntersect16(valid, top->scene, &context, &rh);
  Check(impl_->device, "rtcIntersect16");
  for (int k = 0; k < rays.count; ++k) {
    if (rh.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID) {
      miss(k);
      continue;
    }
    const GeomInfo& g = HitGeom(top->geoms, rh.hit.geomID[k], rh.hit.instID[0][k]);
    hits->t[k] = rh.ray.tfar[k];
    hits->id[k] = g.id;
    hits->prim[k] = rh.hit.primID[k];
    hits->u[k] = rh.hit.u[k];
    hits->v[k] = rh.hit.v[k];
    float n[3];
    WorldNormal(g, rh.hit.Ng_x[k], rh.hit.Ng_y[k], rh.hit.Ng_z[k], n);
    hits->ng_x[k] = n[0];
    hits->ng_y[k] = n[1];
    hits->ng_z[k] = n[2];
    // FillNormal's side, without the unit normal.
    hits->back_face[k] = Dot3(n[0], n[1], n[2], dir.x(), dir.y(), dir.z()) > 0.0f;
  }
}

void RaycastScene::OccludedMany(const std::vector<Ray>& rays,
                                std::vector<uint8_t>* occluded) const {
  RequireCommitted(impl_->committed);
  occluded->assign(rays.size(), 0);
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  alignas(64) RTCRay16 r;
  alignas(64) int valid[16];
  for (size_t start = 0; start < rays.size(); start += 16) {
    const int count = static_cast<int>(std::min<size_t>(16, rays.size() - start));
    for (int k = 0; k < 16; ++k) {
      valid[k] = k < count ? -1 : 0;
      if (k < count) SetRay16(rays[start + k], k, &r);
    }
    rtcOccluded16(valid, impl_->all.scene, &context, &r);
    for (int k = 0; k < count; ++k) (*occluded)[start + k] = r.tfar[k] < 0.0f ? 1 : 0;
  }
  Check(impl_->device, "rtcOccluded16");
}

}  // namespace bingrasp
