#include "cairn/backend/marginalization.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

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

// The linearised system of LinearizeAndMarginalize: the dense blocks (kept, then marginalised),
// H and b over them, and one Elimination per eliminate_first block.
class LinearSystem {
 public:
  LinearSystem(ceres::Problem* problem, const std::vector<ceres::ResidualBlockId>& residual_blocks,
               const std::vector<double*>& eliminate_first, const std::vector<double*>& marginalize)
      : problem_(problem),
        residual_blocks_(residual_blocks),
        first_(eliminate_first.begin(), eliminate_first.end()),
        marg_(marginalize.begin(), marginalize.end()) {
    // One per eliminate_first block, eliminated in the caller's order (not by address, so that
    // the rounding of the Schur updates, and the prior, do not change from one process to the
    // next).
    for (size_t k = 0; k < eliminate_first.size(); ++k) {
      first_index_.emplace(eliminate_first[k], k);
    }
    eliminations_.resize(eliminate_first.size());
  }

  // Throws std::invalid_argument for overlapping or unknown blocks.
  void Validate(const std::vector<double*>& eliminate_first,
                const std::vector<double*>& marginalize) const {
    for (double* b : first_) {
      if (marg_.count(b) > 0) {
        throw std::invalid_argument(
            "LinearizeAndMarginalize: a block is in both eliminate_first and marginalize");
      }
    }
    for (double* b : eliminate_first) {
      if (!problem_->HasParameterBlock(b)) {
        throw std::invalid_argument("LinearizeAndMarginalize: unknown eliminate_first block");
      }
    }
    for (double* b : marginalize) {
      if (!problem_->HasParameterBlock(b)) {
        throw std::invalid_argument("LinearizeAndMarginalize: unknown marginalize block");
      }
    }
  }

  // Pass 1: the dense blocks (kept first, in order of appearance, then the marginalised ones).
  // False when no block is kept.
  bool CollectDenseBlocks() {
    std::vector<double*> dense_marg;
    std::set<double*> seen;
    residual_params_.resize(residual_blocks_.size());
    for (size_t i = 0; i < residual_blocks_.size(); ++i) {
      problem_->GetParameterBlocksForResidualBlock(residual_blocks_[i], &residual_params_[i]);
      int num_first = 0;
      for (double* b : residual_params_[i]) {
        if (first_.count(b) > 0) ++num_first;
        if (problem_->IsParameterBlockConstant(b) || first_.count(b) > 0) continue;
        if (seen.insert(b).second) (marg_.count(b) > 0 ? dense_marg : kept_).push_back(b);
      }
      if (num_first > 1) {
        throw std::invalid_argument(
            "LinearizeAndMarginalize: a residual touches two eliminate_first blocks");
      }
    }
    if (kept_.empty()) return false;
    std::vector<double*> dense = kept_;
    dense.insert(dense.end(), dense_marg.begin(), dense_marg.end());
    offset_.assign(dense.size() + 1, 0);
    for (size_t k = 0; k < dense.size(); ++k) {
      dense_index_[dense[k]] = static_cast<int>(k);
      offset_[k + 1] = offset_[k] + problem_->ParameterBlockTangentSize(dense[k]);
    }
    const int n = offset_.back();
    H_ = Eigen::MatrixXd::Zero(n, n);
    b_ = Eigen::VectorXd::Zero(n);
    return true;
  }

  // Pass 2: every residual evaluated and accumulated, into its landmark's Elimination and H, b.
  void Accumulate() {
    for (size_t i = 0; i < residual_blocks_.size(); ++i) {
      Eigen::VectorXd r;
      const std::vector<std::pair<double*, Eigen::MatrixXd>> J = Linearize(i, &r);
      double* landmark = nullptr;
      for (const auto& [block, Jb] : J) {
        if (first_.count(block) > 0) landmark = block;
      }
      if (landmark != nullptr) AccumulateLandmark(landmark, J, r);
      for (const auto& [bi, Ji] : J) {
        if (bi == landmark) continue;
        const int i0 = offset_[dense_index_.at(bi)];
        b_.segment(i0, Ji.cols()) += Ji.transpose() * r;
        for (const auto& [bj, Jj] : J) {
          if (bj == landmark) continue;
          const int j0 = offset_[dense_index_.at(bj)];
          H_.block(i0, j0, Ji.cols(), Jj.cols()) += Ji.transpose() * Jj;
        }
      }
    }
  }

  // The landmarks eliminated one by one (Schur complement with a 3x3 pseudo-inverse), then the
  // other marginalised blocks; false when the kept system carries no information.
  bool Reduce(const factors::MarginalizationOptions& options, Eigen::MatrixXd* H_kept,
              Eigen::VectorXd* b_kept) {
    for (const Elimination& e : eliminations_) {
      if (e.H_ll.size() == 0) continue;  // in no residual
      const Eigen::MatrixXd H_inv = PseudoInverse(e.H_ll, options.relative_eigenvalue_threshold);
      for (const auto& [d1, H1] : e.H_ld) {
        const Eigen::MatrixXd A = H1.transpose() * H_inv;  // dd1 x dl
        b_.segment(offset_[d1], H1.cols()) -= A * e.b_l;
        for (const auto& [d2, H2] : e.H_ld) {
          H_.block(offset_[d1], offset_[d2], H1.cols(), H2.cols()) -= A * H2;
        }
      }
    }
    H_ = 0.5 * (H_ + H_.transpose()).eval();
    const int n = offset_.back();
    const int num_kept = offset_[kept_.size()];
    if (num_kept == n) {
      *H_kept = H_;
      *b_kept = b_;
    } else {
      std::vector<int> marg_indices;
      for (int i = num_kept; i < n; ++i) marg_indices.push_back(i);
      factors::SchurComplement(H_, b_, marg_indices, H_kept, b_kept, options);
    }
    return H_kept->cwiseAbs().maxCoeff() != 0.0;
  }

  // The prior's linearisation points: the kept blocks at their current values.
  std::vector<factors::MarginalizationBlock> KeptBlocks() const {
    std::vector<factors::MarginalizationBlock> blocks;
    for (double* block : kept_) {
      const ceres::Manifold* manifold = problem_->GetManifold(block);
      const int ambient = problem_->ParameterBlockSize(block);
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
    return blocks;
  }

  const std::vector<double*>& kept() const { return kept_; }

 private:
  // Residual i at the current values, scaled by sqrt(rho') of its loss, with the tangent
  // Jacobians of its non-constant blocks.
  std::vector<std::pair<double*, Eigen::MatrixXd>> Linearize(size_t i, Eigen::VectorXd* r_out) {
    const std::vector<double*>& params = residual_params_[i];
    const ceres::CostFunction* cost =
        problem_->GetCostFunctionForResidualBlock(residual_blocks_[i]);
    const ceres::LossFunction* loss =
        problem_->GetLossFunctionForResidualBlock(residual_blocks_[i]);
    const int m = cost->num_residuals();
    std::vector<RowMatrix> ambient(params.size());
    std::vector<double*> jac_ptrs(params.size());
    for (size_t k = 0; k < params.size(); ++k) {
      ambient[k].resize(m, problem_->ParameterBlockSize(params[k]));
      jac_ptrs[k] = ambient[k].data();
    }
    Eigen::VectorXd& r = *r_out;
    r.resize(m);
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
    std::vector<std::pair<double*, Eigen::MatrixXd>> J;
    for (size_t k = 0; k < params.size(); ++k) {
      if (problem_->IsParameterBlockConstant(params[k])) continue;
      const ceres::Manifold* manifold = problem_->GetManifold(params[k]);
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
    return J;
  }

  void AccumulateLandmark(double* landmark,
                          const std::vector<std::pair<double*, Eigen::MatrixXd>>& J,
                          const Eigen::VectorXd& r) {
    Elimination& e = eliminations_[first_index_.at(landmark)];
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
        const int d = dense_index_.at(other);
        auto it = e.H_ld.find(d);
        if (it == e.H_ld.end()) {
          it = e.H_ld.emplace(d, Eigen::MatrixXd::Zero(Jb.cols(), Jo.cols())).first;
        }
        it->second += Jb.transpose() * Jo;
      }
    }
  }

  ceres::Problem* problem_;
  const std::vector<ceres::ResidualBlockId>& residual_blocks_;
  const std::set<double*> first_;
  const std::set<double*> marg_;
  std::map<double*, size_t> first_index_;
  std::vector<Elimination> eliminations_;
  std::vector<std::vector<double*>> residual_params_;
  std::vector<double*> kept_;
  std::map<double*, int> dense_index_;
  std::vector<int> offset_;
  Eigen::MatrixXd H_;
  Eigen::VectorXd b_;
};

}  // namespace

bool LinearizeAndMarginalize(ceres::Problem* problem,
                             const std::vector<ceres::ResidualBlockId>& residual_blocks,
                             const std::vector<double*>& eliminate_first,
                             const std::vector<double*>& marginalize, MarginalizationResult* result,
                             const factors::MarginalizationOptions& options) {
  options.Check();
  LinearSystem system(problem, residual_blocks, eliminate_first, marginalize);
  system.Validate(eliminate_first, marginalize);
  if (!system.CollectDenseBlocks()) return false;
  system.Accumulate();
  Eigen::MatrixXd H_kept;
  Eigen::VectorXd b_kept;
  if (!system.Reduce(options, &H_kept, &b_kept)) return false;
  result->prior =
      factors::MarginalizationPrior::FromInformation(H_kept, b_kept, system.KeptBlocks(), options);
  result->kept_blocks = system.kept();
  return true;
}

}  // namespace cairn::backend
