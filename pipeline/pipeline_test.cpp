// Tests of bingrasp-gen's pipeline: failing early on a bad mesh, and a small run's output.
#include "pipeline/pipeline.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "formats/dataset.h"
#include "formats/error.h"
#include "formats/scene_io.h"
#include "formats/test_util.h"

namespace bingrasp {
namespace {

namespace fs = std::filesystem;
using testing_util::TempDir;

std::string SourceDir() {
  const char* dir = std::getenv("BINGRASP_SOURCE_DIR");
  return dir ? dir : ".";
}

TEST(PipelineTest, UnreadableMeshFailsBeforeAnySimulationNamingTheMesh) {
  TempDir dir;
  {
    std::ofstream(dir.path() / "good.obj") << "v 0 0 0\nv 0.05 0 0\nv 0 0.05 0\nv 0 0 0.05\n"
                                              "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
    std::ofstream(dir.path() / "broken_mesh.obj") << "\x01\x02 not a mesh {{{\nf 9 9 9\n";
    std::ofstream(dir.path() / "objects.yaml")
        << "objects:\n"
           "  - name: good\n    mesh: good.obj\n    mass_kg: 0.1\n"
           "  - name: broken\n    mesh: broken_mesh.obj\n    mass_kg: 0.1\n";
  }
  GenCommand command;
  command.config_path = SourceDir() + "/samples/gen.yaml";
  command.objects_path = (dir.path() / "objects.yaml").string();
  command.out_dir = (dir.path() / "out").string();
  command.scenes = 2;
  command.quiet = true;
  command.labels = false;
  try {
    RunGen(command);
    FAIL() << "RunGen accepted a broken mesh";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("broken_mesh.obj"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir.path() / "out" / "scenes")) << "work started before the check";
}

// A quiet, label-free gen of `scenes` sample scenes into dir/out.
GenCommand SampleGen(const TempDir& dir, int scenes, int jobs) {
  GenCommand command;
  command.config_path = SourceDir() + "/samples/gen.yaml";
  command.objects_path = SourceDir() + "/samples/objects.yaml";
  command.out_dir = (dir.path() / "out").string();
  command.scenes = scenes;
  command.jobs = jobs;
  command.quiet = true;
  command.labels = false;
  return command;
}

TEST(PipelineTest, GenWritesSettledScenesAndDatasetJson) {
  TempDir dir;
  const std::string samples = SourceDir() + "/samples/objects.yaml";
  if (!fs::exists(samples)) GTEST_SKIP() << samples << " missing (made by the formats issue)";
  GenCommand command = SampleGen(dir, 2, 2);
  setenv("BINGRASP_CACHE_DIR", (dir.path() / "cache").c_str(), 1);
  EXPECT_EQ(RunGen(command), 0);
  const DatasetManifest dataset = ReadDatasetManifest((dir.path() / "out").string());
  EXPECT_EQ(dataset.num_scenes, 2);
  ASSERT_EQ(dataset.scene_files.size(), 2u);
  for (int k = 0; k < 2; ++k) {
    const std::string path = (dir.path() / "out" / dataset.scene_files[k]).string();
    const SceneRecord scene = ReadScene(path);
    EXPECT_EQ(scene.scene_index, k) << path;
    EXPECT_EQ(scene.seed, dataset.seed) << path;
    ASSERT_FALSE(scene.objects.empty()) << path;
    EXPECT_EQ(scene.physics.spawned_objects,
              static_cast<int>(scene.objects.size()) + scene.physics.removed_objects)
        << path;
    ASSERT_FALSE(scene.views.empty()) << path;
    // The settled objects lie in the bin under the camera: view 0 sees some of them, and
    // only ids of objects that stayed.
    const Raster<uint16_t>& instance = scene.views[0].instance;
    ASSERT_FALSE(instance.data.empty()) << path;
    size_t object_px = 0;
    uint16_t max_id = 0;
    for (uint16_t id : instance.data) {
      max_id = std::max(max_id, id);
      object_px += id > 0;
    }
    EXPECT_GT(object_px, 0u) << path;
    EXPECT_LE(max_id, scene.objects.size()) << path;
    EXPECT_EQ(scene.views[0].labels_u8.count("suction"), 0u) << "labels were off";
  }
  // A second run into the same folder is refused without --overwrite.
  EXPECT_THROW(RunGen(command), InputError);
  unsetenv("BINGRASP_CACHE_DIR");
}

// A bin too small for any object: every object drops out of it. Such a scene would be an
// empty bin, which is not what was asked for: it fails, saying why, and the run fails (exit 1).
TEST(PipelineTest, SceneWhoseObjectsAllLeaveTheBinFailsSayingWhy) {
  TempDir dir;
  const std::string samples = SourceDir() + "/samples/objects.yaml";
  if (!fs::exists(samples)) GTEST_SKIP() << samples << " missing (made by the formats issue)";
  GenCommand command = SampleGen(dir, 1, 1);
  command.sets = {"bin.inner_size_x_m=[0.05, 0.05]", "bin.inner_size_y_m=[0.05, 0.05]",
                  "objects.count=[6, 6]", "camera.views=1"};
  setenv("BINGRASP_CACHE_DIR", (dir.path() / "cache").c_str(), 1);
  try {
    RunGen(command);
    ADD_FAILURE() << "a run whose only scene failed succeeded";
  } catch (const WorkError& e) {  // exit 1
    EXPECT_NE(std::string(e.what()).find("1 scene(s) failed"), std::string::npos) << e.what();
  }
  unsetenv("BINGRASP_CACHE_DIR");
  EXPECT_FALSE(fs::exists(dir.path() / "out" / "scenes" / "scene_000000.h5"));
  const fs::path marker = dir.path() / "out" / "scenes" / "scene_000000.failed";
  ASSERT_TRUE(fs::exists(marker));
  std::ifstream in(marker);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("none of the 6 objects dropped stayed in the bin (inner 0.050 x 0.050 m"),
            std::string::npos)
      << text;
}

}  // namespace
}  // namespace bingrasp
