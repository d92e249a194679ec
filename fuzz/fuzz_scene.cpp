// libFuzzer harness of the scene-file reader's validation. Raw byte mutations of an HDF5
// file mostly exercise libhdf5's own parser (not ours, and not fixable here), so the input
// instead describes a scene record: sizes, K, poses, raster shapes and values, some NaN or
// absurd. The record is written with WriteScene and read back with ReadScene, which must
// either refuse it with an InputError or return a scene every tool can use safely.
#include <fuzzer/FuzzedDataProvider.h>

#include <Eigen/Geometry>
#include <cmath>

#include "formats/scene_io.h"
#include "fuzz/fuzz_util.h"

namespace {

using namespace bingrasp;

double Value(FuzzedDataProvider* in, double typical) {
  switch (in->ConsumeIntegralInRange<int>(0, 5)) {
    case 0:
      return std::nan("");
    case 1:
      return in->ConsumeBool() ? INFINITY : -INFINITY;
    case 2:
      return 0.0;
    case 3:
      return in->ConsumeFloatingPoint<double>();
    default:
      return typical * in->ConsumeFloatingPointInRange<double>(-2.0, 2.0);
  }
}

Eigen::Matrix4d Pose(FuzzedDataProvider* in) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  if (in->ConsumeBool()) {  // a proper rigid pose
    Eigen::Vector4d q;
    for (int k = 0; k < 4; ++k) q[k] = in->ConsumeFloatingPointInRange<double>(-1, 1);
    if (q.norm() > 1e-3) m.topLeftCorner<3, 3>() = Eigen::Quaterniond(q.normalized()).matrix();
    for (int k = 0; k < 3; ++k) m(k, 3) = in->ConsumeFloatingPointInRange<double>(-2, 2);
  }
  const int damaged = in->ConsumeIntegralInRange<int>(0, 2);
  for (int d = 0; d < damaged; ++d) {
    m(in->ConsumeIntegralInRange<int>(0, 3), in->ConsumeIntegralInRange<int>(0, 3)) =
        Value(in, 1.0);
  }
  return m;
}

template <typename T>
Raster<T> MakeRaster(FuzzedDataProvider* in, int w, int h, int c, int max_value) {
  const int pick = in->ConsumeIntegralInRange<int>(0, 7);
  if (pick == 0) return Raster<T>();  // missing
  if (pick == 1) {                    // another size
    w = in->ConsumeIntegralInRange<int>(1, 9);
    h = in->ConsumeIntegralInRange<int>(1, 9);
  }
  Raster<T> r(w, h, c);
  for (auto& v : r.data) {
    if constexpr (std::is_floating_point_v<T>) {
      v = static_cast<T>(Value(in, 1.0));
    } else {
      v = static_cast<T>(in->ConsumeIntegralInRange<int>(0, max_value));
    }
  }
  return r;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  FuzzedDataProvider in(data, size);
  SceneRecord s;
  s.seed = in.ConsumeIntegral<uint64_t>();
  s.config_yaml = in.ConsumeRandomLengthString(64);
  const int objects = in.ConsumeIntegralInRange<int>(0, 3);
  for (int i = 0; i < objects; ++i) {
    SceneObject o;
    o.name = in.ConsumeRandomLengthString(8);
    o.mass_kg = in.ConsumeBool() ? 0.1 : Value(&in, 0.1);
    o.scale = in.ConsumeBool() ? 1.0 : Value(&in, 1.0);
    o.material = static_cast<MaterialClass>(in.ConsumeIntegralInRange<int>(0, 2));
    o.world_from_object = Pose(&in);
    s.objects.push_back(o);
  }
  if (!in.ConsumeBool()) s.bin.inner_size_m.x() = Value(&in, 0.4);
  s.bin.world_from_bin = in.ConsumeBool() ? Eigen::Matrix4d::Identity() : Pose(&in);
  const int views = in.ConsumeIntegralInRange<int>(0, 2);
  for (int v = 0; v < views; ++v) {
    ViewRecord view;
    const int w = in.ConsumeIntegralInRange<int>(1, 8), h = in.ConsumeIntegralInRange<int>(1, 8);
    view.intrinsics.width = in.ConsumeIntegralInRange<int>(0, 7) == 0 ? w + 1 : w;
    view.intrinsics.height = h;
    view.intrinsics.K << 10, 0, w / 2.0, 0, 10, h / 2.0, 0, 0, 1;
    const int damaged = in.ConsumeIntegralInRange<int>(0, 2);
    for (int d = 0; d < damaged; ++d) {
      view.intrinsics.K(in.ConsumeIntegralInRange<int>(0, 2),
                        in.ConsumeIntegralInRange<int>(0, 2)) = Value(&in, 10.0);
    }
    if (in.ConsumeIntegralInRange<int>(0, 7) == 0) view.intrinsics.distortion[0] = Value(&in, 0.1);
    view.world_from_cam = Pose(&in);
    view.rgb = MakeRaster<uint8_t>(&in, w, h, 3, 255);
    view.depth = MakeRaster<float>(&in, w, h, 1, 0);
    view.depth_gt = MakeRaster<float>(&in, w, h, 1, 0);
    view.instance = MakeRaster<uint16_t>(&in, w, h, 1, objects + 1);
    view.normals = MakeRaster<float>(&in, w, h, 3, 0);
    view.material = MakeRaster<uint8_t>(&in, w, h, 1, 255);
    if (in.ConsumeBool()) view.labels_u8["suction"] = MakeRaster<uint8_t>(&in, w, h, 1, 255);
    if (in.ConsumeBool()) view.scores["seal"] = MakeRaster<float>(&in, w, h, 1, 0);
    s.views.push_back(std::move(view));
  }
  const std::string path = (fuzz::ScratchDir() / "scene.h5").string();
  fuzz::Expect("WriteScene", [&] { WriteScene(path, s); });
  fuzz::Expect("ReadScene", [&] {
    const SceneRecord r = ReadScene(path);
    fuzz::Check(!r.views.empty(), "at least one view");
    for (const ViewRecord& v : r.views) {
      fuzz::Check(v.intrinsics.K.allFinite() && v.intrinsics.fx() > 0 && v.intrinsics.fy() > 0,
                  "finite K with positive focal lengths");
      fuzz::Check(v.world_from_cam.allFinite(), "finite camera pose");
      fuzz::Check(v.depth.width == v.intrinsics.width && v.depth.height == v.intrinsics.height,
                  "depth of the view's size");
      for (uint16_t id : v.instance.data) fuzz::Check(id <= r.objects.size(), "instance ids");
    }
  });
  return 0;
}
