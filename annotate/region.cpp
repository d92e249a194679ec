#include "annotate/region.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "annotate/labeler.h"

namespace bingrasp {

uint8_t RegionOfPoint(const BinRecord& bin, const AnnotateOptions& options,
                      const Eigen::Vector3d& p_in_world) {
  const Eigen::Matrix3d world_from_bin_rot = bin.world_from_bin.topLeftCorner<3, 3>();
  const Eigen::Vector3d p_in_bin =
      world_from_bin_rot.transpose() * (p_in_world - bin.world_from_bin.topRightCorner<3, 1>());
  const double hx = bin.inner_size_m.x() / 2, hy = bin.inner_size_m.y() / 2;
  const double outer_x = hx + bin.wall_thickness_m, outer_y = hy + bin.wall_thickness_m;
  // A small margin keeps the outer wall faces (rounding) inside the footprint.
  const double margin_m = 1e-6;
  if (std::abs(p_in_bin.x()) > outer_x + margin_m || std::abs(p_in_bin.y()) > outer_y + margin_m) {
    return kLabelIgnore;
  }
  const double dx = hx - std::abs(p_in_bin.x());
  const double dy = hy - std::abs(p_in_bin.y());
  if (dx <= options.region_corner_distance_m && dy <= options.region_corner_distance_m) {
    return kRegionCorner;
  }
  if (std::min(dx, dy) <= options.region_edge_distance_m) return kRegionEdge;
  return kRegionInterior;
}

void LabelRegion(const SceneGeometry& geometry, const AnnotateOptions& options,
                 const SurfaceMap& surface, ViewRecord* view) {
  Raster<uint8_t> region(surface.width, surface.height, 1, kLabelIgnore);
  for (int v = 0; v < surface.height; ++v) {
    for (int u = 0; u < surface.width; ++u) {
      if (!surface.at(u, v).hit()) continue;
      const size_t i = static_cast<size_t>(v) * surface.width + u;
      region.at(u, v) = RegionOfPoint(geometry.bin, options, surface.point_world[i].cast<double>());
    }
  }
  view->labels_u8["region"] = std::move(region);
}

namespace {

// The `region` labeler (labeler.h).
class RegionLabeler : public Labeler {
 public:
  void Label(const LabelContext& c, ViewRecord* view) const override {
    LabelRegion(*c.geometry, *c.options, *c.surface, view);
  }
};

}  // namespace

std::unique_ptr<Labeler> MakeRegionLabeler() { return std::make_unique<RegionLabeler>(); }

}  // namespace bingrasp
