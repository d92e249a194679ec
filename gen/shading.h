// Colour and texture helpers of the renderer (render and randomisation), below render.h.
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "formats/image.h"

namespace bingrasp {

// A procedural (solid) texture: two colours mixed by a pattern in object or world space.
struct ProceduralTexture {
  int kind = 0;  // 0 none, 1 checker, 2 stripes, 3 value noise, 4 speckle
  Eigen::Vector3f colour_a = Eigen::Vector3f::Ones();    // linear
  Eigen::Vector3f colour_b = Eigen::Vector3f::Zero();    // linear
  float scale_m = 0.02f;                                 // feature size, metres
  Eigen::Vector3f direction = Eigen::Vector3f::UnitX();  // stripes
  uint64_t key = 0;                                      // noise key
};

// sRGB <-> linear (IEC 61966-2-1 transfer function).
float SrgbToLinear(float c);
float LinearToSrgb(float c);
Eigen::Vector3f SrgbToLinear(const Eigen::Vector3f& c);
// Fast table lookups: 8-bit sRGB -> linear, and linear [0, 1] -> 8-bit sRGB (4096 steps).
const float* SrgbToLinearTable();  // 256 entries
uint8_t LinearToSrgb8(float linear);
// The table behind LinearToSrgb8: entry i is the sRGB byte of linear i / 4096.
const uint8_t* LinearToSrgbTable();  // 4097 entries

Eigen::Vector3f RgbToHsv(const Eigen::Vector3f& rgb);  // h in [0, 1)
Eigen::Vector3f HsvToRgb(const Eigen::Vector3f& hsv);

// Linear RGB of a blackbody-like light of `kelvin`, scaled to luminance 1 (a curve fit of
// the Planckian locus in sRGB, valid ~1000-40000 K).
Eigen::Vector3f ColourTemperatureLinear(double kelvin);

// Rec. 709 luminance of a linear colour.
inline float Luminance(const Eigen::Vector3f& c) {
  return 0.2126f * c.x() + 0.7152f * c.y() + 0.0722f * c.z();
}

// The procedural texture's linear colour at a point (object frame for objects, world for
// bin and table).
Eigen::Vector3f EvalProcedural(const ProceduralTexture& t, const Eigen::Vector3f& p_m);

// Bilinear, repeating lookup of an RGB texture at uv (OBJ convention: v = 0 at the image's
// bottom row). Returns linear RGB.
Eigen::Vector3f SampleTexture(const Image8& image, float u, float v);

}  // namespace bingrasp
