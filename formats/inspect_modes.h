// bingrasp-inspect's picture and comparison modes (--preview, --diff).
#pragma once

#include <string>

#include "formats/label_diff.h"

namespace bingrasp {

// Writes, for every view of a scene file or dataset (labels from `labels_dir`'s sidecars
// when given): OUT/scene_XXXXXX/view_NNN_<panel>.png (formats/preview.h panels), a contact
// sheet OUT/scene_XXXXXX_sheet.png and OUT/index.html. Returns the exit code (0).
int RunPreview(const std::string& path, const std::string& labels_dir, const std::string& out_dir);

struct DiffRequest {
  std::string a, b;  // scene files, dataset folders, or B = sidecar folder/file for A
  DiffTolerance tolerance;
  std::string png_dir;  // diff PNGs of differing views ("" = none)
  bool json = false;
  bool verbose = false;
};
// Compares the label sets of A and B view by view (scenes paired by index) and prints per map
// and class what changed. A and B may also be two label-map images (PNG/PGM). Returns 0 when
// equal within the tolerance, 1 when not; throws InputError when they cannot be paired.
int RunDiff(const DiffRequest& request);

// Checks that a dataset folder is whole and that the assets on disk are still the ones that
// made it: dataset.json's object manifest and gripper file (sha256), every scene file listed
// (present, opens, every image decodes, made from that manifest), and every object's mesh
// (sha256 recorded in the scenes). Prints one line per finding (text or --json); returns 0
// when everything matches, 1 when something is missing or changed.
int RunVerify(const std::string& dataset_dir, bool json);

}  // namespace bingrasp
