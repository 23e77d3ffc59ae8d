#include "inertial_alignment.h"

#include <array>
#include <cmath>
#include <memory>

#include <ceres/crs_matrix.h>
#include <ceres/normal_prior.h>
#include <ceres/problem.h>
#include <ceres/solver.h>

#include <Eigen/Eigenvalues>
#include <Eigen/QR>

#include "cairn/core/check.h"
#include "cairn/core/strings.h"
#include "cairn/factors/sqrt_information.h"
#include "cairn/frontend/inertial_only_factor.h"

namespace cairn::frontend::internal {
namespace {

using Matrix3 = Eigen::Matrix3d;
using Vector3 = Eigen::Vector3d;
using factors::SO3d;

constexpr int kGyroBiasIterations = 3;
// Gravity-on-the-sphere refinements after the free linear solve.
constexpr int kGravityRefinements = 2;
// H is called singular when its smallest eigenvalue is below this times its largest.
constexpr double kSingularRelativeEigenvalue = 1e-14;
constexpr double kDegreesPerRadian = 180.0 / M_PI;

// Two unit vectors completing `direction` (unit) to an orthonormal basis.
Eigen::Matrix<double, 3, 2> TangentBasis(const Vector3& direction) {
  const Vector3 seed = std::abs(direction.x()) < 0.9 ? Vector3::UnitX() : Vector3::UnitY();
  const Vector3 b1 = (seed - direction * direction.dot(seed)).normalized();
  Eigen::Matrix<double, 3, 2> basis;
  basis << b1, direction.cross(b1);
  return basis;
}

// The rows of one interval of the linear alignment: with x = [v_0..v_{N-1}, gravity, s] the
// unwhitened equations R_i^T (v_j - v_i - g dt) = DeltaV, R_i^T (s dpbar - v_i dt - g dt^2 / 2)
// = DeltaP. `gravity_basis` maps the gravity unknowns (3: g itself, 2: a tangent step) to g, and
// `gravity_fixed` is the part of g that is not unknown.
void AddAlignmentRows(const InertialWindow& window, int k, const factors::ImuBias& bias,
                      bool estimate_scale, const Eigen::MatrixXd& gravity_basis,
                      const Vector3& gravity_fixed, Eigen::MatrixXd* A, Eigen::VectorXd* b) {
  const factors::ImuPreintegration& p = window.preintegrations[k];
  const factors::ImuDelta delta = p.Corrected(bias);
  const double dt = p.delta_t();
  const Matrix3 Rt = window.poses[k].rotation().Matrix().transpose();
  const Vector3 dpbar = window.poses[k + 1].translation() - window.poses[k].translation();
  const int n = static_cast<int>(window.poses.size());
  const int gravity_cols = static_cast<int>(gravity_basis.cols());
  Eigen::MatrixXd rows = Eigen::MatrixXd::Zero(6, A->cols());
  Eigen::Matrix<double, 6, 1> rhs;
  rows.block<3, 3>(0, 3 * k) = -Rt;
  rows.block<3, 3>(0, 3 * k + 3) = Rt;
  rows.block<3, 3>(3, 3 * k) = -Rt * dt;
  const Matrix3 gravity_v = -Rt * dt, gravity_p = -0.5 * Rt * dt * dt;
  rows.block(0, 3 * n, 3, gravity_cols) = gravity_v * gravity_basis;
  rows.block(3, 3 * n, 3, gravity_cols) = gravity_p * gravity_basis;
  rhs << delta.delta_v - gravity_v * gravity_fixed, delta.delta_p - gravity_p * gravity_fixed;
  if (estimate_scale) {
    rows.block<3, 1>(3, A->cols() - 1) = Rt * dpbar;
  } else {
    rhs.tail<3>() -= Rt * dpbar;
  }
  const Eigen::MatrixXd S = factors::SqrtInformationFromCovariance(
      IntervalCovariance(window, k).bottomRightCorner<6, 6>().eval());
  A->middleRows(6 * k, 6) = S * rows;
  b->segment<6>(6 * k) = S * rhs;
}

// One weighted least-squares solve of the alignment; `direction` null: gravity free (3 unknowns),
// else g = gravity_magnitude * direction + tangent step (2 unknowns).
LinearAlignment SolveAlignment(const InertialWindow& window, const factors::ImuBias& bias,
                               bool estimate_scale, double gravity_magnitude,
                               const Vector3* direction) {
  const int n = static_cast<int>(window.poses.size());
  const Eigen::MatrixXd gravity_basis = direction == nullptr
                                            ? Eigen::MatrixXd(Matrix3::Identity())
                                            : Eigen::MatrixXd(TangentBasis(*direction));
  const Vector3 gravity_fixed =
      direction == nullptr ? Vector3::Zero() : Vector3(gravity_magnitude * *direction);
  const int cols = 3 * n + static_cast<int>(gravity_basis.cols()) + (estimate_scale ? 1 : 0);
  Eigen::MatrixXd A(6 * (n - 1), cols);
  Eigen::VectorXd b(6 * (n - 1));
  for (int k = 0; k + 1 < n; ++k) {
    AddAlignmentRows(window, k, bias, estimate_scale, gravity_basis, gravity_fixed, &A, &b);
  }
  LinearAlignment out;
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(A);
  if (qr.rank() < cols) {
    out.reason = core::StrCat("linear alignment is rank deficient (rank ", qr.rank(), " of ", cols,
                              "): gravity", estimate_scale ? ", scale" : "",
                              " and velocities are not observable from this motion");
    return out;
  }
  const Eigen::VectorXd x = qr.solve(b);
  const Vector3 gravity = gravity_fixed + gravity_basis * x.segment(3 * n, gravity_basis.cols());
  out.gravity = direction == nullptr ? gravity : Vector3(gravity.normalized() * gravity_magnitude);
  out.scale = estimate_scale ? x(cols - 1) : 1.0;
  for (int k = 0; k < n; ++k) out.velocities.emplace_back(x.segment<3>(3 * k));
  if (!x.allFinite() || !(out.scale > 0.0) || !(gravity.norm() > 0.0)) {
    out.reason = core::StrCat("linear alignment gave scale ", out.scale, " and |g| ",
                              gravity.norm(), ": the scale is not observable from this motion");
    return out;
  }
  out.ok = true;
  return out;
}

// The inertial-only problem at `state`, with the gravity tilt measured from
// state.world_from_gravity (its parameter starts at zero).
struct InertialProblem {
  InertialProblem(const InertialWindow& window, const InertialInitializerOptions& options,
                  const InertialState& state);

  // The variable blocks, in the order of the columns of the Jacobian.
  std::vector<double*> VariableBlocks() const;

  ceres::Problem problem;
  bool estimate_scale;
  std::array<double, 2> tilt = {0.0, 0.0};
  double log_scale;
  std::vector<std::array<double, 3>> velocities;
  std::array<double, 6> bias{};
};

InertialProblem::InertialProblem(const InertialWindow& window,
                                 const InertialInitializerOptions& options,
                                 const InertialState& state)
    : estimate_scale(options.estimate_scale), log_scale(state.log_scale) {
  for (const Vector3& v : state.velocities) velocities.push_back({v.x(), v.y(), v.z()});
  Eigen::Map<Eigen::Matrix<double, 6, 1>>(bias.data()) = state.bias.ToVector();
  for (std::size_t k = 0; k < window.preintegrations.size(); ++k) {
    problem.AddResidualBlock(
        MakeInertialOnlyFactor(window.preintegrations[k], window.poses[k], window.poses[k + 1],
                               state.world_from_gravity, options.gravity_magnitude,
                               IntervalCovariance(window, k))
            .release(),
        nullptr,
        {tilt.data(), &log_scale, velocities[k].data(), velocities[k + 1].data(), bias.data()});
  }
  Eigen::Matrix<double, 6, 6> prior_sqrt_information = Eigen::Matrix<double, 6, 6>::Zero();
  prior_sqrt_information.diagonal() << Vector3::Constant(1.0 / options.gyro_bias_prior_sigma),
      Vector3::Constant(1.0 / options.accel_bias_prior_sigma);
  problem.AddResidualBlock(
      new ceres::NormalPrior(prior_sqrt_information, options.prior_bias.ToVector()), nullptr,
      bias.data());
  if (!estimate_scale) problem.SetParameterBlockConstant(&log_scale);
}

std::vector<double*> InertialProblem::VariableBlocks() const {
  std::vector<double*> blocks = {const_cast<double*>(tilt.data())};
  if (estimate_scale) blocks.push_back(const_cast<double*>(&log_scale));
  for (const auto& v : velocities) blocks.push_back(const_cast<double*>(v.data()));
  blocks.push_back(const_cast<double*>(bias.data()));
  return blocks;
}

Eigen::MatrixXd ToDense(const ceres::CRSMatrix& crs) {
  Eigen::MatrixXd dense = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
  for (int row = 0; row < crs.num_rows; ++row) {
    for (int i = crs.rows[row]; i < crs.rows[row + 1]; ++i) dense(row, crs.cols[i]) = crs.values[i];
  }
  return dense;
}

}  // namespace

Vector3 EstimateGyroBias(const InertialWindow& window, const Vector3& prior_gyro,
                         double prior_sigma) {
  Vector3 gyro = prior_gyro;
  const double prior_information = 1.0 / (prior_sigma * prior_sigma);
  for (int iteration = 0; iteration < kGyroBiasIterations; ++iteration) {
    Matrix3 H = prior_information * Matrix3::Identity();
    Vector3 g = prior_information * (prior_gyro - gyro);
    for (std::size_t k = 0; k < window.preintegrations.size(); ++k) {
      const factors::ImuPreintegration& p = window.preintegrations[k];
      factors::ImuBias bias = p.linearization_bias();
      bias.gyro = gyro;
      // DeltaR(b_g + d) = DeltaR(b_g) Exp(Jr(phi_b) d_R_d_bg d), phi_b = d_R_d_bg (b_g - b_bar_g);
      // r(d) = Log(Exp(-J d) Exp(e)) = e - Jl^-1(e) J d to first order.
      const Vector3 phi_b = p.d_R_d_bg() * (gyro - p.linearization_bias().gyro);
      const Matrix3 J = SO3d::RightJacobian(phi_b) * p.d_R_d_bg();
      const SO3d relative = window.poses[k].rotation().Inverse() * window.poses[k + 1].rotation();
      const Vector3 e = (p.Corrected(bias).delta_R.Inverse() * relative).Log();
      const Matrix3 A = SO3d::LeftJacobianInverse(e) * J;
      const Matrix3 W = IntervalCovariance(window, k).topLeftCorner<3, 3>().inverse();
      H += A.transpose() * W * A;
      g += A.transpose() * W * e;
    }
    gyro += H.ldlt().solve(g);
  }
  return gyro;
}

LinearAlignment AlignLinear(const InertialWindow& window, const factors::ImuBias& bias,
                            bool estimate_scale, double gravity_magnitude) {
  LinearAlignment alignment =
      SolveAlignment(window, bias, estimate_scale, gravity_magnitude, nullptr);
  for (int refinement = 0; alignment.ok && refinement < kGravityRefinements; ++refinement) {
    const Vector3 direction = alignment.gravity.normalized();
    alignment = SolveAlignment(window, bias, estimate_scale, gravity_magnitude, &direction);
  }
  return alignment;
}

RefinementSummary RefineInertial(const InertialWindow& window,
                                 const InertialInitializerOptions& options, InertialState* state) {
  InertialProblem p(window, options, *state);
  ceres::Solver::Options solver;
  solver.linear_solver_type = ceres::DENSE_QR;
  solver.max_num_iterations = options.max_iterations;
  solver.function_tolerance = 1e-10;
  solver.gradient_tolerance = 1e-12;
  solver.parameter_tolerance = 1e-10;
  solver.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(solver, &p.problem, &summary);

  state->world_from_gravity =
      state->world_from_gravity * SO3d::Exp(Vector3(p.tilt[0], p.tilt[1], 0.0));
  state->log_scale = p.log_scale;
  for (std::size_t k = 0; k < p.velocities.size(); ++k) {
    state->velocities[k] = Eigen::Map<const Vector3>(p.velocities[k].data());
  }
  state->bias = factors::ImuBias::FromData(p.bias.data());

  RefinementSummary out;
  out.iterations = summary.num_successful_steps + summary.num_unsuccessful_steps;
  out.final_cost = summary.final_cost;
  bool finite = std::isfinite(state->log_scale) && state->bias.ToVector().allFinite() &&
                state->world_from_gravity.quaternion().coeffs().allFinite();
  for (const Vector3& v : state->velocities) finite = finite && v.allFinite();
  out.usable = summary.IsSolutionUsable() && finite;
  return out;
}

InertialUncertainty EstimateUncertainty(const InertialWindow& window,
                                        const InertialInitializerOptions& options,
                                        const InertialState& state) {
  InertialProblem p(window, options, state);
  ceres::Problem::EvaluateOptions evaluate;
  evaluate.parameter_blocks = p.VariableBlocks();
  ceres::CRSMatrix crs;
  double cost = 0.0;
  InertialUncertainty out;
  if (!p.problem.Evaluate(evaluate, &cost, nullptr, nullptr, &crs)) {
    out.reason = "the Jacobian at the optimum could not be evaluated";
    return out;
  }
  const Eigen::MatrixXd J = ToDense(crs);
  const int num_unknowns =
      2 + (options.estimate_scale ? 1 : 0) + 3 * static_cast<int>(state.velocities.size()) + 6;
  core::RequireInvariant(J.cols() == num_unknowns, "EstimateUncertainty: the Jacobian has ",
                         J.cols(), " columns, expected ", num_unknowns);
  const Eigen::MatrixXd H = J.transpose() * J;
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(H);
  const Eigen::VectorXd& lambda = eigen.eigenvalues();  // increasing
  if (eigen.info() != Eigen::Success ||
      !(lambda(0) > kSingularRelativeEigenvalue * lambda.tail(1)(0))) {
    out.reason =
        core::StrCat("the information matrix is singular (eigenvalues ", lambda(0), " .. ",
                     lambda.tail(1)(0), "): gravity", options.estimate_scale ? ", scale" : "",
                     " and velocities are not observable from this motion");
    return out;
  }
  // Only the first 3 columns of H^-1 are needed: V diag(1/lambda) V^T restricted to them.
  const Eigen::MatrixXd& V = eigen.eigenvectors();
  const Eigen::MatrixXd covariance =
      V.topRows(3) * lambda.cwiseInverse().asDiagonal() * V.topRows(3).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> tilt(covariance.topLeftCorner<2, 2>());
  out.gravity_std_deg = std::sqrt(std::max(0.0, tilt.eigenvalues()(1))) * kDegreesPerRadian;
  out.scale_relative_std =
      options.estimate_scale ? std::sqrt(std::max(0.0, covariance(2, 2))) : 0.0;
  out.ok = true;
  return out;
}

SO3d WorldFromGravity(const Vector3& gravity_in_world) {
  return SO3d(Eigen::Quaterniond::FromTwoVectors(Vector3(0.0, 0.0, -1.0), gravity_in_world));
}

Eigen::Matrix<double, 9, 9> IntervalCovariance(const InertialWindow& window, std::size_t k) {
  Eigen::Matrix<double, 9, 9> covariance = window.preintegrations[k].Covariance();
  const double rotation = 2.0 * window.pose_rotation_sigma * window.pose_rotation_sigma;
  const double position = 2.0 * window.pose_position_sigma * window.pose_position_sigma;
  covariance.diagonal().head<3>().array() += rotation;
  covariance.diagonal().tail<3>().array() += position;
  return covariance;
}

}  // namespace cairn::frontend::internal
