// COCO run-length encoding of masks (the "counts" of a compressed RLE segmentation).
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "export/exporter.h"

namespace bingrasp {

// Column-major run lengths of (instance == id): background first (possibly 0), alternating.
std::vector<uint32_t> CocoRunLengths(const Raster<uint16_t>& instance, uint16_t id);
// The COCO compressed "counts" string of run lengths.
std::string CocoRleString(const std::vector<uint32_t>& counts);

}  // namespace bingrasp
