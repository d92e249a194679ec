// bingrasp-reproject: spread one hand-labelled frame of an RGB-D capture to every other frame.
#include <CLI/CLI.hpp>
#include <iostream>

#include "formats/cli.h"
#include "formats/config.h"
#include "formats/error.h"
#include "formats/options.h"
#include "reproject/batch.h"
#include "reproject/reproject.h"

namespace {

// --batch DIR: every capture under DIR with the shared options `o`; exit 1 if any failed.
int RunBatchTool(const bingrasp::ReprojectOptions& o, const std::string& batch_dir, bool resume) {
  using namespace bingrasp;
  if (!o.capture_dir.empty() || !o.label_specs.empty() || !o.labelled_frame.empty() ||
      !o.hdf5_path.empty() || !o.report_path.empty()) {
    throw InputError(
        "--batch takes the captures and their labels from the folder: drop "
        "--capture, --label, --labelled-frame, --report and --hdf5");
  }
  BatchOptions b;
  b.captures_dir = batch_dir;
  b.out_dir = o.out_dir;
  b.jobs = o.jobs;
  b.resume = resume;
  b.base = o;
  b.base.capture_dir = "-";
  b.base.label_specs = {"-"};
  b.base.Check();  // the shared options, before any capture runs
  const std::vector<BatchCapture> results = RunBatch(b, std::cout);
  bool failed = false;
  for (const BatchCapture& c : results) {
    if (c.status != "failed") continue;
    std::cerr << "bingrasp-reproject: capture " << c.name << " failed: " << c.error << "\n";
    failed = true;
  }
  return failed ? kExitWorkFailure : kExitOk;
}

int RunReprojectTool(int argc, char** argv) {
  using namespace bingrasp;
  ReprojectOptions o;
  ToolArgs common;
  std::string config_file;
  // Options that are config keys go through the config table (strict, the same checks as
  // --config and --set): missing_depth, tau_min_m, icp.max_correction_*, depth_scale, jobs.
  std::string missing_depth, tau_min_m, icp_max_m, icp_max_deg, depth_scale, jobs;
  bool quiet = false;
  std::string refine, batch_dir;
  bool icp = false, resume = false;

  CLI::App app{
      "Spread hand-labelled frames of an RGB-D capture to every other frame by backward "
      "warping through measured depth, with a depth test tau(z) = 0.0055 z^2 + 0.0005 z + "
      "0.003 m (>= 5 mm). Writes per frame <name>.suction.png / .finger.png (raw classes 0 "
      "background, 1 success, 2 failure, 255 ignore), .palette.png, .finger_angles.png (16-bit "
      "bin mask), .material.png (0 other, 1 metallic, 2 transparent, 255 none), .overlay.png, "
      "plus report.json and config.yaml.\n"
      "Table / report per frame, against its reference (the nearest labelled frame): cover = "
      "share of the reference's pixels with depth whose point this frame sees (inside its view, "
      "its depth within tau); agree = share of co-visible pixels (this frame's pixels with depth "
      "landing on reference pixels with depth) whose depth is within tau, no normal test; normal "
      "= share of those that also pass the 60 deg normal test (they get the label); label = "
      "pixels given a label by any labelled frame; label_pixels per class in report.json; "
      "refinement: ICP target points (finest voxel), inlier RMS = RMS of point-to-plane "
      "residuals of correspondences within the max distance (m, computed by the tool), "
      "correction of the pose (m, deg), agreement before/after; a refined pose is used only if "
      "it raises agreement and lies within the bounds.\n"
      "Exit codes: 0 ok, 1 work failure, 2 bad input.",
      "bingrasp-reproject"};
  AddToolArgs(app, &common);
  app.add_option("--capture", o.capture_dir,
                 "capture folder: capture.yaml, or the 7-Scenes layout (frame-XXXXXX.color.png/"
                 ".depth.png/.pose.txt + camera-intrinsics.txt) without one");
  app.add_option("--label", o.label_specs,
                 "hand label: FILE.json (LabelMe polygons; its imagePath names the frame) or "
                 "[suction=|finger=|finger_angles=|material=]FILE.png (the --labelled-frame); "
                 "repeatable, several frames are fused in 3D (majority; ties and success vs "
                 "failure -> ignore) and each pixel takes the nearest labelled view reaching it");
  app.add_option("--out", o.out_dir,
                 "output folder (written whole at the end, never partial); with --batch: "
                 "OUT/<capture>/ per capture plus OUT/summary.json and OUT/summary.txt")
      ->required();
  app.add_option("--batch", batch_dir,
                 "run every capture folder under this folder that holds a hand label (LabelMe "
                 ".json beside the frames or in labels/); captures run in parallel (--jobs); "
                 "exit 1 if any failed (the others still finish)");
  app.add_flag("--resume", resume,
               "with --batch: skip captures whose OUT/<capture>/report.json exists");
  app.add_option("--labelled-frame", o.labelled_frame,
                 "name (or number) of the frame of label PNGs and LabelMe files whose imagePath "
                 "names no frame");
  app.add_option("--label-names", o.label_names_file,
                 "YAML mapping LabelMe shape names to targets (aliases:, unlabelled:)");
  app.add_option("--refine", refine,
                 "pose refinement: none | pairwise (ICP of each frame to its nearest labelled "
                 "frame) | global (one pose graph over ICP between neighbours and to the "
                 "labelled frames)")
      ->check(CLI::IsMember({"none", "pairwise", "global"}))
      ->capture_default_str();
  app.add_flag("--icp", icp, "same as --refine pairwise");
  app.add_option("--report", o.report_path, "report JSON path (default OUT/report.json)");
  app.add_option("--hdf5", o.hdf5_path,
                 "also write all frames and labels as one HDF5 scene file (synthetic layout)");
  app.add_option("--depth-scale", depth_scale,
                 "stored depth units per metre (1000 = mm, 4000 = L515), in [1, 1e6]; default: "
                 "the capture's (= --set depth_scale=S)");
  app.add_option("--missing-depth", missing_depth,
                 "target pixels without depth: ignore (255, default) or splat (forward z-buffer "
                 "fill) (= --set propagation.missing_depth=M)");
  app.add_option("--tau-min-m", tau_min_m,
                 "lower bound of the depth tolerance, metres; default 0.005 "
                 "(= --set propagation.tau_min_m=T)");
  app.add_option("--icp-max-correction-m", icp_max_m,
                 "ICP corrections beyond this translation are rejected, metres; default 0.01 "
                 "(= --set icp.max_correction_m=D)");
  app.add_option("--icp-max-correction-deg", icp_max_deg,
                 "ICP corrections beyond this rotation are rejected, degrees; default 2 "
                 "(= --set icp.max_correction_deg=A)");
  app.add_option("--config", config_file,
                 "YAML config: depth_scale, labelled_frame, refine, propagation: (tau_a_per_m, "
                 "tau_b, tau_c_m, tau_min_m, missing_depth, search_2x2, max_normal_angle_deg, "
                 "normal_step_px) and icp: (voxel_sizes_m, max_iterations, correspondence_factor, "
                 "normal_radius_m, outlier_neighbours, outlier_std_ratio, max_points, "
                 "max_correction_m, max_correction_deg, min_points, max_depth_m); a written "
                 "config.yaml is accepted back; command-line options win");
  app.add_flag("--overwrite", o.overwrite, "replace an existing non-empty --out folder");
  app.add_option("--jobs", jobs, "worker threads (0 = all cores, default)");
  app.add_flag("--quiet", quiet, "no table on stdout");
  app.footer("Config keys (--config FILE, or --set KEY=VALUE; default  # meaning [limits]):\n" +
             OptionsHelp<ReprojectOptions>(2));
  int rc = 0;
  if (!ParseArgs(app, argc, argv, &rc)) return rc;
  // The command line's values, kept over the config file's.
  const ReprojectOptions from_cli = o;
  ConfigMap root = config_file.empty() ? ConfigMap::LoadString("", "(defaults)")
                                       : ConfigMap::LoadFile(config_file);
  std::vector<std::string> sets = common.sets;
  if (!depth_scale.empty()) sets.push_back("depth_scale=" + depth_scale);
  if (!missing_depth.empty()) sets.push_back("propagation.missing_depth=" + missing_depth);
  if (!tau_min_m.empty()) sets.push_back("propagation.tau_min_m=" + tau_min_m);
  if (!icp_max_m.empty()) sets.push_back("icp.max_correction_m=" + icp_max_m);
  if (!icp_max_deg.empty()) sets.push_back("icp.max_correction_deg=" + icp_max_deg);
  if (!jobs.empty()) sets.push_back("jobs=" + jobs);
  for (const std::string& set : sets) root.Override(set);
  o.ReadConfig(root);
  o.capture_dir = from_cli.capture_dir;
  if (app.count("--labelled-frame")) o.labelled_frame = from_cli.labelled_frame;
  if (icp && refine.empty()) refine = "pairwise";
  if (!refine.empty()) {
    o.refine = refine == "global"     ? RefineMode::kGlobal
               : refine == "pairwise" ? RefineMode::kPairwise
                                      : RefineMode::kNone;
  }

  if (!batch_dir.empty()) return RunBatchTool(o, batch_dir, resume);
  if (resume) throw InputError("--resume needs --batch");
  if (o.capture_dir.empty()) throw InputError("--capture DIR is required (or --batch DIR)");
  if (o.label_specs.empty())
    throw InputError("--label FILE is required (LabelMe JSON or label PNGs)");
  const ReprojectReport report = RunReproject(o);
  for (const std::string& w : report.warnings) {
    std::cerr << "bingrasp-reproject: warning: " << w << "\n";
  }
  if (!quiet) PrintReportTable(report, std::cout);
  return kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  return bingrasp::RunTool("bingrasp-reproject", [&] { return RunReprojectTool(argc, argv); });
}
