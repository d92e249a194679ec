#include "reproject/hand_label.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "formats/config.h"
#include "formats/error.h"
#include "formats/image_io.h"
#include "formats/labels.h"
#include "reproject/capture.h"

namespace bingrasp {

namespace {

constexpr double kPi = 3.14159265358979323846;

nlohmann::json ReadJson(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw InputError(path + ": label file not found");
  if (std::filesystem::is_directory(path, ec))
    throw InputError(path + ": is a folder, expected a label file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open file (permissions?)");
  std::stringstream ss;
  ss << in.rdbuf();
  try {
    return nlohmann::json::parse(ss.str());
  } catch (const nlohmann::json::exception& e) {
    // parse_error, and out_of_range for a number overflow such as 1e999.
    throw InputError(path + ": not valid JSON: " + e.what());
  }
}

// One paint operation of a shape: which map, which value (or angle bit).
struct Target {
  enum Map { kSuction, kFinger, kAngle, kMaterial } map;
  uint8_t value = 0;
  int bin = 0;
};

const char* kTargetHelp =
    "expected '+'-joined targets suction_<class> | finger_<class> (class background, success, "
    "failure, ignore) | finger_angle_<deg> | material_<other|metallic|transparent>, or a name "
    "from the aliases file";

// The value of class name `s` among `classes` (formats/labels.h), or false.
bool ParseClassName(const std::vector<LabelClass>& classes, const std::string& s, uint8_t* value) {
  for (const LabelClass& c : classes) {
    if (c.name == s) {
      *value = static_cast<uint8_t>(c.value);
      return true;
    }
  }
  return false;
}

bool ParseClass(const std::string& s, uint8_t* value) {
  return ParseClassName(GraspLabelClasses(), s, value);
}

bool ParseMaterial(const std::string& s, uint8_t* value) {
  // A hand label names an object's material; "none" (no object) is not one.
  return s != "none" && ParseClassName(MaterialMapClasses(), s, value);
}

std::vector<Target> ParseTargets(const std::string& label, const LabelMeOptions& options,
                                 const std::string& where) {
  std::string list = label;
  auto alias = options.aliases.find(label);
  if (alias != options.aliases.end()) list = alias->second;
  std::vector<Target> targets;
  std::stringstream ss(list);
  std::string item;
  while (std::getline(ss, item, '+')) {
    Target t;
    if (item.rfind("suction_", 0) == 0 && ParseClass(item.substr(8), &t.value)) {
      t.map = Target::kSuction;
    } else if (item.rfind("finger_angle_", 0) == 0) {
      t.map = Target::kAngle;
      const std::string deg = item.substr(13);
      char* end = nullptr;
      const double d = std::strtod(deg.c_str(), &end);
      if (deg.empty() || *end != '\0' || !std::isfinite(d)) {
        throw InputError(where + ": label '" + label + "': '" + item +
                         "' needs an angle in degrees, e.g. finger_angle_-45");
      }
      // A grasp angle is defined modulo 180 deg: beyond one turn it is a typo, not an angle.
      if (d < -180.0 || d > 180.0) {
        throw InputError(where + ": label '" + label + "': '" + item +
                         "': expected an angle in [-180, 180] degrees");
      }
      t.bin = AngleBinOfRad(d * kPi / 180.0);
    } else if (item.rfind("material_", 0) == 0 && ParseMaterial(item.substr(9), &t.value)) {
      t.map = Target::kMaterial;
    } else if (item.rfind("finger_", 0) == 0 && ParseClass(item.substr(7), &t.value)) {
      t.map = Target::kFinger;
    } else {
      throw InputError(where + ": unknown label '" + label + "' (" + kTargetHelp + ")");
    }
    targets.push_back(t);
  }
  if (targets.empty()) throw InputError(where + ": empty label (" + kTargetHelp + ")");
  return targets;
}

void CheckClassMap(const Raster<uint8_t>& r, const std::string& path) {
  for (int v = 0; v < r.height; ++v) {
    for (int u = 0; u < r.width; ++u) {
      const uint8_t x = r.at(u, v);
      if (x != kLabelBackground && x != kLabelSuccess && x != kLabelFailure && x != kLabelIgnore) {
        throw InputError(path + ": pixel (u " + std::to_string(u) + ", v " + std::to_string(v) +
                         ") has value " + std::to_string(x) +
                         "; label classes are 0 background, 1 success, 2 failure, 255 ignore");
      }
    }
  }
}

}  // namespace

LabelMeOptions LabelMeOptions::FromFile(const std::string& path) {
  LabelMeOptions o;
  const ConfigMap root = ConfigMap::LoadFile(path);
  if (root.Has("aliases")) {
    const ConfigMap a = root.GetMap("aliases");
    for (const std::string& k : a.Keys()) o.aliases[k] = a.GetString(k);
  }
  std::string unlabelled = "background";
  root.Read("unlabelled", &unlabelled);
  if (unlabelled == "background") {
    o.unlabelled = kLabelBackground;
  } else if (unlabelled == "ignore") {
    o.unlabelled = kLabelIgnore;
  } else {
    root.Fail("unlabelled", "expected background or ignore");
  }
  root.Finish();
  // Aliases must resolve now, so a typo names the aliases file rather than a shape.
  for (const auto& [name, list] : o.aliases) {
    LabelMeOptions plain;
    ParseTargets(list, plain, path + ": aliases." + name);
  }
  return o;
}

std::string LabelMeImagePath(const std::string& path) {
  const nlohmann::json j = ReadJson(path);
  if (!j.is_object()) {
    throw InputError(path +
                     ": not a LabelMe file (expected a JSON object with 'shapes' and "
                     "'imagePath')");
  }
  if (j.contains("imagePath") && j["imagePath"].is_string()) {
    return j["imagePath"].get<std::string>();
  }
  return "";
}

LabelSet ReadLabelMe(const std::string& path, int width, int height, const LabelMeOptions& options,
                     std::vector<std::string>* warnings) {
  const nlohmann::json j = ReadJson(path);
  if (!j.is_object() || !j.contains("shapes") || !j["shapes"].is_array()) {
    throw InputError(path + ": not a LabelMe file (expected an object with a 'shapes' list)");
  }
  if (j.contains("imageWidth") && j.contains("imageHeight") && j["imageWidth"].is_number() &&
      j["imageHeight"].is_number()) {
    const double wd = j["imageWidth"].get<double>(), hd = j["imageHeight"].get<double>();
    if (wd != width || hd != height) {
      const long long w = std::isfinite(wd) ? static_cast<long long>(wd) : -1;
      const long long h = std::isfinite(hd) ? static_cast<long long>(hd) : -1;
      throw InputError(path + ": labelled image is " + std::to_string(w) + "x" + std::to_string(h) +
                       " but the frame is " + std::to_string(width) + "x" + std::to_string(height));
    }
  }
  cv::Mat suction(height, width, CV_8U, cv::Scalar(options.unlabelled));
  cv::Mat finger(height, width, CV_8U, cv::Scalar(options.unlabelled));
  cv::Mat angles(height, width, CV_16U, cv::Scalar(0));
  cv::Mat material(
      height, width, CV_8U,
      cv::Scalar(options.unlabelled == kLabelIgnore ? kMaterialNone
                                                    : static_cast<uint8_t>(MaterialClass::kOther)));
  bool has_suction = false, has_finger = false, has_angles = false, has_material = false;
  constexpr int kShift = 4;  // sub-pixel vertices for fillPoly
  const double scale = 1 << kShift;
  int index = 0;
  for (const nlohmann::json& s : j["shapes"]) {
    const std::string where = path + ": shapes[" + std::to_string(index++) + "]";
    if (!s.is_object() || !s.contains("label") || !s["label"].is_string() ||
        !s.contains("points") || !s["points"].is_array()) {
      throw InputError(where + ": expected an object with 'label' and 'points'");
    }
    const std::string label = s["label"].get<std::string>();
    const std::vector<Target> targets = ParseTargets(label, options, where);
    std::string type = "polygon";
    if (s.contains("shape_type") && s["shape_type"].is_string()) {
      type = s["shape_type"].get<std::string>();
    }
    std::vector<cv::Point2d> pts;
    for (const nlohmann::json& p : s["points"]) {
      if (!p.is_array() || p.size() != 2 || !p[0].is_number() || !p[1].is_number()) {
        throw InputError(where + ": each point must be [x, y] in pixels");
      }
      const double x = p[0].get<double>(), y = p[1].get<double>();
      // fillPoly works in int with 4 fractional bits: keep coordinates well inside its range.
      if (!std::isfinite(x) || !std::isfinite(y) || std::abs(x) > 1e6 || std::abs(y) > 1e6) {
        throw InputError(where + ": point [" + p[0].dump() + ", " + p[1].dump() +
                         "] is not a finite pixel coordinate within +-1e6");
      }
      pts.emplace_back(x, y);
    }
    // The shape's mask; LabelMe pixel coordinates have pixel centres at integers.
    cv::Mat mask(height, width, CV_8U, cv::Scalar(0));
    if (type == "polygon") {
      if (pts.size() < 3) throw InputError(where + ": a polygon needs at least 3 points");
      std::vector<cv::Point> ip;
      for (const cv::Point2d& p : pts) {
        ip.emplace_back(static_cast<int>(std::lround(p.x * scale)),
                        static_cast<int>(std::lround(p.y * scale)));
      }
      cv::fillPoly(mask, std::vector<std::vector<cv::Point>>{ip}, cv::Scalar(1), cv::LINE_8,
                   kShift);
    } else if (type == "rectangle") {
      if (pts.size() != 2) throw InputError(where + ": a rectangle needs 2 points");
      const int u0 = std::max(0, static_cast<int>(std::ceil(std::min(pts[0].x, pts[1].x))));
      const int u1 =
          std::min(width - 1, static_cast<int>(std::floor(std::max(pts[0].x, pts[1].x))));
      const int v0 = std::max(0, static_cast<int>(std::ceil(std::min(pts[0].y, pts[1].y))));
      const int v1 =
          std::min(height - 1, static_cast<int>(std::floor(std::max(pts[0].y, pts[1].y))));
      if (u0 <= u1 && v0 <= v1) mask(cv::Rect(u0, v0, u1 - u0 + 1, v1 - v0 + 1)).setTo(1);
    } else if (type == "circle") {
      if (pts.size() != 2) throw InputError(where + ": a circle needs centre and rim points");
      const double r = std::hypot(pts[1].x - pts[0].x, pts[1].y - pts[0].y);
      cv::circle(mask,
                 cv::Point(static_cast<int>(std::lround(pts[0].x * scale)),
                           static_cast<int>(std::lround(pts[0].y * scale))),
                 static_cast<int>(std::lround(r * scale)), cv::Scalar(1), cv::FILLED, cv::LINE_8,
                 kShift);
    } else {
      throw InputError(where + ": shape_type '" + type +
                       "' is not supported (polygon, rectangle, circle)");
    }
    // Wholly outside the image: an error (wrong file or image); partly: clipped, with a note.
    const int inside = cv::countNonZero(mask);
    double lo_x = 1e300, lo_y = 1e300, hi_x = -1e300, hi_y = -1e300;
    for (const cv::Point2d& p : pts) {
      lo_x = std::min(lo_x, p.x), hi_x = std::max(hi_x, p.x);
      lo_y = std::min(lo_y, p.y), hi_y = std::max(hi_y, p.y);
    }
    if (type == "circle") {
      const double r = std::hypot(pts[1].x - pts[0].x, pts[1].y - pts[0].y);
      lo_x = pts[0].x - r, hi_x = pts[0].x + r, lo_y = pts[0].y - r, hi_y = pts[0].y + r;
    }
    const bool partly_out = lo_x < -0.5 || lo_y < -0.5 || hi_x > width - 0.5 || hi_y > height - 0.5;
    if (inside == 0 && partly_out) {
      throw InputError(where + " ('" + label + "'): the shape lies wholly outside the " +
                       std::to_string(width) + "x" + std::to_string(height) + " image");
    }
    if (partly_out && warnings) {
      warnings->push_back(where + " ('" + label + "'): partly outside the " +
                          std::to_string(width) + "x" + std::to_string(height) + " image; clipped");
    }
    for (const Target& t : targets) {
      if (t.map == Target::kMaterial) {
        material.setTo(t.value, mask);
        has_material = true;
      } else if (t.map == Target::kSuction) {
        suction.setTo(t.value, mask);
        has_suction = true;
      } else if (t.map == Target::kFinger) {
        finger.setTo(t.value, mask);
        has_finger = true;
      } else {
        cv::Mat bit(height, width, CV_16U, cv::Scalar(1 << t.bin));
        cv::bitwise_or(angles, bit, angles, mask);
        has_angles = true;
      }
    }
  }
  auto to_raster8 = [&](const cv::Mat& m) {
    Raster<uint8_t> r(width, height);
    for (int v = 0; v < height; ++v)
      std::copy(m.ptr<uint8_t>(v), m.ptr<uint8_t>(v) + width, &r.at(0, v));
    return r;
  };
  LabelSet out;
  if (has_suction) out.suction = to_raster8(suction);
  if (has_finger) out.finger = to_raster8(finger);
  if (has_material) out.material = to_raster8(material);
  if (has_angles) {
    out.finger_angles = Raster<uint16_t>(width, height);
    for (int v = 0; v < height; ++v) {
      std::copy(angles.ptr<uint16_t>(v), angles.ptr<uint16_t>(v) + width,
                &out.finger_angles.at(0, v));
    }
  }
  if (out.empty()) throw InputError(path + ": no shapes");
  return out;
}

LabelSet LoadHandLabel(const std::vector<std::string>& specs, int width, int height,
                       const LabelMeOptions& options, std::vector<std::string>* warnings) {
  LabelSet out;
  auto check_size = [&](int w, int h, const std::string& path) {
    if (w != width || h != height) {
      throw InputError(path + ": label image is " + std::to_string(w) + "x" + std::to_string(h) +
                       " but the labelled frame is " + std::to_string(width) + "x" +
                       std::to_string(height));
    }
  };
  auto take = [&](auto* dst, auto&& src, const std::string& what, const std::string& path) {
    if (!dst->empty()) throw InputError(path + ": a second " + what + " label was given");
    *dst = std::move(src);
  };
  for (const std::string& spec : specs) {
    std::string kind, path = spec;
    const size_t eq = spec.find('=');
    if (eq != std::string::npos && !std::filesystem::exists(spec)) {
      kind = spec.substr(0, eq);
      path = spec.substr(eq + 1);
    }
    const std::string ext = std::filesystem::path(path).extension().string();
    if (kind.empty() && ext == ".json") {
      LabelSet l = ReadLabelMe(path, width, height, options, warnings);
      if (!l.material.empty()) take(&out.material, std::move(l.material), "material", path);
      if (!l.suction.empty()) take(&out.suction, std::move(l.suction), "suction", path);
      if (!l.finger.empty()) take(&out.finger, std::move(l.finger), "finger", path);
      if (!l.finger_angles.empty()) {
        take(&out.finger_angles, std::move(l.finger_angles), "finger_angles", path);
      }
      continue;
    }
    if (kind.empty()) {
      const std::string stem = std::filesystem::path(path).filename().string();
      if (stem.find("finger_angles") != std::string::npos)
        kind = "finger_angles";
      else if (stem.find("material") != std::string::npos)
        kind = "material";
      else if (stem.find("suction") != std::string::npos)
        kind = "suction";
      else if (stem.find("finger") != std::string::npos)
        kind = "finger";
      else {
        throw InputError(path +
                         ": cannot tell which label this is; name it "
                         "suction=FILE, finger=FILE, finger_angles=FILE or material=FILE");
      }
    }
    if (!std::filesystem::exists(path)) throw InputError(path + ": label file not found");
    CheckPngIntact(path);
    if (kind == "material") {
      Raster<uint8_t> r = ReadPngGray8(path);
      check_size(r.width, r.height, path);
      for (size_t i = 0; i < r.data.size(); ++i) {
        if (r.data[i] > 2 && r.data[i] != kMaterialNone) {
          throw InputError(path + ": pixel (u " + std::to_string(i % r.width) + ", v " +
                           std::to_string(i / r.width) + ") has value " +
                           std::to_string(r.data[i]) +
                           "; material codes are 0 other, 1 metallic, 2 transparent, 255 none");
        }
      }
      take(&out.material, std::move(r), kind, path);
    } else if (kind == "suction" || kind == "finger") {
      Raster<uint8_t> r = ReadPngGray8(path);
      check_size(r.width, r.height, path);
      CheckClassMap(r, path);
      take(kind == "suction" ? &out.suction : &out.finger, std::move(r), kind, path);
    } else if (kind == "finger_angles") {
      Raster<uint16_t> r = ReadPng16(path);
      check_size(r.width, r.height, path);
      for (int v = 0; v < r.height; ++v) {
        for (int u = 0; u < r.width; ++u) {
          if (r.at(u, v) >= (1 << kNumAngleBins)) {
            throw InputError(path + ": pixel (u " + std::to_string(u) + ", v " + std::to_string(v) +
                             ") has angle bitmask " + std::to_string(r.at(u, v)) +
                             "; only bits 0..11 exist");
          }
        }
      }
      take(&out.finger_angles, std::move(r), kind, path);
    } else {
      throw InputError(spec + ": unknown label kind '" + kind +
                       "' (expected suction, finger, finger_angles or material)");
    }
  }
  if (out.empty()) throw InputError("no hand label given (--label FILE)");
  return out;
}

}  // namespace bingrasp
