#include "formats/label_diff.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <set>
#include <sstream>

#include "formats/labels.h"

namespace bingrasp {
namespace {

template <typename T>
bool SameSize(const Raster<T>& a, const Raster<T>& b) {
  return a.width == b.width && a.height == b.height && a.channels == b.channels;
}

template <typename M>
std::set<std::string> Keys(const M& a, const M& b) {
  std::set<std::string> k;
  for (const auto& [n, _] : a) k.insert(n);
  for (const auto& [n, _] : b) k.insert(n);
  return k;
}

// A distinct colour per (old, new) transition of the classes 0, 1, 2, 255 (others by hash).
cv::Vec3b TransitionColour(int from, int to) {
  static const cv::Vec3b kTable[4][4] = {
      // to:   0                 1                  2                  255
      {{0, 0, 0}, {0, 255, 255}, {255, 160, 0}, {160, 160, 160}},  // from 0
      {{255, 0, 255}, {0, 0, 0}, {255, 0, 0}, {200, 200, 255}},    // from 1
      {{255, 255, 0}, {0, 255, 0}, {0, 0, 0}, {255, 200, 200}},    // from 2
      {{90, 90, 255}, {0, 160, 80}, {160, 40, 40}, {0, 0, 0}}};    // from 255
  auto slot = [](int c) { return c == 255 ? 3 : c; };
  if ((from <= 2 || from == 255) && (to <= 2 || to == 255)) return kTable[slot(from)][slot(to)];
  const unsigned h = static_cast<unsigned>(from * 131 + to * 17);
  return cv::Vec3b(60 + h % 196, 60 + (h / 7) % 196, 60 + (h / 49) % 196);
}

}  // namespace

std::string LabelClassName(const std::string& map, int value) {
  const std::string name = map.rfind("labels/", 0) == 0 ? map.substr(7) : map;
  const std::vector<LabelClass> classes = MapClasses(name);
  // A map no labeler names (e.g. a label PNG compared by file) holds grasp classes.
  return ClassNameOf(classes.empty() ? GraspLabelClasses() : classes, value);
}

ViewDiff DiffViewLabels(const ViewRecord& a, const ViewRecord& b, const DiffTolerance& tol) {
  ViewDiff d;
  for (const auto& name : Keys(a.labels_u8, b.labels_u8)) {
    MapDiff m;
    m.name = "labels/" + name;
    const auto ia = a.labels_u8.find(name), ib = b.labels_u8.find(name);
    if (ia == a.labels_u8.end() || ib == b.labels_u8.end()) {
      m.problem = ia == a.labels_u8.end() ? "only in B" : "only in A";
    } else if (!SameSize(ia->second, ib->second)) {
      m.problem = "sizes differ";
    } else {
      for (size_t i = 0; i < ia->second.data.size(); ++i) {
        const int x = ia->second.data[i], y = ib->second.data[i];
        if (x != y) {
          ++m.changed_px;
          ++m.transitions[{x, y}];
        }
      }
    }
    if (!m.problem.empty() || m.changed_px > tol.label_px) d.equal = false;
    d.maps.push_back(m);
  }
  for (const auto& name : Keys(a.labels_u16, b.labels_u16)) {
    MapDiff m;
    m.name = "labels/" + name;
    const auto ia = a.labels_u16.find(name), ib = b.labels_u16.find(name);
    if (ia == a.labels_u16.end() || ib == b.labels_u16.end()) {
      m.problem = ia == a.labels_u16.end() ? "only in B" : "only in A";
    } else if (!SameSize(ia->second, ib->second)) {
      m.problem = "sizes differ";
    } else {
      m.bin_changed.assign(16, 0);
      for (size_t i = 0; i < ia->second.data.size(); ++i) {
        const unsigned x = ia->second.data[i] ^ ib->second.data[i];
        if (!x) continue;
        ++m.changed_px;
        for (int k = 0; k < 16; ++k) m.bin_changed[k] += (x >> k) & 1;
      }
    }
    if (!m.problem.empty() || m.changed_px > tol.label_px) d.equal = false;
    d.maps.push_back(m);
  }
  for (const auto& name : Keys(a.scores, b.scores)) {
    MapDiff m;
    m.name = "scores/" + name;
    const auto ia = a.scores.find(name), ib = b.scores.find(name);
    if (ia == a.scores.end() || ib == b.scores.end()) {
      m.problem = ia == a.scores.end() ? "only in B" : "only in A";
    } else if (!SameSize(ia->second, ib->second)) {
      m.problem = "sizes differ";
    } else {
      const Raster<float>& x = ia->second;
      for (size_t i = 0; i < x.data.size(); ++i) {
        const float p = x.data[i], q = ib->second.data[i];
        double e = std::abs(static_cast<double>(p) - q);
        if (std::isnan(p) != std::isnan(q)) e = INFINITY;
        if (std::isnan(p) && std::isnan(q)) e = 0;
        if (e > tol.score) ++m.over_tolerance_px;
        if (e > m.max_abs_diff) {
          m.max_abs_diff = e;
          m.max_u = static_cast<int>(i % x.width);
          m.max_v = static_cast<int>(i / x.width);
        }
      }
    }
    if (!m.problem.empty() || m.over_tolerance_px > 0) d.equal = false;
    d.maps.push_back(m);
  }
  return d;
}

std::vector<std::pair<std::string, Raster<uint8_t>>> DiffImages(const ViewRecord& a,
                                                                const ViewRecord& b,
                                                                const ViewDiff& diff) {
  std::vector<std::pair<std::string, Raster<uint8_t>>> out;
  for (const MapDiff& m : diff.maps) {
    if (m.name.rfind("labels/", 0) != 0 || !m.problem.empty() || m.changed_px == 0) continue;
    const std::string name = m.name.substr(7);
    const bool u8 = a.labels_u8.count(name) > 0;
    const int w = u8 ? a.labels_u8.at(name).width : a.labels_u16.at(name).width;
    const int h = u8 ? a.labels_u8.at(name).height : a.labels_u16.at(name).height;
    cv::Mat img(h, w, CV_8UC3, cv::Scalar(40, 40, 40));
    if (a.rgb.width == w && a.rgb.height == h) {
      cv::Mat rgb(h, w, CV_8UC3, const_cast<uint8_t*>(a.rgb.data.data()));
      img = rgb * 0.35;
    }
    for (int v = 0; v < h; ++v) {
      for (int u = 0; u < w; ++u) {
        if (u8) {
          const int x = a.labels_u8.at(name).at(u, v), y = b.labels_u8.at(name).at(u, v);
          if (x != y) img.at<cv::Vec3b>(v, u) = TransitionColour(x, y);
        } else if (a.labels_u16.at(name).at(u, v) != b.labels_u16.at(name).at(u, v)) {
          img.at<cv::Vec3b>(v, u) = cv::Vec3b(255, 255, 255);
        }
      }
    }
    // Legend: one swatch and "old -> new: N px" per transition, largest first.
    std::vector<std::pair<int64_t, std::pair<int, int>>> order;
    for (const auto& [t, n] : m.transitions) order.push_back({n, t});
    std::sort(order.rbegin(), order.rend());
    if (!u8) order.push_back({m.changed_px, {-1, -1}});
    const int line_h = 16;
    cv::Mat legend(line_h * static_cast<int>(order.size()) + 4, w, CV_8UC3, cv::Scalar(0, 0, 0));
    for (size_t i = 0; i < order.size(); ++i) {
      const auto [from, to] = order[i].second;
      const int y = 2 + line_h * static_cast<int>(i);
      const cv::Vec3b c = from < 0 ? cv::Vec3b(255, 255, 255) : TransitionColour(from, to);
      cv::rectangle(legend, cv::Rect(4, y + 2, 12, 12), cv::Scalar(c[0], c[1], c[2]), cv::FILLED);
      const std::string text =
          (from < 0 ? std::string("bits changed")
                    : LabelClassName(m.name, from) + " -> " + LabelClassName(m.name, to)) +
          ": " + std::to_string(order[i].first) + " px";
      cv::putText(legend, text, cv::Point(22, y + 12), cv::FONT_HERSHEY_SIMPLEX, 0.4,
                  cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
    }
    cv::vconcat(img, legend, img);
    Raster<uint8_t> r(img.cols, img.rows, 3);
    cv::Mat wrap(img.rows, img.cols, CV_8UC3, r.data.data());
    img.copyTo(wrap);
    out.emplace_back(name, std::move(r));
  }
  return out;
}

std::string FormatViewDiff(const ViewDiff& d, bool verbose) {
  std::ostringstream o;
  char head[96];
  std::snprintf(head, sizeof(head),
                "scene %06lld view %03zu: ", static_cast<long long>(d.scene_index), d.view);
  if (d.equal && !verbose) return "";
  bool any = false;
  for (const MapDiff& m : d.maps) {
    std::ostringstream line;
    if (!m.problem.empty()) {
      line << m.name << ": " << m.problem;
    } else if (m.name.rfind("scores/", 0) == 0) {
      if (m.max_abs_diff == 0 && !verbose) continue;
      char b[160];
      std::snprintf(b, sizeof(b), "%s: max |diff| %.6g at (%d, %d), %lld px over tolerance",
                    m.name.c_str(), m.max_abs_diff, m.max_u, m.max_v,
                    static_cast<long long>(m.over_tolerance_px));
      line << b;
    } else {
      if (m.changed_px == 0 && !verbose) continue;
      line << m.name << ": " << m.changed_px << " px changed";
      if (!m.transitions.empty()) {
        line << " (";
        bool first = true;
        for (const auto& [t, n] : m.transitions) {
          line << (first ? "" : ", ") << LabelClassName(m.name, t.first) << "->"
               << LabelClassName(m.name, t.second) << " " << n;
          first = false;
        }
        line << ")";
      }
      if (!m.bin_changed.empty() && m.changed_px > 0) {
        line << " (bins:";
        for (int k = 0; k < 12; ++k) {
          if (m.bin_changed[k]) line << " " << k << ":" << m.bin_changed[k];
        }
        line << ")";
      }
    }
    o << "  " << head << line.str() << "\n";
    any = true;
  }
  if (!any && verbose) o << "  " << head << "equal\n";
  return o.str();
}

}  // namespace bingrasp
