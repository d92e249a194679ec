// The whole tool on an analytic capture written to disk in the 7-Scenes layout.
#include "reproject/reproject.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "formats/error.h"
#include "formats/image_io.h"
#include "formats/labels.h"
#include "formats/scene_io.h"
#include "reproject/capture.h"
#include "testing/synthetic_scene.h"

namespace bingrasp {
namespace {

namespace fs = std::filesystem;

// Writes three views of the analytic scene (320 x 240) as a 7-Scenes folder; returns the
// labelled view's ground-truth suction map.
Raster<uint8_t> WriteCapture(const std::string& dir) {
  fs::create_directories(dir);
  const SyntheticScene scene = SyntheticScene::Default();
  const CameraIntrinsics in = SyntheticIntrinsics(320, 240);
  std::ofstream(dir + "/camera-intrinsics.txt")
      << in.fx() << " 0 " << in.cx() << "\n0 " << in.fy() << " " << in.cy() << "\n0 0 1\n";
  Raster<uint8_t> label;
  const double deg = 3.14159265358979323846 / 180;
  for (int i = 0; i < 3; ++i) {
    const double a = (i * 20 - 20) * deg;
    const Eigen::Vector3d eye(0.4 * std::sin(a), -0.4 * std::cos(a), 0.57);
    const SyntheticView v = RenderSyntheticView(scene, in, LookAt(eye, {0, 0.02, 0.03}));
    char name[64];
    std::snprintf(name, sizeof name, "%s/frame-%06d", dir.c_str(), 10 + i);
    Raster<uint8_t> rgb(in.width, in.height, 3);
    for (size_t p = 0; p < v.labels.suction.data.size(); ++p) {
      rgb.data[3 * p] = static_cast<uint8_t>(60 * v.labels.suction.data[p] % 256);
    }
    WritePngRgb(std::string(name) + ".color.png", rgb);
    WritePngDepth16(std::string(name) + ".depth.png", v.depth_m, 1000);
    WriteMatrix4x4File(std::string(name) + ".pose.txt", v.world_from_cam);
    if (i == 1) label = v.labels.suction;
  }
  return label;
}

class ReprojectTool : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = (fs::temp_directory_path() / ("bingrasp_reproject_tool_" + std::to_string(::getpid())))
                .string();
    fs::remove_all(root_);
    fs::create_directories(root_);
    truth_ = WriteCapture(root_ + "/capture");
    Raster<uint8_t> hand = truth_;
    for (uint8_t& x : hand.data) {
      if (x == kLabelIgnore) x = kLabelBackground;  // a person labels the void as background
    }
    WriteRawLabelPng(root_ + "/suction.png", hand);
    options_.capture_dir = root_ + "/capture";
    options_.label_specs = {root_ + "/suction.png"};
    options_.labelled_frame = "11";
    options_.out_dir = root_ + "/out";
    options_.jobs = 2;
  }
  void TearDown() override { fs::remove_all(root_); }
  std::string root_;
  Raster<uint8_t> truth_;
  ReprojectOptions options_;
};

TEST_F(ReprojectTool, WritesLabelsOverlaysReportAndHdf5) {
  options_.hdf5_path = root_ + "/all.h5";
  const ReprojectReport r = RunReproject(options_);
  ASSERT_EQ(r.frames.size(), 3u);
  EXPECT_EQ(r.labelled_frames.at(0), "frame-000011");
  for (const char* f : {"frame-000010", "frame-000011", "frame-000012"}) {
    for (const char* s : {".suction.png", ".suction.palette.png", ".overlay.png"}) {
      EXPECT_TRUE(fs::exists(options_.out_dir + "/" + f + s)) << f << s;
    }
  }
  EXPECT_TRUE(fs::exists(options_.out_dir + "/config.yaml"));
  std::ifstream in(options_.out_dir + "/report.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  ASSERT_EQ(j["frames"].size(), 3u);
  EXPECT_EQ(j["labelled_frame"], "frame-000011");
  for (const auto& f : j["frames"]) {
    // Measured 82.8-100 % labelled and 98.2-100 % depth agreement over the three frames.
    EXPECT_GT(f["labelled_share"].get<double>(), 0.6) << f["frame"];
    EXPECT_GT(f["depth_agreement_share"].get<double>(), 0.97) << f["frame"];
    EXPECT_TRUE(f["ignored_share"].contains("occluded"));
    EXPECT_TRUE(f["ignored_share"].contains("outside_view"));
    EXPECT_TRUE(f["ignored_share"].contains("no_depth"));
  }
  // The written label of a target frame reads back as a valid hand label.
  const LabelSet back = LoadHandLabel({options_.out_dir + "/frame-000012.suction.png"}, 320, 240);
  EXPECT_EQ(back.suction.width, 320);
  const SceneRecord scene = ReadScene(options_.hdf5_path);
  ASSERT_EQ(scene.views.size(), 3u);
  EXPECT_EQ(scene.views[2].labels_u8.count("suction"), 1u);
  EXPECT_EQ(scene.views[2].labels_u8.at("suction").data, back.suction.data);
  EXPECT_EQ(scene.views[1].world_from_cam, r.frames[1].world_from_cam);
}

TEST_F(ReprojectTool, BadLabelLeavesNoOutput) {
  Raster<uint8_t> bad = truth_;
  bad.at(5, 7) = 9;
  WriteRawLabelPng(root_ + "/suction.png", bad);
  try {
    RunReproject(options_);
    ADD_FAILURE() << "bad label accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("suction.png: pixel (u 5, v 7) has value 9"),
              std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(fs::exists(options_.out_dir));
  for (const auto& e : fs::directory_iterator(root_)) {
    EXPECT_EQ(e.path().filename().string().find(".partial"), std::string::npos) << e.path();
  }
}

TEST_F(ReprojectTool, BadTargetFrameLeavesNoOutput) {
  // A target frame whose depth has another size than its colour image: found while the
  // workers run, after other frames were already written to the staging folder.
  WritePngDepth16(options_.capture_dir + "/frame-000012.depth.png",
                  Raster<float>(321, 240, 1, 0.5f), 1000);
  try {
    RunReproject(options_);
    ADD_FAILURE() << "mismatched sizes accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("frame-000012.depth.png"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(options_.out_dir));
  for (const auto& e : fs::directory_iterator(root_)) {
    EXPECT_EQ(e.path().filename().string().find(".partial"), std::string::npos) << e.path();
  }
}

TEST_F(ReprojectTool, FramesWithoutDepth) {
  // A target frame whose depth is all 0: it gets no labels, and the report says so.
  WritePngDepth16(options_.capture_dir + "/frame-000012.depth.png",
                  Raster<float>(320, 240, 1, 0.0f), 1000);
  const ReprojectReport r = RunReproject(options_);
  bool warned = false;
  for (const std::string& w : r.warnings) {
    warned = warned || w.find(
                           "frame-000012.depth.png: frame 'frame-000012' has no pixel with "
                           "depth") != std::string::npos;
  }
  EXPECT_TRUE(warned);
  // The labelled frame without depth: nothing can be spread, one error naming its depth file,
  // and no output.
  fs::remove_all(options_.out_dir);
  WritePngDepth16(options_.capture_dir + "/frame-000011.depth.png",
                  Raster<float>(320, 240, 1, 0.0f), 1000);
  try {
    RunReproject(options_);
    ADD_FAILURE() << "a labelled frame without depth accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("frame-000011.depth.png: the labelled frame "
                                         "'frame-000011' has no pixel with depth"),
              std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(fs::exists(options_.out_dir));
}

TEST_F(ReprojectTool, RefusesToOverwriteUnlessAsked) {
  fs::create_directories(options_.out_dir);
  std::ofstream(options_.out_dir + "/old.txt") << "x";
  EXPECT_THROW(RunReproject(options_), InputError);
  EXPECT_TRUE(fs::exists(options_.out_dir + "/old.txt"));
  options_.overwrite = true;
  RunReproject(options_);
  EXPECT_FALSE(fs::exists(options_.out_dir + "/old.txt"));
  EXPECT_TRUE(fs::exists(options_.out_dir + "/report.json"));
}

}  // namespace
}  // namespace bingrasp
