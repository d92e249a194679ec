// bingrasp-bench-reproject: per target frame, each stage (cloud: voxel centroids, outlier
// removal, normals; ICP; the acceptance check; propagation), one thread (thread CPU ms, best of
// --repeat runs), against a baseline measured in the same process (neighbour searches over all
// 27 grid cells, the acceptance check by the full PropagateLabels); the whole tool on --jobs
// threads (wall), pairwise and global refinement, each against the baseline search; points
// ICP uses on the capture and on the same depth with synthetic missing rows and columns.
//   bingrasp-bench-reproject [CAPTURE_DIR] [--jobs N] [--repeat R] [--tool-only]
//                            [--dump-clouds DIR]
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
#include <memory>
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

double ProcessCpuMs() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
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

std::string LoadAverage() {
  std::ifstream f("/proc/loadavg");
  std::string a, b, c;
  f >> a >> b >> c;
  return a + " " + b + " " + c;
}

// The acceptance check as it was: the full PropagateLabels with the normal test off.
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

struct BenchArgs {
  std::string dir = "../shared/data/captures/7scenes-chess-16", dump;
  int jobs = 2, repeats = 3;
  bool tool_only = false;
};

BenchArgs ParseArgs(int argc, char** argv) {
  BenchArgs a;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--jobs") && i + 1 < argc) {
      a.jobs = std::max(1, std::atoi(argv[++i]));
    } else if (!std::strcmp(argv[i], "--tool-only")) {
      a.tool_only = true;
    } else if (!std::strcmp(argv[i], "--repeat") && i + 1 < argc) {
      a.repeats = std::max(1, std::atoi(argv[++i]));
    } else if (!std::strcmp(argv[i], "--dump-clouds") && i + 1 < argc) {
      a.dump = argv[++i];
    } else {
      a.dir = argv[i];
    }
  }
  return a;
}

// The capture's frames, or 16 views of the analytic scene when `dir` is missing.
std::vector<Frame> LoadFrames(const std::string& dir) {
  std::vector<Frame> frames;
  if (fs::exists(dir)) {
    const CaptureDescription c = DescribeCapture(dir);
    for (const CaptureFrame& f : ListCaptureFrames(c)) {
      RgbdImages im = LoadFrameImages(f, c);
      frames.push_back({f.name, im.intrinsics, std::move(im.depth_m), f.world_from_cam});
    }
    std::printf("capture: %s (%zu frames, %dx%d); load average %s\n", dir.c_str(), frames.size(),
                frames[0].intrinsics.width, frames[0].intrinsics.height, LoadAverage().c_str());
    return frames;
  }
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
  return frames;
}

// Points ICP sees: all valid pixels, and the same depth with every 3rd row and every 4th
// column missing (a structured-light pattern), per level.
void PrintIcpPoints(const Frame& l, const IcpCloud& lc, const IcpOptions& icp) {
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

enum { kVoxel, kOutlier, kNormal, kIcp, kCheck, kProp, kStages };
// One target frame: the best of `repeats` runs per stage, this code and the baseline.
struct FrameTimes {
  double best[kStages], base[kStages];
  IcpResult r, rb;
  double before = 0, after = 0;
  std::unique_ptr<IcpCloud> cloud;
};

FrameTimes TimeFrame(const DepthView& lv, const IcpCloud& lc, const IcpCloud& base_lc,
                     const LabelSet& labels, const DepthView& tv, const Eigen::Matrix4d& given,
                     const IcpOptions& icp, const IcpOptions& base_icp, int repeats) {
  FrameTimes f;
  std::fill(f.best, f.best + kStages, 1e300);
  std::fill(f.base, f.base + kStages, 1e300);
  for (int rep = 0; rep < repeats; ++rep) {
    f.cloud = std::make_unique<IcpCloud>(tv, icp);
    const IcpCloud::BuildTimes bt = f.cloud->build_times();
    double t = CpuMs();
    f.r = RefinePose(lc, *f.cloud, given, icp);
    const double t_icp = CpuMs() - t;
    t = CpuMs();
    f.before = CountDepthAgreement(lv, tv, given, {}).share();
    f.after = CountDepthAgreement(lv, tv, f.r.refined, {}).share();
    const double t_check = CpuMs() - t;
    t = CpuMs();
    const PropagationResult res = PropagateLabels(
        lv, labels, tv, f.after > f.before && f.r.accepted ? f.r.refined : given, {});
    const double t_prop = CpuMs() - t;
    if (res.stats.pixels == 0) std::printf("?");
    const double now[kStages] = {bt.voxel_ms, bt.outlier_ms, bt.normal_ms, t_icp, t_check, t_prop};
    for (int k = 0; k < kStages; ++k) f.best[k] = std::min(f.best[k], now[k]);
    // Baseline: the same stages with the exhaustive search and the old acceptance check.
    t = CpuMs();
    const IcpCloud btc(tv, base_icp);
    const double b_cloud = CpuMs() - t;
    t = CpuMs();
    f.rb = RefinePose(base_lc, btc, given, base_icp);
    const double b_icp = CpuMs() - t;
    t = CpuMs();
    const double b_before = Agree(lv, tv, given), b_after = Agree(lv, tv, f.rb.refined);
    const double b_check = CpuMs() - t;
    if (b_before != f.before) std::printf("!");  // the two checks must agree exactly
    (void)b_after;
    f.base[kVoxel] = std::min(f.base[kVoxel], b_cloud);
    f.base[kIcp] = std::min(f.base[kIcp], b_icp);
    f.base[kCheck] = std::min(f.base[kCheck], b_check);
  }
  return f;
}

void PrintStageSummary(const double* sum, const double* base, double nt, double pose_diff_m,
                       double pose_diff_deg) {
  const double cloud = sum[kVoxel] + sum[kOutlier] + sum[kNormal];
  const double total = cloud + sum[kIcp] + sum[kCheck] + sum[kProp];
  const double base_total = base[kVoxel] + base[kIcp] + base[kCheck] + sum[kProp];
  std::printf("\nmean CPU ms per target frame, one thread     this  baseline  ratio\n");
  auto row = [&](const char* name, double ours, double b) {
    if (b > 0)
      std::printf("  %-40s %7.1f %9.1f %5.2fx\n", name, ours / nt, b / nt, b / ours);
    else
      std::printf("  %-40s %7.1f %9s\n", name, ours / nt, "-");
  };
  row("cloud (voxel centroids+outliers+normals)", cloud, base[kVoxel]);
  row("  voxel centroids of all valid pixels", sum[kVoxel], 0);
  row("  statistical outlier removal", sum[kOutlier], 0);
  row("  normals (PCL plane fit) + search grids", sum[kNormal], 0);
  row("ICP (coarse to fine)", sum[kIcp], base[kIcp]);
  row("accept check (agreement before + after)", sum[kCheck], base[kCheck]);
  row("propagation", sum[kProp], 0);
  row("sum", total, base_total);
  std::printf("  (target: <= 150 ms per frame on 2 threads, i.e. <= 300 ms CPU)\n");
  std::printf("  refined pose, this vs baseline search: at most %.3f mm, %.4f deg apart\n",
              1000 * pose_diff_m, pose_diff_deg);
}

// Every target frame against frames[0], one thread; prints the per-frame table and the
// per-stage summary, and with `dump` writes the clouds and poses for scripts/bench-open3d.py.
void RunStages(const std::vector<Frame>& frames, const BenchArgs& args, const LabelSet& labels) {
  IcpOptions icp;
  IcpOptions base_icp = icp;  // the baseline: every neighbour search scans all 27 cells
  base_icp.exhaustive_search = true;
  const Frame& l = frames[0];
  const DepthView lv{l.intrinsics, &l.depth};
  const IcpCloud lc(lv, icp), base_lc(lv, base_icp);
  PrintIcpPoints(l, lc, icp);
  const std::string& dump = args.dump;
  if (!dump.empty()) fs::create_directories(dump);
  if (!dump.empty()) DumpCloud(dump + "/" + l.name + ".xyzn", lc);
  std::ofstream poses;
  if (!dump.empty()) poses.open(dump + "/pairs.txt");
  poses.precision(17);
  std::printf(
      "\none thread, CPU ms per target frame, best of %d runs (labelled %s; its cloud prepared "
      "once); baseline in the same process: neighbour searches over all 27 cells, acceptance by "
      "the full PropagateLabels\n",
      args.repeats, l.name.c_str());
  std::printf("%-13s %6s %6s %6s %6s %6s %6s | %6s %6s %6s | %6s %6s %5s %5s %5s %11s\n", "frame",
              "voxel", "outlr", "normal", "icp", "check", "prop", "b.cld", "b.icp", "b.chk",
              "points", "used", "rms", "c_mm", "c_deg", "agree");
  // Per stage: sum over frames of the best run, this code and the baseline.
  double sum[kStages] = {}, base[kStages] = {};
  double worst_pose_diff_m = 0, worst_pose_diff_deg = 0;
  for (size_t i = 1; i < frames.size(); ++i) {
    const DepthView tv{frames[i].intrinsics, &frames[i].depth};
    const Eigen::Matrix4d given = InverseRigid(l.world_from_cam) * frames[i].world_from_cam;
    const FrameTimes f = TimeFrame(lv, lc, base_lc, labels, tv, given, icp, base_icp, args.repeats);
    const IcpResult& r = f.r;
    const Eigen::Matrix4d diff = InverseRigid(f.rb.refined) * r.refined;
    worst_pose_diff_m = std::max(worst_pose_diff_m, diff.topRightCorner<3, 1>().norm());
    worst_pose_diff_deg = std::max(worst_pose_diff_deg, RotationDeg(diff));
    for (int k = 0; k < kStages; ++k) sum[k] += f.best[k];
    for (int k : {kVoxel, kIcp, kCheck}) base[k] += f.base[k];
    std::printf(
        "%-13s %6.1f %6.1f %6.1f %6.1f %6.1f %6.1f | %6.1f %6.1f %6.1f | %6d %6d %5.2f %5.1f "
        "%5.2f %4.1f->%4.1f%%\n",
        frames[i].name.c_str(), f.best[kVoxel], f.best[kOutlier], f.best[kNormal], f.best[kIcp],
        f.best[kCheck], f.best[kProp], f.base[kVoxel], f.base[kIcp], f.base[kCheck], r.points,
        r.points_used, 1000 * r.rms_m, 1000 * r.correction_m, r.correction_deg, 100 * f.before,
        100 * f.after);
    if (!dump.empty()) {
      DumpCloud(dump + "/" + frames[i].name + ".xyzn", *f.cloud);
      poses << l.name << ' ' << frames[i].name << ' ' << f.best[kIcp] << ' '
            << lc.voxel_m(lc.levels() - 1) << ' ' << r.correction_m << ' ' << r.correction_deg
            << ' ' << r.rms_m;
      for (int k = 0; k < 16; ++k) poses << ' ' << given(k / 4, k % 4);
      for (int k = 0; k < 16; ++k) poses << ' ' << r.refined(k / 4, k % 4);
      poses << '\n';
    }
  }
  PrintStageSummary(sum, base, double(frames.size() - 1), worst_pose_diff_m, worst_pose_diff_deg);
}

// The whole tool (decode, clouds, refinement, propagation; no image writing) on `jobs`
// threads, wall time; pairwise and global refinement with the baseline search too.
void RunTool(const std::vector<Frame>& frames, const BenchArgs& args, const LabelSet& labels) {
  const double nt = double(frames.size() - 1);
  const std::string tmp =
      (fs::temp_directory_path() / ("bingrasp_bench_reproject_" + std::to_string(::getpid())))
          .string();
  fs::create_directories(tmp);
  WriteRawLabelPng(tmp + "/suction.png", labels.suction);
  auto run = [&](RefineMode mode, bool baseline, double* refine_s, double* cpu_s) {
    ReprojectOptions o;
    o.capture_dir = args.dir;
    o.label_specs = {tmp + "/suction.png"};
    o.labelled_frame = frames[0].name;
    o.write_images = false;
    o.refine = mode;
    o.jobs = args.jobs;
    o.icp_options.exhaustive_search = baseline;
    const double w0 = NowMs(), c0 = ProcessCpuMs();
    const ReprojectReport r = RunReproject(o);
    *refine_s = r.seconds_refine;
    *cpu_s = (ProcessCpuMs() - c0) / 1000;
    return (NowMs() - w0) / 1000;
  };
  std::printf("\nthe tool, %d threads, wall (load average %s):\n", args.jobs,
              LoadAverage().c_str());
  double none_refine = 0, none_cpu = 0;
  const double none = run(RefineMode::kNone, false, &none_refine, &none_cpu);
  std::printf("  refine none    : %5.0f ms per target frame (%.2f s total, %.2f s CPU)\n",
              1000 * none / nt, none, none_cpu);
  for (RefineMode mode : {RefineMode::kPairwise, RefineMode::kGlobal}) {
    double refine_s = 0, cpu = 0, base_refine_s = 0, base_cpu = 0;
    const double w = run(mode, false, &refine_s, &cpu);
    const double wb = run(mode, true, &base_refine_s, &base_cpu);
    std::printf(
        "  refine %-8s: %5.0f ms per target frame, %.2f s total (refinement %.2f s); beyond "
        "refine none (clouds + refinement): %.2f s wall, %.2f s CPU\n"
        "                   baseline search: %.2f s total (refinement %.2f s); beyond refine "
        "none %.2f s wall, %.2f s CPU; ratio %.2fx wall, %.2fx CPU\n",
        mode == RefineMode::kGlobal ? "global" : "pairwise", 1000 * w / nt, w, refine_s, w - none,
        cpu - none_cpu, wb, base_refine_s, wb - none, base_cpu - none_cpu,
        (wb - none) / std::max(1e-9, w - none),
        (base_cpu - none_cpu) / std::max(1e-9, cpu - none_cpu));
  }
  std::printf("  (target: global refinement of 16 frames <= 3 s)\n");
  fs::remove_all(tmp);
}

int Run(int argc, char** argv) {
  const BenchArgs args = ParseArgs(argc, argv);
  const std::vector<Frame> frames = LoadFrames(args.dir);
  const Frame& l = frames[0];
  LabelSet labels;
  labels.suction = Raster<uint8_t>(l.intrinsics.width, l.intrinsics.height, 1, 1);
  labels.finger = Raster<uint8_t>(l.intrinsics.width, l.intrinsics.height, 1, 2);
  if (!args.tool_only) RunStages(frames, args, labels);
  if (fs::exists(args.dir)) RunTool(frames, args, labels);
  std::printf("load average at the end: %s\n", LoadAverage().c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return bingrasp::RunTool("bingrasp-bench-reproject", [&] { return Run(argc, argv); });
}
