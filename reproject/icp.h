// Pose refinement: point-to-plane ICP of one frame's depth against another's (PCL inside).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "reproject/propagate.h"

namespace bingrasp {

struct IcpOptions {
  // Voxel sizes of the coarse-to-fine levels, metres (largest first).
  std::vector<double> voxel_sizes_m{0.02, 0.01, 0.005};
  int max_iterations = 15;             // per level
  double correspondence_factor = 2.0;  // max correspondence distance = factor x voxel size
  double max_correction_m = 0.010;     // larger corrections are rejected (given pose kept)
  double max_correction_deg = 2.0;     // idem, rotation
  int min_points = 200;                // fewer points on a level: ICP is not attempted
  double max_depth_m = 0.0;            // points farther are dropped; 0 = keep all

  void Declare(OptionTable* table);  // the one declaration of every key (icp.cpp)
  static IcpOptions FromConfig(const ConfigMap& config);  // strict
  void Write(ConfigWriter* writer) const;
  void Check() const;  // throws InputError
};

struct IcpResult {
  bool attempted = false;
  bool converged = false;
  bool accepted = false;                                               // refined pose used
  Eigen::Matrix4d labelled_from_target = Eigen::Matrix4d::Identity();  // refined, or given
  // The correction target_cam_given_from_target_cam_refined: how far the target camera moved.
  double correction_m = 0.0;
  double correction_deg = 0.0;
  double rms_m = 0.0;   // point-to-point RMS of the last level's correspondences
  int points = 0;       // target points on the finest level
  std::string message;  // why rejected / not attempted
};

// Refines labelled_from_target by aligning the target frame's cloud to the labelled frame's
// (point-to-plane, normals from the depth grid), starting from `initial`.
IcpResult RefinePose(const DepthView& labelled, const DepthView& target,
                     const Eigen::Matrix4d& initial_labelled_from_target,
                     const IcpOptions& options);

}  // namespace bingrasp
