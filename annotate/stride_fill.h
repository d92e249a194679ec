// The one stride fill of every labeler. With stride N > 1 only the pixels whose u and v are
// multiples of N (block corners) are evaluated. Every other object pixel copies its block
// corner's outputs when the corner sees the same surface (same hit id); otherwise it was not
// evaluated at all and becomes ignore (255): a guess must not pass as success or failure.
#pragma once

#include <cstdint>

#include "annotate/annotate_options.h"
#include "annotate/gripper.h"
#include "annotate/surface_map.h"
#include "formats/labels.h"
#include "formats/scene.h"

namespace bingrasp {

// `is_object(id)` says which hits are labelled; `copy(u, v, su, sv)` copies every output of
// the corner (su, sv) to (u, v) (label included).
template <typename IsObject, typename Copy>
void FillStrideBlocks(const SurfaceMap& surface, int stride, const IsObject& is_object,
                      Raster<uint8_t>* label, const Copy& copy) {
  if (stride <= 1) return;
  for (int v = 0; v < surface.height; ++v) {
    for (int u = 0; u < surface.width; ++u) {
      const int su = u - u % stride, sv = v - v % stride;
      if (su == u && sv == v) continue;
      const uint32_t id = surface.at(u, v).id;
      if (!is_object(id)) continue;
      if (id == surface.at(su, sv).id) {
        copy(u, v, su, sv);
      } else {
        label->at(u, v) = kLabelIgnore;
      }
    }
  }
}

}  // namespace bingrasp
