#include "reproject/propagate.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include "formats/config.h"
#include "formats/error.h"
#include "formats/labels.h"
#include "formats/options.h"

namespace bingrasp {

namespace {

bool HasDistortion(const CameraIntrinsics& in) {
  for (double d : in.distortion) {
    if (d != 0) return true;
  }
  return false;
}

// OpenCV's plumb_bob model on a normalised point.
Eigen::Vector2d Distort(const CameraIntrinsics& in, double x, double y) {
  const auto& d = in.distortion;
  const double r2 = x * x + y * y;
  const double radial = 1 + r2 * (d[0] + r2 * (d[1] + r2 * d[4]));
  return {x * radial + 2 * d[2] * x * y + d[3] * (r2 + 2 * x * x),
          y * radial + d[2] * (r2 + 2 * y * y) + 2 * d[3] * x * y};
}

// Inverse of Distort by fixed-point iteration (as cv::undistortPoints does).
Eigen::Vector2d UndistortNormalised(const CameraIntrinsics& in, double xd, double yd) {
  double x = xd, y = yd;
  const auto& d = in.distortion;
  for (int it = 0; it < 20; ++it) {
    const double r2 = x * x + y * y;
    const double radial = 1 + r2 * (d[0] + r2 * (d[1] + r2 * d[4]));
    const double dx = 2 * d[2] * x * y + d[3] * (r2 + 2 * x * x);
    const double dy = d[2] * (r2 + 2 * y * y) + 2 * d[3] * x * y;
    x = (xd - dx) / radial;
    y = (yd - dy) / radial;
  }
  return {x, y};
}

Eigen::Vector3d PixelRay(const CameraIntrinsics& in, double u, double v) {
  const double xd = (u - in.cx()) / in.fx(), yd = (v - in.cy()) / in.fy();
  if (!HasDistortion(in)) return {xd, yd, 1.0};
  const Eigen::Vector2d n = UndistortNormalised(in, xd, yd);
  return {n.x(), n.y(), 1.0};
}

// Surface normal at pixel (u, v) from depth neighbours `step` pixels away, where the step
// spans about tau of the surface so that sensor noise (within tau) tilts it by < ~30 deg;
// one-sided across depth edges; zero when unknown.
Eigen::Vector3d NormalAt(const CameraIntrinsics& in, const std::vector<Eigen::Vector2f>& rays,
                         const Raster<float>& depth, int u, int v, const PropagationOptions& o) {
  const float z = depth.at(u, v);
  auto point = [&](int uu, int vv) -> Eigen::Vector3d {
    const Eigen::Vector2f& r = rays[static_cast<size_t>(vv) * depth.width + uu];
    const double zz = depth.at(uu, vv);
    return {r.x() * zz, r.y() * zz, zz};
  };
  const double tau = o.Tau(z);
  const int s = o.normal_step_px > 0
                    ? o.normal_step_px
                    : std::clamp(static_cast<int>(std::lround(tau * in.fx() / z)), 1, 8);
  const double lim = 3 * tau;
  auto usable = [&](int uu, int vv) {
    return uu >= 0 && vv >= 0 && uu < depth.width && vv < depth.height && depth.at(uu, vv) > 0 &&
           std::abs(depth.at(uu, vv) - z) <= lim;
  };
  const Eigen::Vector3d p = point(u, v);
  Eigen::Vector3d du, dv;
  if (usable(u + s, v) && usable(u - s, v))
    du = point(u + s, v) - point(u - s, v);
  else if (usable(u + s, v))
    du = point(u + s, v) - p;
  else if (usable(u - s, v))
    du = p - point(u - s, v);
  else
    return Eigen::Vector3d::Zero();
  if (usable(u, v + s) && usable(u, v - s))
    dv = point(u, v + s) - point(u, v - s);
  else if (usable(u, v + s))
    dv = point(u, v + s) - p;
  else if (usable(u, v - s))
    dv = p - point(u, v - s);
  else
    return Eigen::Vector3d::Zero();
  Eigen::Vector3d n = du.cross(dv);
  const double len = n.norm();
  if (!(len > 0)) return Eigen::Vector3d::Zero();
  n /= len;
  return n.dot(p) > 0 ? Eigen::Vector3d(-n) : n;
}

}  // namespace

double PropagationOptions::Tau(double z_m) const {
  return std::max(tau_min_m, tau_a_per_m * z_m * z_m + tau_b * z_m + tau_c_m);
}

void PropagationOptions::Declare(OptionTable* t) {
  t->Add("tau_a_per_m", &tau_a_per_m, "depth tolerance tau(z) = a z^2 + b z + c: a").Range(0, 1);
  t->Add("tau_b", &tau_b, "b (dimensionless)").Range(0, 1);
  t->Add("tau_c_m", &tau_c_m, "c").Range(0, 1);
  t->Add("tau_min_m", &tau_min_m, "lower bound of tau").Range(0, 1);
  t->AddEnum("missing_depth", &splat_missing_depth, {{"ignore", false}, {"splat", true}},
             "target pixels without depth: ignore (255) or splat (forward z-buffer fill)");
  t->Add("search_2x2", &search_2x2,
         "choose the nearest agreeing pixel of the 2x2 around the projection (else the nearest)");
  t->Add("max_normal_angle_deg", &max_normal_angle_deg,
         "a labelled pixel whose normal differs more is another surface; 0 = no normal test")
      .Range(0, 180);
  t->Add("normal_step_px", &normal_step_px,
         "normals from depth neighbours this far away; 0 = auto (about tau of surface)")
      .Range(0, 64);
  t->Rule(
      "tau_min_m", [this] { return Tau(0.1) > 0; },
      "tau(z) must be positive (set tau_min_m or tau_c_m > 0)");
}

PropagationOptions PropagationOptions::FromConfig(const ConfigMap& c) {
  return ReadOptions<PropagationOptions>(c);
}
void PropagationOptions::Write(ConfigWriter* w) const { WriteOptions(*this, w); }
void PropagationOptions::Check() const { CheckOptions(*this, "propagation"); }

Eigen::Matrix4d InverseRigid(const Eigen::Matrix4d& m) {
  Eigen::Matrix4d inv = Eigen::Matrix4d::Identity();
  inv.topLeftCorner<3, 3>() = m.topLeftCorner<3, 3>().transpose();
  inv.topRightCorner<3, 1>() = -inv.topLeftCorner<3, 3>() * m.topRightCorner<3, 1>();
  return inv;
}

std::vector<Eigen::Vector2f> PixelRays(const CameraIntrinsics& in) {
  std::vector<Eigen::Vector2f> rays(static_cast<size_t>(in.width) * in.height);
  const bool distorted = HasDistortion(in);
  for (int v = 0; v < in.height; ++v) {
    for (int u = 0; u < in.width; ++u) {
      const double xd = (u - in.cx()) / in.fx(), yd = (v - in.cy()) / in.fy();
      const Eigen::Vector2d n =
          distorted ? UndistortNormalised(in, xd, yd) : Eigen::Vector2d(xd, yd);
      rays[static_cast<size_t>(v) * in.width + u] = n.cast<float>();
    }
  }
  return rays;
}

std::shared_ptr<const std::vector<Eigen::Vector2f>> SharedPixelRays(const CameraIntrinsics& in) {
  // Per thread, the rays of the last two cameras: every frame of a capture has the same one,
  // and a fresh 2.4 MB table per call costs its page faults.
  struct Entry {
    CameraIntrinsics in;
    std::shared_ptr<const std::vector<Eigen::Vector2f>> rays;
  };
  thread_local Entry cache[2];
  for (Entry& e : cache) {
    if (e.rays && e.in.width == in.width && e.in.height == in.height && e.in.K == in.K &&
        e.in.distortion == in.distortion)
      return e.rays;
  }
  cache[1] = std::move(cache[0]);
  cache[0] = {in, std::make_shared<const std::vector<Eigen::Vector2f>>(PixelRays(in))};
  return cache[0].rays;
}

Eigen::Vector2d ProjectDistorted(const CameraIntrinsics& in, const Eigen::Vector3d& p) {
  double x = p.x() / p.z(), y = p.y() / p.z();
  if (HasDistortion(in)) {
    const Eigen::Vector2d d = Distort(in, x, y);
    x = d.x();
    y = d.y();
  }
  return {in.fx() * x + in.K(0, 1) * y + in.cx(), in.fy() * y + in.cy()};
}

uint16_t RotateAngleBits(uint16_t bits, const CameraIntrinsics& labelled, double u, double v,
                         const Eigen::Vector3d& p_in_labelled, const Eigen::Vector3d& n_in_labelled,
                         const CameraIntrinsics& target,
                         const Eigen::Matrix4d& target_from_labelled) {
  if (bits == 0) return 0;
  const Eigen::Matrix3d r = target_from_labelled.topLeftCorner<3, 3>();
  const Eigen::Vector3d t = target_from_labelled.topRightCorner<3, 1>();
  const Eigen::Vector3d p_in_target = r * p_in_labelled + t;
  if (!(p_in_target.z() > 0)) return 0;
  const Eigen::Vector2d q0 = ProjectDistorted(target, p_in_target);
  uint16_t out = 0;
  for (int k = 0; k < kNumAngleBins; ++k) {
    if (!(bits & (1u << k))) continue;
    const double theta = AngleBinCentreRad(k);
    // A one-pixel step along the bin's direction, lifted onto the surface plane (or the
    // fronto-parallel plane at the point's depth when the normal is unknown or grazing).
    const Eigen::Vector3d ray = PixelRay(labelled, u + std::cos(theta), v + std::sin(theta));
    double s = p_in_labelled.z();
    const double nr = n_in_labelled.dot(ray);
    if (n_in_labelled.squaredNorm() > 0 && std::abs(nr) > 0.1 * ray.norm()) {
      const double s_plane = n_in_labelled.dot(p_in_labelled) / nr;
      if (s_plane > 0) s = s_plane;
    }
    const Eigen::Vector3d q_in_target = r * (ray * s) + t;
    if (!(q_in_target.z() > 0)) continue;
    const Eigen::Vector2d q1 = ProjectDistorted(target, q_in_target);
    const Eigen::Vector2d d = q1 - q0;
    if (!(d.squaredNorm() > 1e-12)) continue;
    out |= static_cast<uint16_t>(1u << AngleBinOfRad(std::atan2(d.y(), d.x())));
  }
  return out;
}

namespace {

// Pixel position of camera-frame points (z > 0) in a camera, distortion applied.
struct Projector {
  explicit Projector(const CameraIntrinsics& in)
      : in(in),
        distorted(HasDistortion(in)),
        fx(in.fx()),
        fy(in.fy()),
        cx(in.cx()),
        cy(in.cy()),
        skew(in.K(0, 1)) {}
  void operator()(const Eigen::Vector3f& p, double* qx, double* qy) const {
    if (distorted) {
      const Eigen::Vector2d q = ProjectDistorted(in, p.cast<double>());
      *qx = q.x();
      *qy = q.y();
    } else {
      const float x = p.x() / p.z(), y = p.y() / p.z();
      *qx = fx * x + skew * y + cx;
      *qy = fy * y + cy;
    }
  }
  const CameraIntrinsics& in;
  bool distorted;
  float fx, fy, cx, cy, skew;
};

// The labelled pixels a target point projected at (qx, qy) may take, nearest first: the
// nearest of the 2x2 around it, then the two edge neighbours (closer axis first), then the
// diagonal; or only the nearest pixel. Returns how many (inside the image).
inline int Candidates(double qx, double qy, int lw, int lh, bool search_2x2, int cand_u[4],
                      int cand_v[4]) {
  if (!search_2x2) {
    cand_u[0] = std::clamp(static_cast<int>(std::lround(qx)), 0, lw - 1);
    cand_v[0] = std::clamp(static_cast<int>(std::lround(qy)), 0, lh - 1);
    return 1;
  }
  int n = 0;
  const int u0 = static_cast<int>(std::floor(qx)), v0 = static_cast<int>(std::floor(qy));
  const double fu = qx - u0, fv = qy - v0;
  const int order_u[2] = {fu < 0.5 ? u0 : u0 + 1, fu < 0.5 ? u0 + 1 : u0};
  const int order_v[2] = {fv < 0.5 ? v0 : v0 + 1, fv < 0.5 ? v0 + 1 : v0};
  const bool u_closer = std::abs(fu - 0.5) < std::abs(fv - 0.5);
  const int pick[4][2] = {
      {0, 0}, {u_closer ? 1 : 0, u_closer ? 0 : 1}, {u_closer ? 0 : 1, u_closer ? 1 : 0}, {1, 1}};
  for (const auto& p : pick) {
    const int cu = order_u[p[0]], cv = order_v[p[1]];
    if (cu >= 0 && cv >= 0 && cu < lw && cv < lh) {
      cand_u[n] = cu;
      cand_v[n] = cv;
      ++n;
    }
  }
  return n;
}

// Forward check of the labelled frame's surface: a labelled pixel with depth is covered when
// its point lands inside the target image in front of the camera and the target's measured
// depth at the nearest pixel agrees within tau (the target sees that surface).
void MeasureCoverage(const DepthView& labelled, const DepthView& target,
                     const Eigen::Matrix4d& target_from_labelled, const PropagationOptions& options,
                     PropagationStats* st) {
  const CameraIntrinsics& ti = target.intrinsics;
  const Raster<float>& ld = *labelled.depth_m;
  const Raster<float>& td = *target.depth_m;
  const auto shared_rays = SharedPixelRays(labelled.intrinsics);
  const std::vector<Eigen::Vector2f>& rays = *shared_rays;
  const Eigen::Matrix3f r = target_from_labelled.topLeftCorner<3, 3>().cast<float>();
  const Eigen::Vector3f t = target_from_labelled.topRightCorner<3, 1>().cast<float>();
  const bool distorted = HasDistortion(ti);
  const float fx = ti.fx(), fy = ti.fy(), cx = ti.cx(), cy = ti.cy(), skew = ti.K(0, 1);
  for (size_t j = 0; j < ld.data.size(); ++j) {
    const float z = ld.data[j];
    if (!(z > 0)) continue;
    ++st->labelled_surface;
    const Eigen::Vector3f p = r * Eigen::Vector3f(rays[j].x() * z, rays[j].y() * z, z) + t;
    if (!(p.z() > 1e-6f)) continue;
    const Eigen::Vector2d q = distorted
                                  ? ProjectDistorted(ti, p.cast<double>())
                                  : Eigen::Vector2d(fx * p.x() / p.z() + skew * p.y() / p.z() + cx,
                                                    fy * p.y() / p.z() + cy);
    const long u = std::lround(q.x()), v = std::lround(q.y());
    if (u < 0 || v < 0 || u >= ti.width || v >= ti.height) continue;
    const float d = td.data[static_cast<size_t>(v) * ti.width + u];
    if (d > 0 && std::abs(p.z() - d) <= options.Tau(p.z())) ++st->covered;
  }
}

}  // namespace

PropagationResult PropagateLabels(const DepthView& labelled, const LabelSet& labels,
                                  const DepthView& target,
                                  const Eigen::Matrix4d& labelled_from_target,
                                  const PropagationOptions& options) {
  const CameraIntrinsics& li = labelled.intrinsics;
  const CameraIntrinsics& ti = target.intrinsics;
  const Raster<float>& ld = *labelled.depth_m;
  const Raster<float>& td = *target.depth_m;
  const int lw = li.width, lh = li.height, tw = ti.width, th = ti.height;

  PropagationResult result;
  if (!labels.suction.empty()) result.labels.suction = Raster<uint8_t>(tw, th, 1, kLabelIgnore);
  if (!labels.finger.empty()) result.labels.finger = Raster<uint8_t>(tw, th, 1, kLabelIgnore);
  if (!labels.finger_angles.empty()) result.labels.finger_angles = Raster<uint16_t>(tw, th, 1, 0);
  if (!labels.material.empty()) result.labels.material = Raster<uint8_t>(tw, th, 1, kMaterialNone);
  result.fate = Raster<uint8_t>(tw, th, 1, static_cast<uint8_t>(PixelFate::kNoDepth));
  PropagationStats& st = result.stats;
  st.pixels = static_cast<int64_t>(tw) * th;

  const auto shared_target_rays = SharedPixelRays(ti);
  const auto shared_labelled_rays = SharedPixelRays(li);
  const std::vector<Eigen::Vector2f>& target_rays = *shared_target_rays;
  const std::vector<Eigen::Vector2f>& labelled_rays = *shared_labelled_rays;
  const Eigen::Matrix4d target_from_labelled = InverseRigid(labelled_from_target);
  const Eigen::Matrix3f r = labelled_from_target.topLeftCorner<3, 3>().cast<float>();
  const Eigen::Vector3f t = labelled_from_target.topRightCorner<3, 1>().cast<float>();
  const Projector project(li);

  // Copies labelled pixel `src` (labelled-frame point p_l) into target pixel `dst`.
  auto copy_labels = [&](size_t src, size_t dst, int su, int sv) {
    if (!labels.suction.empty()) result.labels.suction.data[dst] = labels.suction.data[src];
    if (!labels.finger.empty()) result.labels.finger.data[dst] = labels.finger.data[src];
    if (!labels.material.empty()) result.labels.material.data[dst] = labels.material.data[src];
    if (!labels.finger_angles.empty() && labels.finger_angles.data[src] != 0) {
      const Eigen::Vector2f& ray = labelled_rays[src];
      const double z = ld.data[src];
      const Eigen::Vector3d p_l(ray.x() * z, ray.y() * z, z);
      const Eigen::Vector3d n_l = NormalAt(li, labelled_rays, ld, su, sv, options);
      result.labels.finger_angles.data[dst] = RotateAngleBits(
          labels.finger_angles.data[src], li, su, sv, p_l, n_l, ti, target_from_labelled);
    }
  };

  const bool check_normals = options.max_normal_angle_deg > 0;
  const float cos_normal =
      static_cast<float>(std::cos(options.max_normal_angle_deg * 3.14159265358979323846 / 180));
  std::vector<float> residuals;
  residuals.reserve(st.pixels);
  for (int v = 0; v < th; ++v) {
    for (int u = 0; u < tw; ++u) {
      const size_t i = static_cast<size_t>(v) * tw + u;
      const float z = td.data[i];
      if (!(z > 0)) continue;  // kNoDepth; maybe splatted below
      const Eigen::Vector2f& ray = target_rays[i];
      const Eigen::Vector3f p_l = r * Eigen::Vector3f(ray.x() * z, ray.y() * z, z) + t;
      uint8_t& fate = result.fate.data[i];
      if (!(p_l.z() > 1e-6f)) {
        fate = static_cast<uint8_t>(PixelFate::kOutsideView);
        ++st.outside_view;
        continue;
      }
      double qx, qy;
      project(p_l, &qx, &qy);
      if (!(qx >= -0.5 && qy >= -0.5 && qx < lw - 0.5 && qy < lh - 0.5)) {
        fate = static_cast<uint8_t>(PixelFate::kOutsideView);
        ++st.outside_view;
        continue;
      }
      // Candidate labelled pixels, nearest first.
      int cand_u[4], cand_v[4];
      const int n = Candidates(qx, qy, lw, lh, options.search_2x2, cand_u, cand_v);
      const float tau = static_cast<float>(options.Tau(p_l.z()));
      int best = -1;
      float residual = -1;
      bool depth_agrees = false;
      bool have_target_normal = false;
      Eigen::Vector3f n_t_in_l = Eigen::Vector3f::Zero();
      for (int c = 0; c < n; ++c) {
        const float d = ld.data[static_cast<size_t>(cand_v[c]) * lw + cand_u[c]];
        if (!(d > 0)) continue;
        const float res = std::abs(p_l.z() - d);
        if (residual < 0) residual = res;
        if (res > tau) continue;
        if (!depth_agrees) residual = res;
        depth_agrees = true;
        if (check_normals) {
          if (!have_target_normal) {
            n_t_in_l = r * NormalAt(ti, target_rays, td, u, v, options).cast<float>();
            have_target_normal = true;
          }
          if (n_t_in_l.squaredNorm() > 0) {
            const Eigen::Vector3f n_l =
                NormalAt(li, labelled_rays, ld, cand_u[c], cand_v[c], options).cast<float>();
            if (n_l.squaredNorm() > 0 && n_l.dot(n_t_in_l) < cos_normal) continue;
          }
        }
        best = c;
        residual = res;
        break;
      }
      if (residual < 0) {
        fate = static_cast<uint8_t>(PixelFate::kNoDepth);
        ++st.no_labelled_depth;
        continue;
      }
      ++st.compared;
      residuals.push_back(residual);
      if (depth_agrees) ++st.agreed;
      if (best < 0) {
        fate = static_cast<uint8_t>(PixelFate::kOccluded);
        ++st.occluded;
        continue;
      }
      ++st.labelled;
      fate = static_cast<uint8_t>(PixelFate::kLabelled);
      copy_labels(static_cast<size_t>(cand_v[best]) * lw + cand_u[best], i, cand_u[best],
                  cand_v[best]);
    }
  }

  if (options.splat_missing_depth) {
    // Forward splat: each labelled point lands on its nearest target pixel; the nearest point
    // wins (z-buffer). Only pixels without target depth are filled.
    const Eigen::Matrix3f rt = target_from_labelled.topLeftCorner<3, 3>().cast<float>();
    const Eigen::Vector3f tt = target_from_labelled.topRightCorner<3, 1>().cast<float>();
    std::vector<float> zbuf(static_cast<size_t>(tw) * th, std::numeric_limits<float>::infinity());
    std::vector<int> src(static_cast<size_t>(tw) * th, -1);
    for (int v = 0; v < lh; ++v) {
      for (int u = 0; u < lw; ++u) {
        const size_t j = static_cast<size_t>(v) * lw + u;
        const float z = ld.data[j];
        if (!(z > 0)) continue;
        const Eigen::Vector3f p_t =
            rt * Eigen::Vector3f(labelled_rays[j].x() * z, labelled_rays[j].y() * z, z) + tt;
        if (!(p_t.z() > 1e-6f)) continue;
        const Eigen::Vector2d q = ProjectDistorted(ti, p_t.cast<double>());
        const long tu = std::lround(q.x()), tv = std::lround(q.y());
        if (tu < 0 || tv < 0 || tu >= tw || tv >= th) continue;
        const size_t i = static_cast<size_t>(tv) * tw + tu;
        if (td.data[i] > 0 || p_t.z() >= zbuf[i]) continue;
        zbuf[i] = p_t.z();
        src[i] = static_cast<int>(j);
      }
    }
    for (size_t i = 0; i < src.size(); ++i) {
      if (src[i] < 0) continue;
      result.fate.data[i] = static_cast<uint8_t>(PixelFate::kSplatted);
      ++st.splatted;
      copy_labels(src[i], i, src[i] % lw, src[i] / lw);
    }
  }
  for (size_t i = 0; i < td.data.size(); ++i) {
    if (!(td.data[i] > 0) && result.fate.data[i] == static_cast<uint8_t>(PixelFate::kNoDepth)) {
      ++st.no_depth;
    }
  }
  MeasureCoverage(labelled, target, target_from_labelled, options, &st);
  if (!residuals.empty()) {
    auto mid = residuals.begin() + residuals.size() / 2;
    std::nth_element(residuals.begin(), mid, residuals.end());
    st.median_abs_residual_m = *mid;
  }
  return result;
}

DepthAgreementCounts CountDepthAgreement(const DepthView& labelled, const DepthView& target,
                                         const Eigen::Matrix4d& labelled_from_target,
                                         const PropagationOptions& options) {
  const CameraIntrinsics& li = labelled.intrinsics;
  const Raster<float>& ld = *labelled.depth_m;
  const Raster<float>& td = *target.depth_m;
  const int lw = li.width, lh = li.height;
  const auto shared_rays = SharedPixelRays(target.intrinsics);
  const std::vector<Eigen::Vector2f>& target_rays = *shared_rays;
  const Eigen::Matrix3f r = labelled_from_target.topLeftCorner<3, 3>().cast<float>();
  const Eigen::Vector3f t = labelled_from_target.topRightCorner<3, 1>().cast<float>();
  const Projector project(li);
  DepthAgreementCounts counts;
  for (size_t i = 0; i < td.data.size(); ++i) {
    const float z = td.data[i];
    if (!(z > 0)) continue;
    const Eigen::Vector2f& ray = target_rays[i];
    const Eigen::Vector3f p_l = r * Eigen::Vector3f(ray.x() * z, ray.y() * z, z) + t;
    if (!(p_l.z() > 1e-6f)) continue;
    double qx, qy;
    project(p_l, &qx, &qy);
    if (!(qx >= -0.5 && qy >= -0.5 && qx < lw - 0.5 && qy < lh - 0.5)) continue;
    int cand_u[4], cand_v[4];
    const int n = Candidates(qx, qy, lw, lh, options.search_2x2, cand_u, cand_v);
    const float tau = static_cast<float>(options.Tau(p_l.z()));
    bool seen = false, agrees = false;
    for (int c = 0; c < n && !agrees; ++c) {
      const float d = ld.data[static_cast<size_t>(cand_v[c]) * lw + cand_u[c]];
      if (!(d > 0)) continue;
      seen = true;
      agrees = std::abs(p_l.z() - d) <= tau;
    }
    counts.compared += seen;
    counts.agreed += agrees;
  }
  return counts;
}

}  // namespace bingrasp
