#include "reproject/pose_graph.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <cmath>

#include "reproject/propagate.h"

namespace bingrasp {

namespace {

using Vec6 = Eigen::Matrix<double, 6, 1>;

Eigen::Matrix4d Exp(const Vec6& xi) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  const double a = xi.head<3>().norm();
  if (a > 1e-15)
    m.topLeftCorner<3, 3>() = Eigen::AngleAxisd(a, xi.head<3>() / a).toRotationMatrix();
  m.topRightCorner<3, 1>() = xi.tail<3>();
  return m;
}

double Cost(const std::vector<Eigen::Matrix4d>& poses, const std::vector<PoseEdge>& edges) {
  double c = 0;
  for (const PoseEdge& e : edges) {
    const Vec6 r = PoseEdgeError(poses[e.i], poses[e.j], e.i_from_j);
    c += r.dot(e.information * r);
  }
  return c;
}

}  // namespace

Eigen::Matrix<double, 6, 1> PoseEdgeError(const Eigen::Matrix4d& world_from_i,
                                          const Eigen::Matrix4d& world_from_j,
                                          const Eigen::Matrix4d& i_from_j) {
  const Eigen::Matrix4d m = InverseRigid(world_from_i) * world_from_j * InverseRigid(i_from_j);
  const Eigen::AngleAxisd aa(Eigen::Matrix3d(m.topLeftCorner<3, 3>()));
  Vec6 e;
  e.head<3>() = aa.angle() * aa.axis();
  e.tail<3>() = m.topRightCorner<3, 1>();
  return e;
}

PoseGraphResult SolvePoseGraph(const std::vector<Eigen::Matrix4d>& initial,
                               const std::vector<PoseEdge>& edges, int anchor, int max_iterations) {
  PoseGraphResult res;
  res.world_from_node = initial;
  std::vector<Eigen::Matrix4d>& poses = res.world_from_node;
  const int n = static_cast<int>(poses.size());
  // Unknown k of node i: its pose is world_from_i * Exp(xi) (a right perturbation in the
  // node's own frame); the anchor has none.
  std::vector<int> slot(n, -1);
  int unknowns = 0;
  for (int i = 0; i < n; ++i) {
    if (i != anchor) slot[i] = unknowns++;
  }
  res.initial_cost = res.final_cost = Cost(poses, edges);
  if (unknowns == 0 || edges.empty()) return res;
  const double h = 1e-7;
  double lambda = 1e-6;
  for (int it = 0; it < max_iterations; ++it) {
    Eigen::MatrixXd a = Eigen::MatrixXd::Zero(6 * unknowns, 6 * unknowns);
    Eigen::VectorXd b = Eigen::VectorXd::Zero(6 * unknowns);
    for (const PoseEdge& e : edges) {
      const Vec6 r = PoseEdgeError(poses[e.i], poses[e.j], e.i_from_j);
      Eigen::Matrix<double, 6, 12> jac = Eigen::Matrix<double, 6, 12>::Zero();
      // Numerical Jacobians (cheap: a graph has tens of nodes).
      for (int k = 0; k < 6; ++k) {
        Vec6 d = Vec6::Zero();
        d[k] = h;
        if (slot[e.i] >= 0)
          jac.col(k) = (PoseEdgeError(poses[e.i] * Exp(d), poses[e.j], e.i_from_j) - r) / h;
        if (slot[e.j] >= 0)
          jac.col(6 + k) = (PoseEdgeError(poses[e.i], poses[e.j] * Exp(d), e.i_from_j) - r) / h;
      }
      const int nodes[2] = {e.i, e.j};
      for (int x = 0; x < 2; ++x) {
        if (slot[nodes[x]] < 0) continue;
        const auto jx = jac.middleCols<6>(6 * x);
        b.segment<6>(6 * slot[nodes[x]]) += jx.transpose() * e.information * r;
        for (int y = 0; y < 2; ++y) {
          if (slot[nodes[y]] < 0) continue;
          const auto jy = jac.middleCols<6>(6 * y);
          a.block<6, 6>(6 * slot[nodes[x]], 6 * slot[nodes[y]]) +=
              jx.transpose() * e.information * jy;
        }
      }
    }
    // Levenberg-Marquardt step; a step that raises the cost is retried with more damping.
    bool improved = false;
    for (int tries = 0; tries < 10 && !improved; ++tries) {
      Eigen::MatrixXd damped = a;
      damped.diagonal() += lambda * a.diagonal().cwiseMax(1e-9);
      const Eigen::VectorXd step = damped.ldlt().solve(-b);
      if (!step.allFinite()) break;
      std::vector<Eigen::Matrix4d> trial = poses;
      for (int i = 0; i < n; ++i) {
        if (slot[i] >= 0) trial[i] = poses[i] * Exp(step.segment<6>(6 * slot[i]));
      }
      const double c = Cost(trial, edges);
      if (c <= res.final_cost) {
        const bool small = step.cwiseAbs().maxCoeff() < 1e-9;
        poses = std::move(trial);
        res.final_cost = c;
        lambda = std::max(1e-9, lambda / 10);
        improved = true;
        if (small) {
          res.iterations = it + 1;
          return res;
        }
      } else {
        lambda *= 10;
      }
    }
    res.iterations = it + 1;
    if (!improved) break;
  }
  return res;
}

}  // namespace bingrasp
