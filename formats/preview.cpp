#include "formats/preview.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <set>

#include "formats/atomic_file.h"
#include "formats/error.h"
#include "formats/finger_rects.h"
#include "formats/image_io.h"
#include "formats/labels.h"

namespace fs = std::filesystem;

namespace bingrasp {
namespace {

// Mats here are RGB (not OpenCV's BGR): they only ever go back into Rasters.
cv::Mat ToMat(const Raster<uint8_t>& r) {
  return cv::Mat(r.height, r.width, CV_8UC3, const_cast<uint8_t*>(r.data.data())).clone();
}
Raster<uint8_t> FromMat(const cv::Mat& m) {
  Raster<uint8_t> r(m.cols, m.rows, 3);
  cv::Mat wrap(m.rows, m.cols, CV_8UC3, r.data.data());
  m.copyTo(wrap);
  return r;
}
// OpenCV colour maps produce BGR; swap to RGB.
cv::Mat ColourMap(const cv::Mat& gray, int map) {
  cv::Mat bgr, rgb;
  cv::applyColorMap(gray, bgr, map);
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return rgb;
}

cv::Mat Blank(const ViewRecord& v) {
  return cv::Mat(v.intrinsics.height, v.intrinsics.width, CV_8UC3, cv::Scalar(0, 0, 0));
}

cv::Mat DepthPanel(const Raster<float>& depth) {
  float lo = INFINITY, hi = -INFINITY;
  for (float d : depth.data) {
    if (d > 0 && std::isfinite(d)) lo = std::min(lo, d), hi = std::max(hi, d);
  }
  if (!(hi > lo)) hi = lo + 1e-3f;
  cv::Mat gray(depth.height, depth.width, CV_8UC1), valid(depth.height, depth.width, CV_8UC1);
  for (int v = 0; v < depth.height; ++v) {
    for (int u = 0; u < depth.width; ++u) {
      const float d = depth.at(u, v);
      const bool ok = d > 0 && std::isfinite(d);
      gray.at<uint8_t>(v, u) = ok ? cv::saturate_cast<uint8_t>(255.0 * (d - lo) / (hi - lo)) : 0;
      valid.at<uint8_t>(v, u) = ok;
    }
  }
  cv::Mat rgb = ColourMap(gray, cv::COLORMAP_TURBO);
  rgb.setTo(cv::Scalar(0, 0, 0), valid == 0);
  // Scale bar along the bottom: the same colour map over [lo, hi] with end and middle ticks.
  const int bar_h = std::max(6, depth.height / 24), label_h = std::max(12, depth.height / 16);
  cv::Mat bar(bar_h + label_h, depth.width, CV_8UC3, cv::Scalar(0, 0, 0));
  cv::Mat ramp(1, depth.width, CV_8UC1);
  for (int u = 0; u < depth.width; ++u)
    ramp.at<uint8_t>(0, u) = u * 255 / std::max(1, depth.width - 1);
  cv::Mat ramp_rgb = ColourMap(ramp, cv::COLORMAP_TURBO);
  cv::resize(ramp_rgb, bar(cv::Rect(0, 0, depth.width, bar_h)), cv::Size(depth.width, bar_h), 0, 0,
             cv::INTER_NEAREST);
  const double font = std::max(0.3, depth.height / 1000.0);
  for (double t : {0.0, 0.5, 1.0}) {
    char text[32];
    std::snprintf(text, sizeof(text), "%.3f m", lo + t * (hi - lo));
    int base = 0;
    const cv::Size sz = cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, font, 1, &base);
    const int x = std::clamp(static_cast<int>(t * depth.width - t * sz.width), 0,
                             std::max(0, depth.width - sz.width));
    cv::putText(bar, text, cv::Point(x, bar_h + label_h - base - 1), cv::FONT_HERSHEY_SIMPLEX, font,
                cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  }
  cv::Mat out;
  cv::vconcat(rgb, bar, out);
  return out;
}

cv::Mat InstancePanel(const Raster<uint16_t>& inst) {
  cv::Mat gray(inst.height, inst.width, CV_8UC1);
  for (int v = 0; v < inst.height; ++v) {
    for (int u = 0; u < inst.width; ++u) {
      // Spread consecutive ids around the hue circle (golden-ratio steps).
      const uint16_t id = inst.at(u, v);
      gray.at<uint8_t>(v, u) = static_cast<uint8_t>((id * 157) % 256);
    }
  }
  cv::Mat rgb = ColourMap(gray, cv::COLORMAP_HSV);
  for (int v = 0; v < inst.height; ++v) {
    for (int u = 0; u < inst.width; ++u) {
      if (inst.at(u, v) == 0) rgb.at<cv::Vec3b>(v, u) = cv::Vec3b(0, 0, 0);
    }
  }
  return rgb;
}

cv::Mat PalettePanel(const Raster<uint8_t>& m, const std::map<int, cv::Vec3b>& palette) {
  cv::Mat rgb(m.height, m.width, CV_8UC3, cv::Scalar(0, 0, 0));
  for (int v = 0; v < m.height; ++v) {
    for (int u = 0; u < m.width; ++u) {
      const auto it = palette.find(m.at(u, v));
      if (it != palette.end()) rgb.at<cv::Vec3b>(v, u) = it->second;
    }
  }
  return rgb;
}

cv::Mat LabelOverlay(const ViewRecord& view, const Raster<uint8_t>& label) {
  cv::Mat base = view.rgb.empty() ? Blank(view) : ToMat(view.rgb);
  cv::Mat out = base * 0.45;
  for (int v = 0; v < label.height; ++v) {
    for (int u = 0; u < label.width; ++u) {
      cv::Vec3b& p = out.at<cv::Vec3b>(v, u);
      const uint8_t c = label.at(u, v);
      if (c == kLabelSuccess) p = p * 0.3 + cv::Vec3b(0, 180, 0);
      if (c == kLabelFailure) p = p * 0.3 + cv::Vec3b(180, 0, 0);
      if (c == kLabelIgnore) p = cv::Vec3b(110, 110, 110);
    }
  }
  return out;
}

void DrawFingerRects(const ViewRecord& view, cv::Mat* img) {
  FingerRectOptions opt;
  opt.max_per_object = 2;
  opt.nms_radius_px = std::max(4.0, view.intrinsics.width / 40.0);
  const int thick = std::max(1, view.intrinsics.width / 320);
  for (const FingerRect& r : ExtractFingerRects(view, opt)) {
    const double cu = std::cos(r.theta_rad), sv = std::sin(r.theta_rad);
    const double hw = 0.5 * r.width_px, hh = std::max(2.0, 0.5 * r.height_px);
    const cv::Point2d c(r.centre_u, r.centre_v), d(cu, sv), n(-sv, cu);
    const cv::Point2d a = c - hw * d, b = c + hw * d;
    cv::line(*img, a, b, cv::Scalar(255, 255, 0), thick, cv::LINE_AA);
    for (const cv::Point2d& e : {a, b}) {
      cv::line(*img, e - hh * n, e + hh * n, cv::Scalar(255, 60, 200), thick + 1, cv::LINE_AA);
    }
    cv::circle(*img, c, thick + 1, cv::Scalar(255, 255, 255), cv::FILLED);
  }
}

}  // namespace

std::vector<PreviewPanel> ViewPanels(const ViewRecord& v) {
  std::vector<PreviewPanel> out;
  if (!v.rgb.empty()) out.push_back({"rgb", v.rgb});
  if (!v.depth.empty()) out.push_back({"depth", FromMat(DepthPanel(v.depth))});
  if (!v.instance.empty()) out.push_back({"instance", FromMat(InstancePanel(v.instance))});
  if (!v.material.empty()) {
    out.push_back({"material", FromMat(PalettePanel(v.material, {{0, {60, 90, 200}},
                                                                 {1, {230, 200, 40}},
                                                                 {2, {60, 220, 230}}}))});
  }
  const auto s = v.labels_u8.find("suction");
  if (s != v.labels_u8.end()) out.push_back({"suction", FromMat(LabelOverlay(v, s->second))});
  const auto f = v.labels_u8.find("finger");
  if (f != v.labels_u8.end()) {
    cv::Mat img = LabelOverlay(v, f->second);
    DrawFingerRects(v, &img);
    out.push_back({"finger", FromMat(img)});
  }
  const auto r = v.labels_u8.find("region");
  if (r != v.labels_u8.end()) {
    out.push_back({"region", FromMat(PalettePanel(r->second, {{kRegionInterior, {70, 70, 70}},
                                                              {kRegionEdge, {240, 140, 20}},
                                                              {kRegionCorner, {220, 40, 220}}}))});
  }
  return out;
}

Raster<uint8_t> PanelRow(const std::vector<PreviewPanel>& panels, int panel_width_px) {
  std::vector<cv::Mat> cells;
  int height = 0;
  const int title_h = 20;
  for (const auto& p : panels) {
    cv::Mat m = ToMat(p.rgb), scaled;
    const double s = static_cast<double>(panel_width_px) / m.cols;
    cv::resize(m, scaled, cv::Size(panel_width_px, std::max(1, static_cast<int>(m.rows * s))), 0, 0,
               s < 1 ? cv::INTER_AREA : cv::INTER_NEAREST);
    cv::Mat cell(scaled.rows + title_h, panel_width_px + 4, CV_8UC3, cv::Scalar(30, 30, 30));
    scaled.copyTo(cell(cv::Rect(2, title_h, scaled.cols, scaled.rows)));
    cv::putText(cell, p.name, cv::Point(4, title_h - 6), cv::FONT_HERSHEY_SIMPLEX, 0.45,
                cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
    height = std::max(height, cell.rows);
    cells.push_back(cell);
  }
  if (cells.empty()) return Raster<uint8_t>(panel_width_px, title_h, 3, 30);
  for (auto& c : cells) {
    if (c.rows < height)
      cv::copyMakeBorder(c, c, 0, height - c.rows, 0, 0, cv::BORDER_CONSTANT,
                         cv::Scalar(30, 30, 30));
  }
  cv::Mat row;
  cv::hconcat(cells, row);
  return FromMat(row);
}

Raster<uint8_t> StackRows(const std::vector<Raster<uint8_t>>& rows,
                          const std::vector<std::string>& captions) {
  int width = 1;
  for (const auto& r : rows) width = std::max(width, r.width);
  std::vector<cv::Mat> parts;
  for (size_t i = 0; i < rows.size(); ++i) {
    cv::Mat cap(22, width, CV_8UC3, cv::Scalar(0, 0, 0));
    cv::putText(cap, i < captions.size() ? captions[i] : "", cv::Point(4, 16),
                cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
    parts.push_back(cap);
    cv::Mat m = ToMat(rows[i]);
    if (m.cols < width) {
      cv::copyMakeBorder(m, m, 0, 0, 0, width - m.cols, cv::BORDER_CONSTANT, cv::Scalar(0, 0, 0));
    }
    parts.push_back(m);
  }
  if (parts.empty()) return Raster<uint8_t>(1, 1, 3, 0);
  cv::Mat out;
  cv::vconcat(parts, out);
  return FromMat(out);
}

std::map<std::string, double> ClassFractions(const SceneRecord& scene) {
  std::map<std::string, long long> count;
  std::map<std::string, long long> total;
  // Class names from formats/labels.h (MapClasses): the built-in maps' and the labelers'.
  auto add = [&](const std::string& map, const Raster<uint8_t>& r) {
    const std::vector<LabelClass> classes = MapClasses(map);
    std::map<int, std::string> names;
    for (const LabelClass& c : classes) names[c.value] = c.name;
    for (uint8_t x : r.data) {
      const auto it = names.find(x);
      ++count[map + "/" + (it != names.end() ? it->second : "other_value")];
    }
    total[map] += static_cast<long long>(r.data.size());
  };
  for (const auto& v : scene.views) {
    if (!v.material.empty()) add("material", v.material);
    for (const char* m : {"suction", "finger", "region"}) {
      const auto it = v.labels_u8.find(m);
      if (it != v.labels_u8.end()) add(m, it->second);
    }
  }
  std::map<std::string, double> out;
  for (const auto& [key, n] : count) {
    out[key] = static_cast<double>(n) / total[key.substr(0, key.find('/'))];
  }
  return out;
}

void WritePreviewIndex(const std::string& out_dir, const std::string& title,
                       const std::vector<std::string>& scene_names,
                       const std::vector<std::map<std::string, double>>& fractions,
                       const std::vector<std::string>& sheets) {
  std::set<std::string> keys;
  for (const auto& f : fractions) {
    for (const auto& [k, _] : f) keys.insert(k);
  }
  std::string html =
      "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>" + title +
      "</title>\n<style>body{font-family:sans-serif;background:#111;color:#eee}"
      "table{border-collapse:collapse}td,th{border:1px solid #444;padding:2px 6px;"
      "text-align:right}img{max-width:100%}a{color:#8cf}</style></head><body>\n<h1>" +
      title +
      "</h1>\n<h2>Class fractions (share of pixels over all views)</h2>\n"
      "<table><tr><th>scene</th>";
  for (const auto& k : keys) html += "<th>" + k + "</th>";
  html += "</tr>\n";
  for (size_t i = 0; i < scene_names.size(); ++i) {
    html += "<tr><td><a href=\"#" + scene_names[i] + "\">" + scene_names[i] + "</a></td>";
    for (const auto& k : keys) {
      char cell[32];
      const auto it = fractions[i].find(k);
      std::snprintf(cell, sizeof(cell), "%.1f%%",
                    it != fractions[i].end() ? 100 * it->second : 0.0);
      html += std::string("<td>") + cell + "</td>";
    }
    html += "</tr>\n";
  }
  html += "</table>\n";
  for (size_t i = 0; i < sheets.size(); ++i) {
    html += "<h2 id=\"" + scene_names[i] + "\">" + scene_names[i] + "</h2>\n<a href=\"" +
            sheets[i] + "\"><img src=\"" + sheets[i] + "\" alt=\"" + scene_names[i] + "\"></a>\n";
  }
  html += "</body></html>\n";
  WriteFileAtomic((fs::path(out_dir) / "index.html").string(), html);
}

}  // namespace bingrasp
