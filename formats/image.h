// The one in-memory image type: row-major, channels interleaved. Scene rasters (depth,
// labels, scores) and decoded textures (Image8: 8-bit RGB) are all Raster<T>.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace bingrasp {

// A row-major H x W x C image of T.
template <typename T>
struct Raster {
  int width = 0;
  int height = 0;
  int channels = 1;
  std::vector<T> data;
  Raster() = default;
  Raster(int w, int h, int c = 1, T fill = T())
      : width(w), height(h), channels(c), data(static_cast<size_t>(w) * h * c, fill) {}
  T& at(int u, int v, int c = 0) {
    return data[(static_cast<size_t>(v) * width + u) * channels + c];
  }
  const T& at(int u, int v, int c = 0) const {
    return data[(static_cast<size_t>(v) * width + u) * channels + c];
  }
  bool empty() const { return data.empty(); }
};

// An 8-bit image (textures: RGB, channels 3).
using Image8 = Raster<uint8_t>;

}  // namespace bingrasp
