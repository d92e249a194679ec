// The exporter registry: a toy exporter added with one registration line is found by name
// and run through RunExport like the built-in ones (staged, renamed when complete).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "export/exporter.h"
#include "formats/atomic_file.h"
#include "formats/error.h"
#include "formats/image_io.h"
#include "formats/scene_io.h"

namespace fs = std::filesystem;

namespace bingrasp {
namespace {

// The toy exporter: one line per view with its size.
class ToyExporter : public Exporter {
 public:
  void Run(const ExportSource& source, const std::string& out, ExportSummary* summary) override {
    std::string text;
    for (size_t i = 0; i < source.size(); ++i) {
      for (const auto& v : source.Load(i).views) {
        text +=
            std::to_string(v.intrinsics.width) + "x" + std::to_string(v.intrinsics.height) + "\n";
        ++summary->views;
      }
    }
    if (text.empty()) throw InputError("toy: nothing to export");
    WriteFileAtomic((fs::path(out) / "views.txt").string(), text);
  }
};
std::unique_ptr<Exporter> MakeToy(const ExportOptions&) { return std::make_unique<ToyExporter>(); }
ExporterRegistration toy_registration{{"toy", "one line per view", MakeToy}};

std::string TempDir(const std::string& name) {
  const fs::path p =
      fs::temp_directory_path() / ("bingrasp_export_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p.string();
}

// A scene file with two views of a 4x3 and a 6x5 image.
std::string TinyScene(const std::string& dir) {
  SceneRecord s;
  s.generator_version = "test";
  s.git_sha = "test";
  for (int w : {4, 6}) {
    ViewRecord v;
    v.intrinsics.width = w;
    v.intrinsics.height = w - 1;
    v.rgb = Raster<uint8_t>(w, w - 1, 3, 7);
    v.depth = Raster<float>(w, w - 1, 1, 0.5f);  // every view needs rgb and depth
    s.views.push_back(v);
  }
  const std::string path = (fs::path(dir) / "scene_000003.h5").string();
  WriteScene(path, s);
  return path;
}

TEST(ExporterRegistry, ListsTheBuiltinsAndARegisteredToy) {
  std::vector<std::string> names;
  for (const auto& e : Exporters()) names.push_back(e.name);
  for (const char* n : {"bop", "card", "coco", "graspnet-rect", "jacquard", "smd", "toy"}) {
    EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
  }
  EXPECT_TRUE(std::is_sorted(names.begin(), names.end()));
  EXPECT_THROW(RegisterExporter({"toy", "again", MakeToy}), WorkError);
}

TEST(ExporterRegistry, RunExportStagesAndRenames) {
  const std::string dir = TempDir("toy");
  const std::string scene = TinyScene(dir);
  const std::string out = (fs::path(dir) / "out").string();
  const ExportSummary s = RunExport("toy", scene, out, {});
  EXPECT_EQ(s.views, 2);
  std::ifstream f(fs::path(out) / "views.txt");
  std::stringstream text;
  text << f.rdbuf();
  EXPECT_EQ(text.str(), "4x3\n6x5\n");
  // An existing OUT is refused; an unknown format names the known ones.
  EXPECT_THROW(RunExport("toy", scene, out, {}), InputError);
  try {
    RunExport("nope", scene, (fs::path(dir) / "out2").string(), {});
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("known: bop, card, coco"), std::string::npos) << e.what();
  }
  // A failing exporter leaves no output and no staging folder behind.
  const std::string empty_scene_dir = TempDir("toy_empty");
  SceneRecord none;
  WriteScene((fs::path(empty_scene_dir) / "scene_000000.h5").string(), none);
  const std::string out3 = (fs::path(empty_scene_dir) / "out3").string();
  EXPECT_THROW(RunExport("toy", (fs::path(empty_scene_dir) / "scene_000000.h5").string(), out3, {}),
               InputError);
  for (const auto& e : fs::directory_iterator(empty_scene_dir)) {
    EXPECT_EQ(e.path().filename().string(), "scene_000000.h5") << "left behind: " << e.path();
  }
  fs::remove_all(dir);
  fs::remove_all(empty_scene_dir);
}

}  // namespace
}  // namespace bingrasp
