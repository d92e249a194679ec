// Whole-capture pose refinement: one pose graph over relative-pose measurements (ICP between
// neighbouring frames and to the labelled frames, plus the given poses as a weak prior),
// solved by Gauss-Newton on SE(3) so drift along a capture is spread out, not accumulated.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace bingrasp {

struct PoseEdge {
  int i = 0, j = 0;  // nodes; the measurement is i_from_j
  Eigen::Matrix4d i_from_j = Eigen::Matrix4d::Identity();
  // Information of the error e = Log(T_i^-1 T_j Z^-1) (rotation vector, translation; the
  // left perturbation in frame i), 6x6.
  Eigen::Matrix<double, 6, 6> information = Eigen::Matrix<double, 6, 6>::Identity();
};

struct PoseGraphResult {
  std::vector<Eigen::Matrix4d> world_from_node;
  int iterations = 0;
  double initial_cost = 0, final_cost = 0;  // sum of e^T Lambda e
};

// Minimises sum over edges of e^T Lambda e with node `anchor` fixed at its initial pose.
PoseGraphResult SolvePoseGraph(const std::vector<Eigen::Matrix4d>& initial_world_from_node,
                               const std::vector<PoseEdge>& edges, int anchor,
                               int max_iterations = 20);

// Error of one edge (rotation vector, translation) for the given world poses.
Eigen::Matrix<double, 6, 1> PoseEdgeError(const Eigen::Matrix4d& world_from_i,
                                          const Eigen::Matrix4d& world_from_j,
                                          const Eigen::Matrix4d& i_from_j);

}  // namespace bingrasp
