// bingrasp-reproject: spread hand-labelled frames of a capture to every other frame
// (P_in_labelled = labelled_from_target * P_in_target through measured depth), optionally
// refining the poses (pairwise ICP or one pose graph over the capture), and write labels,
// material maps, overlays and a report.
#pragma once

#include <array>
#include <iosfwd>
#include <map>
#include <string>
#include <vector>

#include "reproject/icp.h"
#include "reproject/propagate.h"

namespace bingrasp {

enum class RefineMode { kNone, kPairwise, kGlobal };

struct ReprojectOptions {
  std::string capture_dir;  // capture folder (capture.yaml or 7-Scenes layout)
  // FILE.json (LabelMe; its imagePath names the frame) or [KIND=]FILE.png (the frame is
  // labelled_frame). Labels of several frames are fused in 3D.
  std::vector<std::string> label_specs;
  std::string label_names_file;  // LabelMe aliases YAML ("" = none)
  std::string labelled_frame;    // frame of labels whose file names none ("" = none)
  std::string out_dir;           // created whole at the end (staged, then renamed)
  std::string report_path;       // "" = out_dir/report.json
  std::string hdf5_path;         // "" = no HDF5 scene file
  double depth_scale = 0.0;      // stored units per metre; 0 = the capture's
  RefineMode refine = RefineMode::kNone;
  bool overwrite = false;    // replace an existing non-empty out_dir
  bool write_images = true;  // false: report only (benchmarks)
  int jobs = 0;              // worker threads; 0 = all cores
  PropagationOptions propagation;
  IcpOptions icp_options;

  void Declare(OptionTable* table);  // the config keys (reproject.cpp)
  // Reads a config file (strict): the keys above, `propagation:` and `icp:`.
  void ReadConfig(const ConfigMap& config);
  void Write(ConfigWriter* writer) const;
  void Check() const;  // throws InputError
};

// Label pixels of one map by class: [0] background / other, [1] success / metallic,
// [2] failure / transparent, [3] ignore / none.
using ClassCounts = std::array<int64_t, 4>;

struct RefinementReport {
  bool attempted = false;
  bool accepted = false;      // the refined pose is used
  std::string reason;         // why accepted / rejected / not attempted
  IcpResult icp;              // registration to the reference labelled frame
  double correction_m = 0.0;  // refined vs given pose of this camera
  double correction_deg = 0.0;
  // Depth agreement (no normal test) with the reference labelled frame: given pose, refined.
  double agreement_before = 0.0, agreement_after = 0.0;
};

struct FrameReport {
  std::string name;
  bool is_labelled = false;
  std::string reference;        // nearest labelled frame (the figures below are against it)
  PropagationStats stats;       // with the pose used, against the reference
  int64_t labelled_pixels = 0;  // target pixels that received a label from any labelled frame
  std::map<std::string, ClassCounts>
      class_pixels;  // written label maps (suction, finger, material)
  RefinementReport refinement;
  Eigen::Matrix4d world_from_cam = Eigen::Matrix4d::Identity();  // pose used
};

struct ReprojectReport {
  std::string capture_dir, capture_source, config_yaml, refine_mode;
  std::vector<std::string> labelled_frames;
  std::vector<FrameReport> frames;  // capture order; the labelled frames included
  double seconds_total = 0.0, seconds_refine = 0.0;
  std::vector<std::string> warnings;
};

// Runs the whole tool. Throws InputError for bad input (nothing is left in out_dir then).
ReprojectReport RunReproject(const ReprojectOptions& options);

// Raw label PNGs as the tool writes them: 8-bit class values, 16-bit angle bitmasks.
void WriteRawLabelPng(const std::string& path, const Raster<uint8_t>& label);
void WriteRawLabelPng(const std::string& path, const Raster<uint16_t>& bits);

std::string ReportJson(const ReprojectReport& report);
void PrintReportTable(const ReprojectReport& report, std::ostream& out);

// Checks that `path` can be created (its folder exists and is writable, it is not a folder)
// by creating and removing a probe file; throws InputError naming `what` and the path.
void CheckWritableFile(const std::string& path, const std::string& what);

// Camera distance used to pick the nearest labelled view: |t_a - t_b| + 0.5 m x angle (rad).
double ViewDistance(const Eigen::Matrix4d& world_from_a, const Eigen::Matrix4d& world_from_b);

}  // namespace bingrasp
