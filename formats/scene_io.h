// Reading and writing HDF5 scene files (DESIGN.md layout). HDF5 types stay inside.
#pragma once

#include <cstdint>
#include <string>

#include "formats/scene.h"

namespace bingrasp {

struct SceneWriteOptions {
  int deflate_level = 4;        // 0 = no compression, 1..9 (shuffle + deflate)
  int compression_threads = 0;  // chunks compressed on this many threads; 0 = all cores
};

// Writes `scene` to `path` atomically: a temporary name in the same folder, renamed when
// complete, so a scene file exists whole or not at all. Images are chunked one chunk per
// image, compressed on worker threads and written with direct chunk writes; readers see an
// ordinary shuffle + deflate dataset. Thread-safe (HDF5 calls are serialised internally).
// Throws WorkError on I/O failure (and removes the temporary file).
void WriteScene(const std::string& path, const SceneRecord& scene,
                const SceneWriteOptions& options = {});

struct SceneReadOptions {
  bool images = true;        // false: metadata, objects, bin and per-view K/poses only
  bool labels_only = false;  // with images: only the labels/ and scores/ images
};

// Reads a scene file. Throws InputError naming the file when it is missing, not HDF5, of a
// format_version this build does not understand (saying which it has and which it expects),
// or lacks a required dataset.
SceneRecord ReadScene(const std::string& path, const SceneReadOptions& options = {});

// Reads a sidecar label set file (LABELDIR/scene_XXXXXX.labels.h5: /views/NNN/labels/... and
// /views/NNN/scores/..., DESIGN.md) into the views of `scene` (read from the scene file it
// labels), replacing their labels and scores. Throws InputError naming the file when it is
// missing, not HDF5, or its views or image sizes do not match the scene's.
void ReadSidecarLabels(const std::string& path, SceneRecord* scene);

// Writes the labels/ and scores/ of every view of `scene` (with their labels/ attributes:
// the gripper and annotate options that made them) as a sidecar label file, atomically.
// Its root carries the scene's format_version, generator_version, git_sha, seed,
// scene_index and config (whose annotate: section says how the labels were made).
void WriteSidecarLabels(const std::string& path, const SceneRecord& scene,
                        const SceneWriteOptions& options = {});

// Writes the scene file at `path` with the labels/ and scores/ groups of every view
// replaced by the given ones (views[i] of `scene`, with their labels/ attributes) and the
// root `config` by scene.config_yaml, to `out_path` ("" = `path` itself), atomically.
// bingrasp-annotate writes every re-labelled file to a temporary this way first and renames
// them all once every scene is done.
void RewriteSceneLabels(const std::string& path, const SceneRecord& scene,
                        const SceneWriteOptions& options = {}, const std::string& out_path = "");

// IEEE binary16 conversions used for normals and scores (round to nearest even).
uint16_t FloatToHalf(float value);
float HalfToFloat(uint16_t bits);

}  // namespace bingrasp
