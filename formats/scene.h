// The scene record: what one HDF5 scene file holds (DESIGN.md "HDF5 scene file").
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "formats/camera.h"
#include "formats/image.h"
#include "formats/labels.h"

namespace bingrasp {

constexpr int kFormatVersion = 1;

struct SceneObject {
  std::string name;
  std::string mesh_path;    // relative to the manifest's folder
  std::string mesh_sha256;  // hex
  MaterialClass material = MaterialClass::kOther;
  double mass_kg = 0.0;
  double scale = 1.0;  // mesh-file coordinates x scale = metres in the object frame
  Eigen::Matrix4d world_from_object = Eigen::Matrix4d::Identity();
  // Measured on the render meshes after settling (/objects/penetration_m, float_m; NaN if
  // the file predates them): deepest point inside another object, the floor or a wall, and
  // the distance to the nearest other surface (0 = touching), capped at 20 mm.
  double penetration_m = 0.0;
  double float_m = 0.0;
};

struct BinRecord {
  Eigen::Vector3d inner_size_m{0.4, 0.3, 0.25};  // x, y, wall height
  double wall_thickness_m = 0.01;
  Eigen::Matrix4d world_from_bin = Eigen::Matrix4d::Identity();  // origin: inner floor centre
};

// Physics outcome, stored as attributes of /objects.
struct PhysicsRecord {
  bool settled = false;
  double simulated_time_s = 0.0;
  // Measured on the render meshes (not Bullet's proxies): the deepest point of an object
  // inside another object, the floor or a wall, and the largest distance of an object from
  // everything else (floating), after the render-mesh rest (gen/mesh_contact.h) if it is on;
  // `settled` requires both within physics.settle_mesh_tolerance_m when that is > 0.
  double max_penetration_m = 0.0;
  double max_float_m = 0.0;
  int removed_objects = 0;  // ended outside the bin or on a wall top
  int spawned_objects = 0;
};

struct ViewRecord {
  CameraIntrinsics intrinsics;  // K, distortion, size
  Eigen::Matrix4d world_from_cam = Eigen::Matrix4d::Identity();
  Raster<uint8_t> rgb;        // H x W x 3 sRGB
  Raster<float> depth;        // metres, sensor-faulted; 0 invalid
  Raster<float> depth_gt;     // metres, exact z-depth; 0 where nothing was hit
  Raster<uint16_t> instance;  // 0 none, else instance_id = object row + 1
  Raster<float> normals;      // H x W x 3 camera frame, unit; stored as float16
  Raster<uint8_t> material;   // material class, 255 none
  std::map<std::string, Raster<uint8_t>> labels_u8;  // labels/<name>: suction, finger, region, ...
  std::map<std::string, Raster<uint16_t>> labels_u16;  // labels/<name>: finger_angles
  std::map<std::string, Raster<float>> scores;         // scores/<name>, stored as float16
  // Text attributes of labels/: what made the labels (kLabelAttrNames).
  std::map<std::string, std::string> labels_attrs;
};

// labels/ attributes: the annotate options and the whole gripper (resolved YAML) that made
// the labels, and the sha256 of that gripper text.
inline constexpr const char* kLabelAttrNames[] = {"annotate", "gripper", "gripper_sha256"};

struct SceneRecord {
  int format_version = kFormatVersion;
  std::string generator_version;
  std::string git_sha;
  uint64_t seed = 0;
  int64_t scene_index = 0;
  std::string config_yaml;      // the full resolved config
  std::string manifest_path;    // file name of the object manifest (no folder: scenes stay pure)
  std::string manifest_sha256;  // of the manifest file's bytes, "" in files made before it
  std::vector<SceneObject> objects;
  BinRecord bin;
  PhysicsRecord physics;
  std::vector<ViewRecord> views;
};

const char* BingraspVersion();  // e.g. "0.1.0"
const char* BingraspGitSha();   // commit the binaries were built from

}  // namespace bingrasp
