// Pictures of existing scene files for people: per-view panels, per-scene contact sheets
// and a dataset index.html (bingrasp-inspect --preview, the dataset card). OpenCV stays
// inside; continuous maps use OpenCV's colour maps, class maps a fixed class palette.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "formats/scene.h"

namespace bingrasp {

struct PreviewPanel {
  std::string name;     // rgb, depth, instance, material, suction, finger, region
  Raster<uint8_t> rgb;  // H x W x 3
};

// The panels of one view, in the order above; maps the view lacks are left out.
//  depth:    OpenCV TURBO over [min, max] of the valid depth, invalid black, with a scale bar
//            in metres along the bottom;
//  instance: OpenCV HSV map over the instance ids (0 black);
//  material: other blue, metallic yellow, transparent cyan, none black;
//  suction, finger: over the dimmed RGB, success green, failure red, ignore grey; the finger
//            panel adds the best grasps (formats/finger_rects.h, two per object): a line
//            between the contacts, centred on their midpoint, and a bar for each jaw;
//  region:   interior dark grey, edge orange, corner magenta, outside black.
std::vector<PreviewPanel> ViewPanels(const ViewRecord& view);

// Panels side by side with their names above, scaled to `panel_width_px` wide.
Raster<uint8_t> PanelRow(const std::vector<PreviewPanel>& panels, int panel_width_px);
// Rows stacked, each with a caption bar ("view 003"); widths padded to the widest.
Raster<uint8_t> StackRows(const std::vector<Raster<uint8_t>>& rows,
                          const std::vector<std::string>& captions);

// Pixel fractions of each class of a scene's label maps over all its views:
// "suction/success" -> fraction, "material/metallic" -> ..., "region/edge" -> ...
std::map<std::string, double> ClassFractions(const SceneRecord& scene);

// Writes OUT/index.html: a table of class fractions per scene (rows) and the sheets below,
// each linked. `sheets` are file names relative to OUT, one per scene, same order.
void WritePreviewIndex(const std::string& out_dir, const std::string& title,
                       const std::vector<std::string>& scene_names,
                       const std::vector<std::map<std::string, double>>& fractions,
                       const std::vector<std::string>& sheets);

}  // namespace bingrasp
