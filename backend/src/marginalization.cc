#include "cairn/backend/marginalization.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <stdexcept>
#include <string>

#include <ceres/loss_function.h>
#include <ceres/manifold.h>

#include <Eigen/Eigenvalues>

namespace cairn::backend {
namespace {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Pseudo-inverse of a small symmetric PSD matrix.
Eigen::MatrixXd PseudoInverse(const Eigen::MatrixXd& A, double relative_threshold) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(A);
  const Eigen::VectorXd& l = eig.eigenvalues();
  const double max_l = l.size() > 0 ? l.maxCoeff() : 0.0;
  Eigen::VectorXd inv = Eigen::VectorXd::Zero(l.size());
  for (int i = 0; i < l.size(); ++i) {
    if (max_l > 0.0 && l(i) > relative_threshold * max_l) inv(i) = 1.0 / l(i);
  }
  return eig.eigenvectors() * inv.asDiagonal() * eig.eigenvectors().transpose();
}

struct Elimination {
  Eigen::MatrixXd H_ll;
  Eigen::VectorXd b_l;
  std::map<int, Eigen::MatrixXd> H_ld;  // dense block index -> dl x dd
};

}  // namespace

bool LinearizeAndMarginalize(ceres::Problem* problem,
                             const std::vector<ceres::ResidualBlockId>& residual_blocks,
                             const std::vector<double*>& eliminate_first,
                             const std::vector<double*>& marginalize, MarginalizationResult* result,
                             const factors::MarginalizationOptions& options) {
  options.Check();
  const std::set<double*> first(eliminate_first.begin(), eliminate_first.end());
  const std::set<double*> marg(marginalize.begin(), marginalize.end());
  for (double* b : first) {
    if (marg.count(b) > 0) {
      throw std::invalid_argument(
          "LinearizeAndMarginalize: a block is in both eliminate_first and marginalize");
    }
  }
  for (double* b : eliminate_first) {
    if (!problem->HasParameterBlock(b)) {
      throw std::invalid_argument("LinearizeAndMarginalize: unknown eliminate_first block");
    }
  }
  for (double* b : marginalize) {
    if (!problem->HasParameterBlock(b)) {
      throw std::invalid_argument("LinearizeAndMarginalize: unknown marginalize block");
    }
  }

  // Pass 1: the dense blocks (kept first, in order of appearance, then the marginalised ones).
  std::vector<double*> kept, dense_marg;
  std::set<double*> seen;
  std::vector<std::vector<double*>> residual_params(residual_blocks.size());
  for (size_t i = 0; i < residual_blocks.size(); ++i) {
    problem->GetParameterBlocksForResidualBlock(residual_blocks[i], &residual_params[i]);
    int num_first = 0;
    for (double* b : residual_params[i]) {
      if (first.count(b) > 0) ++num_first;
      if (problem->IsParameterBlockConstant(b) || first.count(b) > 0) continue;
      if (seen.insert(b).second) (marg.count(b) > 0 ? dense_marg : kept).push_back(b);
    }
    if (num_first > 1) {
      throw std::invalid_argument(
          "LinearizeAndMarginalize: a residual touches two eliminate_first blocks");
    }
  }
  if (kept.empty()) return false;
  std::vector<double*> dense = kept;
  dense.insert(dense.end(), dense_marg.begin(), dense_marg.end());
  std::map<double*, int> dense_index;
  std::vector<int> offset(dense.size() + 1, 0);
  for (size_t k = 0; k < dense.size(); ++k) {
    dense_index[dense[k]] = static_cast<int>(k);
    offset[k + 1] = offset[k] + problem->ParameterBlockTangentSize(dense[k]);
  }
  const int n = offset.back();
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(n);
  // One per eliminate_first block, eliminated in the caller's order (not by address, so that the
  // rounding of the Schur updates, and the prior, do not change from one process to the next).
  std::map<double*, size_t> first_index;
  for (size_t k = 0; k < eliminate_first.size(); ++k) first_index.emplace(eliminate_first[k], k);
  std::vector<Elimination> eliminations(eliminate_first.size());

  // Pass 2: evaluate and accumulate.
  for (size_t i = 0; i < residual_blocks.size(); ++i) {
    const std::vector<double*>& params = residual_params[i];
    const ceres::CostFunction* cost = problem->GetCostFunctionForResidualBlock(residual_blocks[i]);
    const ceres::LossFunction* loss = problem->GetLossFunctionForResidualBlock(residual_blocks[i]);
    const int m = cost->num_residuals();
    std::vector<RowMatrix> ambient(params.size());
    std::vector<double*> jac_ptrs(params.size());
    for (size_t k = 0; k < params.size(); ++k) {
      ambient[k].resize(m, problem->ParameterBlockSize(params[k]));
      jac_ptrs[k] = ambient[k].data();
    }
    Eigen::VectorXd r(m);
    if (!cost->Evaluate(params.data(), r.data(), jac_ptrs.data()) || !r.allFinite()) {
      throw std::invalid_argument("LinearizeAndMarginalize: residual block " + std::to_string(i) +
                                  " cannot be evaluated");
    }
    double scale = 1.0;
    if (loss != nullptr) {
      double rho[3];
      loss->Evaluate(r.squaredNorm(), rho);
      scale = std::sqrt(std::max(rho[1], 0.0));
    }
    r *= scale;
    // Tangent Jacobians of the non-constant blocks.
    std::vector<std::pair<double*, Eigen::MatrixXd>> J;
    for (size_t k = 0; k < params.size(); ++k) {
      if (problem->IsParameterBlockConstant(params[k])) continue;
      const ceres::Manifold* manifold = problem->GetManifold(params[k]);
      Eigen::MatrixXd Jt;
      if (manifold != nullptr) {
        RowMatrix P(manifold->AmbientSize(), manifold->TangentSize());
        manifold->PlusJacobian(params[k], P.data());
        Jt = ambient[k] * P;
      } else {
        Jt = ambient[k];
      }
      J.emplace_back(params[k], scale * Jt);
    }
    double* landmark = nullptr;
    for (const auto& [block, Jb] : J) {
      if (first.count(block) > 0) landmark = block;
    }
    if (landmark != nullptr) {
      Elimination& e = eliminations[first_index.at(landmark)];
      for (const auto& [block, Jb] : J) {
        if (block != landmark) continue;
        if (e.H_ll.size() == 0) {
          e.H_ll = Eigen::MatrixXd::Zero(Jb.cols(), Jb.cols());
          e.b_l = Eigen::VectorXd::Zero(Jb.cols());
        }
        e.H_ll += Jb.transpose() * Jb;
        e.b_l += Jb.transpose() * r;
        for (const auto& [other, Jo] : J) {
          if (other == landmark) continue;
          const int d = dense_index.at(other);
          auto it = e.H_ld.find(d);
          if (it == e.H_ld.end()) {
            it = e.H_ld.emplace(d, Eigen::MatrixXd::Zero(Jb.cols(), Jo.cols())).first;
          }
          it->second += Jb.transpose() * Jo;
        }
      }
    }
    for (const auto& [bi, Ji] : J) {
      if (bi == landmark) continue;
      const int i0 = offset[dense_index.at(bi)];
      b.segment(i0, Ji.cols()) += Ji.transpose() * r;
      for (const auto& [bj, Jj] : J) {
        if (bj == landmark) continue;
        const int j0 = offset[dense_index.at(bj)];
        H.block(i0, j0, Ji.cols(), Jj.cols()) += Ji.transpose() * Jj;
      }
    }
  }

  // Eliminate the landmarks one by one.
  for (const Elimination& e : eliminations) {
    if (e.H_ll.size() == 0) continue;  // in no residual
    const Eigen::MatrixXd H_inv = PseudoInverse(e.H_ll, options.relative_eigenvalue_threshold);
    for (const auto& [d1, H1] : e.H_ld) {
      const Eigen::MatrixXd A = H1.transpose() * H_inv;  // dd1 x dl
      b.segment(offset[d1], H1.cols()) -= A * e.b_l;
      for (const auto& [d2, H2] : e.H_ld) {
        H.block(offset[d1], offset[d2], H1.cols(), H2.cols()) -= A * H2;
      }
    }
  }
  H = 0.5 * (H + H.transpose()).eval();

  Eigen::MatrixXd H_kept;
  Eigen::VectorXd b_kept;
  const int num_kept = offset[kept.size()];
  if (num_kept == n) {
    H_kept = H;
    b_kept = b;
  } else {
    std::vector<int> marg_indices;
    for (int i = num_kept; i < n; ++i) marg_indices.push_back(i);
    factors::SchurComplement(H, b, marg_indices, &H_kept, &b_kept, options);
  }
  if (H_kept.cwiseAbs().maxCoeff() == 0.0) return false;

  std::vector<factors::MarginalizationBlock> blocks;
  for (double* block : kept) {
    const ceres::Manifold* manifold = problem->GetManifold(block);
    const int ambient = problem->ParameterBlockSize(block);
    if (manifold == nullptr) {
      blocks.push_back(factors::MarginalizationBlock::Euclidean(
          Eigen::Map<const Eigen::VectorXd>(block, ambient)));
    } else if (manifold->AmbientSize() == 7 && manifold->TangentSize() == 6) {
      blocks.push_back(factors::MarginalizationBlock::SE3Pose(factors::SE3d::FromData(block)));
    } else if (manifold->AmbientSize() == 8 && manifold->TangentSize() == 7) {
      blocks.push_back(factors::MarginalizationBlock::Sim3Pose(factors::Sim3d::FromData(block)));
    } else {
      throw std::invalid_argument(
          "LinearizeAndMarginalize: kept block with an unsupported manifold (ambient " +
          std::to_string(manifold->AmbientSize()) + ", tangent " +
          std::to_string(manifold->TangentSize()) + ")");
    }
  }
  result->prior =
      factors::MarginalizationPrior::FromInformation(H_kept, b_kept, std::move(blocks), options);
  result->kept_blocks = kept;
  return true;
}

}  // namespace cairn::backend
