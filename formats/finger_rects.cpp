#include "formats/finger_rects.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <tuple>

#include "formats/labels.h"

namespace bingrasp {

std::vector<FingerRect> ExtractFingerRects(const ViewRecord& view,
                                           const FingerRectOptions& options) {
  std::vector<FingerRect> out;
  const auto finger = view.labels_u8.find("finger");
  const auto bits_it = view.labels_u16.find("finger_angles");
  const Raster<float>& depth = view.depth_gt.empty() ? view.depth : view.depth_gt;
  if (finger == view.labels_u8.end() || bits_it == view.labels_u16.end() || depth.empty()) {
    return out;
  }
  const Raster<uint16_t>& bits = bits_it->second;
  const int w = bits.width, h = bits.height;
  if (finger->second.width != w || depth.width != w || depth.height != h) return out;
  const auto width_it = view.scores.find("finger_width");
  const bool has_width = width_it != view.scores.end() && width_it->second.width == w;
  const bool has_instance = view.instance.width == w && view.instance.height == h;

  // Per-bin integral images of the angle bits, for the 5x5 support score.
  const int W1 = w + 1;
  std::vector<std::vector<int>> integral(kNumAngleBins, std::vector<int>(W1 * (h + 1), 0));
  for (int k = 0; k < kNumAngleBins; ++k) {
    std::vector<int>& I = integral[k];
    for (int v = 0; v < h; ++v) {
      int row = 0;
      for (int u = 0; u < w; ++u) {
        row += (bits.at(u, v) >> k) & 1;
        I[(v + 1) * W1 + u + 1] = I[v * W1 + u + 1] + row;
      }
    }
  }
  auto support = [&](int k, int u, int v) {
    const int u0 = std::max(0, u - 2), u1 = std::min(w, u + 3);
    const int v0 = std::max(0, v - 2), v1 = std::min(h, v + 3);
    const std::vector<int>& I = integral[k];
    const int n = I[v1 * W1 + u1] - I[v0 * W1 + u1] - I[v1 * W1 + u0] + I[v0 * W1 + u0];
    return static_cast<double>(n) / ((u1 - u0) * (v1 - v0));
  };

  struct Candidate {
    double score;
    int v, u, k;
  };
  std::map<int, std::vector<Candidate>> by_object;
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const uint16_t b = bits.at(u, v);
      if (finger->second.at(u, v) != kLabelSuccess || b == 0 || !(depth.at(u, v) > 0)) continue;
      const int id = has_instance ? view.instance.at(u, v) : 1;
      for (int k = 0; k < kNumAngleBins; ++k) {
        if ((b >> k) & 1) by_object[id].push_back({support(k, u, v), v, u, k});
      }
    }
  }
  const double fx = view.intrinsics.fx();
  for (auto& [object_id, cands] : by_object) {
    const auto id = object_id;  // a structured binding cannot be captured in C++17 (clang)
    std::sort(cands.begin(), cands.end(), [](const Candidate& a, const Candidate& b) {
      if (a.score != b.score) return a.score > b.score;
      return std::tie(a.v, a.u, a.k) < std::tie(b.v, b.u, b.k);
    });
    std::vector<FingerRect> kept;
    for (const Candidate& c : cands) {
      if (static_cast<int>(kept.size()) >= options.max_per_object) break;
      const double theta = AngleBinCentreRad(c.k);
      const double du = std::cos(theta), dv = std::sin(theta);
      // The object's run along the closing line through the pixel (half-pixel steps).
      auto inside = [&](double t) {
        const int x = static_cast<int>(std::lround(c.u + t * du));
        const int y = static_cast<int>(std::lround(c.v + t * dv));
        if (x < 0 || y < 0 || x >= w || y >= h) return false;
        return has_instance ? view.instance.at(x, y) == id : depth.at(x, y) > 0;
      };
      double t_plus = 0, t_minus = 0;
      while (t_plus < w + h && inside(t_plus + 0.5)) t_plus += 0.5;
      while (t_minus < w + h && inside(-(t_minus + 0.5))) t_minus += 0.5;
      FingerRect r;
      r.centre_u = c.u + 0.5 * (t_plus - t_minus) * du;
      r.centre_v = c.v + 0.5 * (t_plus - t_minus) * dv;
      bool suppressed = false;
      for (const FingerRect& k : kept) {
        const double eu = k.centre_u - r.centre_u, ev = k.centre_v - r.centre_v;
        if (eu * eu + ev * ev < options.nms_radius_px * options.nms_radius_px) suppressed = true;
      }
      if (suppressed) continue;
      const double z = depth.at(c.u, c.v);
      r.theta_rad = theta;
      r.bin = c.k;
      r.width_px = has_width && width_it->second.at(c.u, c.v) > 0
                       ? width_it->second.at(c.u, c.v) * fx / z
                       : t_plus + t_minus + 1;
      r.height_px = options.jaw_size_m * fx / z;
      r.score = c.score;
      r.instance = id;
      r.grasp_u = c.u;
      r.grasp_v = c.v;
      kept.push_back(r);
    }
    out.insert(out.end(), kept.begin(), kept.end());
  }
  return out;
}

}  // namespace bingrasp
