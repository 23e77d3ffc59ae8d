// Linear prior left behind by marginalisation (sliding-window smoothers).
//
// Marginalising variables x_m out of a Gauss-Newton system over [x_m; x_k], linearised at x0,
//   cost(dx) ~= const + b^T dx + 1/2 dx^T H dx     (b = J^T r is the GRADIENT, H = J^T J),
// leaves on the kept variables the Schur complement
//   H* = H_kk - H_km H_mm^+ H_mk,   b* = b_k - H_km H_mm^+ b_m          (SchurComplement below).
// MarginalizationPrior::FromInformation factors it as H* = J^T J with the eigendecomposition
// H* = V diag(lambda) V^T (eigenvalues below a threshold dropped, so J has rank(H*) rows):
//   J = diag(sqrt(lambda)) V^T,   r0 = diag(1 / sqrt(lambda)) V^T b*,
// so that 1/2 |J dx + r0|^2 = 1/2 dx^T H* dx + b*^T dx + const (b* projected on range(H*)).
//
// The factor: residual r = J delta(x) + r0 (rows = rank), where delta stacks, for each kept
// parameter block in order, the tangent offset of the block's current value x from its
// linearisation point x0:
//   SE(3) pose  [qx qy qz qw tx ty tz] (7, SE3Manifold):  delta = [R0^T (t - t0); Log(R0^T R)] (6)
//   Sim(3) pose [.., s] (8, Sim3Manifold): delta = [R0^T (t - t0)/s0; Log(R0^T R); log(s/s0)] (7)
//   Euclidean   (n): delta = x - x0 (n)
// (the prior charts of pose_factor_common.h; each has d delta / d xi = I at x = x0 and agrees with
// the manifold's Minus(x, x0) to first order, so H and b computed from tangent-space Jacobians at
// x0 are used unchanged). The Jacobian of r w.r.t. block k is J_k d(delta_k)/d(xi_k) in tangent
// space, lifted to the ambient block with LiftSE3/Sim3Jacobian.
//
// Consistency (first-estimate Jacobians): J and r0 stay fixed at x0 however far the estimate
// moves; only delta(x) is re-evaluated. The prior therefore never injects information along
// directions that were unobservable at x0 (e.g. the global gauge of a visual-inertial window),
// which relinearising the marginalised factors at new estimates would do (Huang, Mourikis,
// Roumeliotis, "A First-Estimates Jacobian EKF", ICRA 2008; Leutenegger et al., OKVIS, IJRR
// 2015). Factors that still share kept variables with the prior should evaluate their Jacobians
// for those variables at the same x0 where exact consistency is required.
//
// MarginalizationPriorCostFunction is the analytic ceres::CostFunction (dynamic block sizes);
// MarginalizationPriorFactor is its autodiff twin (DynamicAutoDiffCostFunction). The information is
// built into J, so there is no whitening factory.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <ceres/cost_function.h>
#include <ceres/dynamic_autodiff_cost_function.h>

#include <Eigen/Core>

#include "cairn/factors/pose_factor_common.h"
#include "cairn/factors/sim3.h"

namespace cairn::factors {

enum class MarginalizationBlockKind { kSE3, kSim3, kEuclidean };
const char* ToString(MarginalizationBlockKind kind);

// One kept parameter block: its kind and its linearisation point x0 (ambient layout).
struct MarginalizationBlock {
  static MarginalizationBlock SE3Pose(const SE3d& linearization_point);
  static MarginalizationBlock Sim3Pose(const Sim3d& linearization_point);
  static MarginalizationBlock Euclidean(const Eigen::VectorXd& linearization_point);

  int AmbientSize() const;
  int TangentSize() const;

  MarginalizationBlockKind kind = MarginalizationBlockKind::kEuclidean;
  // x0: [qx qy qz qw tx ty tz] (unit quaternion), [.., s] (s > 0), or the Euclidean vector.
  Eigen::VectorXd linearization_point;
};

struct MarginalizationOptions {
  // Eigenvalues below this fraction of the largest one are treated as zero: those directions carry
  // no information and are dropped from J (resp. pseudo-inverted as zero in SchurComplement).
  double relative_eigenvalue_threshold = 1e-12;
  // H is rejected as not positive semi-definite when its smallest eigenvalue is below
  // -negative_eigenvalue_tolerance * (largest eigenvalue).
  double negative_eigenvalue_tolerance = 1e-9;
  // H is rejected as not symmetric when max |H - H^T| > symmetry_tolerance * max(1, max |H|).
  double symmetry_tolerance = 1e-9;
  // Throws std::invalid_argument naming the bad field.
  void Check() const;
};

// Marginalises the tangent coordinates `marginalized_indices` (distinct, in [0, n)) out of the
// system (H, b) (n x n, n; b the gradient, see above); the kept coordinates, in increasing order,
// give H_kept and b_kept. H_mm is pseudo-inverted through its eigendecomposition. Throws
// std::invalid_argument on wrong sizes, bad indices, non-finite or non-symmetric H.
void SchurComplement(const Eigen::MatrixXd& H, const Eigen::VectorXd& b,
                     const std::vector<int>& marginalized_indices, Eigen::MatrixXd* H_kept,
                     Eigen::VectorXd* b_kept, const MarginalizationOptions& options = {});

// The prior's data, shared by the analytic cost function and its autodiff twin.
struct MarginalizationPrior {
  // Builds J and r0 from the marginalised system (H, b) over the stacked tangent offsets of
  // `blocks` (see above). Throws std::invalid_argument when the sizes disagree, H is not finite,
  // not symmetric, not positive semi-definite or has no eigenvalue above the threshold, or a
  // block is malformed.
  static MarginalizationPrior FromInformation(const Eigen::MatrixXd& H, const Eigen::VectorXd& b,
                                              std::vector<MarginalizationBlock> blocks,
                                              const MarginalizationOptions& options = {});

  // Sum of the blocks' tangent sizes (the number of columns of J).
  int TangentSize() const;
  // Throws std::invalid_argument unless blocks are well formed and J (m x TangentSize(), m >= 1)
  // and r0 (m) are finite with matching sizes.
  void Check() const;

  std::vector<MarginalizationBlock> blocks;
  Eigen::MatrixXd J;   // rank x TangentSize()
  Eigen::VectorXd r0;  // rank
};

class MarginalizationPriorCostFunction final : public ceres::CostFunction {
 public:
  // Calls prior.Check().
  explicit MarginalizationPriorCostFunction(MarginalizationPrior prior);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

  const MarginalizationPrior& prior() const { return prior_; }

 private:
  struct BlockData {
    MarginalizationBlockKind kind;
    int offset;   // first column of the block in J
    int tangent;  // tangent size
    Sim3d origin_sim3;
    SE3d origin_se3;
    SO3d origin_rotation_inverse;
  };
  const MarginalizationPrior prior_;
  std::vector<BlockData> block_data_;
};

// Autodiff twin: the same residual r = J delta(x) + r0, differentiated by Ceres.
struct MarginalizationPriorFactor {
  // Calls prior.Check().
  explicit MarginalizationPriorFactor(MarginalizationPrior prior);

  template <typename T>
  bool operator()(T const* const* parameters, T* residuals) const {
    using Vector = Eigen::Matrix<T, Eigen::Dynamic, 1>;
    Vector delta(prior_.TangentSize());
    int offset = 0;
    for (size_t k = 0; k < prior_.blocks.size(); ++k) {
      const MarginalizationBlock& block = prior_.blocks[k];
      const double* x0 = block.linearization_point.data();
      switch (block.kind) {
        case MarginalizationBlockKind::kSE3:
          delta.template segment<6>(offset) =
              SE3ChartOffset(SE3d::FromData(x0), SE3<T>::FromData(parameters[k]));
          break;
        case MarginalizationBlockKind::kSim3:
          if (!(parameters[k][7] > T(0))) return false;
          delta.template segment<7>(offset) =
              Sim3ChartOffset(Sim3d::FromData(x0), Sim3<T>::FromData(parameters[k]));
          break;
        case MarginalizationBlockKind::kEuclidean:
          for (int i = 0; i < block.TangentSize(); ++i)
            delta(offset + i) = parameters[k][i] - x0[i];
          break;
      }
      offset += block.TangentSize();
    }
    Eigen::Map<Vector> r(residuals, prior_.r0.size());
    r = prior_.J.template cast<T>() * delta + prior_.r0.template cast<T>();
    return true;
  }

  // DynamicAutoDiffCostFunction with the prior's block sizes.
  static std::unique_ptr<ceres::CostFunction> Create(MarginalizationPrior prior) {
    auto functor = std::make_unique<MarginalizationPriorFactor>(std::move(prior));
    const MarginalizationPrior& p = functor->prior_;
    const int num_residuals = static_cast<int>(p.r0.size());
    std::vector<int> sizes;
    for (const MarginalizationBlock& block : p.blocks) sizes.push_back(block.AmbientSize());
    auto cost = std::make_unique<ceres::DynamicAutoDiffCostFunction<MarginalizationPriorFactor>>(
        functor.release());
    for (int size : sizes) cost->AddParameterBlock(size);
    cost->SetNumResiduals(num_residuals);
    return cost;
  }

  const MarginalizationPrior prior_;
};

}  // namespace cairn::factors
