// Domain randomisation: the render options (ranges) and the per-scene appearance drawn
// from them.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>

#include "formats/error.h"
#include "formats/image_io.h"
#include "formats/options.h"
#include "formats/random.h"
#include "gen/render.h"
#include "gen/shading.h"

namespace bingrasp {
namespace fs = std::filesystem;

namespace {

std::vector<std::string> ImagesIn(const std::string& dir) {
  std::vector<std::string> files;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (!entry.is_regular_file()) continue;
    std::string ext = entry.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
    if (ext == ".png" || ext == ".jpg" || ext == ".jpeg") files.push_back(entry.path().string());
  }
  std::sort(files.begin(), files.end());  // directory order is not stable across machines
  return files;
}

}  // namespace

void RenderOptions::Declare(OptionTable* t) {
  t->AddRange("lights", &lights_min, &lights_max, "lights per scene").Range(1, 4);
  t->Add("area_light_prob", &area_light_prob, "chance a light is a horizontal disc (soft shadows)")
      .Range(0.0, 1.0);
  t->AddRange("area_radius_m", &area_radius_min_m, &area_radius_max_m, "disc light radius")
      .Range(0.0, 2.0);
  t->AddRange("light_height_m", &light_height_min_m, &light_height_max_m,
              "light height above the bin floor")
      .Range(0.1, 20.0);
  t->Add("light_offset_max_m", &light_offset_max_m,
         "horizontal light offset from the bin centre, each of x, y")
      .Range(0.0, 20.0);
  t->AddRange("intensity", &intensity_min, &intensity_max,
              "irradiance at 1 m, relative (1 = full scale on white paper)")
      .Range(0.0, 100.0);
  t->AddRange("colour_temp_k", &colour_temp_min_k, &colour_temp_max_k,
              "light colour (blackbody fit)")
      .Range(1000.0, 40000.0);
  t->AddRange("ambient", &ambient_min, &ambient_max, "ambient irradiance, relative")
      .Range(0.0, 10.0);
  t->Add("hue_jitter_deg", &hue_jitter_deg, "object colour hue shift, +-").Range(0.0, 180.0);
  t->Add("saturation_jitter", &saturation_jitter, "object saturation x (1 +- j)").Range(0.0, 1.0);
  t->Add("value_jitter", &value_jitter, "object value (brightness) x (1 +- j)").Range(0.0, 1.0);
  t->Add("procedural_texture_prob", &procedural_texture_prob,
         "chance an object gets a procedural texture")
      .Range(0.0, 1.0);
  t->Add("bin_texture_prob", &bin_texture_prob, "chance the bin gets a texture").Range(0.0, 1.0);
  t->Add("table_texture_prob", &table_texture_prob, "chance the table gets a texture")
      .Range(0.0, 1.0);
  t->Add("texture_dir", &texture_dir, "folder of .png/.jpg for bin/table (\"\" = none)");
  t->Add("texture_image_prob", &texture_image_prob,
         "chance of an image (not a procedural texture) when texture_dir is set")
      .Range(0.0, 1.0);
  t->AddRange("exposure_ev", &exposure_min_ev, &exposure_max_ev, "per view, stops")
      .Range(-10.0, 10.0);
  t->AddRange("rgb_noise", &rgb_noise_min, &rgb_noise_max, "per view, sigma in sRGB [0, 1] units")
      .Range(0.0, 1.0);
  t->AddRange("blur_px", &blur_min_px, &blur_max_px, "per view, Gaussian sigma").Range(0.0, 10.0);
  t->AddRange("specular", &specular_min, &specular_max, "plain surfaces' specular weight")
      .Range(0.0, 1.0);
  t->AddRange("shininess", &shininess_min, &shininess_max, "Blinn-Phong exponent")
      .Range(1.0, 10000.0);
  t->Add("metallic_specular", &metallic_specular, "metallic: mirror reflection weight")
      .Range(0.0, 1.0);
  t->Add("transparent_transmission", &transparent_transmission,
         "share of light passing a glass surface")
      .Range(0.0, 1.0);
  t->Add("max_transparent_layers", &max_transparent_layers, "surfaces a ray passes before it stops")
      .Range(1, 32);
  t->AddRange("background", &background_min, &background_max, "colour where nothing is hit")
      .Range(0.0, 1.0);
  t->AfterRead([this](const ConfigMap& c) {
    if (texture_dir.empty()) return;
    std::error_code ec;
    if (!fs::is_directory(texture_dir, ec)) {
      c.Fail("texture_dir", "'" + texture_dir + "' is not a folder");
    }
    if (ImagesIn(texture_dir).empty()) {
      c.Fail("texture_dir", "'" + texture_dir + "' holds no .png/.jpg images");
    }
  });
}

RenderOptions RenderOptions::FromConfig(const ConfigMap& c) {
  return ReadOptions<RenderOptions>(c);
}
void RenderOptions::Write(ConfigWriter* w) const { WriteOptions(*this, w); }
void RenderOptions::Check() const { CheckOptions(*this, "render"); }

namespace {

Eigen::Vector3f RandomColourSrgb(RandomStream& rng, double s_max, double v_lo, double v_hi) {
  return HsvToRgb(Eigen::Vector3f(static_cast<float>(rng.Uniform01()),
                                  static_cast<float>(rng.Uniform(0.0, s_max)),
                                  static_cast<float>(rng.Uniform(v_lo, v_hi))));
}

Eigen::Vector3f JitterSrgb(const Eigen::Vector3f& srgb, float dh, float s_scale, float v_scale) {
  Eigen::Vector3f hsv = RgbToHsv(srgb);
  hsv.x() += dh;
  hsv.y() *= s_scale;
  hsv.z() *= v_scale;
  return HsvToRgb(hsv);
}

ProceduralTexture RandomProcedural(RandomStream& rng, const Eigen::Vector3f& a_linear,
                                   double scale_lo_m, double scale_hi_m) {
  ProceduralTexture t;
  t.kind = static_cast<int>(rng.UniformInt(1, 4));
  t.colour_a = a_linear;
  t.colour_b = SrgbToLinear(RandomColourSrgb(rng, 0.9, 0.05, 0.95));
  t.scale_m = static_cast<float>(rng.Uniform(scale_lo_m, scale_hi_m));
  t.direction = Eigen::Vector3f(static_cast<float>(rng.Normal()), static_cast<float>(rng.Normal()),
                                static_cast<float>(rng.Normal()))
                    .normalized();
  if (!t.direction.allFinite()) t.direction = Eigen::Vector3f::UnitX();
  t.key = rng.NextU64();
  return t;
}

// Mean colour of a texture (a sparse grid of texels is enough for a tint).
Eigen::Vector3f MeanTexelSrgb(const Image8& image) {
  Eigen::Vector3f sum = Eigen::Vector3f::Zero();
  int n = 0;
  const int step_x = std::max(1, image.width / 32), step_y = std::max(1, image.height / 32);
  for (int y = 0; y < image.height; y += step_y) {
    for (int x = 0; x < image.width; x += step_x) {
      const uint8_t* p = &image.data[(static_cast<size_t>(y) * image.width + x) * image.channels];
      sum +=
          image.channels >= 3 ? Eigen::Vector3f(p[0], p[1], p[2]) : Eigen::Vector3f::Constant(p[0]);
      ++n;
    }
  }
  return n ? Eigen::Vector3f(sum / (255.0f * n)) : Eigen::Vector3f::Constant(0.5f);
}

// Bin or table: a random colour, then maybe a procedural texture or an image.
SurfaceAppearance RandomSurface(RandomStream& rng, const RenderOptions& o, double texture_prob,
                                double scale_lo_m, double scale_hi_m,
                                const std::vector<std::string>& images, RenderAppearance* out,
                                int* image_slot) {
  SurfaceAppearance s;
  s.material_linear = {SrgbToLinear(RandomColourSrgb(rng, 0.7, 0.15, 0.9))};
  s.texture_tint = {Eigen::Vector3f::Ones()};
  s.specular = static_cast<float>(rng.Uniform(o.specular_min, o.specular_max));
  s.shininess = static_cast<float>(rng.Uniform(o.shininess_min, o.shininess_max));
  if (rng.Bernoulli(texture_prob)) {
    if (!images.empty() && rng.Bernoulli(o.texture_image_prob)) {
      const auto index =
          static_cast<size_t>(rng.UniformInt(0, static_cast<int64_t>(images.size()) - 1));
      *image_slot = static_cast<int>(out->images.size());
      out->images.push_back(ReadImage8(images[index]));
      s.image_scale_m = static_cast<float>(rng.Uniform(0.15, 0.6));
    } else {
      s.procedural = RandomProcedural(rng, s.material_linear[0], scale_lo_m, scale_hi_m);
    }
  }
  return s;
}

}  // namespace

RenderAppearance SampleAppearance(const SceneGeometry& geometry, const RenderOptions& o,
                                  uint64_t seed, int64_t scene_index) {
  o.Check();
  RenderAppearance a;
  RandomStream rng(seed, scene_index, "appearance");
  const Eigen::Matrix4d& world_from_bin = geometry.bin.world_from_bin;
  const int count = static_cast<int>(rng.UniformInt(o.lights_min, o.lights_max));
  for (int i = 0; i < count; ++i) {
    RenderLight light;
    const Eigen::Vector3d p_in_bin(rng.Uniform(-o.light_offset_max_m, o.light_offset_max_m),
                                   rng.Uniform(-o.light_offset_max_m, o.light_offset_max_m),
                                   rng.Uniform(o.light_height_min_m, o.light_height_max_m));
    light.position_m = (world_from_bin * p_in_bin.homogeneous()).head<3>().cast<float>();
    const double kelvin = rng.Uniform(o.colour_temp_min_k, o.colour_temp_max_k);
    // Several lights share the exposure: split the drawn intensity among them.
    const double intensity =
        rng.Uniform(o.intensity_min, o.intensity_max) * 1.6 / (1 + 0.6 * count);
    light.radiance_rgb = ColourTemperatureLinear(kelvin) * static_cast<float>(intensity);
    const bool area = rng.Bernoulli(o.area_light_prob);
    const double radius = rng.Uniform(o.area_radius_min_m, o.area_radius_max_m);
    light.radius_m = area ? static_cast<float>(radius) : 0.0f;
    a.lights.push_back(light);
  }
  const Eigen::Vector3f ambient_tint =
      ColourTemperatureLinear(rng.Uniform(o.colour_temp_min_k, o.colour_temp_max_k));
  a.ambient_rgb = ambient_tint * static_cast<float>(rng.Uniform(o.ambient_min, o.ambient_max));
  a.background_rgb = Eigen::Vector3f::Constant(
      static_cast<float>(rng.Uniform(o.background_min, o.background_max)));

  const std::vector<std::string> images =
      o.texture_dir.empty() ? std::vector<std::string>() : ImagesIn(o.texture_dir);
  int bin_image = -1, table_image = -1;
  a.bin = RandomSurface(rng, o, o.bin_texture_prob, 0.01, 0.06, images, &a, &bin_image);
  a.table = RandomSurface(rng, o, o.table_texture_prob, 0.02, 0.15, images, &a, &table_image);
  a.bin.image_index = bin_image;
  a.table.image_index = table_image;

  for (size_t i = 0; i < geometry.objects.size(); ++i) {
    const ObjectGeometry& object = geometry.objects[i];
    // One stream per object: an object's look does not depend on how many come before it.
    RandomStream orng(seed, scene_index, "appearance.object." + std::to_string(i));
    SurfaceAppearance s;
    const float dh = static_cast<float>(orng.Uniform(-o.hue_jitter_deg, o.hue_jitter_deg) / 360.0);
    const float ds =
        static_cast<float>(1.0 + orng.Uniform(-o.saturation_jitter, o.saturation_jitter));
    const float dv = static_cast<float>(1.0 + orng.Uniform(-o.value_jitter, o.value_jitter));
    const std::vector<Material>& materials = object.asset->mesh.materials;
    for (const Material& m : materials) {
      const Eigen::Vector3f jittered = JitterSrgb(m.base_color_srgb, dh, ds, dv);
      s.material_linear.push_back(SrgbToLinear(jittered));
      Eigen::Vector3f tint = Eigen::Vector3f::Ones();
      if (!m.texture.empty()) {
        const Eigen::Vector3f mean = MeanTexelSrgb(m.texture);
        const Eigen::Vector3f mean_lin = SrgbToLinear(mean);
        const Eigen::Vector3f jit_lin = SrgbToLinear(JitterSrgb(mean, dh, ds, dv));
        for (int k = 0; k < 3; ++k) tint[k] = jit_lin[k] / std::max(1e-3f, mean_lin[k]);
        tint = tint.cwiseMin(4.0f);
      }
      s.texture_tint.push_back(tint);
    }
    if (s.material_linear.empty()) {
      s.material_linear.push_back(Eigen::Vector3f::Constant(0.5f));
      s.texture_tint.push_back(Eigen::Vector3f::Ones());
    }
    s.specular = static_cast<float>(orng.Uniform(o.specular_min, o.specular_max));
    s.shininess = static_cast<float>(orng.Uniform(o.shininess_min, o.shininess_max));
    const bool procedural = orng.Bernoulli(o.procedural_texture_prob);
    if (procedural && object.material == MaterialClass::kOther) {
      s.procedural = RandomProcedural(orng, s.material_linear[0], 0.004, 0.03);
    }
    if (object.material == MaterialClass::kMetallic) {
      s.specular = static_cast<float>(o.metallic_specular);
      s.shininess = 300.0f;
    } else if (object.material == MaterialClass::kTransparent) {
      s.specular = 0.6f;
      s.shininess = 400.0f;
    }
    a.objects.push_back(s);
  }
  return a;
}

}  // namespace bingrasp
