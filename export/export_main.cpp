// bingrasp-export: writes a dataset (or one scene file) in another format (exporter.h).
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "export/exporter.h"
#include "formats/cli.h"
#include "formats/error.h"

namespace fs = std::filesystem;

namespace {

uintmax_t FolderBytes(const std::string& dir) {
  uintmax_t n = 0;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(dir, ec);
       it != fs::recursive_directory_iterator(); it.increment(ec)) {
    if (it->is_regular_file(ec)) n += it->file_size(ec);
  }
  return n;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace bingrasp;
  return RunTool("bingrasp-export", [&]() -> int {
    std::string list_text;
    for (const auto& e : Exporters()) list_text += "\n  " + e.name + ": " + e.description;
    CLI::App app(
        "bingrasp-export: write a bingrasp dataset folder (or one scene file, e.g. "
        "bingrasp-reproject's --hdf5 output) in another format. Formats:" +
        list_text +
        "\nOUT must not exist (the export is staged and renamed when complete); the card is "
        "written into OUT in place (usually the dataset folder itself).\n"
        "Exit codes: 0 ok, 1 failure while working, 2 bad input or usage.");
    std::string format, input, out;
    ExportOptions opt;
    app.add_option("--format", format, "Exporter name (see above)")->required();
    app.add_option("input", input, "Dataset folder or scene file (.h5)")->required();
    app.add_option("out", out, "Output folder")->required();
    app.add_option("--labels", opt.labels_dir,
                   "Sidecar label set folder (scene_XXXXXX.labels.h5) to export instead of the "
                   "scene files' labels");
    app.add_option("--seed", opt.seed, "smd: seed of the crop sampling")->capture_default_str();
    app.add_option("--crop-px", opt.crop_px, "smd: crop side in pixels")->capture_default_str();
    app.add_option("--sigma-px", opt.sigma_px,
                   "smd: Gaussian sigma (px) of the crop centre around a grasp pixel")
        ->capture_default_str();
    app.add_option("--crops-per-view", opt.crops_per_view, "smd: crops drawn per view")
        ->capture_default_str();
    app.add_flag("--balanced", opt.balanced, "smd: the same number of crops for every class");
    app.add_option("--depth-units-per-m", opt.depth_units_per_m,
                   "bop: depth PNG units per metre (10000 = 0.1 mm, BOP depth_scale 0.1)")
        ->capture_default_str();
    app.add_option("--nms-radius-px", opt.nms_radius_px,
                   "graspnet-rect, jacquard: suppression radius between grasps of one object")
        ->capture_default_str();
    app.add_option("--max-grasps-per-object", opt.max_grasps_per_object,
                   "graspnet-rect, jacquard: grasps kept per object and view")
        ->capture_default_str();
    app.add_option("--jaw-size-m", opt.jaw_size_m,
                   "graspnet-rect, jacquard: rectangle side along the jaws, metres")
        ->capture_default_str();
    int rc = 0;
    if (!ParseArgs(app, argc, argv, &rc)) return rc;
    const auto start = std::chrono::steady_clock::now();
    const ExportSummary s = RunExport(format, input, out, opt);
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    for (const auto& n : s.notes) std::cerr << "bingrasp-export: note: " << n << "\n";
    std::printf("%s: %lld views, %lld items -> %s (%.1f MB) in %.2f s (%.1f ms per view)\n",
                format.c_str(), static_cast<long long>(s.views), static_cast<long long>(s.items),
                out.c_str(), FolderBytes(out) / 1e6, secs,
                s.views ? 1000 * secs / static_cast<double>(s.views) : 0.0);
    return kExitOk;
  });
}
