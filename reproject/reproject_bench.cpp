// bingrasp-bench-reproject: ms per target frame at 640x480, without and with ICP, against a
// baseline measured in the same run (decoding the frame's colour + depth PNGs).
//   bingrasp-bench-reproject [CAPTURE_DIR] [--repeat N]
// With no folder (or a missing one) the benchmark uses ../shared/data/captures/7scenes-chess-16
// and falls back to the analytic scene.
#include <time.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "formats/cli.h"
#include "formats/error.h"
#include "reproject/capture.h"
#include "reproject/icp.h"
#include "reproject/propagate.h"
#include "testing/synthetic_scene.h"

namespace {

using namespace bingrasp;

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
  CameraIntrinsics intrinsics;
  Raster<float> depth;
  Eigen::Matrix4d world_from_cam;
};

int Run(int argc, char** argv) {
  std::string dir = "../shared/data/captures/7scenes-chess-16";
  int repeat = 3;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--repeat") && i + 1 < argc) {
      repeat = std::max(1, std::atoi(argv[++i]));
    } else {
      dir = argv[i];
    }
  }
  std::vector<Frame> frames;
  double decode_ms = -1;
  if (std::filesystem::exists(dir)) {
    const CaptureDescription c = DescribeCapture(dir);
    const std::vector<CaptureFrame> list = ListCaptureFrames(c);
    const double t0 = CpuMs();
    for (const CaptureFrame& f : list) {
      RgbdImages im = LoadFrameImages(f, c);
      frames.push_back({im.intrinsics, std::move(im.depth_m), f.world_from_cam});
    }
    decode_ms = (CpuMs() - t0) / list.size();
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
      frames.push_back({v.intrinsics, std::move(v.depth_m), v.world_from_cam});
    }
  }
  const Frame& l = frames[0];
  const DepthView lv{l.intrinsics, &l.depth};
  LabelSet labels;
  labels.suction = Raster<uint8_t>(l.intrinsics.width, l.intrinsics.height, 1, 1);
  labels.finger = Raster<uint8_t>(l.intrinsics.width, l.intrinsics.height, 1, 2);
  labels.finger_angles = Raster<uint16_t>(l.intrinsics.width, l.intrinsics.height, 1, 0);
  // A quarter of the pixels carry one angle bit (a busy hand label).
  for (int v = 0; v < l.intrinsics.height; v += 2) {
    for (int u = 0; u < l.intrinsics.width; u += 2) labels.finger_angles.at(u, v) = 1u << 3;
  }
  const size_t targets = frames.size() - 1;
  // Thread CPU time: the machine may be shared; wall time is printed alongside.
  auto time_it = [&](bool icp, const IcpOptions& icp_options, double* wall_ms) {
    double best = 1e300;
    *wall_ms = 1e300;
    for (int r = 0; r < repeat; ++r) {
      const double t0 = CpuMs(), w0 = NowMs();
      for (size_t i = 1; i < frames.size(); ++i) {
        const DepthView tv{frames[i].intrinsics, &frames[i].depth};
        Eigen::Matrix4d lt = InverseRigid(l.world_from_cam) * frames[i].world_from_cam;
        if (icp) lt = RefinePose(lv, tv, lt, icp_options).labelled_from_target;
        const PropagationResult res = PropagateLabels(lv, labels, tv, lt, {});
        if (res.stats.pixels == 0) std::printf("?");
      }
      best = std::min(best, (CpuMs() - t0) / targets);
      *wall_ms = std::min(*wall_ms, (NowMs() - w0) / targets);
    }
    return best;
  };
  double warp_wall = 0, icp_wall = 0;
  const double warp_ms = time_it(false, {}, &warp_wall);
  const double icp_ms = time_it(true, {}, &icp_wall);
  std::printf("one thread, CPU ms (the tool runs frames on --jobs threads; 2 cores here)\n");
  if (decode_ms >= 0)
    std::printf("  baseline: decode colour + depth PNGs   %8.2f ms/frame\n", decode_ms);
  std::printf("  propagate (no ICP)                     %8.2f ms/frame", warp_ms);
  if (decode_ms > 0) std::printf("   = %.2f x decode", warp_ms / decode_ms);
  std::printf("\n  ICP + propagate                        %8.2f ms/frame", icp_ms);
  if (decode_ms > 0) std::printf("   = %.2f x decode", icp_ms / decode_ms);
  std::printf("   = %.1f x no-ICP\n", icp_ms / warp_ms);
  std::printf("  wall ms/frame (shared machine): propagate %.2f, ICP + propagate %.2f\n", warp_wall,
              icp_wall);
  std::printf("  15 target frames without ICP: %.3f s compute (+ %.3f s decode)\n",
              15 * warp_ms / 1000, decode_ms >= 0 ? 15 * decode_ms / 1000 : 0.0);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return bingrasp::RunTool("bingrasp-bench-reproject", [&] { return Run(argc, argv); });
}
