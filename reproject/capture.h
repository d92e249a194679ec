// Real RGB-D captures: frames, intrinsics and camera poses in the formats robots and datasets
// write, converted at the edge to world_from_cam (DESIGN.md conventions). The direction of a
// pose and the order of a quaternion are fixed by the named format, never guessed.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "formats/camera.h"
#include "formats/scene.h"

namespace bingrasp {

// ---- Pose files ----------------------------------------------------------------------------

// A 4x4 text matrix (16 numbers, row-major, whitespace-separated), as 7-Scenes and
// tsdf-fusion store camera-to-world = world_from_cam, metres. Throws InputError naming the
// file if it does not hold 16 numbers, the last row is not 0 0 0 1 or the rotation part is
// not a rotation (|R^T R - I| > 1e-3).
Eigen::Matrix4d ReadMatrix4x4File(const std::string& path);
void WriteMatrix4x4File(const std::string& path, const Eigen::Matrix4d& m);

// One row of a TUM trajectory: `t tx ty tz qx qy qz qw` (seconds, metres, unit quaternion in
// x y z w order); TUM stores world_from_cam.
struct StampedPose {
  double timestamp_s = 0.0;
  Eigen::Matrix4d world_from_cam = Eigen::Matrix4d::Identity();
};
// Lines starting with '#' and blank lines are skipped. Quaternions must have norm 1 +- 1e-3.
std::vector<StampedPose> ReadTumFile(const std::string& path);
void WriteTumFile(const std::string& path, const std::vector<StampedPose>& poses);

// A named list of poses in JSON (.json) or YAML (.yaml/.yml):
//   direction: world_from_cam    # or cam_from_world, world_from_flange, flange_from_world
//   quaternion_order: xyzw       # or wxyz; required when any pose uses `quaternion`
//   poses:
//     - {frame: frame-000150, matrix: [16 numbers, row-major]}
//     - {frame: frame-000151, translation_m: [x, y, z], quaternion: [qx, qy, qz, qw]}
// Returned poses are world_from_cam, or world_from_flange for the flange directions
// (`of_flange` says which).
struct PoseList {
  bool of_flange = false;
  std::vector<std::string> frames;
  std::vector<Eigen::Matrix4d> poses;  // world_from_cam or world_from_flange
};
PoseList ReadPoseList(const std::string& path);
// Writes matrix form with direction world_from_cam (or world_from_flange); JSON if the path
// ends in .json, YAML otherwise.
void WritePoseList(const std::string& path, const PoseList& list);

// Quaternion (unit, any sign) + translation -> pose; throws InputError with `where` if the
// norm is off by more than 1e-3.
Eigen::Matrix4d PoseFromQuaternion(const Eigen::Vector3d& translation_m, double qx, double qy,
                                   double qz, double qw, const std::string& where);

// ---- Intrinsics files ----------------------------------------------------------------------

// 7-Scenes camera-intrinsics.txt: a 3x3 K, no size (given) and no distortion.
CameraIntrinsics ReadSevenScenesIntrinsics(const std::string& path, int width, int height);
// ROS camera_calibration_parsers YAML (image_width, image_height, camera_matrix.data,
// distortion_model plumb_bob, distortion_coefficients.data) or a CameraInfo message dump
// (width, height, K, D, distortion_model).
CameraIntrinsics ReadRosCameraInfo(const std::string& path);
// OpenCV FileStorage YAML/XML (cv::FileStorage): camera_matrix | K | cameraMatrix, and
// optionally distortion_coefficients | dist_coeffs | distCoeffs | D, image_width | width,
// image_height | height (else `width`/`height` given, or 0 = unknown -> error).
CameraIntrinsics ReadOpenCvIntrinsics(const std::string& path, int width = 0, int height = 0);

// ---- Capture folders -----------------------------------------------------------------------

// What a capture folder holds; read from DIR/capture.yaml, or recognised without one for the
// 7-Scenes layout (frame-XXXXXX.color.png / .depth.png / .pose.txt + camera-intrinsics.txt).
// See docs in reproject/README.md for every key.
struct CaptureDescription {
  std::string dir;
  std::string source;           // "capture.yaml" path, or "7-Scenes layout (no capture.yaml)"
  double depth_scale = 1000.0;  // stored depth units per metre (1000 = mm, 4000 = L515)
  std::vector<int> invalid_depth_values{0};        // stored values meaning "no depth"
  std::string color_pattern = "{name}.color.png";  // {name} = frame name
  std::string depth_pattern = "{name}.depth.png";
  std::vector<std::string> frames;  // names; default: every colour file matching the pattern
  std::string intrinsics_format = "7scenes_txt";  // 7scenes_txt | ros_camera_info | opencv_yaml
  std::string intrinsics_file = "camera-intrinsics.txt";  // one file for every frame, or
  std::string intrinsics_pattern;                         // one per frame ({name})
  std::string pose_format = "matrix_per_frame";           // matrix_per_frame | tum | list
  std::string pose_file;                                  // tum, list
  std::string pose_pattern = "{name}.pose.txt";           // matrix_per_frame
  bool poses_of_flange = false;                           // matrix/tum: poses are world_from_flange
  std::string tum_match = "timestamp";      // timestamp (frame name = seconds) | order
  double tum_max_time_difference_s = 0.02;  // timestamp matching tolerance, seconds
  bool has_hand_eye = false;
  Eigen::Matrix4d flange_from_cam = Eigen::Matrix4d::Identity();  // hand-eye, metres
};

// Reads DIR/capture.yaml (strict: unknown keys are errors) or recognises the 7-Scenes
// layout. Throws InputError naming the folder/file when neither applies.
CaptureDescription DescribeCapture(const std::string& dir);

struct CaptureFrame {
  std::string name;
  std::string color_path;
  std::string depth_path;
  CameraIntrinsics intrinsics;  // width/height checked against the images when loaded
  Eigen::Matrix4d world_from_cam = Eigen::Matrix4d::Identity();
};

// Resolves every frame's files, intrinsics and world_from_cam (flange poses composed with the
// hand-eye transform). Throws InputError naming the file for a frame without depth or pose.
std::vector<CaptureFrame> ListCaptureFrames(const CaptureDescription& capture);

struct RgbdImages {
  CameraIntrinsics intrinsics;  // the frame's, with the image size filled in
  Raster<uint8_t> rgb;          // H x W x 3
  Raster<float> depth_m;        // metres, 0 = no depth
};
// Loads colour + depth (metres; invalid stored values -> 0). Intrinsics of size 0 x 0 (7-Scenes
// txt) take the images' size. Throws InputError naming the file when the sizes of colour,
// depth and intrinsics differ.
RgbdImages LoadFrameImages(const CaptureFrame& frame, const CaptureDescription& capture);

// Checks a PNG file's structure (signature, chunk lengths, CRCs, IEND) so a truncated or
// damaged file is refused with InputError naming it, before a decoder prints its own noise.
// Files that are not PNGs pass (the decoder judges them).
void CheckPngIntact(const std::string& path);

// Finds a frame by exact name, or by the digits of its name ("150" matches "frame-000150").
// Throws InputError listing the names when none or several match.
int FindFrame(const std::vector<CaptureFrame>& frames, const std::string& name);

}  // namespace bingrasp
