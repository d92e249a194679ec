// bingrasp-bench-reproject: per target frame, ICP (cloud preparation + registration) and
// propagation, one thread (thread CPU ms) and the whole tool on --jobs threads (wall ms per
// target frame); global refinement of the capture; points ICP uses on the capture and on the
// same depth with synthetic missing rows and columns.
//   bingrasp-bench-reproject [CAPTURE_DIR] [--jobs N] [--dump-clouds DIR]
// With no folder the benchmark uses ../shared/data/captures/7scenes-chess-16 (falls back to
// the analytic scene). --dump-clouds writes the finest-level clouds (x y z nx ny nz text) and
// the given poses for scripts/bench-open3d.py (Open3D's ICP on the same clouds).
#include <time.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "formats/cli.h"
#include "formats/error.h"
#include "formats/image_io.h"
#include "reproject/capture.h"
#include "reproject/icp.h"
#include "reproject/propagate.h"
#include "reproject/reproject.h"
#include "testing/synthetic_scene.h"

namespace {

using namespace bingrasp;
namespace fs = std::filesystem;

double CpuMs() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

double NowMs() {
  return std::chrono::duration<double, std::milli>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

struct Frame {
  std::string name;
  CameraIntrinsics intrinsics;
  Raster<float> depth;
  Eigen::Matrix4d world_from_cam;
};

double Agree(const DepthView& l, const DepthView& t, const Eigen::Matrix4d& lt) {
  PropagationOptions o;
  o.max_normal_angle_deg = 0;
  const PropagationStats s = PropagateLabels(l, LabelSet{}, t, lt, o).stats;
  return s.compared ? double(s.agreed) / s.compared : 0;
}

void DumpCloud(const std::string& path, const IcpCloud& c) {
  std::vector<Eigen::Vector3f> p, n;
  c.LevelPoints(c.levels() - 1, &p, &n);
  std::ofstream f(path);
  for (size_t i = 0; i < p.size(); ++i) {
    f << p[i].x() << ' ' << p[i].y() << ' ' << p[i].z() << ' ' << n[i].x() << ' ' << n[i].y() << ' '
      << n[i].z() << '\n';
  }
}

int Run(int argc, char** argv) {
  std::string dir = "../shared/data/captures/7scenes-chess-16", dump;
  int jobs = 2;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--jobs") && i + 1 < argc) {
      jobs = std::max(1, std::atoi(argv[++i]));
    } else if (!std::strcmp(argv[i], "--dump-clouds") && i + 1 < argc) {
      dump = argv[++i];
    } else {
      dir = argv[i];
    }
  }
  std::vector<Frame> frames;
  const bool real = fs::exists(dir);
  if (real) {
    const CaptureDescription c = DescribeCapture(dir);
    for (const CaptureFrame& f : ListCaptureFrames(c)) {
      RgbdImages im = LoadFrameImages(f, c);
      frames.push_back({f.name, im.intrinsics, std::move(im.depth_m), f.world_from_cam});
    }
    std::printf("capture: %s (%zu frames, %dx%d)\n", dir.c_str(), frames.size(),
                frames[0].intrinsics.width, frames[0].intrinsics.height);
  } else {
    std::printf("capture: %s missing; analytic scene, 16 views at 640x480\n", dir.c_str());
    const SyntheticScene scene = SyntheticScene::Default();
    for (int i = 0; i < 16; ++i) {
      const double a = (i - 8) * 4.0 * 3.14159265358979 / 180;
      const Eigen::Vector3d eye(0.7 * 0.57 * std::sin(a), -0.7 * 0.57 * std::cos(a), 0.7 * 0.82);
      SyntheticView v =
          RenderSyntheticView(scene, SyntheticIntrinsics(), LookAt(eye, {0, 0.02, 0.03}));
      frames.push_back(
          {"view" + std::to_string(i), v.intrinsics, std::move(v.depth_m), v.world_from_cam});
    }
  }
  const IcpOptions icp;
  const Frame& l = frames[0];
  const DepthView lv{l.intrinsics, &l.depth};
  LabelSet labels;
  labels.suction = Raster<uint8_t>(l.intrinsics.width, l.intrinsics.height, 1, 1);
  labels.finger = Raster<uint8_t>(l.intrinsics.width, l.intrinsics.height, 1, 2);
  const IcpCloud lc(lv, icp);
  {
    // Points ICP sees: all valid pixels, and the same depth with every 3rd row and every 4th
    // column missing (a structured-light pattern), per level.
    Raster<float> holes = l.depth;
    for (int v = 0; v < holes.height; ++v) {
      for (int u = 0; u < holes.width; ++u) {
        if (v % 3 == 0 || u % 4 == 0) holes.at(u, v) = 0;
      }
    }
    const IcpCloud hc(DepthView{l.intrinsics, &holes}, icp);
    std::printf("ICP points of %s (valid pixels -> points per level, voxel):\n", l.name.c_str());
    for (const IcpCloud* c : {&lc, &hc}) {
      std::printf("  %-28s %7d px:", c == &lc ? "as captured" : "rows%3, cols%4 missing",
                  c->valid_pixels());
      for (size_t k = 0; k < c->levels(); ++k)
        std::printf("  %6d @ %.1f mm", c->points(k), 1000 * c->voxel_m(k));
      std::printf("\n");
    }
    const IcpResult self = RefinePose(lc, hc, Eigen::Matrix4d::Identity(), icp);
    std::printf("  holes vs full, identity start: correction %.2f mm %.3f deg, rms %.2f mm\n",
                1000 * self.correction_m, self.correction_deg, 1000 * self.rms_m);
  }
  if (!dump.empty()) fs::create_directories(dump);
  if (!dump.empty()) DumpCloud(dump + "/" + l.name + ".xyzn", lc);
  std::ofstream poses;
  if (!dump.empty()) poses.open(dump + "/pairs.txt");
  std::printf("\none thread, CPU ms per target frame (labelled %s; its cloud prepared once)\n",
              l.name.c_str());
  std::printf("%-14s %8s %8s %8s %9s %8s %8s %7s %7s %8s %8s\n", "frame", "cloud", "icp", "check",
              "propagate", "points", "used", "rms_mm", "corr_mm", "corr_deg", "agree");
  double sum_cloud = 0, sum_icp = 0, sum_check = 0, sum_prop = 0;
  for (size_t i = 1; i < frames.size(); ++i) {
    const DepthView tv{frames[i].intrinsics, &frames[i].depth};
    const Eigen::Matrix4d given = InverseRigid(l.world_from_cam) * frames[i].world_from_cam;
    double t0 = CpuMs();
    const IcpCloud tc(tv, icp);
    const double t1 = CpuMs();
    const IcpResult r = RefinePose(lc, tc, given, icp);
    const double t2 = CpuMs();
    const double before = Agree(lv, tv, given), after = Agree(lv, tv, r.refined);
    const double t3 = CpuMs();
    const PropagationResult res =
        PropagateLabels(lv, labels, tv, after > before && r.accepted ? r.refined : given, {});
    const double t4 = CpuMs();
    if (res.stats.pixels == 0) std::printf("?");
    sum_cloud += t1 - t0, sum_icp += t2 - t1, sum_check += t3 - t2, sum_prop += t4 - t3;
    std::printf("%-14s %8.1f %8.1f %8.1f %9.1f %8d %8d %7.2f %7.1f %8.2f %4.1f->%4.1f%%\n",
                frames[i].name.c_str(), t1 - t0, t2 - t1, t3 - t2, t4 - t3, r.points, r.points_used,
                1000 * r.rms_m, 1000 * r.correction_m, r.correction_deg, 100 * before, 100 * after);
    if (!dump.empty()) {
      DumpCloud(dump + "/" + frames[i].name + ".xyzn", tc);
      poses << l.name << ' ' << frames[i].name << ' ' << t2 - t1 << ' '
            << lc.voxel_m(lc.levels() - 1) << ' ' << r.correction_m << ' ' << r.correction_deg
            << ' ' << r.rms_m;
      for (int k = 0; k < 16; ++k) poses << ' ' << given(k / 4, k % 4);
      poses << '\n';
    }
  }
  const double nt = double(frames.size() - 1);
  std::printf(
      "mean: cloud %.1f + icp %.1f + check %.1f + propagate %.1f = %.1f ms CPU per target\n",
      sum_cloud / nt, sum_icp / nt, sum_check / nt, sum_prop / nt,
      (sum_cloud + sum_icp + sum_check + sum_prop) / nt);

  // The whole tool (decode, clouds, refinement, propagation; no image writing) on `jobs`
  // threads, wall time.
  if (real) {
    const std::string tmp =
        (fs::temp_directory_path() / ("bingrasp_bench_reproject_" + std::to_string(::getpid())))
            .string();
    fs::create_directories(tmp);
    WriteRawLabelPng(tmp + "/suction.png", labels.suction);
    for (RefineMode mode : {RefineMode::kNone, RefineMode::kPairwise, RefineMode::kGlobal}) {
      ReprojectOptions o;
      o.capture_dir = dir;
      o.label_specs = {tmp + "/suction.png"};
      o.labelled_frame = l.name;
      o.write_images = false;
      o.refine = mode;
      o.jobs = jobs;
      const double w0 = NowMs();
      const ReprojectReport r = RunReproject(o);
      const double wall = NowMs() - w0;
      std::printf(
          "tool, %d threads, refine %-8s: %.0f ms wall per target frame (%.2f s total, "
          "refinement %.2f s)\n",
          jobs, r.refine_mode.c_str(), wall / nt, wall / 1000, r.seconds_refine);
    }
    fs::remove_all(tmp);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return bingrasp::RunTool("bingrasp-bench-reproject", [&] { return Run(argc, argv); });
}
