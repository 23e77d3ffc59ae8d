#include "cairn/backend/chordal_initialization.h"

#include <algorithm>
#include <stdexcept>
#include <unordered_map>
#include <utility>

#include <Eigen/LU>
#include <Eigen/SVD>

#include "pose_graph_internal.h"

namespace cairn::backend {
namespace {

using internal::IndexVertices;
using internal::SolveLeastSquares;
using internal::Triplets;

Eigen::Matrix3d ProjectToSO3(const Eigen::Matrix3d& M) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  return svd.matrixU() * D * svd.matrixV().transpose();
}

}  // namespace

IsotropicWeights SeSyncWeights(const PoseGraphEdge& edge) {
  const Eigen::Matrix3d info_t = edge.information.topLeftCorner<3, 3>();
  const Eigen::Matrix3d info_q = 4.0 * edge.information.bottomRightCorner<3, 3>();
  return {3.0 / info_t.inverse().trace(), 3.0 / (2.0 * info_q.inverse().trace())};
}

std::map<int, factors::SE3d> ChordalInitialization(const PoseGraph& graph,
                                                   const ChordalInitializationOptions& options) {
  const std::vector<int> ids = graph.VertexIds();
  const int anchor = internal::ChordalAnchor(ids, graph.edges, options.anchor_id);
  const std::unordered_map<int, int> index = IndexVertices(ids, anchor);
  const int n = static_cast<int>(ids.size()) - 1;
  const int m = static_cast<int>(graph.edges.size());
  std::map<int, factors::SE3d> poses;
  if (n == 0) return {{anchor, factors::SE3d()}};

  // 1. Rotations: for each edge, sqrt(kappa) (x_j - R_ij^T x_i) = 0, three right-hand sides
  // (one per row of R), anchor rows e_k moved to the right.
  Triplets a;
  Eigen::MatrixXd b = Eigen::MatrixXd::Zero(3 * m, 3);
  for (int k = 0; k < m; ++k) {
    const PoseGraphEdge& e = graph.edges[k];
    const double w = std::sqrt(SeSyncWeights(e).kappa);
    const Eigen::Matrix3d Rt = e.from_T_to.rotation().Matrix().transpose();
    const int i = index.at(e.from);
    const int j = index.at(e.to);
    for (int r = 0; r < 3; ++r) {
      if (j >= 0) {
        a.emplace_back(3 * k + r, 3 * j + r, w);
      } else {
        b(3 * k + r, r) -= w;
      }
      for (int c = 0; c < 3; ++c) {
        if (i >= 0) {
          a.emplace_back(3 * k + r, 3 * i + c, -w * Rt(r, c));
        } else {
          b(3 * k + r, c) += w * Rt(r, c);
        }
      }
    }
  }
  const Eigen::MatrixXd rows = SolveLeastSquares(3 * m, 3 * n, a, b);
  std::unordered_map<int, Eigen::Matrix3d> rotations;
  for (int id : ids) {
    const int i = index.at(id);
    if (i < 0) {
      rotations[id] = Eigen::Matrix3d::Identity();
      continue;
    }
    // Column k of `rows` holds row k of R: R(k, :) = rows.block(3 i, k, 3, 1)^T.
    rotations[id] = ProjectToSO3(rows.block<3, 3>(3 * i, 0).transpose());
  }

  // 2. Translations: sqrt(tau) (t_j - t_i) = sqrt(tau) R_i t_ij.
  a.clear();
  Eigen::VectorXd bt = Eigen::VectorXd::Zero(3 * m);
  for (int k = 0; k < m; ++k) {
    const PoseGraphEdge& e = graph.edges[k];
    const double w = std::sqrt(SeSyncWeights(e).tau);
    const int i = index.at(e.from);
    const int j = index.at(e.to);
    bt.segment<3>(3 * k) = w * rotations[e.from] * e.from_T_to.translation();
    for (int r = 0; r < 3; ++r) {
      if (j >= 0) a.emplace_back(3 * k + r, 3 * j + r, w);
      if (i >= 0) a.emplace_back(3 * k + r, 3 * i + r, -w);
    }
  }
  const Eigen::VectorXd t = SolveLeastSquares(3 * m, 3 * n, a, bt);
  for (int id : ids) {
    const int i = index.at(id);
    const Eigen::Vector3d ti =
        i < 0 ? Eigen::Vector3d::Zero() : Eigen::Vector3d(t.segment<3>(3 * i));
    poses.emplace(id, factors::SE3d(factors::SO3d::FromMatrix(rotations[id]), ti));
  }
  return poses;
}

double SeSyncObjective(const PoseGraph& graph, const std::map<int, factors::SE3d>& poses) {
  double f = 0.0;
  for (const PoseGraphEdge& e : graph.edges) {
    const auto [pi, pj] = internal::EdgePoses(poses, e, "SeSyncObjective");
    const IsotropicWeights w = SeSyncWeights(e);
    const Eigen::Matrix3d Ri = pi->rotation().Matrix();
    const Eigen::Matrix3d Rj = pj->rotation().Matrix();
    const Eigen::Matrix3d Rij = e.from_T_to.rotation().Matrix();
    f += w.kappa * (Rj - Ri * Rij).squaredNorm();
    f += w.tau *
         (pj->translation() - pi->translation() - Ri * e.from_T_to.translation()).squaredNorm();
  }
  return f;
}

}  // namespace cairn::backend
