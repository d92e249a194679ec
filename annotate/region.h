// labels/region: where a pixel's surface point lies in the bin (DESIGN.md), the paper's
// collision-related region tags.
//
// From the point in the bin frame, d_x and d_y are its horizontal distances to the nearest
// wall along x and along y (inner faces). corner (2) when d_x <= corner and d_y <= corner
// distance; else edge (1) when min(d_x, d_y) <= edge distance; else interior (0). Every
// surface point is tagged (objects, bin floor, wall tops, the table inside the bin's outer
// footprint); pixels that hit nothing, or the table outside the bin's outer footprint, get
// kLabelIgnore (255).
#pragma once

#include <cstdint>

#include "annotate/annotate_options.h"
#include "annotate/gripper.h"
#include "annotate/surface_map.h"
#include "formats/scene.h"
#include "geometry/scene_geometry.h"

namespace bingrasp {

// Region of a world point (the rule above); ignore outside the bin's outer footprint.
uint8_t RegionOfPoint(const BinRecord& bin, const AnnotateOptions& options,
                      const Eigen::Vector3d& p_in_world);

// Writes labels/region into `view`.
void LabelRegion(const SceneGeometry& geometry, const AnnotateOptions& options,
                 const SurfaceMap& surface, ViewRecord* view);

}  // namespace bingrasp
