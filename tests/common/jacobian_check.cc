#include "common/jacobian_check.h"

#include <sstream>

#include <ceres/gradient_checker.h>

namespace cairn::test {

bool EvaluateTangent(const ceres::CostFunction& cost,
                     const std::vector<const ceres::Manifold*>& manifolds,
                     const ParameterBlocks& parameters, Eigen::VectorXd* residuals,
                     std::vector<Eigen::MatrixXd>* tangent_jacobians) {
  const int num_residuals = cost.num_residuals();
  const std::vector<int32_t>& sizes = cost.parameter_block_sizes();
  if (sizes.size() != parameters.size()) return false;
  std::vector<const double*> params;
  std::vector<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> ambient;
  std::vector<double*> jac_ptrs;
  for (size_t i = 0; i < sizes.size(); ++i) {
    if (static_cast<int>(parameters[i].size()) != sizes[i]) return false;
    params.push_back(parameters[i].data());
    ambient.emplace_back(num_residuals, sizes[i]);
  }
  jac_ptrs.reserve(ambient.size());
  for (auto& a : ambient) jac_ptrs.push_back(a.data());
  residuals->resize(num_residuals);
  if (!cost.Evaluate(params.data(), residuals->data(), jac_ptrs.data())) return false;
  tangent_jacobians->clear();
  for (size_t i = 0; i < sizes.size(); ++i) {
    const ceres::Manifold* m = i < manifolds.size() ? manifolds[i] : nullptr;
    if (m == nullptr) {
      tangent_jacobians->emplace_back(ambient[i]);
      continue;
    }
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> plus(m->AmbientSize(),
                                                                                m->TangentSize());
    if (!m->PlusJacobian(params[i], plus.data())) return false;
    tangent_jacobians->emplace_back(ambient[i] * plus);
  }
  return true;
}

std::string GradientCheck(const ceres::CostFunction& cost,
                          const std::vector<const ceres::Manifold*>& manifolds,
                          const ParameterBlocks& parameters, double relative_precision) {
  // GradientChecker differentiates with Ridders' extrapolation, whose first probe is
  // 2^5 * ridders_relative_initial_step_size * max(1, |x|) per coordinate: with the default 1e-2
  // that is >= 0.32 on a quaternion component, far outside the linear range. 1e-4 keeps the probes
  // local (the extrapolation then reaches ~1e-9 on every factor here).
  ceres::NumericDiffOptions options;
  options.ridders_relative_initial_step_size = 1e-4;
  std::vector<const ceres::Manifold*> padded = manifolds;
  padded.resize(parameters.size(), nullptr);
  ceres::GradientChecker checker(&cost, &padded, options);
  ceres::GradientChecker::ProbeResults results;
  std::vector<const double*> params;
  for (const auto& p : parameters) params.push_back(p.data());
  checker.Probe(params.data(), relative_precision, &results);
  if (!results.return_value) return "gradient check: the cost function failed to evaluate";
  // Ceres flags entries by their own relative error, which misfires on entries that are zero
  // analytically and ~1e-17 vs ~1e-14 numerically. Judge each block's tangent Jacobian against
  // the numeric one relative to the block's magnitude instead.
  std::ostringstream out;
  for (size_t i = 0; i < results.local_jacobians.size(); ++i) {
    const Eigen::MatrixXd& analytic = results.local_jacobians[i];
    const Eigen::MatrixXd& numeric = results.local_numeric_jacobians[i];
    if (analytic.size() == 0) continue;
    const double scale = std::max(1.0, numeric.cwiseAbs().maxCoeff());
    const double error = (analytic - numeric).cwiseAbs().maxCoeff();
    if (!(error <= relative_precision * scale)) {
      out << "tangent Jacobian of block " << i << " differs from numeric differences by " << error
          << " (scale " << scale << "):\nanalytic\n"
          << analytic << "\nnumeric\n"
          << numeric << "\n";
    }
  }
  return out.str();
}

std::string CompareCostFunctions(const ceres::CostFunction& a, const ceres::CostFunction& b,
                                 const std::vector<const ceres::Manifold*>& manifolds,
                                 const ParameterBlocks& parameters, double tolerance) {
  Eigen::VectorXd ra, rb;
  std::vector<Eigen::MatrixXd> ja, jb;
  if (!EvaluateTangent(a, manifolds, parameters, &ra, &ja)) return "first cost function failed";
  if (!EvaluateTangent(b, manifolds, parameters, &rb, &jb)) return "second cost function failed";
  std::ostringstream out;
  if (ra.size() != rb.size() || (!ra.isApprox(rb, tolerance) && (ra - rb).norm() > tolerance)) {
    out << "residuals differ:\n" << ra.transpose() << "\nvs\n" << rb.transpose() << "\n";
  }
  if (ja.size() != jb.size()) out << "different numbers of parameter blocks\n";
  for (size_t i = 0; i < ja.size() && i < jb.size(); ++i) {
    const double diff = (ja[i] - jb[i]).cwiseAbs().maxCoeff();
    const double scale = std::max(1.0, ja[i].cwiseAbs().maxCoeff());
    if (diff > tolerance * scale) {
      out << "tangent Jacobian of block " << i << " differs by " << diff << ":\n"
          << ja[i] << "\nvs\n"
          << jb[i] << "\n";
    }
  }
  return out.str();
}

Eigen::Vector3d RandomVector3(std::mt19937& rng, double scale) {
  std::uniform_real_distribution<double> u(-scale, scale);
  return {u(rng), u(rng), u(rng)};
}

factors::SO3d RandomRotation(std::mt19937& rng, double max_angle) {
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, max_angle);
  Eigen::Vector3d axis(n(rng), n(rng), n(rng));
  axis.normalize();
  return factors::SO3d::Exp(axis * u(rng));
}

factors::SE3d RandomPose(std::mt19937& rng, double translation_scale) {
  return {RandomRotation(rng), RandomVector3(rng, translation_scale)};
}

factors::Sim3d RandomSim3(std::mt19937& rng, double translation_scale) {
  std::uniform_real_distribution<double> log_s(-1.0, 1.0);
  return {RandomRotation(rng), RandomVector3(rng, translation_scale), std::exp(log_s(rng))};
}

std::vector<double> ToVector(const factors::SE3d& T) {
  std::vector<double> v(7);
  T.ToData(v.data());
  return v;
}

std::vector<double> ToVector(const factors::Sim3d& S) {
  std::vector<double> v(8);
  S.ToData(v.data());
  return v;
}

}  // namespace cairn::test
