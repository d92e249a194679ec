// Batch propagation: every capture folder under one folder that holds a hand label, in
// parallel, resumable, with one summary over all captures.
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

#include "reproject/reproject.h"

namespace bingrasp {

struct BatchOptions {
  std::string captures_dir;  // one sub-folder per capture
  std::string out_dir;       // OUT/<capture>/ per capture, OUT/summary.json, OUT/summary.txt
  int jobs = 0;              // captures run in parallel (0 = all cores)
  bool resume = false;       // skip captures whose OUT/<capture>/report.json exists
  ReprojectOptions base;     // options for every capture (capture, labels, out are set per capture)
};

struct BatchCapture {
  std::string name, status;  // status: ok | resumed | failed
  std::string error;         // why it failed
  int frames = 0, targets = 0, accepted = 0, rejected = 0, warnings = 0;
  double mean_coverage = 0, mean_agreement = 0, mean_labelled = 0, seconds = 0;
};

// The hand labels of a capture folder: LabelMe files (JSON objects with `shapes`) in the
// folder itself or in its `labels/` sub-folder. Empty = not a labelled capture.
std::vector<std::string> FindCaptureLabels(const std::string& capture_dir);

// Runs every labelled capture; returns the per-capture results (capture order: sorted
// names) and writes OUT/summary.json + OUT/summary.txt. Throws InputError for a bad
// CAPTURES_DIR/OUT before any work; a failing capture does not stop the others.
std::vector<BatchCapture> RunBatch(const BatchOptions& options, std::ostream& table);

}  // namespace bingrasp
