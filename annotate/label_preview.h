// Label previews: PNGs that show a view's suction and finger labels over its RGB.
#pragma once

#include <string>

#include "annotate/gripper.h"
#include "formats/scene.h"

namespace bingrasp {

// Label previews of one view: <prefix>_suction.png (overlay: success green, failure red) and
// <prefix>_finger.png (the best finger grasps drawn over the RGB).
void WriteLabelPreviews(const ViewRecord& view, const GripperModel& gripper,
                        const std::string& prefix);

// WriteLabelPreviews of every view, named <prefix>_viewNN_<what>.png.
void WriteSceneLabelPreviews(const SceneRecord& scene, const GripperModel& gripper,
                             const std::string& prefix);

}  // namespace bingrasp
