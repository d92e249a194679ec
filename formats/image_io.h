// PNG image export and import (OpenCV stays inside).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "formats/mesh.h"
#include "formats/scene.h"

namespace bingrasp {

// All writers are atomic (temporary name, then rename) and throw WorkError on failure.
void WritePngRgb(const std::string& path, const Raster<uint8_t>& rgb);  // H x W x 3
// Raw single-channel PNGs: values as they are (masks, label maps, bit masks).
void WritePngGray8(const std::string& path, const Raster<uint8_t>& gray);
void WritePng16(const std::string& path, const Raster<uint16_t>& values);
// 32-bit float single-channel TIFF (e.g. depth in metres, as Jacquard ships it).
void WriteTiffFloat(const std::string& path, const Raster<float>& values);
// 16-bit depth PNG: stored = round(depth_m * depth_scale) (e.g. 1000 = mm, 4000 = L515).
void WritePngDepth16(const std::string& path, const Raster<float>& depth_m, double depth_scale);
// Colourised depth for people (turbo colour map over [near_m, far_m], invalid black).
void WritePngDepthPreview(const std::string& path, const Raster<float>& depth_m, double near_m,
                          double far_m);
// A label map with the class palette (0 clear/black, 1 green, 2 red, 255 grey).
void WritePngLabel(const std::string& path, const Raster<uint8_t>& label);
// Instance ids as distinct colours (0 black).
void WritePngInstance(const std::string& path, const Raster<uint16_t>& instance);
// Label overlay on RGB: success green, failure red, background and ignore clear.
void WritePngOverlay(const std::string& path, const Raster<uint8_t>& rgb,
                     const Raster<uint8_t>& label, double alpha = 0.5);

// Readers throw InputError naming the file when missing, undecodable or of another type.
Raster<uint8_t> ReadPngRgb(const std::string& path);    // any colour PNG/JPEG -> RGB
Raster<uint8_t> ReadPngGray8(const std::string& path);  // 8-bit single channel
Raster<uint16_t> ReadPng16(const std::string& path);    // 16-bit single channel
Raster<float> ReadPngDepth16(const std::string& path, double depth_scale);  // metres
Image8 ReadImage8(const std::string& path);                                 // textures: RGB
// Decodes PNG/JPEG bytes in memory to RGB (embedded glTF textures); `context` names them.
Image8 DecodeImage8(const std::vector<uint8_t>& bytes, const std::string& context);
// `image` at half its width and height (rounded up), each pixel the mean of its 2x2 block
// (OpenCV INTER_AREA): one mip level down.
Image8 HalveImage8(const Image8& image);

}  // namespace bingrasp
