// The view renderer: primary rays in 16-wide packets (4 x 4 pixel tiles) over 32 x 32 pixel
// blocks spread across threads; transparent surfaces continue the ray; shadow rays per
// light in packets; then exposure, blur, noise and sRGB; then the depth sensor's faults.
#include "gen/render.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

#include "formats/error.h"
#include "formats/labels.h"
#include "formats/random.h"
#include "gen/render_parallel.h"
#include "gen/shading.h"

namespace bingrasp {
namespace {

constexpr int kBandRows = 16;
constexpr float kSurfaceOffsetM = 1e-4f;  // lifts secondary rays off their surface

using Clock = std::chrono::steady_clock;
double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// The primary rays and their block/tile layout are geometry/primary_cast.h's, so that
// annotate casting the same view again gets the very same hits.
using Camera = PinholeRays;
using Block = PixelBlock;

std::vector<Block> MakeBlocks(int width, int height) { return MakePixelBlocks(width, height); }

void CheckView(const SceneGeometry& geometry, const ViewPose& pose) {
  const CameraIntrinsics& k = pose.intrinsics;
  if (k.width <= 0 || k.height <= 0 || !(k.fx() > 0) || !(k.fy() > 0) ||
      !pose.world_from_cam.allFinite()) {
    throw InputError(
        "render: view needs a positive image size and focal length and a finite "
        "world_from_cam");
  }
}

uint32_t InstanceOf(const RayHit& hit, size_t num_objects) {
  return (hit.id >= 1 && hit.id <= num_objects) ? hit.id : 0;
}

// Per-object transforms for shading, computed once per view.
struct ObjectFrame {
  Eigen::Matrix4f mesh_from_world;
  Eigen::Matrix3f normal_world_from_mesh;
};

struct Surface {
  Eigen::Vector3f p = Eigen::Vector3f::Zero();    // world
  Eigen::Vector3f ng = Eigen::Vector3f::UnitZ();  // geometric normal, towards the ray origin
  Eigen::Vector3f ns = Eigen::Vector3f::UnitZ();  // shading normal, same side
  Eigen::Vector3f albedo = Eigen::Vector3f::Constant(0.5f);  // linear
  float specular = 0.05f, shininess = 30.0f;
  MaterialClass material = MaterialClass::kOther;
  bool transparent() const { return material == MaterialClass::kTransparent; }
};

struct ShadeContext {
  const SceneGeometry* geometry;
  const RenderAppearance* appearance;
  const RenderOptions* options;
  std::vector<ObjectFrame> frames;
};

Eigen::Vector3f SurfaceAlbedo(const ShadeContext& c, const SurfaceAppearance& s,
                              const Eigen::Vector3f& p_world, const Eigen::Vector3f& ng) {
  if (s.procedural.kind != 0) return EvalProcedural(s.procedural, p_world);
  if (s.image_index >= 0) {
    const Image8& image = c.appearance->images[s.image_index];
    // Planar mapping along the dominant axis of the face.
    const Eigen::Vector3f a = ng.cwiseAbs();
    float x, y;
    if (a.z() >= a.x() && a.z() >= a.y()) {
      x = p_world.x(), y = p_world.y();
    } else if (a.x() >= a.y()) {
      x = p_world.y(), y = p_world.z();
    } else {
      x = p_world.x(), y = p_world.z();
    }
    return SampleTexture(image, x / s.image_scale_m, y / s.image_scale_m);
  }
  return s.material_linear[0];
}

// Writes *out in place: a returned Surface is copied out of a temporary that was just
// written in pieces, which stalls on store forwarding.
void EvalSurface(const ShadeContext& c, const Ray& ray, const RayHit& hit, Surface* out) {
  Surface& s = *out;
  s.p = ray.origin + ray.dir * hit.t;
  s.ng = hit.normal_world;
  s.ns = s.ng;
  const size_t n_objects = c.geometry->objects.size();
  if (hit.id >= 1 && hit.id <= n_objects) {
    const size_t i = hit.id - 1;
    const ObjectGeometry& object = c.geometry->objects[i];
    const SurfaceAppearance& look = c.appearance->objects[i];
    const TriangleMesh& mesh = object.asset->mesh;
    const Eigen::Vector3i& tri = mesh.triangles[hit.prim];
    const float b1 = hit.barycentric.x(), b2 = hit.barycentric.y(), b0 = 1.0f - b1 - b2;
    if (mesh.normals.size() == mesh.positions_m.size()) {
      const Eigen::Vector3f n_mesh =
          b0 * mesh.normals[tri[0]] + b1 * mesh.normals[tri[1]] + b2 * mesh.normals[tri[2]];
      Eigen::Vector3f n = c.frames[i].normal_world_from_mesh * n_mesh;
      const float len = n.norm();
      if (len > 1e-12f) {
        n /= len;
        if (n.dot(s.ng) < 0) n = -n;
        s.ns = n;
      }
    }
    const int mi = (static_cast<size_t>(hit.prim) < mesh.triangle_material.size())
                       ? mesh.triangle_material[hit.prim]
                       : 0;
    const int m = (mi >= 0 && mi < static_cast<int>(look.material_linear.size())) ? mi : 0;
    if (look.procedural.kind != 0) {
      const Eigen::Vector3f p_mesh = (c.frames[i].mesh_from_world * s.p.homogeneous()).head<3>();
      s.albedo = EvalProcedural(look.procedural, p_mesh);
    } else if (m < static_cast<int>(mesh.materials.size()) && !mesh.materials[m].texture.empty() &&
               mesh.uvs.size() == mesh.positions_m.size()) {
      const Eigen::Vector2f uv =
          b0 * mesh.uvs[tri[0]] + b1 * mesh.uvs[tri[1]] + b2 * mesh.uvs[tri[2]];
      s.albedo = SampleTexture(mesh.materials[m].texture, uv.x(), uv.y())
                     .cwiseProduct(look.texture_tint[m]);
    } else {
      s.albedo = look.material_linear[m];
    }
    s.specular = look.specular;
    s.shininess = look.shininess;
    s.material = object.material;
  } else {
    const SurfaceAppearance& look = hit.id == kHitTable ? c.appearance->table : c.appearance->bin;
    s.albedo = SurfaceAlbedo(c, look, s.p, s.ng);
    s.specular = look.specular;
    s.shininess = look.shininess;
    s.material = MaterialClass::kOther;
  }
}

// Point on light `l` used by a pixel's shadow ray (a disc light is sampled per pixel).
Eigen::Vector3f LightPoint(const RenderLight& light, uint64_t key) {
  if (light.radius_m <= 0) return light.position_m;
  const uint64_t h = MixBits(key);
  const float r = light.radius_m * std::sqrt(HashToUnit(h));
  const float a = 6.2831853f * HashToUnit(MixBits(h + 1));
  return light.position_m + Eigen::Vector3f(r * std::cos(a), r * std::sin(a), 0.0f);
}

// Blinn-Phong highlight, energy-normalised so a sharper lobe is brighter, not dimmer.
float Highlight(const Surface& s, const Eigen::Vector3f& l, const Eigen::Vector3f& to_eye) {
  const Eigen::Vector3f h = (l + to_eye).normalized();
  const float ndh = s.ns.dot(h);
  // ndh^n < 1e-4 when (1 - ndh) n > 9.2: skip the pow() for most pixels.
  if (ndh <= 0.0f || (1.0f - ndh) * s.shininess > 9.2f) return 0.0f;
  return s.specular * (s.shininess + 8.0f) / 25.1327f * std::pow(ndh, s.shininess);
}

// Colour of a surface lit by every light without shadows (reflections, glass highlights).
Eigen::Vector3f UnshadowedDiffuse(const RenderAppearance& a, const Surface& s) {
  Eigen::Vector3f e = a.ambient_rgb;
  for (const RenderLight& light : a.lights) {
    const Eigen::Vector3f L = light.position_m - s.p;
    const float d2 = L.squaredNorm();
    const float ndl = std::max(0.0f, s.ns.dot(L) / std::sqrt(d2));
    e += light.radiance_rgb * (ndl / d2);
  }
  return s.albedo.cwiseProduct(e);
}

float Fresnel(float cos_theta) {
  const float m = 1.0f - std::clamp(cos_theta, 0.0f, 1.0f);
  return 0.04f + 0.96f * m * m * m * m * m;  // Schlick, glass F0 = 0.04
}

// What one pixel resolved to before shadows.
struct PixelState {
  bool has_final = false;  // an opaque (or last transparent) surface to shade: surfaces[i]
  Eigen::Vector3f to_eye = Eigen::Vector3f::Zero();
  Eigen::Vector3f accum = Eigen::Vector3f::Zero();       // light added by glass surfaces
  Eigen::Vector3f throughput = Eigen::Vector3f::Ones();  // glass tint on what lies behind
  Eigen::Vector3f reflected = Eigen::Vector3f::Zero();   // metallic: mirror colour
};

struct ViewBuffers {
  Raster<float> linear;        // H x W x 3
  Raster<float> depth_behind;  // for the sensor
  Raster<float> albedo;        // luminance, for the sensor
};

void PrimaryPass(const SceneGeometry& geometry, const Camera& cam, const Block& b, bool single_ray,
                 std::vector<std::pair<int, int>>* pixels, std::vector<Ray>* rays,
                 std::vector<float>* dz, std::vector<RayHit>* hits) {
  BlockPixels(b, pixels);
  rays->resize(pixels->size());
  dz->resize(pixels->size());
  for (size_t i = 0; i < pixels->size(); ++i) {
    cam.PixelRay((*pixels)[i].first, (*pixels)[i].second, &(*rays)[i], &(*dz)[i]);
  }
  if (single_ray) {
    hits->resize(rays->size());
    for (size_t i = 0; i < rays->size(); ++i) (*hits)[i] = geometry.raycast.Intersect((*rays)[i]);
  } else {
    geometry.raycast.IntersectMany(*rays, hits);
  }
}

}  // namespace

void RenderDepthInstance(const SceneGeometry& geometry, const ViewPose& pose, int threads,
                         Raster<float>* depth_gt, Raster<uint16_t>* instance, bool single_ray) {
  CheckView(geometry, pose);
  const Camera cam(pose.intrinsics, pose.world_from_cam);
  *depth_gt = Raster<float>(cam.width, cam.height, 1, 0.0f);
  *instance = Raster<uint16_t>(cam.width, cam.height, 1, 0);
  const std::vector<Block> blocks = MakeBlocks(cam.width, cam.height);
  const size_t n_objects = geometry.objects.size();
  ParallelFor(static_cast<int>(blocks.size()), threads, [&](int bi) {
    thread_local std::vector<std::pair<int, int>> pixels;
    thread_local std::vector<Ray> rays;
    thread_local std::vector<float> dz;
    thread_local std::vector<RayHit> hits;
    PrimaryPass(geometry, cam, blocks[bi], single_ray, &pixels, &rays, &dz, &hits);
    for (size_t i = 0; i < pixels.size(); ++i) {
      const auto [u, v] = pixels[i];
      if (!hits[i].hit()) continue;
      depth_gt->at(u, v) = hits[i].t * dz[i];
      instance->at(u, v) = static_cast<uint16_t>(InstanceOf(hits[i], n_objects));
    }
  });
}

void RenderView(const SceneGeometry& geometry, const RenderAppearance& appearance,
                const ViewPose& pose, const RenderOptions& options, const SensorOptions& sensor,
                uint64_t seed, int64_t scene_index, int view_index, int threads, ViewRecord* out,
                RenderTimings* timings, PrimaryCast* primary) {
  CheckView(geometry, pose);
  if (appearance.objects.size() != geometry.objects.size()) {
    throw WorkError("render: the appearance was sampled for another scene (" +
                    std::to_string(appearance.objects.size()) + " objects, scene has " +
                    std::to_string(geometry.objects.size()) + ")");
  }
  const Camera cam(pose.intrinsics, pose.world_from_cam);
  const int W = cam.width, H = cam.height;
  out->intrinsics = pose.intrinsics;
  out->intrinsics.distortion = {0, 0, 0, 0, 0};
  out->world_from_cam = pose.world_from_cam;
  // Every pixel of these is written by its block below, misses included.
  SizeRaster<float>(&out->depth_gt, W, H, 1);
  SizeRaster<uint16_t>(&out->instance, W, H, 1);
  SizeRaster<float>(&out->normals, W, H, 3);
  SizeRaster<uint8_t>(&out->material, W, H, 1);
  if (primary != nullptr) ResetPrimaryCast(W, H, primary);
  // Scratch of the calling thread, reused view after view. (A reference, so the worker
  // lambdas see the caller's buffers, not their own thread's.)
  thread_local ViewBuffers caller_buffers;
  ViewBuffers& buf = caller_buffers;
  SizeRaster<float>(&buf.linear, W, H, 3);
  SizeRaster<float>(&buf.depth_behind, W, H, 1);
  SizeRaster<float>(&buf.albedo, W, H, 1);

  ShadeContext ctx{&geometry, &appearance, &options, {}};
  for (const ObjectGeometry& object : geometry.objects) {
    ObjectFrame f;
    f.mesh_from_world = object.world_from_mesh.inverse().cast<float>();
    f.normal_world_from_mesh =
        object.world_from_mesh.topLeftCorner<3, 3>().inverse().transpose().cast<float>();
    ctx.frames.push_back(f);
  }
  const size_t n_objects = geometry.objects.size();
  const Eigen::Matrix3f cam_from_world_rot = cam.world_from_cam_rot.transpose();
  const uint64_t view_key = HashKey(seed, scene_index, view_index, 0x52454e44);  // "REND"
  const std::vector<Block> blocks = MakeBlocks(W, H);
  const int n_lights = static_cast<int>(appearance.lights.size());

  std::vector<double> raycast_ms(blocks.size(), 0.0), shade_ms(blocks.size(), 0.0);
  const auto t_blocks = Clock::now();
  ParallelFor(static_cast<int>(blocks.size()), threads, [&](int bi) {
    thread_local std::vector<std::pair<int, int>> pixels;
    thread_local std::vector<Ray> rays, shadow_rays, next_rays;
    thread_local std::vector<float> dz;
    thread_local std::vector<RayHit> hits, next_hits;
    thread_local std::vector<PixelState> states;
    thread_local std::vector<int> shadow_owner, active, next_owner;
    thread_local std::vector<uint8_t> occluded;
    thread_local std::vector<Eigen::Vector3f> direct;
    thread_local std::vector<Surface> surfaces;
    const auto t0 = Clock::now();
    PrimaryPass(geometry, cam, blocks[bi], false, &pixels, &rays, &dz, &hits);
    if (primary != nullptr) StorePrimaryHits(pixels, rays, hits, primary);
    const size_t n = pixels.size();
    states.assign(n, PixelState());
    surfaces.resize(n);
    active.clear();
    // Local pointers: a byte store (material) may alias anything, so members and captures
    // would be loaded again after each one.
    float* depth_gt = out->depth_gt.data.data();
    uint16_t* instance = out->instance.data.data();
    uint8_t* material = out->material.data.data();
    float* normals = out->normals.data.data();
    const std::pair<int, int>* pixel = pixels.data();
    const RayHit* hit = hits.data();
    const Ray* ray = rays.data();
    const float* ray_dz = dz.data();
    PixelState* state = states.data();
    Surface* surface = surfaces.data();
    const Eigen::Matrix3f& r = cam_from_world_rot;
    for (size_t i = 0; i < n; ++i) {
      const size_t at = static_cast<size_t>(pixel[i].second) * W + pixel[i].first;
      const RayHit& first = hit[i];
      state[i].to_eye = -ray[i].dir;
      if (!first.hit()) {
        depth_gt[at] = 0.0f;
        instance[at] = 0;
        material[at] = kMaterialNone;
        for (int k = 0; k < 3; ++k) normals[3 * at + k] = 0.0f;
        continue;
      }
      depth_gt[at] = first.t * ray_dz[i];
      const uint32_t inst = InstanceOf(first, n_objects);
      instance[at] = static_cast<uint16_t>(inst);
      material[at] =
          inst ? static_cast<uint8_t>(geometry.objects[inst - 1].material) : kMaterialNone;
      EvalSurface(ctx, ray[i], first, &surface[i]);
      const Eigen::Vector3f& ns = surface[i].ns;
      Mul3(r, ns.x(), ns.y(), ns.z(), &normals[3 * at]);
      active.push_back(static_cast<int>(i));
    }
    // Glass: add its reflection and highlights, tint what lies behind, and continue the
    // same ray (no refraction, so depth stays t * dz) -- all glass pixels of the block at
    // once, layer by layer, in packets.
    const Eigen::Vector3f env = appearance.ambient_rgb + appearance.background_rgb;
    for (int layer = 0; layer <= options.max_transparent_layers && !active.empty(); ++layer) {
      next_rays.clear();
      next_owner.clear();
      for (int i : active) {
        const Surface& sf = surfaces[i];
        PixelState& st = states[i];
        if (!sf.transparent() || layer == options.max_transparent_layers) {
          const auto [u, v] = pixels[i];
          buf.depth_behind.at(u, v) = hits[i].t * dz[i];
          buf.albedo.at(u, v) = Luminance(sf.albedo);
          st.has_final = true;
          continue;
        }
        const float fresnel = Fresnel(std::abs(sf.ns.dot(st.to_eye)));
        Eigen::Vector3f glint = Eigen::Vector3f::Zero();
        for (const RenderLight& light : appearance.lights) {
          const Eigen::Vector3f L = light.position_m - sf.p;
          const float d2 = L.squaredNorm();
          const Eigen::Vector3f l = L / std::sqrt(d2);
          if (sf.ns.dot(l) > 0) glint += light.radiance_rgb * (Highlight(sf, l, st.to_eye) / d2);
        }
        st.accum += st.throughput.cwiseProduct(glint + fresnel * env);
        const float peak = std::max(1e-3f, sf.albedo.maxCoeff());
        const Eigen::Vector3f tint = (Eigen::Vector3f::Constant(0.5f) + 0.5f * sf.albedo / peak) *
                                     static_cast<float>(options.transparent_transmission) *
                                     (1.0f - fresnel);
        st.throughput = st.throughput.cwiseProduct(tint);
        Ray r = rays[i];
        r.tmin = hits[i].t + kSurfaceOffsetM;
        next_rays.push_back(r);
        next_owner.push_back(i);
      }
      if (next_rays.empty()) break;
      geometry.raycast.IntersectMany(next_rays, &next_hits);
      active.clear();
      for (size_t k = 0; k < next_rays.size(); ++k) {
        const int i = next_owner[k];
        if (!next_hits[k].hit()) {
          // Seen through to nothing: the background shows, tinted.
          states[i].accum += states[i].throughput.cwiseProduct(appearance.background_rgb);
          states[i].throughput.setZero();
          continue;
        }
        hits[i] = next_hits[k];
        EvalSurface(ctx, next_rays[k], next_hits[k], &surfaces[i]);
        active.push_back(i);
      }
    }
    // Metal: one mirror bounce, in packets, lit without shadows.
    next_rays.clear();
    next_owner.clear();
    for (size_t i = 0; i < n; ++i) {
      const PixelState& st = states[i];
      if (!st.has_final || surfaces[i].material != MaterialClass::kMetallic) continue;
      const Surface& sf = surfaces[i];
      const Eigen::Vector3f d = -st.to_eye;
      Ray mirror;
      mirror.origin = sf.p + sf.ng * kSurfaceOffsetM;
      mirror.dir = (d - 2.0f * d.dot(sf.ns) * sf.ns).normalized();
      next_rays.push_back(mirror);
      next_owner.push_back(static_cast<int>(i));
    }
    if (!next_rays.empty()) {
      geometry.raycast.IntersectMany(next_rays, &next_hits);
      for (size_t k = 0; k < next_rays.size(); ++k) {
        const RayHit& rh = next_hits[k];
        if (!rh.hit()) {
          states[next_owner[k]].reflected = env;
          continue;
        }
        Surface seen;
        EvalSurface(ctx, next_rays[k], rh, &seen);
        states[next_owner[k]].reflected = UnshadowedDiffuse(appearance, seen);
      }
    }
    const auto t1 = Clock::now();
    // Direct light with shadows, one light at a time in packets. Plain floats in Eigen's
    // order (Dot3): these two loops run per pixel, and Eigen's 3-vectors compiled here to
    // partial SIMD copies that stall on store forwarding.
    direct.assign(n, Eigen::Vector3f::Zero());
    for (int li = 0; li < n_lights; ++li) {
      const RenderLight& light = appearance.lights[li];
      const Eigen::Vector3f& centre = light.position_m;
      const bool area = light.radius_m > 0;
      shadow_rays.resize(n);
      shadow_owner.resize(n);
      size_t n_shadow = 0;
      for (size_t i = 0; i < n; ++i) {
        if (!states[i].has_final) continue;
        const Surface& s = surfaces[i];
        float lx = centre.x(), ly = centre.y(), lz = centre.z();
        if (area) {
          const auto [u, v] = pixels[i];
          const Eigen::Vector3f target =
              LightPoint(light, HashKey(view_key, static_cast<int64_t>(v) * W + u, li));
          lx = target.x(), ly = target.y(), lz = target.z();
        }
        lx -= s.p.x(), ly -= s.p.y(), lz -= s.p.z();
        const float dist = std::sqrt(Dot3(lx, ly, lz, lx, ly, lz));
        lx /= dist, ly /= dist, lz /= dist;
        if (Dot3(s.ns, lx, ly, lz) <= 0 || Dot3(s.ng, lx, ly, lz) <= 0) continue;
        Ray& r = shadow_rays[n_shadow];
        r.origin = s.p + s.ng * kSurfaceOffsetM;
        r.dir = {lx, ly, lz};
        r.tmin = 0.0f;
        r.tmax = dist - 2 * kSurfaceOffsetM;
        shadow_owner[n_shadow++] = static_cast<int>(i);
      }
      shadow_rays.resize(n_shadow);
      geometry.raycast.OccludedMany(shadow_rays, &occluded);
      for (size_t k = 0; k < n_shadow; ++k) {
        if (occluded[k]) continue;
        const int i = shadow_owner[k];
        const Surface& s = surfaces[i];
        // Falloff with the distance to the light's centre, as for an unshadowed surface.
        const float tx = centre.x() - s.p.x(), ty = centre.y() - s.p.y(), tz = centre.z() - s.p.z();
        const float d2 = Dot3(tx, ty, tz, tx, ty, tz);
        const Eigen::Vector3f& l = shadow_rays[k].dir;
        const float ndl = Dot3(s.ns, l.x(), l.y(), l.z());
        const bool metal = s.material == MaterialClass::kMetallic;
        const float kd = metal ? 0.15f * ndl : ndl;
        const float spec = Highlight(s, l, states[i].to_eye) * ndl;
        for (int c = 0; c < 3; ++c) {
          const float spec_c = metal ? s.albedo[c] * spec : spec;
          direct[i][c] += light.radiance_rgb[c] * (s.albedo[c] * kd + spec_c) / d2;
        }
      }
    }
    for (size_t i = 0; i < n; ++i) {
      const PixelState& st = states[i];
      const auto [u, v] = pixels[i];
      if (!st.has_final) {  // no last surface: nothing for the sensor there
        buf.depth_behind.at(u, v) = 0.0f;
        buf.albedo.at(u, v) = 1.0f;
      }
      Eigen::Vector3f c;
      if (!st.has_final && !hits[i].hit()) {
        c = appearance.background_rgb;
      } else if (!st.has_final) {
        c = st.accum;
      } else {
        const Surface& s = surfaces[i];
        const bool metal = s.material == MaterialClass::kMetallic;
        Eigen::Vector3f surface =
            s.albedo.cwiseProduct(appearance.ambient_rgb) * (metal ? 0.15f : 1.0f);
        surface += direct[i];
        if (metal) surface += s.specular * s.albedo.cwiseProduct(st.reflected);
        c = st.accum + st.throughput.cwiseProduct(surface);
      }
      for (int k = 0; k < 3; ++k) buf.linear.at(u, v, k) = c[k];
    }
    raycast_ms[bi] = std::chrono::duration<double, std::milli>(t1 - t0).count();
    shade_ms[bi] = MsSince(t1);
  });
  const double blocks_ms = MsSince(t_blocks);

  // Post: exposure, lens blur, sensor noise, sRGB. Per-view draws first, in a fixed order.
  const auto t_post = Clock::now();
  RandomStream view_rng(seed, scene_index, "render.view." + std::to_string(view_index));
  const float exposure = static_cast<float>(
      std::exp2(view_rng.Uniform(options.exposure_min_ev, options.exposure_max_ev)));
  const double noise_sigma = view_rng.Uniform(options.rgb_noise_min, options.rgb_noise_max);
  const double blur_sigma = view_rng.Uniform(options.blur_min_px, options.blur_max_px);
  const int bands = (H + kBandRows - 1) / kBandRows;
  if (blur_sigma > 0.05) {
    const int radius = static_cast<int>(std::ceil(2.5 * blur_sigma));
    std::vector<float> kernel(2 * radius + 1);
    float sum = 0;
    for (int k = -radius; k <= radius; ++k) {
      kernel[k + radius] = static_cast<float>(std::exp(-0.5 * k * k / (blur_sigma * blur_sigma)));
      sum += kernel[k + radius];
    }
    for (float& k : kernel) k /= sum;
    thread_local Raster<float> caller_tmp;
    Raster<float>& tmp = caller_tmp;
    SizeRaster<float>(&tmp, W, H, 3);  // the row pass writes all of it
    const int row = 3 * W;
    // Rows: pad each with its edge pixels, then a contiguous (vectorisable) weighted sum.
    ParallelFor(bands, threads, [&](int b) {
      std::vector<float> padded(3 * (W + 2 * radius));
      for (int v = b * kBandRows; v < std::min(H, (b + 1) * kBandRows); ++v) {
        const float* in = &buf.linear.data[static_cast<size_t>(v) * row];
        for (int u = -radius; u < W + radius; ++u) {
          const int src = std::clamp(u, 0, W - 1);
          for (int c = 0; c < 3; ++c) padded[3 * (u + radius) + c] = in[3 * src + c];
        }
        float* o = &tmp.data[static_cast<size_t>(v) * row];
        for (int i = 0; i < row; ++i) o[i] = 0.0f;
        for (int k = 0; k <= 2 * radius; ++k) {
          const float w = kernel[k];
          const float* p = &padded[3 * k];
          for (int i = 0; i < row; ++i) o[i] += w * p[i];
        }
      }
    });
    ParallelFor(bands, threads, [&](int b) {
      for (int v = b * kBandRows; v < std::min(H, (b + 1) * kBandRows); ++v) {
        float* o = &buf.linear.data[static_cast<size_t>(v) * row];
        for (int i = 0; i < row; ++i) o[i] = 0.0f;
        for (int k = -radius; k <= radius; ++k) {
          const float w = kernel[k + radius];
          const float* p = &tmp.data[static_cast<size_t>(std::clamp(v + k, 0, H - 1)) * row];
          for (int i = 0; i < row; ++i) o[i] += w * p[i];
        }
      }
    });
  }
  SizeRaster<uint8_t>(&out->rgb, W, H, 3);  // every byte written below
  const float noise_255 = static_cast<float>(noise_sigma * 255.0);
  const uint8_t* to_srgb = LinearToSrgbTable();
  const float scale = exposure * 4096.0f;
  ParallelFor(bands, threads, [&](int b) {
    PixelRng rng(
        RandomStream(seed, scene_index,
                     "render.view." + std::to_string(view_index) + ".band." + std::to_string(b))
            .NextU64());
    const int v0 = b * kBandRows, v1 = std::min(H, (b + 1) * kBandRows);
    const size_t i0 = static_cast<size_t>(v0) * W * 3, i1 = static_cast<size_t>(v1) * W * 3;
    const float* in = buf.linear.data.data();
    uint8_t* rgb = out->rgb.data.data();
    for (size_t i = i0; i < i1; ++i) {
      const float x = in[i] * scale;  // NaN compares false: black
      const int index = x > 0.0f ? static_cast<int>(std::min(x, 4096.0f) + 0.5f) : 0;
      float value = to_srgb[index];
      if (noise_255 > 0) {
        value += noise_255 * rng.QuickNormal();
        value = std::clamp(value, 0.0f, 255.0f);
      }
      rgb[i] = static_cast<uint8_t>(value + 0.5f);
    }
  });
  const double post_ms = MsSince(t_post);

  const auto t_sensor = Clock::now();
  SensorInputs in;
  in.depth_gt = &out->depth_gt;
  in.depth_behind = &buf.depth_behind;
  in.material = &out->material;
  in.normals = &out->normals;
  in.albedo = &buf.albedo;
  in.intrinsics = &out->intrinsics;
  ApplySensorFaults(sensor, in, seed, scene_index, view_index, threads, &out->depth);
  const double sensor_ms = MsSince(t_sensor);

  if (timings) {
    double r = 0, s = 0;
    for (size_t i = 0; i < blocks.size(); ++i) r += raycast_ms[i], s += shade_ms[i];
    const double share = (r + s) > 0 ? r / (r + s) : 0.5;
    timings->raycast_ms += blocks_ms * share;
    timings->shading_ms += blocks_ms * (1 - share);
    timings->post_ms += post_ms;
    timings->sensor_ms += sensor_ms;
  }
}

}  // namespace bingrasp
