#include "cairn/factors/marginalization_prior_factor.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <Eigen/Eigenvalues>

#include "cairn/core/check.h"
#include "cairn/factors/pose_manifold.h"

namespace cairn::factors {
namespace {

using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

using core::Fail;

// Square, finite and symmetric (to options.symmetry_tolerance); `what` names the argument.
void CheckSymmetric(const Eigen::MatrixXd& H, const char* what,
                    const MarginalizationOptions& options) {
  if (H.rows() != H.cols() || H.rows() == 0) {
    std::ostringstream msg;
    msg << what << " must be square and non-empty, got " << H.rows() << "x" << H.cols();
    Fail(msg.str());
  }
  if (!H.allFinite()) Fail(std::string(what) + " has non-finite entries");
  const double asymmetry = (H - H.transpose()).cwiseAbs().maxCoeff();
  if (asymmetry > options.symmetry_tolerance * std::max(1.0, H.cwiseAbs().maxCoeff())) {
    std::ostringstream msg;
    msg << what << " is not symmetric (max |H - H^T| = " << asymmetry << ")";
    Fail(msg.str());
  }
}

void CheckBlock(const MarginalizationBlock& block, size_t index) {
  const std::string field = "blocks[" + std::to_string(index) + "].linearization_point";
  const Eigen::VectorXd& x0 = block.linearization_point;
  if (x0.size() != block.AmbientSize()) {
    std::ostringstream msg;
    msg << field << " has size " << x0.size() << ", expected " << block.AmbientSize() << " for a "
        << ToString(block.kind) << " block";
    Fail(msg.str());
  }
  if (x0.size() == 0) Fail(field + " is empty");
  if (!x0.allFinite()) Fail(field + " has non-finite entries");
  if (block.kind != MarginalizationBlockKind::kEuclidean &&
      std::abs(x0.head<4>().norm() - 1.0) > 1e-6) {
    Fail(field + " has a quaternion that is not of unit norm");
  }
  if (block.kind == MarginalizationBlockKind::kSim3 && !(x0(7) > 0.0)) {
    Fail(field + " has a non-positive scale");
  }
}

}  // namespace

const char* ToString(MarginalizationBlockKind kind) {
  switch (kind) {
    case MarginalizationBlockKind::kSE3:
      return "SE3";
    case MarginalizationBlockKind::kSim3:
      return "Sim3";
    case MarginalizationBlockKind::kEuclidean:
      return "Euclidean";
  }
  return "unknown";
}

MarginalizationBlock MarginalizationBlock::SE3Pose(const SE3d& linearization_point) {
  CheckPoseArgument(linearization_point, "linearization_point");
  MarginalizationBlock block;
  block.kind = MarginalizationBlockKind::kSE3;
  block.linearization_point.resize(7);
  linearization_point.ToData(block.linearization_point.data());
  return block;
}

MarginalizationBlock MarginalizationBlock::Sim3Pose(const Sim3d& linearization_point) {
  CheckPoseArgument(linearization_point, "linearization_point");
  MarginalizationBlock block;
  block.kind = MarginalizationBlockKind::kSim3;
  block.linearization_point.resize(8);
  linearization_point.ToData(block.linearization_point.data());
  return block;
}

MarginalizationBlock MarginalizationBlock::Euclidean(const Eigen::VectorXd& linearization_point) {
  MarginalizationBlock block;
  block.kind = MarginalizationBlockKind::kEuclidean;
  block.linearization_point = linearization_point;
  return block;
}

int MarginalizationBlock::AmbientSize() const {
  switch (kind) {
    case MarginalizationBlockKind::kSE3:
      return 7;
    case MarginalizationBlockKind::kSim3:
      return 8;
    case MarginalizationBlockKind::kEuclidean:
      return static_cast<int>(linearization_point.size());
  }
  return 0;
}

int MarginalizationBlock::TangentSize() const {
  switch (kind) {
    case MarginalizationBlockKind::kSE3:
      return 6;
    case MarginalizationBlockKind::kSim3:
      return 7;
    case MarginalizationBlockKind::kEuclidean:
      return static_cast<int>(linearization_point.size());
  }
  return 0;
}

void MarginalizationOptions::Check() const {
  if (!(relative_eigenvalue_threshold >= 0.0 && relative_eigenvalue_threshold < 1.0)) {
    Fail("MarginalizationOptions.relative_eigenvalue_threshold must be in [0, 1)");
  }
  if (!(negative_eigenvalue_tolerance >= 0.0)) {
    Fail("MarginalizationOptions.negative_eigenvalue_tolerance must be >= 0");
  }
  if (!(symmetry_tolerance >= 0.0)) Fail("MarginalizationOptions.symmetry_tolerance must be >= 0");
}

void SchurComplement(const Eigen::MatrixXd& H, const Eigen::VectorXd& b,
                     const std::vector<int>& marginalized_indices, Eigen::MatrixXd* H_kept,
                     Eigen::VectorXd* b_kept, const MarginalizationOptions& options) {
  options.Check();
  CheckSymmetric(H, "H", options);
  const int n = static_cast<int>(H.rows());
  if (b.size() != n) {
    std::ostringstream msg;
    msg << "b has size " << b.size() << " but H is " << n << "x" << n;
    Fail(msg.str());
  }
  if (!b.allFinite()) Fail("b has non-finite entries");
  std::vector<bool> is_marginalized(n, false);
  for (int index : marginalized_indices) {
    if (index < 0 || index >= n) {
      Fail("marginalized_indices has " + std::to_string(index) + ", outside [0, " +
           std::to_string(n) + ")");
    }
    if (is_marginalized[index]) {
      Fail("marginalized_indices has " + std::to_string(index) + " twice");
    }
    is_marginalized[index] = true;
  }
  std::vector<int> kept, marg;
  for (int i = 0; i < n; ++i) (is_marginalized[i] ? marg : kept).push_back(i);
  if (kept.empty()) Fail("marginalized_indices leaves no variable to keep");
  const int nk = static_cast<int>(kept.size());
  const int nm = static_cast<int>(marg.size());
  Eigen::MatrixXd H_kk(nk, nk), H_km(nk, nm), H_mm(nm, nm);
  Eigen::VectorXd b_k(nk), b_m(nm);
  for (int i = 0; i < nk; ++i) {
    b_k(i) = b(kept[i]);
    for (int j = 0; j < nk; ++j) H_kk(i, j) = H(kept[i], kept[j]);
    for (int j = 0; j < nm; ++j) H_km(i, j) = H(kept[i], marg[j]);
  }
  for (int i = 0; i < nm; ++i) {
    b_m(i) = b(marg[i]);
    for (int j = 0; j < nm; ++j) H_mm(i, j) = H(marg[i], marg[j]);
  }
  if (nm == 0) {
    *H_kept = H_kk;
    *b_kept = b_k;
    return;
  }
  // Pseudo-inverse of H_mm through its eigendecomposition (drops directions without information).
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(0.5 * (H_mm + H_mm.transpose()));
  if (eig.info() != Eigen::Success) Fail("H_mm: eigendecomposition failed");
  const Eigen::VectorXd& lambda = eig.eigenvalues();
  const double lambda_max = std::max(lambda.maxCoeff(), 0.0);
  Eigen::VectorXd lambda_inv = Eigen::VectorXd::Zero(nm);
  for (int i = 0; i < nm; ++i) {
    if (lambda(i) > options.relative_eigenvalue_threshold * lambda_max && lambda(i) > 0.0) {
      lambda_inv(i) = 1.0 / lambda(i);
    }
  }
  const Eigen::MatrixXd H_mm_inv =
      eig.eigenvectors() * lambda_inv.asDiagonal() * eig.eigenvectors().transpose();
  const Eigen::MatrixXd H_km_H_mm_inv = H_km * H_mm_inv;
  *H_kept = H_kk - H_km_H_mm_inv * H_km.transpose();
  *H_kept = 0.5 * (*H_kept + H_kept->transpose());
  *b_kept = b_k - H_km_H_mm_inv * b_m;
}

// ---- MarginalizationPrior
// ------------------------------------------------------------------------

int MarginalizationPrior::TangentSize() const {
  int n = 0;
  for (const MarginalizationBlock& block : blocks) n += block.TangentSize();
  return n;
}

void MarginalizationPrior::Check() const {
  if (blocks.empty()) Fail("MarginalizationPrior.blocks is empty");
  for (size_t k = 0; k < blocks.size(); ++k) CheckBlock(blocks[k], k);
  const int n = TangentSize();
  if (J.cols() != n || J.rows() == 0) {
    std::ostringstream msg;
    msg << "MarginalizationPrior.J is " << J.rows() << "x" << J.cols() << ", expected m x " << n
        << " (the blocks' tangent sizes) with m >= 1";
    Fail(msg.str());
  }
  if (r0.size() != J.rows()) {
    std::ostringstream msg;
    msg << "MarginalizationPrior.r0 has size " << r0.size() << " but J has " << J.rows() << " rows";
    Fail(msg.str());
  }
  if (!J.allFinite()) Fail("MarginalizationPrior.J has non-finite entries");
  if (!r0.allFinite()) Fail("MarginalizationPrior.r0 has non-finite entries");
}

MarginalizationPrior MarginalizationPrior::FromInformation(const Eigen::MatrixXd& H,
                                                           const Eigen::VectorXd& b,
                                                           std::vector<MarginalizationBlock> blocks,
                                                           const MarginalizationOptions& options) {
  options.Check();
  if (blocks.empty()) Fail("FromInformation: blocks is empty");
  for (size_t k = 0; k < blocks.size(); ++k) CheckBlock(blocks[k], k);
  MarginalizationPrior prior;
  prior.blocks = std::move(blocks);
  const int n = prior.TangentSize();
  if (H.rows() != n || H.cols() != n) {
    std::ostringstream msg;
    msg << "FromInformation: H is " << H.rows() << "x" << H.cols() << " but the blocks' tangent "
        << "sizes sum to " << n;
    Fail(msg.str());
  }
  if (b.size() != n) {
    std::ostringstream msg;
    msg << "FromInformation: b has size " << b.size() << " but the blocks' tangent sizes sum to "
        << n;
    Fail(msg.str());
  }
  CheckSymmetric(H, "H", options);
  if (!b.allFinite()) Fail("FromInformation: b has non-finite entries");

  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(0.5 * (H + H.transpose()));
  if (eig.info() != Eigen::Success) Fail("FromInformation: eigendecomposition of H failed");
  const Eigen::VectorXd& lambda = eig.eigenvalues();  // increasing
  const double lambda_max = lambda(n - 1);
  if (!(lambda_max > 0.0)) Fail("FromInformation: H has no positive eigenvalue (no information)");
  if (lambda(0) < -options.negative_eigenvalue_tolerance * lambda_max) {
    std::ostringstream msg;
    msg << "FromInformation: H is not positive semi-definite (eigenvalue " << lambda(0)
        << ", largest " << lambda_max << ")";
    Fail(msg.str());
  }
  std::vector<int> kept;
  for (int i = 0; i < n; ++i) {
    if (lambda(i) > options.relative_eigenvalue_threshold * lambda_max) kept.push_back(i);
  }
  const int m = static_cast<int>(kept.size());
  prior.J.resize(m, n);
  prior.r0.resize(m);
  for (int row = 0; row < m; ++row) {
    const int i = kept[row];
    const double sqrt_lambda = std::sqrt(lambda(i));
    const auto v = eig.eigenvectors().col(i);
    prior.J.row(row) = sqrt_lambda * v.transpose();
    prior.r0(row) = v.dot(b) / sqrt_lambda;
  }
  return prior;
}

// ---- Analytic cost function
// ----------------------------------------------------------------------

MarginalizationPriorCostFunction::MarginalizationPriorCostFunction(MarginalizationPrior prior)
    : prior_((prior.Check(), std::move(prior))) {
  int offset = 0;
  for (const MarginalizationBlock& block : prior_.blocks) {
    BlockData data;
    data.kind = block.kind;
    data.offset = offset;
    data.tangent = block.TangentSize();
    const double* x0 = block.linearization_point.data();
    if (block.kind == MarginalizationBlockKind::kSE3) {
      data.origin_se3 = SE3d::FromData(x0);
      data.origin_rotation_inverse = data.origin_se3.rotation().Inverse();
    } else if (block.kind == MarginalizationBlockKind::kSim3) {
      data.origin_sim3 = Sim3d::FromData(x0);
      data.origin_rotation_inverse = data.origin_sim3.rotation().Inverse();
    }
    block_data_.push_back(data);
    mutable_parameter_block_sizes()->push_back(block.AmbientSize());
    offset += data.tangent;
  }
  set_num_residuals(static_cast<int>(prior_.r0.size()));
}

bool MarginalizationPriorCostFunction::Evaluate(double const* const* parameters, double* residuals,
                                                double** jacobians) const {
  const int m = num_residuals();
  Eigen::VectorXd delta(prior_.TangentSize());
  // d delta_k / d xi_k for the pose blocks whose Jacobian is requested.
  std::vector<Eigen::Matrix<double, 7, 7>> d_delta(block_data_.size());
  for (size_t k = 0; k < block_data_.size(); ++k) {
    const BlockData& data = block_data_[k];
    const bool want = jacobians != nullptr && jacobians[k] != nullptr;
    switch (data.kind) {
      case MarginalizationBlockKind::kSE3: {
        Eigen::Matrix<double, 6, 6> D;
        delta.segment<6>(data.offset) =
            SE3ChartOffset(data.origin_se3, data.origin_rotation_inverse,
                           SE3d::FromData(parameters[k]), want ? &D : nullptr);
        if (want) d_delta[k].topLeftCorner<6, 6>() = D;
        break;
      }
      case MarginalizationBlockKind::kSim3: {
        if (!(parameters[k][7] > 0.0)) return false;
        delta.segment<7>(data.offset) =
            Sim3ChartOffset(data.origin_sim3, data.origin_rotation_inverse,
                            Sim3d::FromData(parameters[k]), want ? &d_delta[k] : nullptr);
        break;
      }
      case MarginalizationBlockKind::kEuclidean:
        delta.segment(data.offset, data.tangent) =
            Eigen::Map<const Eigen::VectorXd>(parameters[k], data.tangent) -
            prior_.blocks[k].linearization_point;
        break;
    }
  }
  if (!delta.allFinite()) return false;
  Eigen::Map<Eigen::VectorXd> r(residuals, m);
  r.noalias() = prior_.J * delta;
  r += prior_.r0;
  if (jacobians == nullptr) return true;

  for (size_t k = 0; k < block_data_.size(); ++k) {
    if (jacobians[k] == nullptr) continue;
    const BlockData& data = block_data_[k];
    const auto J_k = prior_.J.middleCols(data.offset, data.tangent);
    switch (data.kind) {
      case MarginalizationBlockKind::kSE3: {
        const Eigen::Matrix<double, Eigen::Dynamic, 6> J_tangent =
            J_k * d_delta[k].topLeftCorner<6, 6>();
        Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, 7, Eigen::RowMajor>> J_ambient(
            jacobians[k], m, 7);
        J_ambient.noalias() = J_tangent * SE3LiftJacobian(parameters[k]);
        break;
      }
      case MarginalizationBlockKind::kSim3: {
        const Eigen::Matrix<double, Eigen::Dynamic, 7> J_tangent = J_k * d_delta[k];
        Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, 8, Eigen::RowMajor>> J_ambient(
            jacobians[k], m, 8);
        J_ambient.noalias() = J_tangent * Sim3LiftJacobian(parameters[k]);
        break;
      }
      case MarginalizationBlockKind::kEuclidean:
        Eigen::Map<RowMajorMatrix>(jacobians[k], m, data.tangent) = J_k;
        break;
    }
  }
  return true;
}

// ---- Autodiff twin
// -------------------------------------------------------------------------------

MarginalizationPriorFactor::MarginalizationPriorFactor(MarginalizationPrior prior)
    : prior_((prior.Check(), std::move(prior))) {}

}  // namespace cairn::factors
