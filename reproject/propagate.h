// Spreading a hand label from the labelled frame to another frame by backward warping through
// measured depth (P_in_labelled = labelled_from_target * P_in_target), with a depth test.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>

#include "formats/camera.h"
#include "formats/scene.h"
#include "reproject/hand_label.h"

namespace bingrasp {

class ConfigMap;
class ConfigWriter;
class OptionTable;

struct PropagationOptions {
  // Depth agreement tolerance tau(z) = a z^2 + b z + c (z in metres), at least tau_min_m;
  // the default is EasyLabel's Kinect-class sensor model.
  double tau_a_per_m = 0.0055;  // 1/m
  double tau_b = 0.0005;        // dimensionless
  double tau_c_m = 0.003;       // m
  double tau_min_m = 0.005;     // m
  // Target pixels without depth: false = ignore (255); true = fill by forward splatting the
  // labelled frame's points with a z-buffer.
  bool splat_missing_depth = false;
  // Labelled pixels the warp may choose from: the nearest of the 2x2 pixels around the
  // projected position whose depth agrees (true), or only the nearest pixel (false).
  bool search_2x2 = true;
  // A labelled pixel whose surface normal (from its depth neighbours) differs from the target
  // pixel's by more than this is another surface (e.g. a box top seen where the target sees
  // its side, within tau of the edge): rejected as occluded. 0 = no normal test.
  double max_normal_angle_deg = 60.0;
  // Normals come from depth neighbours this many pixels away; 0 = auto: the step spans about
  // tau of surface (1..8 px), so sensor noise within tau tilts a normal by < ~30 deg. Use 1
  // for exact (rendered) depth, where it keeps creases sharp.
  int normal_step_px = 0;

  double Tau(double z_m) const;
  void Declare(OptionTable* table);  // the one declaration of every key (propagate.cpp)
  static PropagationOptions FromConfig(const ConfigMap& config);  // strict
  void Write(ConfigWriter* writer) const;
  void Check() const;  // throws InputError
};

// One RGB-D frame as the warp sees it.
struct DepthView {
  CameraIntrinsics intrinsics;
  const Raster<float>* depth_m = nullptr;  // metres, 0 = no depth
};

// Why a target pixel got 255 (or its label).
enum class PixelFate : uint8_t {
  kLabelled = 0,     // depth agreed: label copied
  kSplatted = 1,     // no target depth; filled from the labelled frame's splat
  kNoDepth = 2,      // no target depth (or, for the depth test, none in the labelled frame)
  kOutsideView = 3,  // projects outside the labelled image or behind its camera
  kOccluded = 4,     // the labelled frame sees another surface there (depth disagrees)
};

struct PropagationStats {
  int64_t pixels = 0;
  int64_t labelled = 0;           // kLabelled
  int64_t splatted = 0;           // kSplatted
  int64_t no_depth = 0;           // target has no depth
  int64_t no_labelled_depth = 0;  // projects onto labelled pixels without depth
  int64_t outside_view = 0;
  int64_t occluded = 0;
  // Depth test: compared = target pixels with depth whose point projects inside the labelled
  // image onto labelled pixels with depth (the co-visible pixels); agreed = of those, the
  // labelled depth of one of the candidate pixels is within tau (no normal test). The pixels
  // that also pass the normal test are `labelled`.
  int64_t compared = 0;
  int64_t agreed = 0;
  // Coverage: labelled pixels with depth (labelled_surface), and those whose point the target
  // sees (inside its image, its depth within tau there).
  int64_t labelled_surface = 0;
  int64_t covered = 0;
  double median_abs_residual_m = 0.0;  // |z in labelled frame - labelled depth|, compared pixels
};

struct PropagationResult {
  LabelSet labels;       // target-frame maps (same set of maps as the hand label)
  Raster<uint8_t> fate;  // PixelFate per target pixel
  PropagationStats stats;
};

// Warps `labels` (of `labelled`) into `target`. `labelled_from_target` maps target-camera
// points to labelled-camera points (inverse(world_from_labelled) * world_from_target).
// Class values are copied from one labelled pixel (never interpolated). Angle bits are
// carried as 3D closing directions in the labelled surface's plane into the target camera
// and re-binned.
PropagationResult PropagateLabels(const DepthView& labelled, const LabelSet& labels,
                                  const DepthView& target,
                                  const Eigen::Matrix4d& labelled_from_target,
                                  const PropagationOptions& options);

// Only the depth test of PropagateLabels (its stats' compared and agreed, no normal test, no
// splatting), without labels, fates, coverage or residuals: what deciding between two poses
// needs, at a fraction of the cost.
struct DepthAgreementCounts {
  int64_t compared = 0;
  int64_t agreed = 0;
  double share() const { return compared > 0 ? double(agreed) / double(compared) : 0.0; }
};
DepthAgreementCounts CountDepthAgreement(const DepthView& labelled, const DepthView& target,
                                         const Eigen::Matrix4d& labelled_from_target,
                                         const PropagationOptions& options);

// Maps an angle bitmask at labelled pixel (u, v) (3D point p_in_labelled, surface normal
// n_in_labelled, zero if unknown) to the target frame's bins.
uint16_t RotateAngleBits(uint16_t bits, const CameraIntrinsics& labelled, double u, double v,
                         const Eigen::Vector3d& p_in_labelled, const Eigen::Vector3d& n_in_labelled,
                         const CameraIntrinsics& target,
                         const Eigen::Matrix4d& target_from_labelled);

// Undistorted normalised ray (x/z, y/z) of every pixel, row-major (K^-1 [u v 1] when there
// is no distortion).
std::vector<Eigen::Vector2f> PixelRays(const CameraIntrinsics& intrinsics);
// The same, shared: a per-thread cache of the last two cameras' tables.
std::shared_ptr<const std::vector<Eigen::Vector2f>> SharedPixelRays(
    const CameraIntrinsics& intrinsics);
// Pixel of a camera-frame point with the intrinsics' distortion applied (z > 0).
Eigen::Vector2d ProjectDistorted(const CameraIntrinsics& intrinsics, const Eigen::Vector3d& p);

Eigen::Matrix4d InverseRigid(const Eigen::Matrix4d& m);

}  // namespace bingrasp
