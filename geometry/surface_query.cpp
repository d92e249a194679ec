// SurfaceQuery: Embree 3 point queries (closest point) and repeated ray casts (parity).
#include "geometry/surface_query.h"

#include <embree3/rtcore.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <mutex>
#include <vector>

#include "formats/error.h"

namespace bingrasp {
namespace {

// One device for every SurfaceQuery of the process (Embree devices are thread-safe).
RTCDevice SharedDevice() {
  static RTCDevice device = []() {
    RTCDevice d = rtcNewDevice(nullptr);
    if (!d) throw WorkError("Embree: cannot create a device for surface queries");
    return d;
  }();
  return device;
}

// Closest point of triangle abc to p (Ericson, Real-Time Collision Detection, 5.1.5).
Eigen::Vector3f ClosestOnTriangle(const Eigen::Vector3f& p, const Eigen::Vector3f& a,
                                  const Eigen::Vector3f& b, const Eigen::Vector3f& c) {
  const Eigen::Vector3f ab = b - a, ac = c - a, ap = p - a;
  const float d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Eigen::Vector3f bp = p - b;
  const float d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const float vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + ab * (d1 / (d1 - d3));
  const Eigen::Vector3f cp = p - c;
  const float d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const float vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + ac * (d2 / (d2 - d6));
  const float va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
  }
  const float denom = 1.0f / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

}  // namespace

struct SurfaceQuery::Impl {
  RTCScene scene = nullptr;
  std::vector<Eigen::Vector3f> positions;
  std::vector<Eigen::Vector3i> triangles;
  Eigen::Vector3f lo, hi;
  float box_margin_m = 0.0f;  // Distance(): slack on the box as a bound of the surface
};

namespace {

struct ClosestResult {
  const SurfaceQuery::Impl* impl = nullptr;
  Eigen::Vector3f point = Eigen::Vector3f::Zero();
  bool found = false;
};

bool ClosestCallback(RTCPointQueryFunctionArguments* args) {
  auto* result = static_cast<ClosestResult*>(args->userPtr);
  const SurfaceQuery::Impl& impl = *result->impl;
  const Eigen::Vector3i& t = impl.triangles[args->primID];
  const Eigen::Vector3f p(args->query->x, args->query->y, args->query->z);
  const Eigen::Vector3f q =
      ClosestOnTriangle(p, impl.positions[t[0]], impl.positions[t[1]], impl.positions[t[2]]);
  const float d = (q - p).norm();
  if (d < args->query->radius) {
    args->query->radius = d;
    result->point = q;
    result->found = true;
    return true;  // the radius shrank
  }
  return false;
}

}  // namespace

SurfaceQuery::SurfaceQuery(const TriangleMesh& mesh) : impl_(new Impl) {
  if (mesh.positions_m.empty() || mesh.triangles.empty()) {
    throw WorkError("surface query: a mesh without triangles");
  }
  impl_->positions = mesh.positions_m;
  impl_->triangles = mesh.triangles;
  impl_->lo = mesh.bbox_min_m();
  impl_->hi = mesh.bbox_max_m();
  impl_->box_margin_m =
      1e-6f * (1.0f + impl_->lo.cwiseAbs().cwiseMax(impl_->hi.cwiseAbs()).maxCoeff());
  RTCDevice device = SharedDevice();
  RTCGeometry geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0,
                                                        RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                                        impl_->positions.size()));
  auto* ix = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0,
                                                            RTC_FORMAT_UINT3, 3 * sizeof(unsigned),
                                                            impl_->triangles.size()));
  if (!v || !ix) {
    rtcReleaseGeometry(geom);
    throw WorkError("Embree: cannot allocate surface query buffers");
  }
  for (size_t i = 0; i < impl_->positions.size(); ++i) {
    for (int a = 0; a < 3; ++a) v[3 * i + a] = impl_->positions[i][a];
  }
  for (size_t i = 0; i < impl_->triangles.size(); ++i) {
    for (int a = 0; a < 3; ++a) ix[3 * i + a] = static_cast<unsigned>(impl_->triangles[i][a]);
  }
  rtcCommitGeometry(geom);
  impl_->scene = rtcNewScene(device);
  rtcSetSceneFlags(impl_->scene, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(impl_->scene, RTC_BUILD_QUALITY_HIGH);
  rtcAttachGeometry(impl_->scene, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(impl_->scene);
  if (rtcGetDeviceError(device) != RTC_ERROR_NONE) {
    throw WorkError("Embree: building a surface query BVH failed");
  }
}

SurfaceQuery::~SurfaceQuery() {
  if (impl_ && impl_->scene) rtcReleaseScene(impl_->scene);
}

float SurfaceQuery::Distance(const Eigen::Vector3f& p, float max_distance_m,
                             Eigen::Vector3f* closest) const {
  // Nothing of the surface is nearer than its bounding box: a point at least max_distance_m
  // from the box finds nothing (the margin covers the float rounding of closest points, a
  // few ulps of the coordinates), without a BVH query.
  const Eigen::Vector3f outside =
      (impl_->lo - p).cwiseMax(p - impl_->hi).cwiseMax(Eigen::Vector3f::Zero());
  if (outside.norm() >= max_distance_m + impl_->box_margin_m) {
    return std::numeric_limits<float>::infinity();
  }
  RTCPointQuery query;
  query.x = p.x();
  query.y = p.y();
  query.z = p.z();
  query.time = 0.0f;
  query.radius = max_distance_m;
  RTCPointQueryContext context;
  rtcInitPointQueryContext(&context);
  ClosestResult result;
  result.impl = impl_.get();
  rtcPointQuery(impl_->scene, &query, &context, ClosestCallback, &result);
  if (!result.found) return std::numeric_limits<float>::infinity();
  if (closest) *closest = result.point;
  return (result.point - p).norm();
}

bool SurfaceQuery::Inside(const Eigen::Vector3f& p) const {
  // Skew directions: no axis-aligned face or edge of a scan or a box lies along them.
  static const Eigen::Vector3f kDirs[3] = {
      Eigen::Vector3f(0.5377f, 0.1831f, 0.8230f).normalized(),
      Eigen::Vector3f(-0.4146f, 0.8592f, -0.2997f).normalized(),
      Eigen::Vector3f(0.7071f, -0.6124f, -0.3536f).normalized()};
  if ((p.array() < impl_->lo.array()).any() || (p.array() > impl_->hi.array()).any()) return false;
  int votes = 0;
  for (int d = 0; d < 3; ++d) {
    int crossings = 0;
    float tnear = 0.0f;
    for (int guard = 0; guard < 10000; ++guard) {
      const float t = FirstHit(p, kDirs[d], tnear, std::numeric_limits<float>::infinity());
      if (!std::isfinite(t)) break;
      ++crossings;
      // Step just past the hit: far enough that float rounding cannot find it again.
      tnear = std::nextafter(t, std::numeric_limits<float>::infinity()) + 1e-7f * (1.0f + t);
    }
    votes += crossings & 1;
    if (d == 1 && votes != 1) break;  // two agree: the third cannot change the majority
  }
  return votes >= 2;
}

float SurfaceQuery::FirstHit(const Eigen::Vector3f& origin, const Eigen::Vector3f& dir, float t_min,
                             float t_max) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rh;
  rh.ray.org_x = origin.x();
  rh.ray.org_y = origin.y();
  rh.ray.org_z = origin.z();
  rh.ray.dir_x = dir.x();
  rh.ray.dir_y = dir.y();
  rh.ray.dir_z = dir.z();
  rh.ray.tnear = t_min;
  rh.ray.tfar = t_max;
  rh.ray.time = 0.0f;
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &context, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::numeric_limits<float>::infinity();
  return rh.ray.tfar;
}

const std::vector<Eigen::Vector3f>& SurfaceQuery::vertices() const { return impl_->positions; }
const std::vector<Eigen::Vector3i>& SurfaceQuery::triangles() const { return impl_->triangles; }
Eigen::Vector3f SurfaceQuery::bbox_min_m() const { return impl_->lo; }
Eigen::Vector3f SurfaceQuery::bbox_max_m() const { return impl_->hi; }

}  // namespace bingrasp
