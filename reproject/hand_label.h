// The hand label of the representative frame: label PNGs with DESIGN.md class values, or
// LabelMe JSON polygons rasterised into them.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "formats/scene.h"

namespace bingrasp {

// The label maps of one frame; an empty raster = that map was not labelled.
struct LabelSet {
  Raster<uint8_t> suction;         // class values 0, 1, 2, 255
  Raster<uint8_t> finger;          // class values 0, 1, 2, 255
  Raster<uint16_t> finger_angles;  // bit k set = angle bin k succeeds (k < 12)
  Raster<uint8_t> material;        // DESIGN.md material codes 0 other, 1 metallic,
                                   // 2 transparent, 255 none / unknown
  bool empty() const {
    return suction.empty() && finger.empty() && finger_angles.empty() && material.empty();
  }
};

// How LabelMe shape labels become label values. A shape's label is a '+'-joined list of
// targets, each `<map>_<class>` with map suction | finger and class background | success |
// failure | ignore, or `finger_angle_<deg>` (sets the bin of the closing direction <deg>,
// image angle from +u towards +v), or `material_<m>` with m other | metallic | transparent
// (the material map; pixels no material shape covers are 0 other, or 255 with `unlabelled:
// ignore`). Example: "suction_success+finger_success+finger_angle_0+material_metallic".
// `aliases` maps the user's own names (e.g. "box") to such lists.
struct LabelMeOptions {
  std::map<std::string, std::string> aliases;  // shape label -> target list
  uint8_t unlabelled = 0;  // value of pixels no shape covers, in every map a shape targets
  // Reads `aliases:` (a mapping name -> target list) and `unlabelled:` (background | ignore)
  // from a YAML file (strict).
  static LabelMeOptions FromFile(const std::string& path);
};

// Rasterises a LabelMe JSON file for a width x height image; shapes are painted in file
// order (later on top), polygon, rectangle and circle shapes are supported. Only maps some
// shape targets are produced. Throws InputError naming the file and shape for unknown
// labels, shape types, non-finite or overflowing numbers, a shape wholly outside the image
// or an image size that differs from width x height; a shape partly outside is clipped and
// a warning appended to `warnings` (if given).
LabelSet ReadLabelMe(const std::string& path, int width, int height,
                     const LabelMeOptions& options = {},
                     std::vector<std::string>* warnings = nullptr);

// The imagePath field of a LabelMe file ("" if absent). Throws InputError naming the file when
// it is missing, not JSON or not a JSON object.
std::string LabelMeImagePath(const std::string& path);

// Loads the hand label from `specs`: each `FILE.json` (LabelMe) or `[KIND=]FILE.png` with KIND
// suction | finger | finger_angles | material (else inferred from the file name containing
// it). PNGs must be width x height; class maps 8-bit with values 0/1/2/255, finger_angles
// 16-bit with values < 4096. Throws InputError naming the file and the first bad pixel.
LabelSet LoadHandLabel(const std::vector<std::string>& specs, int width, int height,
                       const LabelMeOptions& options = {},
                       std::vector<std::string>* warnings = nullptr);

}  // namespace bingrasp
