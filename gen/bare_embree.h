// The bare Embree pass the benchmarks compare our renderer to (bingrasp-bench-render's (a),
// bingrasp-bench-pipeline's floor): the scene's meshes as plain Embree instances, depth only,
// 16-wide packets over 4x4 tiles, nothing else. For benchmarks only; header-only so it links
// nowhere else.
#pragma once

#include <embree3/rtcore.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <map>
#include <vector>

#include "formats/mesh.h"
#include "formats/parallel.h"
#include "gen/camera_sampler.h"
#include "geometry/scene_geometry.h"

namespace bingrasp {

struct BareEmbree {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  std::map<const Asset*, RTCScene> meshes;  // one BVH per distinct asset, instanced

  static RTCGeometry Triangles(RTCDevice device, const TriangleMesh& m, const Eigen::Matrix4d* xf) {
    RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(
        g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 12, m.positions_m.size()));
    for (size_t i = 0; i < m.positions_m.size(); ++i) {
      Eigen::Vector3f p = m.positions_m[i];
      if (xf) p = (*xf * p.cast<double>().homogeneous()).head<3>().cast<float>();
      v[3 * i] = p.x(), v[3 * i + 1] = p.y(), v[3 * i + 2] = p.z();
    }
    auto* t = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
        g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 12, m.triangles.size()));
    for (size_t i = 0; i < m.triangles.size(); ++i)
      for (int k = 0; k < 3; ++k) t[3 * i + k] = static_cast<unsigned>(m.triangles[i][k]);
    rtcCommitGeometry(g);
    return g;
  }

  explicit BareEmbree(const SceneGeometry& s) {
    device = rtcNewDevice(nullptr);
    scene = rtcNewScene(device);
    for (const ObjectGeometry& o : s.objects) {
      RTCScene& ms = meshes[o.asset];
      if (ms == nullptr) {
        ms = rtcNewScene(device);
        rtcSetSceneBuildQuality(ms, RTC_BUILD_QUALITY_HIGH);
        RTCGeometry g = Triangles(device, o.asset->mesh, nullptr);
        rtcAttachGeometry(ms, g);
        rtcReleaseGeometry(g);
        rtcCommitScene(ms);
      }
      RTCGeometry inst = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_INSTANCE);
      rtcSetGeometryInstancedScene(inst, ms);
      float xfm[12];
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 4; ++c) xfm[4 * r + c] = static_cast<float>(o.world_from_mesh(r, c));
      rtcSetGeometryTransform(inst, 0, RTC_FORMAT_FLOAT3X4_ROW_MAJOR, xfm);
      rtcCommitGeometry(inst);
      rtcAttachGeometry(scene, inst);
      rtcReleaseGeometry(inst);
    }
    for (const TriangleMesh& m : {BinMesh(s.bin), TableMesh(s.bin)}) {
      RTCGeometry g = Triangles(device, m, nullptr);
      rtcAttachGeometry(scene, g);
      rtcReleaseGeometry(g);
    }
    rtcCommitScene(scene);
    if (rtcGetDeviceError(device) != RTC_ERROR_NONE) {
      std::fprintf(stderr, "bench: Embree error while building the bare scene\n");
      std::exit(1);
    }
  }
  ~BareEmbree() {
    rtcReleaseScene(scene);
    for (auto& m : meshes) rtcReleaseScene(m.second);
    rtcReleaseDevice(device);
  }

  // Depth only, 32x32 blocks of 4x4 packets over `threads` threads.
  void Depth(const ViewPose& pose, int threads, std::vector<float>* depth) const {
    const CameraIntrinsics& K = pose.intrinsics;
    const int W = K.width, H = K.height;
    depth->assign(static_cast<size_t>(W) * H, 0.0f);
    const Eigen::Matrix3f R = pose.world_from_cam.topLeftCorner<3, 3>().cast<float>();
    const Eigen::Vector3f eye = pose.world_from_cam.topRightCorner<3, 1>().cast<float>();
    const float fx = K.fx(), fy = K.fy(), cx = K.cx(), cy = K.cy();
    const int bw = (W + 31) / 32, bh = (H + 31) / 32;
    ParallelFor(bw * bh, threads, [&](int b) {
      RTCIntersectContext ctx;
      rtcInitIntersectContext(&ctx);
      ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
      alignas(64) RTCRayHit16 rh;
      alignas(64) int valid[16];
      float dz[16];
      const int u0 = (b % bw) * 32, v0 = (b / bw) * 32;
      for (int tv = v0; tv < std::min(H, v0 + 32); tv += 4) {
        for (int tu = u0; tu < std::min(W, u0 + 32); tu += 4) {
          for (int k = 0; k < 16; ++k) {
            const int u = tu + (k & 3), v = tv + (k >> 2);
            valid[k] = (u < W && v < H) ? -1 : 0;
            const Eigen::Vector3f d((u - cx) / fx, (v - cy) / fy, 1.0f);
            const float inv = 1.0f / d.norm();
            const Eigen::Vector3f dw = R * (d * inv);
            dz[k] = inv;
            rh.ray.org_x[k] = eye.x(), rh.ray.org_y[k] = eye.y(), rh.ray.org_z[k] = eye.z();
            rh.ray.dir_x[k] = dw.x(), rh.ray.dir_y[k] = dw.y(), rh.ray.dir_z[k] = dw.z();
            rh.ray.tnear[k] = 0, rh.ray.tfar[k] = std::numeric_limits<float>::infinity();
            rh.ray.time[k] = 0, rh.ray.mask[k] = 0xFFFFFFFF, rh.ray.flags[k] = 0;
            rh.ray.id[k] = k;
            rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
            rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
          }
          rtcIntersect16(valid, scene, &ctx, &rh);
          for (int k = 0; k < 16; ++k) {
            const int u = tu + (k & 3), v = tv + (k >> 2);
            if (!valid[k] || rh.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID) continue;
            (*depth)[static_cast<size_t>(v) * W + u] = rh.ray.tfar[k] * dz[k];
          }
        }
      }
    });
  }
};

}  // namespace bingrasp
