// Differences between two label sets of the same views (bingrasp-inspect --diff): golden-file
// checks of annotations, re-labelling with another gripper, sidecar vs scene file.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "formats/scene.h"

namespace bingrasp {

struct MapDiff {
  std::string name;        // "labels/suction", "scores/suction_seal", ...
  std::string problem;     // non-empty: only in one side, or sizes differ
  int64_t changed_px = 0;  // label maps: pixels whose value differs
  std::map<std::pair<int, int>, int64_t> transitions;  // (old, new) -> pixels (uint8 maps)
  std::vector<int64_t> bin_changed;  // uint16 bit masks: pixels whose bit k differs
  double max_abs_diff = 0;           // scores: largest |a - b| (NaN vs number counts as inf)
  int max_u = -1, max_v = -1;        // where
  int64_t over_tolerance_px = 0;     // scores: pixels with |a - b| > tolerance
};

struct ViewDiff {
  int64_t scene_index = 0;
  size_t view = 0;
  std::vector<MapDiff> maps;  // every map of either side, sorted by name
  bool equal = true;          // within the tolerances
};

struct DiffTolerance {
  double score = 0.0;    // largest |a - b| of a score map still counted equal
  int64_t label_px = 0;  // changed pixels of a label map still counted equal
};

// Compares the labels/ and scores/ of two views of the same size.
ViewDiff DiffViewLabels(const ViewRecord& a, const ViewRecord& b, const DiffTolerance& tol);

// One image per label map that differs: A's RGB (or grey) dimmed, changed pixels coloured by
// their (old -> new) class transition, with a legend strip of the transitions present.
// Returns the panels' names and images ("suction", ...); empty when nothing differs.
std::vector<std::pair<std::string, Raster<uint8_t>>> DiffImages(const ViewRecord& a,
                                                                const ViewRecord& b,
                                                                const ViewDiff& diff);

// Human-readable lines of a view's differences (nothing when equal and not verbose).
std::string FormatViewDiff(const ViewDiff& d, bool verbose);

// Class names of a label map's values ("success", "edge", ...), for the reports.
std::string LabelClassName(const std::string& map_name, int value);

}  // namespace bingrasp
