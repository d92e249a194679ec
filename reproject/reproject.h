// bingrasp-reproject: spread one hand-labelled frame of a capture to every other frame
// (P_in_labelled = labelled_from_target * P_in_target through measured depth), optionally
// refining each relative pose with ICP, and write labels, overlays and a report.
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

#include "reproject/icp.h"
#include "reproject/propagate.h"

namespace bingrasp {

struct ReprojectOptions {
  std::string capture_dir;               // capture folder (capture.yaml or 7-Scenes layout)
  std::vector<std::string> label_specs;  // FILE.json (LabelMe) or [KIND=]FILE.png
  std::string label_names_file;          // LabelMe aliases YAML ("" = none)
  std::string labelled_frame;            // frame name ("" = from the LabelMe imagePath)
  std::string out_dir;                   // created whole at the end (staged, then renamed)
  std::string report_path;               // "" = out_dir/report.json
  std::string hdf5_path;                 // "" = no HDF5 scene file
  double depth_scale = 0.0;              // stored units per metre; 0 = the capture's
  bool icp = false;                      // refine each relative pose with ICP
  bool overwrite = false;                // replace an existing non-empty out_dir
  bool write_images = true;              // false: report only (benchmarks)
  int jobs = 0;                          // worker threads; 0 = all cores
  PropagationOptions propagation;
  IcpOptions icp_options;

  void Declare(OptionTable* table);  // the config keys (reproject.cpp)
  // Reads a config file (strict): the keys above, `propagation:` and `icp:`.
  void ReadConfig(const ConfigMap& config);
  void Write(ConfigWriter* writer) const;
  void Check() const;  // throws InputError
};

struct FrameReport {
  std::string name;
  bool is_labelled = false;
  PropagationStats stats;        // with the pose used (refined when ICP was accepted)
  PropagationStats stats_given;  // with the given pose (equal to stats without ICP)
  IcpResult icp;
  Eigen::Matrix4d world_from_cam = Eigen::Matrix4d::Identity();  // pose used
};

struct ReprojectReport {
  std::string capture_dir, capture_source, labelled_frame, config_yaml;
  std::vector<FrameReport> frames;  // capture order; the labelled frame included
  double seconds_total = 0.0;
  std::vector<std::string> warnings;
};

// Runs the whole tool. Throws InputError for bad input (nothing is left in out_dir then).
ReprojectReport RunReproject(const ReprojectOptions& options);

// Raw label PNGs as the tool writes them: 8-bit class values, 16-bit angle bitmasks.
void WriteRawLabelPng(const std::string& path, const Raster<uint8_t>& label);
void WriteRawLabelPng(const std::string& path, const Raster<uint16_t>& bits);

std::string ReportJson(const ReprojectReport& report);
void PrintReportTable(const ReprojectReport& report, std::ostream& out);

}  // namespace bingrasp
