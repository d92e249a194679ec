// Real data: the 7-Scenes chess sample (../shared/data/captures/7scenes-chess-16). Warping
// frame 150's depth into every other frame must agree with that frame's measured depth.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>

#include "reproject/capture.h"
#include "reproject/icp.h"
#include "reproject/propagate.h"
#include "reproject/reproject.h"

namespace bingrasp {
namespace {

std::string SampleDir() {
  const char* root = std::getenv("BINGRASP_SOURCE_DIR");
  return std::string(root ? root : ".") + "/../shared/data/captures/7scenes-chess-16";
}

TEST(RealData, SevenScenesDepthAgreesAcrossFrames) {
  const std::string dir = SampleDir();
  if (!std::filesystem::exists(dir)) {
    GTEST_SKIP() << "7-Scenes sample missing: " << dir
                 << " (see ../shared/data/README.md); real-data check not run";
  }
  const CaptureDescription c = DescribeCapture(dir);
  const std::vector<CaptureFrame> frames = ListCaptureFrames(c);
  ASSERT_EQ(frames.size(), 16u);
  const int li = FindFrame(frames, "150");
  const RgbdImages l = LoadFrameImages(frames[li], c);
  EXPECT_EQ(l.intrinsics.width, 640);
  EXPECT_DOUBLE_EQ(l.intrinsics.fx(), 585);
  const DepthView lv{l.intrinsics, &l.depth_m};
  LabelSet labels;
  labels.suction = Raster<uint8_t>(640, 480, 1, 1);
  double worst_given = 1;
  for (size_t i = 0; i < frames.size(); ++i) {
    if (static_cast<int>(i) == li) continue;
    const RgbdImages t = LoadFrameImages(frames[i], c);
    const DepthView tv{t.intrinsics, &t.depth_m};
    const Eigen::Matrix4d given =
        InverseRigid(frames[li].world_from_cam) * frames[i].world_from_cam;
    const PropagationStats s0 = PropagateLabels(lv, labels, tv, given, {}).stats;
    worst_given = std::min(worst_given, double(s0.agreed) / s0.compared);
    EXPECT_GT(s0.compared, 640 * 480 / 2) << frames[i].name;
  }
  // Frames 151-165 are 1-15 frames (up to half a second of hand-held motion) from 150.
  EXPECT_GE(worst_given, 0.80);
}

// The whole tool with pairwise and global refinement: no accepted correction lowers a
// frame's agreement, and the figures of the report are printed (the README's table).
TEST(RealData, SevenScenesRefinementNeverMakesAFrameWorse) {
  const std::string dir = SampleDir();
  if (!std::filesystem::exists(dir)) {
    GTEST_SKIP() << "7-Scenes sample missing: " << dir << "; real-data check not run";
  }
  const std::string tmp = (std::filesystem::temp_directory_path() /
                           ("bingrasp_real_refine_" + std::to_string(::getpid())))
                              .string();
  std::filesystem::create_directories(tmp);
  WriteRawLabelPng(tmp + "/suction.png", Raster<uint8_t>(640, 480, 1, 1));
  for (RefineMode mode : {RefineMode::kPairwise, RefineMode::kGlobal}) {
    ReprojectOptions o;
    o.capture_dir = dir;
    o.label_specs = {tmp + "/suction.png"};
    o.labelled_frame = "150";
    o.write_images = false;
    o.refine = mode;
    o.jobs = 2;
    const ReprojectReport r = RunReproject(o);
    PrintReportTable(r, std::cout);
    int accepted = 0;
    for (const FrameReport& f : r.frames) {
      if (f.is_labelled) continue;
      const double agree = double(f.stats.agreed) / f.stats.compared;
      if (mode == RefineMode::kPairwise) {
        EXPECT_TRUE(f.refinement.attempted) << f.name;
      }
      if (f.refinement.accepted) {
        ++accepted;
        EXPECT_GT(f.refinement.agreement_after, f.refinement.agreement_before) << f.name;
        EXPECT_NEAR(agree, f.refinement.agreement_after, 1e-12) << f.name;
      } else {
        EXPECT_NEAR(agree, f.refinement.agreement_before, 1e-12) << f.name;
      }
      // Measured 85.9-98.7 % on frames 151-165 (agreement falls as the view moves away).
      EXPECT_GE(agree, 0.80) << f.name;
      // Coverage is a share of the labelled frame's surface; it shrinks as the view moves.
      EXPECT_GT(f.stats.covered, 0);
      EXPECT_LE(f.stats.covered, f.stats.labelled_surface);
      if (f.refinement.icp.converged) {
        EXPECT_GT(f.refinement.icp.points, 5000) << f.name;
        EXPECT_LT(f.refinement.icp.rms_m, 0.02) << f.name;  // measured 5.1-7.3 mm (Kinect v1)
      }
    }
    std::printf("refine %s: %d of 15 refined poses kept\n", r.refine_mode.c_str(), accepted);
  }
  std::filesystem::remove_all(tmp);
}

}  // namespace
}  // namespace bingrasp
