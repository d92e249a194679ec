// ICP sampling, accept-only-if-it-helps, global refinement against drift, several hand
// labels, material maps, batch runs and bad input of the whole tool, on analytic captures
// written to disk in the 7-Scenes layout.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>
#include <zlib.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "formats/dataset_lock.h"
#include "formats/error.h"
#include "formats/image_io.h"
#include "formats/labels.h"
#include "formats/random.h"
#include "formats/scene_io.h"
#include "reproject/batch.h"
#include "reproject/capture.h"
#include "reproject/icp.h"
#include "reproject/reproject.h"
#include "testing/synthetic_scene.h"

namespace bingrasp {
namespace {

namespace fs = std::filesystem;
constexpr double kPi = 3.14159265358979323846;

Eigen::Matrix4d Noise(double deg, double m, RandomStream* rng) {
  Eigen::Vector3d axis(rng->Normal(), rng->Normal(), rng->Normal()),
      dir(rng->Normal(), rng->Normal(), rng->Normal());
  Eigen::Matrix4d n = Eigen::Matrix4d::Identity();
  n.topLeftCorner<3, 3>() =
      Eigen::AngleAxisd(deg * kPi / 180, axis.normalized()).toRotationMatrix();
  n.topRightCorner<3, 1>() = m * dir.normalized();
  return n;
}

struct Capture {
  std::vector<SyntheticView> views;      // true poses
  std::vector<Eigen::Matrix4d> written;  // poses in the files
};

// `count` views on an arc around the boxes (320 x 240), poses written with optional
// random-walk noise (deg, m per step, accumulating from view 0 which stays exact).
Capture WriteCapture(const std::string& dir, int count, double step_deg, double noise_deg = 0,
                     double noise_m = 0, uint64_t seed = 1) {
  fs::create_directories(dir);
  const SyntheticScene scene = SyntheticScene::Default();
  const CameraIntrinsics in = SyntheticIntrinsics(320, 240);
  std::ofstream(dir + "/camera-intrinsics.txt")
      << in.fx() << " 0 " << in.cx() << "\n0 " << in.fy() << " " << in.cy() << "\n0 0 1\n";
  Capture c;
  RandomStream rng(seed, 0, "reproject drift");
  Eigen::Matrix4d drift = Eigen::Matrix4d::Identity();
  for (int i = 0; i < count; ++i) {
    const double a = (i * step_deg - 20) * kPi / 180;
    const Eigen::Vector3d eye(0.4 * std::sin(a), -0.4 * std::cos(a), 0.57);
    SyntheticView v = RenderSyntheticView(scene, in, LookAt(eye, {0, 0.02, 0.03}));
    if (i > 0 && (noise_deg > 0 || noise_m > 0)) drift = drift * Noise(noise_deg, noise_m, &rng);
    char id[32];
    std::snprintf(id, sizeof id, "/frame-%06d", 10 + i);
    const std::string name = dir + id;
    Raster<uint8_t> rgb(in.width, in.height, 3, 90);
    WritePngRgb(name + ".color.png", rgb);
    WritePngDepth16(name + ".depth.png", v.depth_m, 1000);
    c.written.push_back(v.world_from_cam * drift);
    WriteMatrix4x4File(name + ".pose.txt", c.written.back());
    c.views.push_back(std::move(v));
  }
  return c;
}

void WriteLabelMe(const std::string& path, const std::string& image, const std::string& shapes_json,
                  int w = 320, int h = 240) {
  std::ofstream(path) << "{\"imagePath\": \"" << image << "\", \"imageWidth\": " << w
                      << ", \"imageHeight\": " << h << ", \"shapes\": [" << shapes_json << "]}";
}

std::string Rect(const std::string& label, double u0, double v0, double u1, double v1) {
  std::ostringstream s;
  s << "{\"label\": \"" << label << "\", \"shape_type\": \"rectangle\", \"points\": [[" << u0
    << ", " << v0 << "], [" << u1 << ", " << v1 << "]]}";
  return s.str();
}

class Tool : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = (fs::temp_directory_path() /
             ("bingrasp_reproject_refine_" + std::to_string(::getpid()) + "_" +
              ::testing::UnitTest::GetInstance()->current_test_info()->name()))
                .string();
    fs::remove_all(root_);
    fs::create_directories(root_);
    o_.capture_dir = root_ + "/capture";
    o_.out_dir = root_ + "/out";
    o_.jobs = 2;
  }
  void TearDown() override { fs::remove_all(root_); }
  // Suction ground truth of view i as the hand label PNG (void -> background).
  void LabelFromTruth(const Capture& c, int i) {
    Raster<uint8_t> hand = c.views[i].labels.suction;
    for (uint8_t& x : hand.data) {
      if (x == kLabelIgnore) x = kLabelBackground;
    }
    WriteRawLabelPng(root_ + "/suction.png", hand);
    o_.label_specs = {root_ + "/suction.png"};
    o_.labelled_frame = std::to_string(10 + i);
  }
  void ExpectNothingLeft() {
    EXPECT_FALSE(fs::exists(o_.out_dir));
    for (const auto& e : fs::directory_iterator(root_)) {
      const std::string n = e.path().filename().string();
      EXPECT_EQ(n.find(".tmp-"), std::string::npos) << e.path();
      EXPECT_EQ(n.find(".probe"), std::string::npos) << e.path();
    }
  }
  std::string ExpectInputError(const std::string& must_contain) {
    try {
      RunReproject(o_);
      ADD_FAILURE() << "accepted; expected an error naming " << must_contain;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(must_contain), std::string::npos) << e.what();
      return e.what();
    }
    return "";
  }
  std::string root_;
  ReprojectOptions o_;
};

// ---- 1. ICP sampling on sparse depth -------------------------------------------------------

// Depth with every 3rd row and every 4th column missing.
Raster<float> WithMissingRowsAndColumns(Raster<float> depth) {
  for (int v = 0; v < depth.height; ++v) {
    for (int u = 0; u < depth.width; ++u) {
      if (v % 3 == 0 || u % 4 == 0) depth.at(u, v) = 0;
    }
  }
  return depth;
}

TEST(IcpSampling, MissingRowsAndColumnsKeepPointsAndPose) {
  const SyntheticScene scene = SyntheticScene::Default();
  const CameraIntrinsics in = SyntheticIntrinsics();
  const SyntheticView l = RenderSyntheticView(scene, in, LookAt({0, -0.4, 0.57}, {0, 0.02, 0.03}));
  const SyntheticView t =
      RenderSyntheticView(scene, in, LookAt({0.1, -0.38, 0.58}, {0, 0.02, 0.03}));
  // Every 3rd row and 4th column missing, as a structured-light sensor's pattern: the old
  // sampler (all four neighbours 8 px away needed) kept almost nothing of such depth.
  const Raster<float> holes = WithMissingRowsAndColumns(t.depth_m);
  IcpOptions o;
  o.max_points = 200000;  // no coarsening: both clouds on the same 5 mm voxels
  const IcpCloud full({in, &t.depth_m}, o), sparse({in, &holes}, o), lc({in, &l.depth_m}, o);
  const size_t fine = full.levels() - 1;
  std::printf("ICP points at %.1f mm: full %d, rows/cols missing %d (valid pixels %d / %d)\n",
              1000 * full.voxel_m(fine), full.points(fine), sparse.points(fine),
              full.valid_pixels(), sparse.valid_pixels());
  EXPECT_EQ(full.voxel_m(fine), sparse.voxel_m(fine));
  EXPECT_GE(sparse.points(fine), 0.9 * full.points(fine));  // measured 33,330 of 36,305
  RandomStream rng(3, 0, "icp sampling");
  const Eigen::Matrix4d truth = InverseRigid(l.world_from_cam) * t.world_from_cam;
  const Eigen::Matrix4d given = truth * Noise(0.5, 0.003, &rng);
  const IcpResult r = RefinePose(lc, sparse, given, o);
  ASSERT_TRUE(r.accepted) << r.message;
  const Eigen::Matrix4d err = InverseRigid(truth) * r.refined;
  // Measured 0.10 mm and 0.014 deg from the true pose, from 3 mm / 0.5 deg of noise.
  EXPECT_LT((err.topRightCorner<3, 1>().norm()), 0.001);
  EXPECT_LT(RotationDeg(err), 0.1);
  // Our inlier RMS: exact depth at the right pose leaves voxel-averaging residuals only, and
  // it can never exceed the correspondence distance.
  EXPECT_LT(r.rms_m, 0.001);
  EXPECT_GT(r.correspondences, r.points_used / 2);
  EXPECT_LE(r.rms_m, o.correspondence_factor * r.finest_voxel_m);
}

// The pruned neighbour search (only the grid cells nearer than the radius or the best so
// far) finds what the scan of all 27 cells finds: the same clouds (voxel centroids, outlier
// removal, normals) and the same registration, on full depth and on depth with holes.
TEST(IcpSampling, PrunedSearchFindsWhatTheExhaustiveScanFinds) {
  const SyntheticScene scene = SyntheticScene::Default();
  const CameraIntrinsics in = SyntheticIntrinsics();
  const SyntheticView l = RenderSyntheticView(scene, in, LookAt({0, -0.4, 0.57}, {0, 0.02, 0.03}));
  const SyntheticView t =
      RenderSyntheticView(scene, in, LookAt({0.08, -0.39, 0.58}, {0, 0.02, 0.03}));
  const Raster<float> holes = WithMissingRowsAndColumns(t.depth_m);
  for (int max_points : {20000, 200000}) {  // with and without coarsening
    IcpOptions pruned;
    pruned.max_points = max_points;
    IcpOptions exhaustive = pruned;
    exhaustive.exhaustive_search = true;
    const IcpCloud lp({in, &l.depth_m}, pruned), le({in, &l.depth_m}, exhaustive);
    for (const Raster<float>* d : std::vector<const Raster<float>*>{&t.depth_m, &holes}) {
      const IcpCloud tp({in, d}, pruned), te({in, d}, exhaustive);
      ASSERT_EQ(tp.levels(), te.levels());
      for (size_t k = 0; k < tp.levels(); ++k) {
        std::vector<Eigen::Vector3f> pp, pn, ep, en;
        tp.LevelPoints(k, &pp, &pn);
        te.LevelPoints(k, &ep, &en);
        ASSERT_EQ(pp.size(), ep.size()) << "level " << k;
        ASSERT_GT(pp.size(), 1000u);
        for (size_t i = 0; i < pp.size(); ++i) {
          ASSERT_EQ(pp[i], ep[i]) << i;
          ASSERT_LT((pn[i] - en[i]).norm(), 1e-5f) << i;  // PCA of the same set, other order
        }
      }
      RandomStream rng(5, max_points, "pruned search");
      const Eigen::Matrix4d truth = InverseRigid(l.world_from_cam) * t.world_from_cam;
      const Eigen::Matrix4d given = truth * Noise(0.5, 0.003, &rng);
      const IcpResult rp = RefinePose(lp, tp, given, pruned);
      const IcpResult re = RefinePose(le, te, given, exhaustive);
      ASSERT_TRUE(rp.accepted) << rp.message;
      const Eigen::Matrix4d diff = InverseRigid(re.refined) * rp.refined;
      EXPECT_LT((diff.topRightCorner<3, 1>().norm()), 1e-5);
      EXPECT_LT(RotationDeg(diff), 1e-3);
      EXPECT_EQ(rp.correspondences, re.correspondences);
      EXPECT_NEAR(rp.rms_m, re.rms_m, 1e-7);
    }
  }
}

// ---- 2. Accept only if it helps; 3. global beats pairwise on drift --------------------------

TEST_F(Tool, GlobalRefinementBeatsPairwiseOnDrift) {
  // 10 views 6 deg apart; 1 deg / 5 mm random-walk pose noise per step (view 0 exact).
  const Capture c = WriteCapture(o_.capture_dir, 10, 6, 1.0, 0.005, 11);
  LabelFromTruth(c, 0);
  o_.write_images = false;
  double mean[3] = {0, 0, 0};
  const char* names[3] = {"none", "pairwise", "global"};
  for (int m = 0; m < 3; ++m) {
    o_.refine = static_cast<RefineMode>(m);
    const ReprojectReport r = RunReproject(o_);
    std::printf("refine %-8s:", names[m]);
    for (const FrameReport& f : r.frames) {
      const double agree = double(f.stats.agreed) / std::max<int64_t>(1, f.stats.compared);
      if (!f.is_labelled) mean[m] += agree / 9;
      std::printf(" %5.1f", 100 * agree);
      if (f.refinement.accepted) {
        // 2. an accepted correction never lowers the frame's own agreement.
        EXPECT_GT(f.refinement.agreement_after, f.refinement.agreement_before) << f.name;
        EXPECT_NEAR(f.refinement.agreement_after, agree, 1e-12) << f.name;
      } else if (f.refinement.attempted) {
        EXPECT_NEAR(f.refinement.agreement_before, agree, 1e-12) << f.name;
        EXPECT_FALSE(f.refinement.reason.empty());
      }
    }
    std::printf("   mean %.2f %% (refinement %.2f s)\n", 100 * mean[m], r.seconds_refine);
  }
  EXPECT_GE(mean[1], mean[0]);
  // Measured means: none 37.10 %, pairwise 43.52 %, global 96.95 % (the drifting chain is
  // recovered only by the global pose graph).
  EXPECT_GT(mean[2], mean[1] + 0.01);
  EXPECT_GT(mean[2], 0.95);
}

TEST_F(Tool, CorrectionBeyondTheBoundIsRejectedWithAWarning) {
  const Capture c = WriteCapture(o_.capture_dir, 2, 10, 0.0, 0.0);
  // Frame 11's pose file is off by 8 mm; the bound is 2 mm.
  Eigen::Matrix4d off = c.written[1];
  off(0, 3) += 0.008;
  WriteMatrix4x4File(o_.capture_dir + "/frame-000011.pose.txt", off);
  LabelFromTruth(c, 0);
  o_.refine = RefineMode::kPairwise;
  o_.icp_options.max_correction_m = 0.002;
  const ReprojectReport r = RunReproject(o_);
  ASSERT_EQ(r.frames.size(), 2u);
  EXPECT_FALSE(r.frames[1].refinement.accepted);
  EXPECT_NE(r.frames[1].refinement.reason.find("exceeds the bound"), std::string::npos);
  EXPECT_EQ(r.frames[1].world_from_cam, off);
  bool warned = false;
  for (const std::string& w : r.warnings) warned |= w.find("frame-000011") != std::string::npos;
  EXPECT_TRUE(warned);
  std::ifstream in(o_.out_dir + "/report.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  const nlohmann::json& f = j["frames"][1];
  for (const char* k : {"coverage_share", "depth_agreement_share", "normal_test_pass_share",
                        "labelled_share", "label_pixels"}) {
    EXPECT_TRUE(f.contains(k)) << k;
  }
  EXPECT_GT(f["refinement"]["icp"]["points_used"].get<int>(), 1000);
  // Measured 0.32 mm over 21,046 points: exact depth leaves voxel-averaging residuals only.
  EXPECT_LT(f["refinement"]["icp"]["inlier_rms_m"].get<double>(), 0.002);
  EXPECT_GT(f["label_pixels"]["suction"]["success"].get<int64_t>(), 1000);
}

// ---- 5. several hand labels; 6. material maps ----------------------------------------------

TEST_F(Tool, SeveralLabelsFuseByMajorityAndConflictsAreIgnored) {
  WriteCapture(o_.capture_dir, 4, 5);
  // Frames 10 and 11 say success everywhere, frame 12 background everywhere: where all three
  // see a surface, success wins 2:1; where only 12 and one other see it, the tie is ignored.
  // Frame 13 (a target) takes the nearest labelled view: 12.
  WriteLabelMe(root_ + "/a.json", "frame-000010.color.png",
               Rect("suction_success", 0, 0, 319, 239));
  WriteLabelMe(root_ + "/b.json", "frame-000011.color.png",
               Rect("suction_success", 0, 0, 319, 239));
  WriteLabelMe(root_ + "/c.json", "frame-000012.color.png",
               Rect("suction_background", 0, 0, 319, 239));
  o_.label_specs = {root_ + "/a.json", root_ + "/b.json", root_ + "/c.json"};
  const ReprojectReport r = RunReproject(o_);
  ASSERT_EQ(r.labelled_frames.size(), 3u);
  EXPECT_EQ(r.frames[3].reference, "frame-000012");
  const ClassCounts f12 = r.frames[2].class_pixels.at("suction");
  const ClassCounts f13 = r.frames[3].class_pixels.at("suction");
  EXPECT_GT(f12[kLabelSuccess], 5 * f12[kLabelBackground] + 1000);
  EXPECT_GT(f13[kLabelSuccess], 1000);
  // Conflicts: 10 says failure on its left half, 11 success everywhere.
  WriteLabelMe(
      root_ + "/a.json", "frame-000010.color.png",
      Rect("suction_success", 0, 0, 319, 239) + "," + Rect("suction_failure", 0, 0, 159, 239));
  o_.label_specs = {root_ + "/a.json", root_ + "/b.json"};
  o_.overwrite = true;
  const ReprojectReport q = RunReproject(o_);
  const ClassCounts g10 = q.frames[0].class_pixels.at("suction");
  const ClassCounts g11 = q.frames[1].class_pixels.at("suction");
  // Where both frames see the left half, it is ignored; no pixel seen by both says failure.
  EXPECT_GT(g10[3], 5000);
  EXPECT_GT(g11[3], 5000);
  EXPECT_LT(g11[kLabelFailure], g11[3] / 10);
}

TEST_F(Tool, MaterialClassesPropagateToPngsAndHdf5) {
  WriteCapture(o_.capture_dir, 2, 8);
  WriteLabelMe(root_ + "/m.json", "frame-000010.color.png",
               Rect("suction_success", 0, 0, 319, 239) + "," +
                   Rect("material_metallic", 100, 60, 220, 180) + "," +
                   Rect("material_transparent", 20, 20, 60, 60));
  o_.label_specs = {root_ + "/m.json"};
  o_.hdf5_path = root_ + "/all.h5";
  const ReprojectReport r = RunReproject(o_);
  const Raster<uint8_t> m10 = ReadPngGray8(o_.out_dir + "/frame-000010.material.png");
  EXPECT_EQ(m10.at(150, 100), 1);
  EXPECT_EQ(m10.at(40, 40), 2);
  EXPECT_EQ(m10.at(300, 220), 0);
  const Raster<uint8_t> m11 = ReadPngGray8(o_.out_dir + "/frame-000011.material.png");
  const ClassCounts c = r.frames[1].class_pixels.at("material");
  EXPECT_GT(c[1], 2000);
  EXPECT_GT(c[0], 2000);
  int64_t metallic = 0;
  for (uint8_t x : m11.data) metallic += x == 1;
  EXPECT_EQ(metallic, c[1]);
  const SceneRecord scene = ReadScene(o_.hdf5_path);
  ASSERT_EQ(scene.views.size(), 2u);
  EXPECT_EQ(scene.views[1].material.data, m11.data);
}

// ---- 7. bad input: exit 2 naming the file, nothing left behind ----------------------------

TEST_F(Tool, PolygonWhollyOutsideIsAnErrorPartlyOutsideIsClipped) {
  WriteCapture(o_.capture_dir, 2, 8);
  WriteLabelMe(root_ + "/l.json", "frame-000010.color.png",
               Rect("suction_success", 400, 300, 500, 400));
  o_.label_specs = {root_ + "/l.json"};
  ExpectInputError("l.json: shapes[0]");
  ExpectNothingLeft();
  WriteLabelMe(root_ + "/l.json", "frame-000010.color.png",
               Rect("suction_success", 300, 200, 500, 400));
  const ReprojectReport r = RunReproject(o_);
  bool warned = false;
  for (const std::string& w : r.warnings) warned |= w.find("clipped") != std::string::npos;
  EXPECT_TRUE(warned);
}

TEST_F(Tool, NumberOverflowAndInfinityAreRefused) {
  WriteCapture(o_.capture_dir, 2, 8);
  std::ofstream(root_ + "/l.json")
      << "{\"imagePath\": \"frame-000010.color.png\", \"shapes\": [{\"label\": "
         "\"suction_success\", \"points\": [[1e999, 0], [3, 3], [0, 3]]}]}";
  o_.label_specs = {root_ + "/l.json"};
  ExpectInputError("l.json");
  ExpectNothingLeft();
  // A pose list with 1e999 (JSON) or .inf (YAML) in a translation.
  std::ofstream(root_ + "/poses.json")
      << "{\"direction\": \"world_from_cam\", \"quaternion_order\": \"xyzw\", \"poses\": "
         "[{\"frame\": \"a\", \"translation_m\": [1e999, 0, 0], \"quaternion\": [0, 0, 0, 1]}]}";
  EXPECT_THROW(ReadPoseList(root_ + "/poses.json"), InputError);
  std::ofstream(root_ + "/poses.yaml")
      << "direction: world_from_cam\nquaternion_order: xyzw\nposes:\n  - {frame: a, "
         "translation_m: [.inf, 0, 0], quaternion: [0, 0, 0, 1]}\n";
  try {
    ReadPoseList(root_ + "/poses.yaml");
    ADD_FAILURE() << ".inf accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("poses.yaml"), std::string::npos) << e.what();
  }
}

TEST_F(Tool, MissingLabelAndUnmatchedImagePathAreNamed) {
  WriteCapture(o_.capture_dir, 2, 8);
  o_.label_specs = {root_ + "/nope.json"};
  ExpectInputError("nope.json: label file not found");
  WriteLabelMe(root_ + "/l.json", "elsewhere.png", Rect("suction_success", 0, 0, 10, 10));
  o_.label_specs = {root_ + "/l.json"};
  const std::string msg = ExpectInputError("l.json");
  EXPECT_NE(msg.find("elsewhere.png"), std::string::npos) << msg;
  EXPECT_NE(msg.find(o_.capture_dir), std::string::npos) << msg;
  std::ofstream(root_ + "/arr.json") << "[1, 2]";
  o_.label_specs = {root_ + "/arr.json"};
  ExpectInputError("arr.json: not a LabelMe file");
  ExpectNothingLeft();
}

TEST_F(Tool, ColourMissingWithDepthAndPoseIsAnError) {
  WriteCapture(o_.capture_dir, 3, 8);
  fs::remove(o_.capture_dir + "/frame-000011.color.png");
  o_.label_specs = {root_ + "/l.json"};
  WriteLabelMe(root_ + "/l.json", "frame-000010.color.png", Rect("suction_success", 0, 0, 10, 10));
  ExpectInputError("frame-000011.color.png: colour image missing");
  ExpectNothingLeft();
}

TEST_F(Tool, UnwritableReportOrHdf5IsFoundBeforeWork) {
  WriteCapture(o_.capture_dir, 2, 8);
  WriteLabelMe(root_ + "/l.json", "frame-000010.color.png", Rect("suction_success", 0, 0, 10, 10));
  o_.label_specs = {root_ + "/l.json"};
  o_.report_path = root_ + "/no/such/dir/report.json";
  ExpectInputError("report.json: --report");
  ExpectNothingLeft();
  o_.report_path.clear();
  fs::create_directories(root_ + "/h5dir");
  o_.hdf5_path = root_ + "/h5dir";
  ExpectInputError("h5dir: --hdf5 is a folder");
  ExpectNothingLeft();
  fs::remove_all(root_ + "/h5dir");
  // --capture given a file.
  o_.hdf5_path.clear();
  o_.capture_dir = root_ + "/l.json";
  ExpectInputError("is a file, expected a capture folder");
}

TEST_F(Tool, DamagedPngIsOurMessageNotLibpngs) {
  WriteCapture(o_.capture_dir, 2, 8);
  WriteLabelMe(root_ + "/l.json", "frame-000010.color.png", Rect("suction_success", 0, 0, 10, 10));
  o_.label_specs = {root_ + "/l.json"};
  const std::string depth = o_.capture_dir + "/frame-000011.depth.png";
  fs::resize_file(depth, fs::file_size(depth) / 2);
  ::testing::internal::CaptureStderr();
  ExpectInputError("frame-000011.depth.png: PNG is truncated");
  const std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_EQ(err.find("libpng"), std::string::npos) << err;
  ExpectNothingLeft();
}

TEST_F(Tool, PngDeclaringTooManyPixelsIsRefusedBeforeDecoding) {
  WriteCapture(o_.capture_dir, 2, 8);
  WriteLabelMe(root_ + "/l.json", "frame-000010.color.png", Rect("suction_success", 0, 0, 10, 10));
  o_.label_specs = {root_ + "/l.json"};
  // A well-formed header of 40000 x 40000 16-bit pixels (3.2 GB decoded) in a 57-byte file.
  std::string png("\x89PNG\r\n\x1a\n", 8);
  auto chunk = [&png](const std::string& type, const std::string& data) {
    auto be32 = [](uint32_t v) {
      return std::string{static_cast<char>(v >> 24), static_cast<char>(v >> 16),
                         static_cast<char>(v >> 8), static_cast<char>(v)};
    };
    const std::string body = type + data;
    const uint32_t crc = static_cast<uint32_t>(
        crc32(0L, reinterpret_cast<const Bytef*>(body.data()), static_cast<uInt>(body.size())));
    png += be32(static_cast<uint32_t>(data.size())) + body + be32(crc);
  };
  chunk("IHDR", std::string("\x00\x00\x9c\x40\x00\x00\x9c\x40\x10\x00\x00\x00\x00", 13));
  chunk("IEND", "");
  std::ofstream(o_.capture_dir + "/frame-000011.depth.png", std::ios::binary) << png;
  ExpectInputError("frame-000011.depth.png: PNG header declares 40000x40000 pixels");
  ExpectNothingLeft();
}

TEST_F(Tool, ConfigRecordsFrameAndDepthScaleAndStaleStagingIsRemoved) {
  WriteCapture(o_.capture_dir, 2, 8);
  WriteLabelMe(root_ + "/l.json", "frame-000010.color.png", Rect("suction_success", 0, 0, 10, 10));
  o_.label_specs = {root_ + "/l.json"};
  // A killed run's staging folder (PID not alive) is removed by the next run.
  const std::string stale = root_ + "/out.tmp-2147483646-0@" + HostName();
  fs::create_directories(stale);
  ASSERT_NE(::kill(2147483646, 0), 0);
  RunReproject(o_);
  EXPECT_FALSE(fs::exists(stale));
  std::ifstream in(o_.out_dir + "/config.yaml");
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_NE(ss.str().find("labelled_frame: frame-000010"), std::string::npos) << ss.str();
  EXPECT_NE(ss.str().find("depth_scale: 1000"), std::string::npos) << ss.str();
}

// ---- 8. batch ------------------------------------------------------------------------------

TEST_F(Tool, BatchRunsLabelledCapturesResumesAndReportsFailures) {
  const std::string all = root_ + "/captures";
  WriteCapture(all + "/a", 3, 8);
  WriteCapture(all + "/b", 3, 8);
  WriteCapture(all + "/c", 3, 8);
  WriteCapture(all + "/unlabelled", 2, 8);
  WriteLabelMe(all + "/a/hand.json", "frame-000010.color.png",
               Rect("suction_success", 0, 0, 319, 239));
  fs::create_directories(all + "/b/labels");
  WriteLabelMe(all + "/b/labels/x.json", "frame-000011.color.png",
               Rect("suction_failure", 0, 0, 319, 239));
  WriteLabelMe(all + "/c/hand.json", "frame-000010.color.png", Rect("suction_success", 0, 0, 9, 9));
  fs::remove(all + "/c/frame-000012.pose.txt");  // c fails; a and b still finish
  BatchOptions b;
  b.captures_dir = all;
  b.out_dir = root_ + "/batch";
  b.jobs = 2;
  std::ostringstream table;
  std::vector<BatchCapture> r = RunBatch(b, table);
  ASSERT_EQ(r.size(), 3u) << table.str();
  EXPECT_EQ(r[0].status, "ok");
  EXPECT_EQ(r[1].status, "ok");
  EXPECT_EQ(r[2].status, "failed");
  EXPECT_NE(r[2].error.find("frame-000012.pose.txt"), std::string::npos) << r[2].error;
  EXPECT_EQ(r[0].frames, 3);
  EXPECT_GT(r[0].mean_agreement, 0.9);  // measured 99.03 % (exact synthetic depth)
  EXPECT_TRUE(fs::exists(b.out_dir + "/a/frame-000012.suction.png"));
  EXPECT_FALSE(fs::exists(b.out_dir + "/c"));
  // b was labelled failure on frame 11: its frame 10 output carries failure pixels.
  const Raster<uint8_t> s = ReadPngGray8(b.out_dir + "/b/frame-000010.suction.png");
  int64_t failure = 0;
  for (uint8_t x : s.data) failure += x == kLabelFailure;
  EXPECT_GT(failure, 5000);
  std::ifstream in(b.out_dir + "/summary.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["failed"], 1);
  EXPECT_EQ(j["captures"].size(), 3u);
  // Without --resume a non-empty OUT is refused; with it, finished captures are skipped.
  EXPECT_THROW(RunBatch(b, table), InputError);
  b.resume = true;
  r = RunBatch(b, table);
  EXPECT_EQ(r[0].status, "resumed");
  EXPECT_EQ(r[0].frames, 3);
  EXPECT_EQ(r[2].status, "failed");
}

}  // namespace
}  // namespace bingrasp
