// Small helpers shared by the render stages: raster reuse and keyed hashing for per-pixel
// patterns (the parallel loop is formats/parallel.h). Results never depend on the thread
// count: each item does the same work with its own random stream whichever thread runs it.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "formats/parallel.h"
#include "formats/random.h"
#include "formats/scene.h"

namespace bingrasp {

// Gives *r the size w x h x c filled with `fill`, reusing its memory when it has the
// size already (fresh multi-megabyte buffers per view cost page faults).
template <typename T>
void ResetRaster(Raster<T>* r, int w, int h, int c, T fill) {
  r->width = w;
  r->height = h;
  r->channels = c;
  r->data.assign(static_cast<size_t>(w) * h * c, fill);
}

// Gives *r the size w x h x c without clearing it, for a raster whose every element the
// caller writes (a fill would be a serial pass over megabytes for nothing).
template <typename T>
void SizeRaster(Raster<T>* r, int w, int h, int c) {
  r->width = w;
  r->height = h;
  r->channels = c;
  r->data.resize(static_cast<size_t>(w) * h * c);
}

// Hash of an integer lattice point: one mix per point (value noise evaluates 4 or 8).
inline float LatticeValue(uint64_t key, int64_t x, int64_t y, int64_t z = 0) {
  const uint64_t h = key ^ (static_cast<uint64_t>(x) * 0x9E3779B97F4A7C15ull) ^
                     (static_cast<uint64_t>(y) * 0xC2B2AE3D27D4EB4Full) ^
                     (static_cast<uint64_t>(z) * 0x165667B19E3779F9ull);
  return HashToUnit(MixBits(h));
}

// Smooth value noise in [0, 1) on a lattice of unit spacing (2D), keyed.
inline float ValueNoise2(uint64_t key, float x, float y) {
  const float fx = std::floor(x), fy = std::floor(y);
  const int64_t ix = static_cast<int64_t>(fx), iy = static_cast<int64_t>(fy);
  float tx = x - fx, ty = y - fy;
  tx = tx * tx * (3 - 2 * tx);
  ty = ty * ty * (3 - 2 * ty);
  const float a = LatticeValue(key, ix, iy), b = LatticeValue(key, ix + 1, iy);
  const float c = LatticeValue(key, ix, iy + 1), d = LatticeValue(key, ix + 1, iy + 1);
  const float bottom = a + (b - a) * tx, top = c + (d - c) * tx;
  return bottom + (top - bottom) * ty;
}

// Smooth value noise in [0, 1) in 3D (solid textures), keyed.
inline float ValueNoise3(uint64_t key, float x, float y, float z) {
  const float fx = std::floor(x), fy = std::floor(y), fz = std::floor(z);
  const int64_t ix = static_cast<int64_t>(fx), iy = static_cast<int64_t>(fy),
                iz = static_cast<int64_t>(fz);
  float t[3] = {x - fx, y - fy, z - fz};
  for (float& s : t) s = s * s * (3 - 2 * s);
  float corner[8];
  for (int i = 0; i < 8; ++i) {
    corner[i] = LatticeValue(key, ix + (i & 1), iy + ((i >> 1) & 1), iz + ((i >> 2) & 1));
  }
  const float x00 = corner[0] + (corner[1] - corner[0]) * t[0];
  const float x10 = corner[2] + (corner[3] - corner[2]) * t[0];
  const float x01 = corner[4] + (corner[5] - corner[4]) * t[0];
  const float x11 = corner[6] + (corner[7] - corner[6]) * t[0];
  const float y0 = x00 + (x10 - x00) * t[1], y1 = x01 + (x11 - x01) * t[1];
  return y0 + (y1 - y0) * t[2];
}

}  // namespace bingrasp
