#include "gen/shading.h"

#include <algorithm>
#include <cmath>

#include "gen/render_parallel.h"

namespace bingrasp {

float SrgbToLinear(float c) {
  return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}

float LinearToSrgb(float c) {
  c = std::clamp(c, 0.0f, 1.0f);
  return c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1.0f / 2.4f) - 0.055f;
}

Eigen::Vector3f SrgbToLinear(const Eigen::Vector3f& c) {
  return {SrgbToLinear(c.x()), SrgbToLinear(c.y()), SrgbToLinear(c.z())};
}

namespace {
constexpr int kLinearSteps = 4096;

struct Tables {
  float to_linear[256];
  uint8_t to_srgb[kLinearSteps + 1];
  Tables() {
    for (int i = 0; i < 256; ++i) to_linear[i] = SrgbToLinear(i / 255.0f);
    for (int i = 0; i <= kLinearSteps; ++i) {
      to_srgb[i] = static_cast<uint8_t>(
          std::lround(255.0f * LinearToSrgb(static_cast<float>(i) / kLinearSteps)));
    }
  }
};

const Tables& GetTables() {
  static const Tables tables;
  return tables;
}
}  // namespace

const float* SrgbToLinearTable() { return GetTables().to_linear; }
const uint8_t* LinearToSrgbTable() { return GetTables().to_srgb; }

uint8_t LinearToSrgb8(float linear) {
  // NaN compares false: maps to 0.
  const float x = linear > 0.0f ? std::min(linear, 1.0f) : 0.0f;
  return GetTables().to_srgb[static_cast<int>(x * kLinearSteps + 0.5f)];
}

Eigen::Vector3f RgbToHsv(const Eigen::Vector3f& c) {
  const float mx = c.maxCoeff(), mn = c.minCoeff(), d = mx - mn;
  float h = 0;
  if (d > 1e-8f) {
    if (mx == c.x()) {
      h = (c.y() - c.z()) / d;
    } else if (mx == c.y()) {
      h = 2 + (c.z() - c.x()) / d;
    } else {
      h = 4 + (c.x() - c.y()) / d;
    }
    h /= 6;
    if (h < 0) h += 1;
  }
  return {h, mx > 0 ? d / mx : 0.0f, mx};
}

Eigen::Vector3f HsvToRgb(const Eigen::Vector3f& hsv) {
  const float h = (hsv.x() - std::floor(hsv.x())) * 6, s = std::clamp(hsv.y(), 0.0f, 1.0f);
  const float v = std::clamp(hsv.z(), 0.0f, 1.0f);
  const int i = static_cast<int>(h) % 6;
  const float f = h - std::floor(h), p = v * (1 - s), q = v * (1 - s * f),
              t = v * (1 - s * (1 - f));
  switch (i) {
    case 0:
      return {v, t, p};
    case 1:
      return {q, v, p};
    case 2:
      return {p, v, t};
    case 3:
      return {p, q, v};
    case 4:
      return {t, p, v};
    default:
      return {v, p, q};
  }
}

Eigen::Vector3f ColourTemperatureLinear(double kelvin) {
  // Piecewise fit of blackbody colour in 8-bit sRGB (the widely used fit published by
  // Tanner Helland, 2012), then linearised and normalised to unit luminance.
  const double t = std::clamp(kelvin, 1000.0, 40000.0) / 100.0;
  double r, g, b;
  if (t <= 66) {
    r = 255;
    g = 99.4708025861 * std::log(t) - 161.1195681661;
    b = t <= 19 ? 0 : 138.5177312231 * std::log(t - 10) - 305.0447927307;
  } else {
    r = 329.698727446 * std::pow(t - 60, -0.1332047592);
    g = 288.1221695283 * std::pow(t - 60, -0.0755148492);
    b = 255;
  }
  Eigen::Vector3f srgb(static_cast<float>(std::clamp(r, 0.0, 255.0) / 255),
                       static_cast<float>(std::clamp(g, 0.0, 255.0) / 255),
                       static_cast<float>(std::clamp(b, 0.0, 255.0) / 255));
  Eigen::Vector3f lin = SrgbToLinear(srgb);
  return lin / std::max(1e-6f, Luminance(lin));
}

Eigen::Vector3f EvalProcedural(const ProceduralTexture& t, const Eigen::Vector3f& p_m) {
  const Eigen::Vector3f q = p_m / t.scale_m;
  switch (t.kind) {
    case 1: {
      const int64_t parity = static_cast<int64_t>(std::floor(q.x())) +
                             static_cast<int64_t>(std::floor(q.y())) +
                             static_cast<int64_t>(std::floor(q.z()));
      return (parity & 1) ? t.colour_b : t.colour_a;
    }
    case 2: {
      const float s = q.dot(t.direction);
      return (s - std::floor(s)) < 0.5f ? t.colour_a : t.colour_b;
    }
    case 3: {
      const float n = ValueNoise3(t.key, q.x(), q.y(), q.z());
      return t.colour_a + (t.colour_b - t.colour_a) * n;
    }
    case 4: {
      const float n = ValueNoise3(t.key, 4 * q.x(), 4 * q.y(), 4 * q.z());
      return n > 0.72f ? t.colour_b : t.colour_a;
    }
    default:
      return t.colour_a;
  }
}

Eigen::Vector3f SampleTexture(const Image8& image, float u, float v) {
  const float* lin = SrgbToLinearTable();
  const int w = image.width, h = image.height, c = image.channels;
  float x = u * w - 0.5f, y = (1.0f - v) * h - 0.5f;
  if (!std::isfinite(x) || !std::isfinite(y)) return Eigen::Vector3f::Constant(0.5f);
  const float fx = std::floor(x), fy = std::floor(y);
  const float tx = x - fx, ty = y - fy;
  auto wrap = [](int64_t i, int n) {
    return (i >= 0 && i < n) ? static_cast<int>(i) : static_cast<int>(((i % n) + n) % n);
  };
  const int x0 = wrap(static_cast<int64_t>(fx), w), x1 = wrap(static_cast<int64_t>(fx) + 1, w);
  const int y0 = wrap(static_cast<int64_t>(fy), h), y1 = wrap(static_cast<int64_t>(fy) + 1, h);
  auto texel = [&](int xx, int yy) {
    const uint8_t* p = &image.data[(static_cast<size_t>(yy) * w + xx) * c];
    return c >= 3 ? Eigen::Vector3f(lin[p[0]], lin[p[1]], lin[p[2]])
                  : Eigen::Vector3f::Constant(lin[p[0]]);
  };
  const Eigen::Vector3f top = texel(x0, y0) * (1 - tx) + texel(x1, y0) * tx;
  const Eigen::Vector3f bottom = texel(x0, y1) * (1 - tx) + texel(x1, y1) * tx;
  return top * (1 - ty) + bottom * ty;
}

}  // namespace bingrasp
