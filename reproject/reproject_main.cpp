// bingrasp-reproject: spread one hand-labelled frame of an RGB-D capture to every other frame.
#include <CLI/CLI.hpp>
#include <iostream>

#include "formats/cli.h"
#include "formats/config.h"
#include "formats/error.h"
#include "reproject/batch.h"
#include "reproject/reproject.h"

namespace {

int RunReprojectTool(int argc, char** argv) {
  using namespace bingrasp;
  ReprojectOptions o;
  std::string config_file, missing_depth = "ignore", refine = "none";
  bool icp = false;
  double tau_min_m = o.propagation.tau_min_m;
  double icp_max_m = o.icp_options.max_correction_m;
  double icp_max_deg = o.icp_options.max_correction_deg;
  bool quiet = false, resume = false;
  std::string batch_dir;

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
  app.add_option("--depth-scale", o.depth_scale,
                 "stored depth units per metre (1000 = mm, 4000 = L515); default: the capture's")
      ->check(CLI::PositiveNumber);
  app.add_option("--missing-depth", missing_depth,
                 "target pixels without depth: ignore (255) or splat (forward z-buffer fill)")
      ->check(CLI::IsMember({"ignore", "splat"}))
      ->capture_default_str();
  app.add_option("--tau-min-m", tau_min_m, "lower bound of the depth tolerance, m")
      ->capture_default_str();
  app.add_option("--icp-max-correction-m", icp_max_m,
                 "ICP corrections beyond this translation are rejected (with a warning), m")
      ->capture_default_str();
  app.add_option("--icp-max-correction-deg", icp_max_deg,
                 "ICP corrections beyond this rotation are rejected, degrees")
      ->capture_default_str();
  app.add_option("--config", config_file,
                 "YAML with propagation: (tau_a_per_m, tau_b, tau_c_m, tau_min_m, missing_depth, "
                 "search_2x2, max_normal_angle_deg, normal_step_px) and icp: (voxel_sizes_m, "
                 "max_iterations, correspondence_factor, normal_radius_m, outlier_neighbours, "
                 "outlier_std_ratio, max_correction_m, max_correction_deg, min_points, "
                 "max_depth_m) sections; command-line options win");
  app.add_flag("--overwrite", o.overwrite, "replace an existing non-empty --out folder");
  app.add_option("--jobs", o.jobs, "worker threads (0 = all cores)")->capture_default_str();
  app.add_flag("--quiet", quiet, "no table on stdout");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? kExitOk : kExitBadInput;
  }
  if (!config_file.empty()) o.ReadConfig(ConfigMap::LoadFile(config_file));
  if (app.count("--missing-depth")) o.propagation.splat_missing_depth = missing_depth == "splat";
  if (app.count("--tau-min-m")) o.propagation.tau_min_m = tau_min_m;
  if (app.count("--icp-max-correction-m")) o.icp_options.max_correction_m = icp_max_m;
  if (icp && refine == "none") refine = "pairwise";
  o.refine = refine == "global"     ? RefineMode::kGlobal
             : refine == "pairwise" ? RefineMode::kPairwise
                                    : RefineMode::kNone;
  if (app.count("--icp-max-correction-deg")) o.icp_options.max_correction_deg = icp_max_deg;

  if (!batch_dir.empty()) {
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
    for (const BatchCapture& c : results) {
      if (c.status == "failed") {
        std::cerr << "bingrasp-reproject: capture " << c.name << " failed: " << c.error << "\n";
      }
    }
    for (const BatchCapture& c : results) {
      if (c.status == "failed") return kExitWorkFailure;
    }
    return kExitOk;
  }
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
