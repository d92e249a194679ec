// Pose refinement: point-to-plane ICP of one frame's depth against another's (PCL inside).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "reproject/propagate.h"

namespace bingrasp {

struct IcpOptions {
  // Voxel sizes of the coarse-to-fine levels, metres (largest first). Every valid pixel is
  // back-projected and averaged per voxel (the centroids of PCL's VoxelGrid), so depth with
  // missing rows or columns keeps all the points it has.
  std::vector<double> voxel_sizes_m{0.02, 0.01, 0.005};
  int max_iterations = 20;             // per level
  double correspondence_factor = 2.0;  // max correspondence distance = factor x voxel size
  // Normals: PCA of the finest level's points within max(normal_radius_m, voxel) (PCL
  // NormalEstimation), oriented towards the camera.
  double normal_radius_m = 0.015;
  // Statistical outlier removal on the finest level (PCL StatisticalOutlierRemoval): a point
  // whose mean distance to its outlier_neighbours nearest points exceeds the cloud's mean by
  // more than outlier_std_ratio standard deviations is dropped; 0 = off.
  int outlier_neighbours = 8;
  double outlier_std_ratio = 2.0;
  // A level with more points than this is re-voxelised coarser (voxel x sqrt(n / max_points),
  // surfaces being 2D) so the cost stays bounded on close or large scenes.
  int max_points = 20000;
  // Target points per Gauss-Newton iteration at most (an even stride through the level).
  int max_iteration_points = 5000;
  double max_correction_m = 0.010;  // larger corrections are rejected (given pose kept)
  double max_correction_deg = 2.0;  // idem, rotation
  int min_points = 200;             // fewer points on a level: ICP is not attempted
  double max_depth_m = 0.0;         // points farther are dropped; 0 = keep all
  // Not a config key: neighbour searches scan all 27 grid cells around a query instead of
  // only those nearer than the search radius (the same results, slower; the reference of
  // tests and of bingrasp-bench-reproject).
  bool exhaustive_search = false;

  void Declare(OptionTable* table);  // the one declaration of every key (icp.cpp)
  static IcpOptions FromConfig(const ConfigMap& config);  // strict
  void Write(ConfigWriter* writer) const;
  void Check() const;  // throws InputError
};

// One frame's depth prepared for ICP: every level's points, normals and search tree. Built
// once per frame and shared (read-only, thread-safe) by every registration that uses it.
class IcpCloud {
 public:
  IcpCloud(const DepthView& view, const IcpOptions& options);
  ~IcpCloud();
  IcpCloud(IcpCloud&&) noexcept;
  IcpCloud& operator=(IcpCloud&&) noexcept;
  size_t levels() const;
  int points(size_t level) const;  // points with a normal on that level
  int valid_pixels() const;        // pixels with depth that went into the cloud
  // Thread CPU ms the construction spent (for benchmarks): voxel centroids of the pixels,
  // outlier removal, every level's normals and search grid.
  struct BuildTimes {
    double voxel_ms = 0, outlier_ms = 0, normal_ms = 0;
  };
  BuildTimes build_times() const;
  double voxel_m(size_t level) const;  // after any coarsening for max_points
  // Points and normals of a level (camera frame), e.g. to run another ICP on the same clouds.
  void LevelPoints(size_t level, std::vector<Eigen::Vector3f>* points,
                   std::vector<Eigen::Vector3f>* normals) const;

  struct Impl;
  const Impl& impl() const { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

struct IcpResult {
  bool attempted = false;
  bool converged = false;
  bool accepted = false;  // within the bounds (the caller may still refuse it, see reproject)
  Eigen::Matrix4d labelled_from_target = Eigen::Matrix4d::Identity();  // refined, or given
  Eigen::Matrix4d refined = Eigen::Matrix4d::Identity();               // what ICP found
  // The correction target_cam_given_from_target_cam_refined: how far the target camera moved.
  double correction_m = 0.0;
  double correction_deg = 0.0;
  // Finest level, at the refined pose: correspondences = target points whose nearest labelled
  // point lies within the level's max correspondence distance with normals within 60 deg;
  // rms_m = RMS of their point-to-plane residuals n_l . (T p_t - p_l), metres (computed here,
  // as Open3D's inlier_rmse for point-to-plane; not PCL's fitness score).
  double rms_m = 0.0;
  int points = 0;             // target points on the finest level
  int points_used = 0;        // of those, used per iteration (max_iteration_points)
  double finest_voxel_m = 0;  // voxel of the finest level actually used
  int labelled_points = 0;    // labelled points on the finest level
  int correspondences = 0;    // inliers on the finest level
  double inlier_share = 0.0;  // correspondences / points
  // Gauss-Newton information J^T J of the final point-to-plane problem, in the twist
  // (rotation, translation) of the left-multiplied correction; weights pose-graph edges.
  Eigen::Matrix<double, 6, 6> information = Eigen::Matrix<double, 6, 6>::Zero();
  std::string message;  // why rejected / not attempted
};

// Refines labelled_from_target by aligning the target frame's cloud to the labelled frame's
// (point-to-plane Gauss-Newton with Cauchy weights, coarse to fine), starting from `initial`.
// Corrections beyond the bounds are reported with accepted = false and the given pose kept.
IcpResult RefinePose(const IcpCloud& labelled, const IcpCloud& target,
                     const Eigen::Matrix4d& initial_labelled_from_target,
                     const IcpOptions& options);
IcpResult RefinePose(const DepthView& labelled, const DepthView& target,
                     const Eigen::Matrix4d& initial_labelled_from_target,
                     const IcpOptions& options);

// Rotation angle of a rigid transform, degrees.
double RotationDeg(const Eigen::Matrix4d& m);

}  // namespace bingrasp
