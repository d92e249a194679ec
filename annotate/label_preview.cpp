#include "annotate/label_preview.h"

#include <cstdio>

#include "annotate/finger.h"
#include "formats/image_io.h"

namespace bingrasp {
namespace {

// Finger grasps drawn per preview (the paper's figures show a handful).
constexpr int kPreviewGrasps = 8;

}  // namespace

void WriteSceneLabelPreviews(const SceneRecord& scene, const GripperModel& gripper,
                             const std::string& prefix) {
  for (size_t k = 0; k < scene.views.size(); ++k) {
    char name[32];
    std::snprintf(name, sizeof(name), "_view%02zu", k);
    WriteLabelPreviews(scene.views[k], gripper, prefix + name);
  }
}

void WriteLabelPreviews(const ViewRecord& view, const GripperModel& gripper,
                        const std::string& prefix) {
  if (view.rgb.empty()) return;
  const auto suction = view.labels_u8.find("suction");
  if (suction != view.labels_u8.end()) {
    WritePngOverlay(prefix + "_suction.png", view.rgb, suction->second);
  }
  if (view.labels_u8.count("finger")) {
    Raster<uint8_t> drawn;
    DrawFingerGraspPreview(view, kPreviewGrasps, &drawn, gripper.finger.width_m);
    WritePngRgb(prefix + "_finger.png", drawn);
  }
}

}  // namespace bingrasp
