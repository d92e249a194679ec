// Dataset folders built by several runs: scene ranges, shards, and dataset.json rebuilt
// from the scene files present (bingrasp-dataset merge; every gen run does it at its end).
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "formats/dataset.h"

namespace bingrasp {

// The scene indices a run makes: those in [begin, end) that are ≡ shard_index (mod
// shard_count). Shards interleave (scene i belongs to shard i mod N) so every task of an
// array gets the same mix of scenes and the same count to within one.
struct SceneRange {
  int64_t begin = 0;
  int64_t end = 0;
  int64_t shard_index = 0;
  int64_t shard_count = 1;
  std::vector<int64_t> Indices() const;
  std::string Describe() const;  // "scenes 0:20", "scenes 0:20, shard 1/4"
};
// "--scenes" text: "N" = 0:N (a count), "A:B" = half-open [A, B). Throws InputError.
SceneRange ParseSceneRange(const std::string& text);
// "--shard" text "I/N" with 0 <= I < N; sets the shard fields. Throws InputError.
void ParseShard(const std::string& text, SceneRange* range);

// "scenes/scene_000042.failed": a scene that could not be made (holds the error text).
std::string FailedMarkerName(int64_t scene_index);

// What a run records about itself when it (re)writes dataset.json.
struct RunProvenance {
  uint64_t seed = 0;
  std::string config_yaml;    // the scenes' config (run-level keys excluded)
  std::string gripper_yaml;   // resolved gripper, "" = no labels
  std::string manifest_path;  // object manifest as given (absolute or relative to cwd)
  std::string gripper_path;   // gripper file as given, "" = none
  std::pair<int64_t, int64_t> planned{0, 0};  // [begin, end) this run was asked for
};

// Under the dataset.json lock: checks that DIR holds the same dataset as `run` (exit-2
// InputError naming what differs: seed, config, gripper or object manifest), then records
// the run's planned range in DIR/dataset.json (writing a first, incomplete one if absent).
void JoinDataset(const std::string& dataset_dir, const RunProvenance& run);

// "" when DIR holds a finished dataset (a dataset.json that says complete: true); else why
// not, in words for an error message ("has no dataset.json: ...", "... missing scenes 3, 7").
std::string DatasetIncompleteReason(const std::string& dataset_dir);

struct MergeOptions {
  bool class_fractions = true;  // read the label images for class fractions (slower)
};
struct MergeReport {
  int64_t scenes = 0;
  int64_t views = 0;
  std::vector<int64_t> missing;  // planned indices without a scene file
  std::vector<int64_t> failed;   // planned indices with a .failed marker and no file
  bool complete = false;         // nothing missing
};
// Rebuilds DIR/dataset.json from the scene files present (under the dataset.json lock):
// counts, class fractions, unsettled/missing/failed scenes, provenance and the split kept
// from the previous dataset.json. Throws InputError for a folder of mixed datasets.
MergeReport MergeDataset(const std::string& dataset_dir, const MergeOptions& options = {});

struct SplitOptions {
  double val = 0.1;
  double test = 0.1;
  uint64_t seed = 0;
  bool held_out_objects = false;  // split the objects; a scene goes to the most held-out
                                  // split of its objects (train never sees val/test objects)
};
// Writes a deterministic train/val/test split by scene into DIR/dataset.json: "splits"
// {train, val, test: scene indices} and "split_options" (seed, fractions, mode, objects).
// Returns the counts {train, val, test}.
std::vector<int64_t> SplitDataset(const std::string& dataset_dir, const SplitOptions& options);

}  // namespace bingrasp
