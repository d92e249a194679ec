// RGB-D views of a scene by CPU raycasting (Embree): RGB with shadows and domain
// randomisation, exact z-depth, sensor-faulted depth, instance, normal and material maps.
//
// Per scene:   RenderAppearance a = SampleAppearance(geometry, render_options, seed, scene);
//              std::vector<ViewPose> poses = SampleViews(camera_options, bin, seed, scene);
// Per view k:  RenderView(geometry, a, poses[k], render_options, sensor_options, seed, scene,
//                         k, threads, &view_record);
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "formats/config.h"
#include "formats/mesh.h"
#include "formats/scene.h"
#include "gen/camera_sampler.h"
#include "gen/sensor.h"
#include "gen/shading.h"
#include "geometry/primary_cast.h"
#include "geometry/scene_geometry.h"

namespace bingrasp {

class OptionTable;

// Config section `render:`: lights and domain randomisation ranges. A [lo, hi] range is
// sampled uniformly; per scene unless marked per view.
struct RenderOptions {
  int lights_min = 1, lights_max = 4;  // light count per scene
  double area_light_prob = 0.5;        // chance a light is a disc (soft shadows)
  double area_radius_min_m = 0.05, area_radius_max_m = 0.25;  // disc light radius, metres
  double light_height_min_m = 0.8, light_height_max_m = 2.0;  // above the bin floor, metres
  double light_offset_max_m = 1.0;                  // horizontal offset from the bin centre, m
  double intensity_min = 0.5, intensity_max = 1.2;  // irradiance at 1 m, relative (1 = white
                                                    // paper lit to full scale at 1 m)
  double colour_temp_min_k = 3000, colour_temp_max_k = 7500;  // light colour, kelvin
  double ambient_min = 0.08, ambient_max = 0.3;               // ambient irradiance, relative
  double hue_jitter_deg = 12.0;          // object colour hue shift, +-, degrees
  double saturation_jitter = 0.15;       // object saturation scale 1 +- j
  double value_jitter = 0.2;             // object value (brightness) scale 1 +- j
  double procedural_texture_prob = 0.2;  // chance an object gets a procedural texture
  double bin_texture_prob = 0.5;         // chance the bin gets a procedural texture
  double table_texture_prob = 0.7;       // chance the table gets a texture
  std::string texture_dir;               // images for bin/table textures ("" none)
  double texture_image_prob = 0.5;       // chance of an image when texture_dir is set
  double exposure_min_ev = -0.5, exposure_max_ev = 0.5;  // per view, stops
  double rgb_noise_min = 0.0, rgb_noise_max = 0.02;      // per view, sigma, sRGB [0, 1] units
  double blur_min_px = 0.0, blur_max_px = 0.8;           // per view, Gaussian sigma, px
  double specular_min = 0.02, specular_max = 0.15;       // plain surfaces' specular weight
  double shininess_min = 10, shininess_max = 80;         // Blinn-Phong exponent
  double metallic_specular = 0.85;                       // metallic: mirror reflection weight
  double transparent_transmission = 0.85;                // share of light passing a glass surface
  int max_transparent_layers = 6;                        // surfaces a ray passes before it stops
  double background_min = 0.02, background_max = 0.2;    // colour where nothing is hit

  void Declare(OptionTable* table);  // the one declaration of every key (randomization.cpp)
  static RenderOptions FromConfig(const ConfigMap& config);
  void Write(ConfigWriter* writer) const;
  void Check() const;  // throws InputError naming the key
};

struct RenderLight {
  Eigen::Vector3f position_m = Eigen::Vector3f(0, 0, 1.5);  // world
  Eigen::Vector3f radiance_rgb = Eigen::Vector3f::Ones();   // linear, irradiance at 1 m
  float radius_m = 0.0f;                                    // 0 = point light
};

struct SurfaceAppearance {
  std::vector<Eigen::Vector3f> material_linear;  // per mesh material, jittered, linear RGB
  std::vector<Eigen::Vector3f> texture_tint;     // per mesh material: multiplies texels
  ProceduralTexture procedural;                  // replaces colours when kind != 0
  int image_index = -1;                          // bin/table image: RenderAppearance::images
  float image_scale_m = 0.3f;                    // metres per image repeat
  float specular = 0.05f;
  float shininess = 30.0f;
};

// Per-scene appearance: RandomStream(seed, scene_index, "appearance").
struct RenderAppearance {
  std::vector<RenderLight> lights;
  Eigen::Vector3f ambient_rgb = Eigen::Vector3f::Constant(0.15f);
  Eigen::Vector3f background_rgb = Eigen::Vector3f::Constant(0.05f);
  std::vector<SurfaceAppearance> objects;  // objects[i] for instance_id i + 1
  SurfaceAppearance bin, table;
  std::vector<Image8> images;  // loaded texture_dir images this scene uses
};

RenderAppearance SampleAppearance(const SceneGeometry& geometry, const RenderOptions& options,
                                  uint64_t seed, int64_t scene_index);

// Wall time of each stage of RenderView, milliseconds (added to, not reset).
struct RenderTimings {
  double raycast_ms = 0;  // primary rays, transparency continuation
  double shading_ms = 0;  // shadow rays, reflections, colour
  double post_ms = 0;     // exposure, noise, blur, sRGB
  double sensor_ms = 0;   // depth faults
};

// Fills every per-view field of *out: rgb, depth, depth_gt, instance, normals (camera
// frame), material, intrinsics (K, zero distortion), world_from_cam. Per-view randomness:
// RandomStream(seed, scene_index, "render.view.<k>") and one stream per band of 16 rows
// "render.view.<k>.band.<b>" (area-light samples hash the pixel); the images are
// byte-identical for any `threads` (0 = all cores).
void RenderView(const SceneGeometry& geometry, const RenderAppearance& appearance,
                const ViewPose& pose, const RenderOptions& render, const SensorOptions& sensor,
                uint64_t seed, int64_t scene_index, int view_index, int threads, ViewRecord* out,
                RenderTimings* timings = nullptr,
                PrimaryCast* primary = nullptr);  // primary: its hits

// Geometry only (depth_gt, instance; no RGB, no noise): the cheapest pass, for labels-only
// uses and for the benchmark. `single_ray` uses rtcIntersect1 instead of 16-wide packets
// (the packet path must give the same result; tested).
void RenderDepthInstance(const SceneGeometry& geometry, const ViewPose& pose, int threads,
                         Raster<float>* depth_gt, Raster<uint16_t>* instance,
                         bool single_ray = false);

}  // namespace bingrasp
