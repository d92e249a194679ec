// bingrasp-reproject: spread one hand-labelled frame of an RGB-D capture to every other frame.
#include <CLI/CLI.hpp>
#include <iostream>

#include "formats/cli.h"
#include "formats/config.h"
#include "formats/error.h"
#include "formats/options.h"
#include "reproject/reproject.h"

namespace {

int RunReprojectTool(int argc, char** argv) {
  using namespace bingrasp;
  ReprojectOptions o;
  ToolArgs common;
  std::string config_file;
  // Options that are config keys go through the config table (strict, the same checks as
  // --config and --set): missing_depth, tau_min_m, icp.max_correction_*, depth_scale, jobs.
  std::string missing_depth, tau_min_m, icp_max_m, icp_max_deg, depth_scale, jobs;
  bool quiet = false;

  CLI::App app{
      "Spread one hand-labelled frame of an RGB-D capture to every other frame by backward "
      "warping through measured depth, with a depth test tau(z) = 0.0055 z^2 + 0.0005 z + "
      "0.003 m (>= 5 mm). Writes per frame <name>.suction.png / .finger.png (raw classes 0 "
      "background, 1 success, 2 failure, 255 ignore), .palette.png, .finger_angles.png (16-bit "
      "bin mask), .overlay.png, plus report.json and config.yaml (accepted back by --config). "
      "Exit codes: 0 ok, 1 work failure, 2 bad input.",
      "bingrasp-reproject"};
  AddToolArgs(app, &common);
  app.add_option("--capture", o.capture_dir,
                 "capture folder: capture.yaml, or the 7-Scenes layout (frame-XXXXXX.color.png/"
                 ".depth.png/.pose.txt + camera-intrinsics.txt) without one")
      ->required();
  app.add_option("--label", o.label_specs,
                 "hand label of the labelled frame: FILE.json (LabelMe polygons) or "
                 "[suction=|finger=|finger_angles=]FILE.png; repeatable")
      ->required();
  app.add_option("--out", o.out_dir, "output folder (written whole at the end, never partial)")
      ->required();
  app.add_option("--labelled-frame", o.labelled_frame,
                 "name (or number) of the labelled frame; default: the LabelMe imagePath");
  app.add_option("--label-names", o.label_names_file,
                 "YAML mapping LabelMe shape names to targets (aliases:, unlabelled:)");
  app.add_flag("--icp", o.icp, "refine each relative pose with point-to-plane ICP");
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
  app.add_option(
      "--config", config_file,
      "YAML config: depth_scale, labelled_frame, icp_enabled, propagation: (tau_a_per_m, "
      "tau_b, tau_c_m, tau_min_m, missing_depth, search_2x2, max_normal_angle_deg, "
      "normal_step_px) and icp: (voxel_sizes_m, max_iterations, correspondence_factor, "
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
  if (from_cli.icp) o.icp = true;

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
