#include "reproject/capture.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <locale>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <set>
#include <sstream>

#include "formats/config.h"
#include "formats/error.h"
#include "formats/image_io.h"

namespace bingrasp {

namespace fs = std::filesystem;

namespace {

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open file");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Locale-independent number list from text.
std::vector<double> ParseNumbers(const std::string& text, const std::string& where) {
  std::istringstream in(text);
  in.imbue(std::locale::classic());
  std::vector<double> values;
  std::string token;
  while (in >> token) {
    std::istringstream t(token);
    t.imbue(std::locale::classic());
    double v;
    if (!(t >> v) || !t.eof() || !std::isfinite(v)) {
      throw InputError(where + ": expected a number, found '" + token + "'");
    }
    values.push_back(v);
  }
  return values;
}

void CheckRigid(const Eigen::Matrix4d& m, const std::string& where) {
  const Eigen::RowVector4d last = m.row(3);
  if ((last - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-6) {
    throw InputError(where + ": last row of the 4x4 pose is not 0 0 0 1");
  }
  const Eigen::Matrix3d r = m.topLeftCorner<3, 3>();
  if ((r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-3 ||
      r.determinant() < 0) {
    throw InputError(where + ": rotation part of the 4x4 pose is not a rotation matrix");
  }
}

Eigen::Matrix4d MatrixFromRowMajor(const std::vector<double>& v) {
  Eigen::Matrix4d m;
  for (int i = 0; i < 16; ++i) m(i / 4, i % 4) = v[i];
  return m;
}

Eigen::Matrix4d InversePose(const Eigen::Matrix4d& m) {
  Eigen::Matrix4d inv = Eigen::Matrix4d::Identity();
  inv.topLeftCorner<3, 3>() = m.topLeftCorner<3, 3>().transpose();
  inv.topRightCorner<3, 1>() = -inv.topLeftCorner<3, 3>() * m.topRightCorner<3, 1>();
  return inv;
}

std::string Expand(const std::string& pattern, const std::string& name) {
  std::string out = pattern;
  const std::string key = "{name}";
  for (size_t pos = out.find(key); pos != std::string::npos; pos = out.find(key, pos)) {
    out.replace(pos, key.size(), name);
    pos += name.size();
  }
  return out;
}

std::string FormatNumber(double v) {
  std::ostringstream out;
  out.imbue(std::locale::classic());
  out << std::setprecision(17) << v;
  return out.str();
}

bool EndsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

CameraIntrinsics IntrinsicsFromK(const std::vector<double>& k, const std::string& where) {
  if (k.size() != 9) {
    throw InputError(where + ": expected 9 numbers for the 3x3 camera matrix, found " +
                     std::to_string(k.size()));
  }
  CameraIntrinsics in;
  for (int i = 0; i < 9; ++i) in.K(i / 3, i % 3) = k[i];
  if (!(in.fx() > 0 && in.fy() > 0) || std::abs(in.K(2, 2) - 1) > 1e-9 || in.K(1, 0) != 0 ||
      in.K(2, 0) != 0 || in.K(2, 1) != 0) {
    throw InputError(where + ": not a pinhole camera matrix [fx 0 cx; 0 fy cy; 0 0 1]");
  }
  return in;
}

void SetDistortion(CameraIntrinsics* in, const std::vector<double>& d, const std::string& where) {
  if (d.empty()) return;
  if (d.size() != 4 && d.size() != 5) {
    throw InputError(where +
                     ": expected 4 or 5 distortion coefficients (k1 k2 p1 p2 [k3]), found " +
                     std::to_string(d.size()));
  }
  for (size_t i = 0; i < d.size(); ++i) in->distortion[i] = d[i];
}

}  // namespace

// ---- Pose files ----------------------------------------------------------------------------

Eigen::Matrix4d ReadMatrix4x4File(const std::string& path) {
  const std::vector<double> v = ParseNumbers(ReadText(path), path);
  if (v.size() != 16) {
    throw InputError(path + ": expected 16 numbers (a 4x4 world_from_cam matrix), found " +
                     std::to_string(v.size()));
  }
  Eigen::Matrix4d m = MatrixFromRowMajor(v);
  CheckRigid(m, path);
  return m;
}

void WriteMatrix4x4File(const std::string& path, const Eigen::Matrix4d& m) {
  std::ostringstream out;
  out.imbue(std::locale::classic());
  out << std::setprecision(17);
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) out << m(r, c) << (c == 3 ? "\n" : " ");
  }
  std::ofstream f(path, std::ios::binary);
  f << out.str();
  if (!f) throw WorkError(path + ": cannot write file");
}

Eigen::Matrix4d PoseFromQuaternion(const Eigen::Vector3d& translation_m, double qx, double qy,
                                   double qz, double qw, const std::string& where) {
  const double norm = std::sqrt(qx * qx + qy * qy + qz * qz + qw * qw);
  if (!(std::abs(norm - 1) <= 1e-3)) {
    throw InputError(where + ": quaternion norm is " + FormatNumber(norm) + ", expected 1");
  }
  Eigen::Quaterniond q(qw, qx, qy, qz);
  q.normalize();
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = q.toRotationMatrix();
  m.topRightCorner<3, 1>() = translation_m;
  return m;
}

std::vector<StampedPose> ReadTumFile(const std::string& path) {
  std::istringstream in(ReadText(path));
  std::vector<StampedPose> poses;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const size_t first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    const std::string where = path + ":" + std::to_string(line_no);
    const std::vector<double> v = ParseNumbers(line, where);
    if (v.size() != 8) {
      throw InputError(where + ": expected 8 numbers 't tx ty tz qx qy qz qw', found " +
                       std::to_string(v.size()));
    }
    StampedPose p;
    p.timestamp_s = v[0];
    p.world_from_cam = PoseFromQuaternion({v[1], v[2], v[3]}, v[4], v[5], v[6], v[7], where);
    poses.push_back(p);
  }
  if (poses.empty()) throw InputError(path + ": no poses in TUM trajectory file");
  return poses;
}

void WriteTumFile(const std::string& path, const std::vector<StampedPose>& poses) {
  std::ostringstream out;
  out.imbue(std::locale::classic());
  out << std::setprecision(17) << "# timestamp tx ty tz qx qy qz qw (world_from_cam)\n";
  for (const StampedPose& p : poses) {
    const Eigen::Quaterniond q(Eigen::Matrix3d(p.world_from_cam.topLeftCorner<3, 3>()));
    const Eigen::Vector3d t = p.world_from_cam.topRightCorner<3, 1>();
    out << p.timestamp_s << ' ' << t.x() << ' ' << t.y() << ' ' << t.z() << ' ' << q.x() << ' '
        << q.y() << ' ' << q.z() << ' ' << q.w() << '\n';
  }
  std::ofstream f(path, std::ios::binary);
  f << out.str();
  if (!f) throw WorkError(path + ": cannot write file");
}

namespace {

// One pose entry, from JSON or YAML, already pulled into plain values.
struct RawPoseEntry {
  std::string frame;
  std::vector<double> matrix, translation, quaternion;
};

PoseList BuildPoseList(const std::string& path, const std::string& direction,
                       const std::string& order, const std::vector<RawPoseEntry>& entries) {
  PoseList list;
  bool inverse = false;
  if (direction == "world_from_cam") {
  } else if (direction == "cam_from_world") {
    inverse = true;
  } else if (direction == "world_from_flange") {
    list.of_flange = true;
  } else if (direction == "flange_from_world") {
    list.of_flange = true;
    inverse = true;
  } else {
    throw InputError(path + ": key 'direction' is '" + direction +
                     "'; expected world_from_cam, cam_from_world, world_from_flange or "
                     "flange_from_world");
  }
  if (entries.empty()) throw InputError(path + ": key 'poses' holds no poses");
  std::set<std::string> seen;
  for (size_t i = 0; i < entries.size(); ++i) {
    const RawPoseEntry& e = entries[i];
    const std::string where = path + ": poses[" + std::to_string(i) + "] (frame '" + e.frame + "')";
    if (e.frame.empty())
      throw InputError(path + ": poses[" + std::to_string(i) + "] has no 'frame'");
    if (!seen.insert(e.frame).second) throw InputError(where + ": frame listed twice");
    for (const std::vector<double>* numbers : {&e.matrix, &e.translation, &e.quaternion}) {
      for (double x : *numbers) {
        if (!std::isfinite(x)) {
          throw InputError(where + ": holds a non-finite number (" + FormatNumber(x) +
                           "); poses must be finite");
        }
      }
    }
    Eigen::Matrix4d m;
    if (!e.matrix.empty()) {
      if (!e.translation.empty() || !e.quaternion.empty()) {
        throw InputError(where + ": give either 'matrix' or 'translation_m' + 'quaternion'");
      }
      if (e.matrix.size() != 16)
        throw InputError(where + ": 'matrix' needs 16 numbers (row-major)");
      m = MatrixFromRowMajor(e.matrix);
      CheckRigid(m, where);
    } else {
      if (e.translation.size() != 3 || e.quaternion.size() != 4) {
        throw InputError(where +
                         ": needs 'matrix' (16 numbers) or 'translation_m' (3) and "
                         "'quaternion' (4)");
      }
      const std::vector<double>& q = e.quaternion;
      if (order == "xyzw") {
        m = PoseFromQuaternion({e.translation[0], e.translation[1], e.translation[2]}, q[0], q[1],
                               q[2], q[3], where);
      } else if (order == "wxyz") {
        m = PoseFromQuaternion({e.translation[0], e.translation[1], e.translation[2]}, q[1], q[2],
                               q[3], q[0], where);
      } else {
        throw InputError(path + ": key 'quaternion_order' must be xyzw or wxyz (found '" + order +
                         "'); it is required when poses use 'quaternion'");
      }
    }
    list.frames.push_back(e.frame);
    list.poses.push_back(inverse ? InversePose(m) : m);
  }
  return list;
}

std::vector<double> JsonNumbers(const nlohmann::json& j, const std::string& key,
                                const std::string& where) {
  std::vector<double> v;
  if (!j.contains(key)) return v;
  const nlohmann::json& a = j.at(key);
  if (!a.is_array()) throw InputError(where + ": key '" + key + "' must be a list of numbers");
  for (const auto& x : a) {
    if (!x.is_number()) throw InputError(where + ": key '" + key + "' must be a list of numbers");
    v.push_back(x.get<double>());
  }
  return v;
}

}  // namespace

PoseList ReadPoseList(const std::string& path) {
  std::string direction, order;
  std::vector<RawPoseEntry> entries;
  if (EndsWith(path, ".json")) {
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(ReadText(path));
    } catch (const nlohmann::json::exception& e) {
      // parse_error, and out_of_range for a number overflow such as 1e999.
      throw InputError(path + ": not valid JSON: " + e.what());
    }
    if (!j.is_object()) throw InputError(path + ": expected a JSON object at the top");
    for (auto it = j.begin(); it != j.end(); ++it) {
      if (it.key() != "direction" && it.key() != "quaternion_order" && it.key() != "poses") {
        throw InputError(path + ": unknown key '" + it.key() +
                         "' (expected direction, quaternion_order, poses)");
      }
    }
    if (!j.contains("direction") || !j["direction"].is_string()) {
      throw InputError(path + ": key 'direction' (a string) is required");
    }
    direction = j["direction"].get<std::string>();
    if (j.contains("quaternion_order")) {
      if (!j["quaternion_order"].is_string()) {
        throw InputError(path + ": key 'quaternion_order' must be a string");
      }
      order = j["quaternion_order"].get<std::string>();
    }
    if (!j.contains("poses") || !j["poses"].is_array()) {
      throw InputError(path + ": key 'poses' (a list) is required");
    }
    int i = 0;
    for (const auto& p : j["poses"]) {
      const std::string where = path + ": poses[" + std::to_string(i++) + "]";
      if (!p.is_object()) throw InputError(where + ": expected an object");
      for (auto it = p.begin(); it != p.end(); ++it) {
        if (it.key() != "frame" && it.key() != "matrix" && it.key() != "translation_m" &&
            it.key() != "quaternion") {
          throw InputError(where + ": unknown key '" + it.key() +
                           "' (expected frame, matrix, translation_m, quaternion)");
        }
      }
      RawPoseEntry e;
      if (p.contains("frame")) {
        if (p["frame"].is_string()) {
          e.frame = p["frame"].get<std::string>();
        } else if (p["frame"].is_number_integer()) {
          e.frame = std::to_string(p["frame"].get<long long>());
        } else {
          throw InputError(where + ": key 'frame' must be a string");
        }
      }
      e.matrix = JsonNumbers(p, "matrix", where);
      e.translation = JsonNumbers(p, "translation_m", where);
      e.quaternion = JsonNumbers(p, "quaternion", where);
      entries.push_back(e);
    }
  } else {
    const ConfigMap root = ConfigMap::LoadFile(path);
    direction = root.GetString("direction");
    root.Read("quaternion_order", &order);
    for (const ConfigMap& p : root.GetMaps("poses")) {
      RawPoseEntry e;
      e.frame = p.GetString("frame");
      p.Read("matrix", &e.matrix);
      p.Read("translation_m", &e.translation);
      p.Read("quaternion", &e.quaternion);
      entries.push_back(e);
    }
    root.Finish();
  }
  return BuildPoseList(path, direction, order, entries);
}

void WritePoseList(const std::string& path, const PoseList& list) {
  const std::string direction = list.of_flange ? "world_from_flange" : "world_from_cam";
  std::ostringstream out;
  out.imbue(std::locale::classic());
  out << std::setprecision(17);
  const bool json = EndsWith(path, ".json");
  if (json) {
    out << "{\n  \"direction\": \"" << direction << "\",\n  \"poses\": [\n";
  } else {
    out << "direction: " << direction << "\nposes:\n";
  }
  for (size_t i = 0; i < list.frames.size(); ++i) {
    const Eigen::Matrix4d& m = list.poses[i];
    if (json) {
      out << "    {\"frame\": " << nlohmann::json(list.frames[i]).dump() << ", \"matrix\": [";
    } else {
      out << "  - frame: " << nlohmann::json(list.frames[i]).dump() << "\n    matrix: [";
    }
    for (int k = 0; k < 16; ++k) out << (k ? ", " : "") << m(k / 4, k % 4);
    out << (json ? (i + 1 < list.frames.size() ? "]},\n" : "]}\n") : "]\n");
  }
  if (json) out << "  ]\n}\n";
  std::ofstream f(path, std::ios::binary);
  f << out.str();
  if (!f) throw WorkError(path + ": cannot write file");
}

// ---- Intrinsics files ----------------------------------------------------------------------

CameraIntrinsics ReadSevenScenesIntrinsics(const std::string& path, int width, int height) {
  CameraIntrinsics in = IntrinsicsFromK(ParseNumbers(ReadText(path), path), path);
  in.width = width;
  in.height = height;
  return in;
}

CameraIntrinsics ReadRosCameraInfo(const std::string& path) {
  const ConfigMap root = ConfigMap::LoadFile(path);
  CameraIntrinsics in;
  std::vector<double> d;
  std::string model = "plumb_bob";
  root.Read("distortion_model", &model);
  if (root.Has("camera_matrix")) {  // camera_calibration_parsers file
    in = IntrinsicsFromK(root.GetMap("camera_matrix").GetDoubles("data"), path + ": camera_matrix");
    in.width = static_cast<int>(root.GetInt("image_width"));
    in.height = static_cast<int>(root.GetInt("image_height"));
    if (root.Has("distortion_coefficients")) {
      d = root.GetMap("distortion_coefficients").GetDoubles("data");
    }
  } else if (root.Has("K")) {  // sensor_msgs/CameraInfo message dump
    in = IntrinsicsFromK(root.GetDoubles("K"), path + ": K");
    in.width = static_cast<int>(root.GetInt("width"));
    in.height = static_cast<int>(root.GetInt("height"));
    if (root.Has("D")) d = root.GetDoubles("D");
  } else {
    throw InputError(path + ": not a ROS CameraInfo YAML (expected 'camera_matrix' or 'K')");
  }
  const bool all_zero = std::all_of(d.begin(), d.end(), [](double x) { return x == 0; });
  if (model != "plumb_bob" && !(all_zero)) {
    throw InputError(path + ": distortion_model '" + model +
                     "' is not supported (only plumb_bob: k1 k2 p1 p2 k3)");
  }
  SetDistortion(&in, d, path + ": distortion");
  if (in.width <= 0 || in.height <= 0) throw InputError(path + ": image size must be positive");
  return in;
}

CameraIntrinsics ReadOpenCvIntrinsics(const std::string& path, int width, int height) {
  if (!fs::exists(path)) throw InputError(path + ": cannot open file");
  cv::FileStorage fsr;
  try {
    fsr.open(path, cv::FileStorage::READ);
  } catch (const cv::Exception& e) {
    throw InputError(path + ": not an OpenCV FileStorage file: " + e.what());
  }
  if (!fsr.isOpened()) throw InputError(path + ": not an OpenCV FileStorage file");
  auto read_mat = [&](std::initializer_list<const char*> names) {
    cv::Mat m;
    for (const char* n : names) {
      cv::FileNode node = fsr[n];
      if (node.empty()) continue;
      try {
        if (node.isSeq()) {
          std::vector<double> v;
          node >> v;
          m = cv::Mat(v, true).reshape(1, 1);
        } else {
          node >> m;
        }
      } catch (const cv::Exception& e) {
        throw InputError(path + ": key '" + n + "' is not a matrix: " + e.what());
      }
      if (!m.empty()) break;
    }
    std::vector<double> v;
    if (!m.empty()) {
      cv::Mat d;
      m.convertTo(d, CV_64F);
      d = d.reshape(1, 1);
      v.assign(d.ptr<double>(), d.ptr<double>() + d.total());
    }
    return v;
  };
  const std::vector<double> k =
      read_mat({"camera_matrix", "K", "cameraMatrix", "intrinsic_matrix"});
  if (k.empty()) {
    throw InputError(path + ": no camera matrix (expected key camera_matrix, K or cameraMatrix)");
  }
  CameraIntrinsics in = IntrinsicsFromK(k, path + ": camera_matrix");
  SetDistortion(
      &in, read_mat({"distortion_coefficients", "dist_coeffs", "distCoeffs", "D", "distortion"}),
      path + ": distortion");
  auto read_int = [&](std::initializer_list<const char*> names, int fallback) {
    for (const char* n : names) {
      cv::FileNode node = fsr[n];
      if (!node.empty() && (node.isInt() || node.isReal())) return static_cast<int>(node.real());
    }
    return fallback;
  };
  in.width = read_int({"image_width", "width"}, width);
  in.height = read_int({"image_height", "height"}, height);
  return in;
}

// ---- Capture folders -----------------------------------------------------------------------

CaptureDescription DescribeCapture(const std::string& dir) {
  CaptureDescription c;
  c.dir = dir;
  std::error_code ec;
  if (!fs::exists(dir, ec)) throw InputError(dir + ": capture folder does not exist");
  if (!fs::is_directory(dir, ec)) {
    throw InputError(dir + ": is a file, expected a capture folder (--capture DIR)");
  }
  const std::string yaml = (fs::path(dir) / "capture.yaml").string();
  if (!fs::exists(yaml)) {
    const bool has_intrinsics = fs::exists(fs::path(dir) / "camera-intrinsics.txt");
    bool has_frames = false;
    for (const auto& e : fs::directory_iterator(dir)) {
      const std::string n = e.path().filename().string();
      if (n.rfind("frame-", 0) == 0 && EndsWith(n, ".color.png")) has_frames = true;
    }
    if (!has_intrinsics || !has_frames) {
      throw InputError(dir +
                       ": no capture.yaml, and not a 7-Scenes layout "
                       "(frame-XXXXXX.color.png/.depth.png/.pose.txt + "
                       "camera-intrinsics.txt); see reproject/README.md");
    }
    c.source = "7-Scenes layout (no capture.yaml)";
    // 7-Scenes marks missing depth with 65535 as well as 0.
    c.invalid_depth_values = {0, 65535};
    return c;
  }
  c.source = yaml;
  const ConfigMap root = ConfigMap::LoadFile(yaml);
  root.Read("depth_scale", &c.depth_scale);
  root.CheckPositive("depth_scale", c.depth_scale);
  if (root.Has("invalid_depth_values")) {
    std::vector<double> v = root.GetDoubles("invalid_depth_values");
    c.invalid_depth_values.clear();
    for (double x : v) {
      if (x < 0 || x > 65535 || x != std::floor(x)) {
        root.Fail("invalid_depth_values", "values must be integers in [0, 65535]");
      }
      c.invalid_depth_values.push_back(static_cast<int>(x));
    }
  }
  root.Read("color", &c.color_pattern);
  root.Read("depth", &c.depth_pattern);
  if (root.Has("frames")) c.frames = root.GetStrings("frames");
  if (c.color_pattern.find("{name}") == std::string::npos) {
    root.Fail("color", "pattern must contain {name}");
  }
  if (c.depth_pattern.find("{name}") == std::string::npos) {
    root.Fail("depth", "pattern must contain {name}");
  }
  const ConfigMap intr = root.GetMap("intrinsics");
  c.intrinsics_format = intr.GetString("format");
  if (c.intrinsics_format != "7scenes_txt" && c.intrinsics_format != "ros_camera_info" &&
      c.intrinsics_format != "opencv_yaml") {
    intr.Fail("format", "expected 7scenes_txt, ros_camera_info or opencv_yaml");
  }
  c.intrinsics_file.clear();
  intr.Read("file", &c.intrinsics_file);
  intr.Read("pattern", &c.intrinsics_pattern);
  if (c.intrinsics_file.empty() == c.intrinsics_pattern.empty()) {
    intr.Fail("file", "give exactly one of 'file' (one camera) or 'pattern' (one per frame)");
  }
  const ConfigMap poses = root.GetMap("poses");
  c.pose_format = poses.GetString("format");
  c.pose_pattern.clear();
  if (c.pose_format == "matrix_per_frame") {
    c.pose_pattern = poses.GetString("pattern");
  } else if (c.pose_format == "tum" || c.pose_format == "list") {
    c.pose_file = poses.GetString("file");
  } else {
    poses.Fail("format", "expected matrix_per_frame, tum or list");
  }
  if (c.pose_format != "list") {
    // Matrix and TUM files carry no direction of their own: say what they describe.
    const std::string of = poses.GetString("of");
    if (of == "camera") {
      c.poses_of_flange = false;
    } else if (of == "flange") {
      c.poses_of_flange = true;
    } else {
      poses.Fail("of", "expected camera (world_from_cam) or flange (world_from_flange)");
    }
  }
  if (c.pose_format == "tum") {
    poses.Read("match", &c.tum_match);
    if (c.tum_match != "timestamp" && c.tum_match != "order") {
      poses.Fail("match", "expected timestamp or order");
    }
    poses.Read("max_time_difference_s", &c.tum_max_time_difference_s);
    poses.CheckPositive("max_time_difference_s", c.tum_max_time_difference_s);
  }
  if (root.Has("hand_eye")) {
    const ConfigMap he = root.GetMap("hand_eye");
    const std::vector<double> v = he.GetDoubles("flange_from_cam");
    if (v.size() != 16) he.Fail("flange_from_cam", "expected 16 numbers (4x4 row-major, metres)");
    c.flange_from_cam = MatrixFromRowMajor(v);
    CheckRigid(c.flange_from_cam, yaml + ": hand_eye.flange_from_cam");
    c.has_hand_eye = true;
  }
  root.Finish();
  return c;
}

std::vector<CaptureFrame> ListCaptureFrames(const CaptureDescription& c) {
  const fs::path dir(c.dir);
  std::vector<std::string> names = c.frames;
  if (names.empty()) {
    const size_t at = c.color_pattern.find("{name}");
    const std::string prefix = c.color_pattern.substr(0, at);
    const std::string suffix = c.color_pattern.substr(at + 6);
    const fs::path sub = fs::path(prefix).parent_path();
    const std::string file_prefix = fs::path(prefix).filename().string();
    const fs::path list_dir = dir / sub;
    if (!fs::is_directory(list_dir))
      throw InputError(list_dir.string() + ": folder does not exist");
    for (const auto& e : fs::directory_iterator(list_dir)) {
      const std::string n = e.path().filename().string();
      if (n.size() > file_prefix.size() + suffix.size() && n.rfind(file_prefix, 0) == 0 &&
          EndsWith(n, suffix)) {
        names.push_back(
            n.substr(file_prefix.size(), n.size() - file_prefix.size() - suffix.size()));
      }
    }
    std::sort(names.begin(), names.end());
    // A frame whose depth exists without its colour image is an error, not a silent drop.
    const size_t dat = c.depth_pattern.find("{name}");
    if (dat != std::string::npos) {
      const std::string dprefix = c.depth_pattern.substr(0, dat);
      const std::string dsuffix = c.depth_pattern.substr(dat + 6);
      const fs::path ddir = dir / fs::path(dprefix).parent_path();
      const std::string dfile_prefix = fs::path(dprefix).filename().string();
      std::error_code ec;
      if (fs::is_directory(ddir, ec)) {
        for (const auto& e : fs::directory_iterator(ddir)) {
          const std::string n = e.path().filename().string();
          if (n.size() > dfile_prefix.size() + dsuffix.size() && n.rfind(dfile_prefix, 0) == 0 &&
              EndsWith(n, dsuffix)) {
            const std::string name =
                n.substr(dfile_prefix.size(), n.size() - dfile_prefix.size() - dsuffix.size());
            if (!std::binary_search(names.begin(), names.end(), name)) {
              throw InputError((dir / Expand(c.color_pattern, name)).string() +
                               ": colour image missing for frame '" + name + "' (its depth " +
                               e.path().string() + " exists)");
            }
          }
        }
      }
    }
  }
  if (names.empty()) {
    throw InputError(c.dir + ": no frames match the colour pattern '" + c.color_pattern + "'");
  }
  std::vector<CaptureFrame> frames(names.size());
  for (size_t i = 0; i < names.size(); ++i) {
    CaptureFrame& f = frames[i];
    f.name = names[i];
    f.color_path = (dir / Expand(c.color_pattern, f.name)).string();
    f.depth_path = (dir / Expand(c.depth_pattern, f.name)).string();
    if (!fs::exists(f.color_path)) throw InputError(f.color_path + ": colour image missing");
    if (!fs::exists(f.depth_path)) {
      throw InputError(f.depth_path + ": depth image missing for frame '" + f.name + "'");
    }
  }
  // Intrinsics.
  auto read_intrinsics = [&](const std::string& path) {
    if (!fs::exists(path)) throw InputError(path + ": intrinsics file missing");
    if (c.intrinsics_format == "7scenes_txt") return ReadSevenScenesIntrinsics(path, 0, 0);
    if (c.intrinsics_format == "ros_camera_info") return ReadRosCameraInfo(path);
    return ReadOpenCvIntrinsics(path);
  };
  if (!c.intrinsics_file.empty()) {
    const CameraIntrinsics in = read_intrinsics((dir / c.intrinsics_file).string());
    for (CaptureFrame& f : frames) f.intrinsics = in;
  } else {
    for (CaptureFrame& f : frames) {
      f.intrinsics = read_intrinsics((dir / Expand(c.intrinsics_pattern, f.name)).string());
    }
  }
  // Poses.
  std::vector<Eigen::Matrix4d> poses(frames.size());
  bool of_flange = c.poses_of_flange;
  if (c.pose_format == "matrix_per_frame") {
    for (size_t i = 0; i < frames.size(); ++i) {
      const std::string p = (dir / Expand(c.pose_pattern, frames[i].name)).string();
      if (!fs::exists(p))
        throw InputError(p + ": pose file missing for frame '" + frames[i].name + "'");
      poses[i] = ReadMatrix4x4File(p);
    }
  } else if (c.pose_format == "tum") {
    const std::string path = (dir / c.pose_file).string();
    const std::vector<StampedPose> tum = ReadTumFile(path);
    if (c.tum_match == "order") {
      if (tum.size() != frames.size()) {
        throw InputError(path + ": " + std::to_string(tum.size()) + " poses for " +
                         std::to_string(frames.size()) + " frames (match: order needs one each)");
      }
      for (size_t i = 0; i < frames.size(); ++i) poses[i] = tum[i].world_from_cam;
    } else {
      for (size_t i = 0; i < frames.size(); ++i) {
        std::istringstream t(frames[i].name);
        t.imbue(std::locale::classic());
        double stamp;
        if (!(t >> stamp) || !t.eof()) {
          throw InputError(path + ": frame '" + frames[i].name +
                           "' is not a timestamp in seconds (poses.match: timestamp)");
        }
        double best = std::numeric_limits<double>::infinity();
        for (const StampedPose& p : tum) {
          const double dt = std::abs(p.timestamp_s - stamp);
          if (dt < best) {
            best = dt;
            poses[i] = p.world_from_cam;
          }
        }
        if (best > c.tum_max_time_difference_s) {
          throw InputError(path + ": no pose within " + FormatNumber(c.tum_max_time_difference_s) +
                           " s of frame '" + frames[i].name + "'");
        }
      }
    }
  } else {
    const std::string path = (dir / c.pose_file).string();
    const PoseList list = ReadPoseList(path);
    of_flange = list.of_flange;
    for (size_t i = 0; i < frames.size(); ++i) {
      auto it = std::find(list.frames.begin(), list.frames.end(), frames[i].name);
      if (it == list.frames.end()) {
        throw InputError(path + ": no pose for frame '" + frames[i].name + "'");
      }
      poses[i] = list.poses[it - list.frames.begin()];
    }
  }
  if (of_flange && !c.has_hand_eye) {
    throw InputError(c.source +
                     ": poses are world_from_flange but no hand_eye.flange_from_cam "
                     "is given");
  }
  for (size_t i = 0; i < frames.size(); ++i) {
    frames[i].world_from_cam = of_flange ? Eigen::Matrix4d(poses[i] * c.flange_from_cam) : poses[i];
  }
  return frames;
}

void CheckPngIntact(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open file");
  std::string data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  static const char kSignature[8] = {'\x89', 'P', 'N', 'G', '\r', '\n', '\x1a', '\n'};
  if (data.size() < 8 || data.compare(0, 8, std::string(kSignature, 8)) != 0) {
    // Not a PNG: leave other formats (JPEG colour images) to the decoder.
    return;
  }
  static uint32_t table[256];
  static const bool init = [] {
    for (uint32_t n = 0; n < 256; ++n) {
      uint32_t c = n;
      for (int k = 0; k < 8; ++k) c = c & 1 ? 0xedb88320u ^ (c >> 1) : c >> 1;
      table[n] = c;
    }
    return true;
  }();
  (void)init;
  auto be32 = [&](size_t at) {
    return (uint32_t(uint8_t(data[at])) << 24) | (uint32_t(uint8_t(data[at + 1])) << 16) |
           (uint32_t(uint8_t(data[at + 2])) << 8) | uint32_t(uint8_t(data[at + 3]));
  };
  size_t at = 8;
  while (true) {
    if (at + 12 > data.size()) {
      throw InputError(path + ": PNG is truncated (" + std::to_string(data.size()) +
                       " bytes, no IEND chunk)");
    }
    const uint32_t len = be32(at);
    if (len > data.size() - at - 12) {
      throw InputError(path + ": PNG is truncated or corrupt (a chunk at byte " +
                       std::to_string(at) + " runs past the end of the file)");
    }
    uint32_t crc = 0xffffffffu;
    for (size_t k = at + 4; k < at + 8 + len; ++k)
      crc = table[(crc ^ uint8_t(data[k])) & 0xff] ^ (crc >> 8);
    if ((crc ^ 0xffffffffu) != be32(at + 8 + len)) {
      throw InputError(path + ": PNG is corrupt (CRC mismatch in chunk '" + data.substr(at + 4, 4) +
                       "' at byte " + std::to_string(at) + ")");
    }
    const bool end = data.compare(at + 4, 4, "IEND") == 0;
    at += 12 + len;
    if (end) return;
  }
}

RgbdImages LoadFrameImages(const CaptureFrame& frame, const CaptureDescription& capture) {
  RgbdImages out;
  // libpng reports damaged files on stderr before OpenCV fails; check them first and say
  // it in our words.
  CheckPngIntact(frame.color_path);
  CheckPngIntact(frame.depth_path);
  out.rgb = ReadPngRgb(frame.color_path);
  const Raster<uint16_t> raw = ReadPng16(frame.depth_path);
  if (raw.width != out.rgb.width || raw.height != out.rgb.height) {
    throw InputError(frame.depth_path + ": depth image is " + std::to_string(raw.width) + "x" +
                     std::to_string(raw.height) + " but the colour image " + frame.color_path +
                     " is " + std::to_string(out.rgb.width) + "x" + std::to_string(out.rgb.height));
  }
  out.intrinsics = frame.intrinsics;
  if (out.intrinsics.width == 0 && out.intrinsics.height == 0) {
    out.intrinsics.width = raw.width;
    out.intrinsics.height = raw.height;
  } else if (out.intrinsics.width != raw.width || out.intrinsics.height != raw.height) {
    throw InputError(frame.depth_path + ": image is " + std::to_string(raw.width) + "x" +
                     std::to_string(raw.height) + " but the intrinsics say " +
                     std::to_string(out.intrinsics.width) + "x" +
                     std::to_string(out.intrinsics.height));
  }
  bool invalid[65536] = {};
  for (int v : capture.invalid_depth_values) invalid[v] = true;
  out.depth_m = Raster<float>(raw.width, raw.height);
  const float scale = static_cast<float>(1.0 / capture.depth_scale);
  for (size_t i = 0; i < raw.data.size(); ++i) {
    const uint16_t d = raw.data[i];
    out.depth_m.data[i] = invalid[d] ? 0.0f : d * scale;
  }
  return out;
}

int FindFrame(const std::vector<CaptureFrame>& frames, const std::string& name) {
  std::string names;
  for (const CaptureFrame& f : frames) names += (names.empty() ? "" : ", ") + f.name;
  for (size_t i = 0; i < frames.size(); ++i) {
    if (frames[i].name == name) return static_cast<int>(i);
  }
  // Match by number: "150" and "000150" both find "frame-000150".
  auto digits = [](const std::string& s) -> long long {
    std::string d;
    for (char ch : s) {
      if (ch >= '0' && ch <= '9') d += ch;
    }
    return d.empty() || d.size() > 18 ? -1 : std::stoll(d);
  };
  const long long want = digits(name);
  int found = -1;
  if (want >= 0) {
    for (size_t i = 0; i < frames.size(); ++i) {
      if (digits(frames[i].name) == want) {
        if (found >= 0) throw InputError("frame '" + name + "' is ambiguous among: " + names);
        found = static_cast<int>(i);
      }
    }
  }
  if (found < 0) throw InputError("no frame named '" + name + "'; frames are: " + names);
  return found;
}

}  // namespace bingrasp
