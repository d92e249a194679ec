// Tests of bingrasp-gen's pipeline: failing early on a bad mesh, and a small run's output.
#include "pipeline/pipeline.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "formats/error.h"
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

TEST(PipelineTest, GenWritesSettledScenesAndDatasetJson) {
  TempDir dir;
  const std::string samples = SourceDir() + "/samples/objects.yaml";
  if (!fs::exists(samples)) GTEST_SKIP() << samples << " missing (made by the formats issue)";
  GenCommand command;
  command.config_path = SourceDir() + "/samples/gen.yaml";
  command.objects_path = samples;
  command.out_dir = (dir.path() / "out").string();
  command.scenes = 2;
  command.jobs = 2;
  command.quiet = true;
  command.labels = false;
  setenv("BINGRASP_CACHE_DIR", (dir.path() / "cache").c_str(), 1);
  EXPECT_EQ(RunGen(command), 0);
  EXPECT_TRUE(fs::exists(dir.path() / "out" / "dataset.json"));
  EXPECT_TRUE(fs::exists(dir.path() / "out" / "scenes" / "scene_000000.h5"));
  EXPECT_TRUE(fs::exists(dir.path() / "out" / "scenes" / "scene_000001.h5"));
  // A second run into the same folder is refused without --overwrite.
  EXPECT_THROW(RunGen(command), InputError);
  unsetenv("BINGRASP_CACHE_DIR");
}

}  // namespace
}  // namespace bingrasp
