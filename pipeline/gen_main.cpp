// bingrasp-gen: makes a dataset of settled bin scenes (see pipeline/pipeline.h).
#include <CLI/CLI.hpp>

#include "annotate/annotate.h"
#include "formats/cli.h"
#include "formats/error.h"
#include "formats/options.h"
#include "pipeline/pipeline.h"

int main(int argc, char** argv) {
  return bingrasp::RunTool("bingrasp-gen", [&]() {
    bingrasp::GenCommand command;
    CLI::App app{
        "bingrasp-gen: drops objects of a manifest into randomised bins (Bullet), lets them "
        "settle, raycasts RGB-D views (Embree) with domain randomisation and sensor faults, "
        "labels every pixel analytically for suction and finger grasps, and writes one HDF5 "
        "file per scene (DIR/scenes/scene_XXXXXX.h5) plus DIR/dataset.json. Units: metres, "
        "kilograms, seconds. Scene i of seed S is the same in any run, on any number of jobs."};
    bingrasp::ToolArgs common;
    bingrasp::AddToolArgs(app, &common);
    std::string seed, jobs;  // checked as config keys (dataset.seed, dataset.jobs)
    app.add_option(
           "--config", command.config_path,
           "generation config (YAML; sections dataset, bin, objects, physics, camera, render, "
           "sensor, annotate); "
           "default samples/gen.yaml")
        ->check(CLI::ExistingFile);
    app.add_option("--objects", command.objects_path,
                   "object manifest (YAML); default samples/objects.yaml")
        ->check(CLI::ExistingFile);
    app.add_option("--gripper", command.gripper_path,
                   "gripper model for the labels (YAML); default samples/gripper.yaml")
        ->check(CLI::ExistingFile);
    app.add_option("--out", command.out_dir,
                   "dataset folder; must be absent or empty, unless --resume, --overwrite, or a "
                   "scene range (--scenes A:B, --shard) that joins a folder of the same dataset")
        ->required();
    app.add_option("--scenes", command.scenes_spec,
                   "N = a count (scenes first_scene ... first_scene+N-1; default config "
                   "dataset.scenes, 10), or A:B = the half-open range of scene indices A ... B-1");
    app.add_option("--shard", command.shard_spec,
                   "I/N: make only the scenes i of the range with i mod N == I (task I of N; "
                   "shards interleave, so every task gets the same mix)");
    app.add_flag("--resume", command.resume,
                 "continue a non-empty --out of this dataset: skip whole scene files of the same "
                 "seed, index and config, remove dead runs' temporaries, remake the rest; exit 2 "
                 "if the folder holds another dataset");
    app.add_flag(
        "--no-merge", [&](int64_t) { command.merge = false; },
        "do not rebuild dataset.json at the end (cluster tasks: a final "
        "`bingrasp-dataset merge DIR` does it once)");
    app.add_flag("--dry-run", command.dry_run,
                 "validate config, manifest, meshes and gripper, print the resolved config, the "
                 "scene and view counts, and a time and disk estimate from one probe scene; "
                 "writes nothing");
    app.add_option("--log-file", command.log_file,
                   "append one line per finished scene (and the summary) to this file");
    app.add_flag("--quiet", command.quiet,
                 "no progress and no summary on stderr (errors and failed scenes still show)");
    auto* seed_opt = app.add_option(
        "--seed", seed, "dataset seed (default: config dataset.seed, 20240513: reproducible)");
    auto* jobs_opt =
        app.add_option("--jobs", jobs, "worker threads, one scene each; 0 = all cores (default)");
    app.add_flag("--overwrite", command.overwrite,
                 "allow a non-empty --out: its dataset.json and scenes/*.h5 are deleted first "
                 "(refused while another run writes into it)");
    app.add_flag("--preview", command.preview,
                 "write PNGs beside each scene file: <scene>_viewNN_{rgb,depth,instance,suction,"
                 "finger}.png");
    app.add_flag("--profile", command.profile, "print the wall time of each stage at the end");
    app.footer(
        "Config keys (--config FILE, or --set SECTION.KEY=VALUE; default  # meaning "
        "[limits]):\n" +
        bingrasp::GenConfig::Help() + "annotate:\n" +
        bingrasp::OptionsHelp<bingrasp::AnnotateOptions>(2));
    int code = 0;
    if (!bingrasp::ParseArgs(app, argc, argv, &code)) return code;
    command.range_given =
        !command.shard_spec.empty() || command.scenes_spec.find(':') != std::string::npos;
    command.sets = common.sets;
    if (*seed_opt) command.sets.push_back("dataset.seed=" + seed);
    if (*jobs_opt) command.sets.push_back("dataset.jobs=" + jobs);
    return bingrasp::RunGen(command);
  });
}
