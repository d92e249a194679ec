// bingrasp-dataset: dataset-folder maintenance. `merge` rebuilds dataset.json from the scene
// files present (after sharded or cluster runs); `split` writes a train/val/test split.
#include <CLI/CLI.hpp>
#include <cstdio>

#include "formats/cli.h"
#include "formats/dataset_merge.h"
#include "formats/error.h"

int main(int argc, char** argv) {
  using namespace bingrasp;
  return RunTool("bingrasp-dataset", [&]() -> int {
    CLI::App app(
        "bingrasp-dataset: maintain a dataset folder made by bingrasp-gen (possibly by many "
        "runs or cluster tasks).\nExit codes: 0 ok, 1 failure while working, 2 bad input or "
        "usage (also: merge of an incomplete dataset with --require-complete).");
    app.require_subcommand(1);
    std::string dir;
    bool no_fractions = false, require_complete = false;
    CLI::App* merge = app.add_subcommand(
        "merge",
        "rebuild DIR/dataset.json from the scene files present: counts, label class fractions, "
        "unsettled, missing and failed scene indices; provenance and split kept");
    merge->add_option("dir", dir, "dataset folder")->required();
    merge->add_flag("--no-class-fractions", no_fractions,
                    "skip the label class fractions (reads only metadata: faster)");
    merge->add_flag("--require-complete", require_complete,
                    "exit 2 if planned scenes are missing or failed");
    SplitOptions split_options;
    bool held_out = false;
    CLI::App* split = app.add_subcommand(
        "split",
        "write a deterministic train/val/test split by scene into DIR/dataset.json (\"splits\")");
    split->add_option("dir", dir, "dataset folder (with dataset.json)")->required();
    split->add_option("--val", split_options.val, "fraction of scenes (or objects) for val")
        ->capture_default_str();
    split->add_option("--test", split_options.test, "fraction of scenes (or objects) for test")
        ->capture_default_str();
    split->add_option("--seed", split_options.seed, "split seed")->capture_default_str();
    split->add_flag("--held-out-objects", held_out,
                    "split the objects instead: val/test scenes hold objects never seen in "
                    "train (a scene goes to the most held-out split among its objects)");
    int rc = 0;
    if (!ParseArgs(app, argc, argv, &rc)) return rc;
    if (merge->parsed()) {
      MergeOptions options;
      options.class_fractions = !no_fractions;
      const MergeReport r = MergeDataset(dir, options);
      std::printf("bingrasp-dataset: merged %lld scenes, %lld views into %s/dataset.json; %s\n",
                  static_cast<long long>(r.scenes), static_cast<long long>(r.views), dir.c_str(),
                  r.complete ? "complete"
                             : (std::to_string(r.missing.size()) + " planned scene(s) missing (" +
                                std::to_string(r.failed.size()) + " failed)")
                                   .c_str());
      if (!r.complete && require_complete) {
        throw InputError(dir + ": incomplete: first missing scene is " +
                         std::to_string(r.missing.front()) +
                         " (run bingrasp-gen with --resume on the same --out to finish it)");
      }
      return kExitOk;
    }
    split_options.held_out_objects = held_out;
    const std::vector<int64_t> c = SplitDataset(dir, split_options);
    std::printf("bingrasp-dataset: split %s: train %lld, val %lld, test %lld scenes\n", dir.c_str(),
                static_cast<long long>(c[0]), static_cast<long long>(c[1]),
                static_cast<long long>(c[2]));
    return kExitOk;
  });
}
