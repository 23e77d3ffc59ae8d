#include "bal_native_solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/LU>

#include "cairn/factors/snavely_reprojection_factor.h"

namespace cairn::backend::internal {
namespace {

using Mat29 = Eigen::Matrix<double, 2, 9, Eigen::RowMajor>;
using Mat23 = Eigen::Matrix<double, 2, 3, Eigen::RowMajor>;
using Mat93 = Eigen::Matrix<double, 9, 3>;
using Mat99 = Eigen::Matrix<double, 9, 9>;
using Vec9 = Eigen::Matrix<double, 9, 1>;
using Snavely = factors::SnavelyReprojectionCostFunction;

// Ceres' Levenberg-Marquardt constants (ceres::Solver::Options defaults).
constexpr double kInitialRadius = 1e4;
constexpr double kMaxRadius = 1e16;
constexpr double kMinRadius = 1e-32;
constexpr double kMinDiagonal = 1e-6;
constexpr double kMaxDiagonal = 1e32;
constexpr double kMinRelativeDecrease = 1e-3;

class NativeSolver {
 public:
  NativeSolver(BalProblem* problem, const BundleAdjusterOptions& options)
      : p_(*problem), options_(options) {
    const int n = p_.num_observations();
    num_cameras_ = p_.num_cameras();
    num_points_ = p_.num_points();
    // Observations grouped by point (CSR), for the elimination.
    track_start_.assign(num_points_ + 1, 0);
    for (const BalObservation& o : p_.observations) ++track_start_[o.point + 1];
    for (int j = 0; j < num_points_; ++j) track_start_[j + 1] += track_start_[j];
    track_obs_.resize(n);
    std::vector<int> fill(track_start_.begin(), track_start_.end() - 1);
    for (int k = 0; k < n; ++k) track_obs_[fill[p_.observations[k].point]++] = k;
    r_.resize(2 * n);
    Jc_.resize(n);
    Jp_.resize(n);
    W_.resize(n);
    T_.resize(n);
    fixed_.assign(kBalCameraSize * num_cameras_, false);
    for (const int i : options.constant_cameras) {
      for (int c = 0; c < kBalCameraSize; ++c) fixed_[kBalCameraSize * i + c] = true;
    }
    if (options.constant_intrinsics) {
      for (int i = 0; i < num_cameras_; ++i) {
        for (int c = 6; c < kBalCameraSize; ++c) fixed_[kBalCameraSize * i + c] = true;
      }
    }
  }

  BundleAdjusterSummary Solve() {
    using Clock = std::chrono::steady_clock;
    const auto t0 = Clock::now();
    BundleAdjusterSummary s;
    double cost = 0.0;
    if (!Linearize(&cost)) {
      s.termination = "FAILURE";
      s.ceres_report = "native: the initial residuals could not be evaluated";
      return s;
    }
    s.initial_cost = cost;
    double radius = kInitialRadius, decrease_factor = 2.0;
    std::string message = "maximum number of iterations reached";
    s.termination = "NO_CONVERGENCE";
    std::vector<double> cameras_new, points_new;
    Eigen::VectorXd dc;
    std::vector<double> dp(3 * num_points_);
    if (GradientMaxNorm() <= options_.gradient_tolerance) {
      s.termination = "CONVERGENCE";
      message = "gradient tolerance reached";
    }
    while (s.termination == "NO_CONVERGENCE" && s.iterations < options_.max_iterations) {
      ++s.iterations;
      const auto ts = Clock::now();
      const bool solved = ComputeStep(1.0 / radius, &dc, &dp);
      s.linear_solver_seconds += std::chrono::duration<double>(Clock::now() - ts).count();
      double new_cost = 0.0, model_change = 0.0;
      bool valid = solved;
      if (valid) {
        // Step-size test (Ceres: |dx| <= parameter_tolerance (|x| + parameter_tolerance)).
        const double step_norm = std::sqrt(dc.squaredNorm() + SquaredNorm(dp));
        const double x_norm = std::sqrt(SquaredNorm(p_.cameras) + SquaredNorm(p_.points));
        if (step_norm <= options_.parameter_tolerance * (x_norm + options_.parameter_tolerance)) {
          s.termination = "CONVERGENCE";
          message = "parameter tolerance reached";
          break;
        }
        model_change = ModelCostChange(dc, dp);
        cameras_new = p_.cameras;
        points_new = p_.points;
        for (int i = 0; i < dc.size(); ++i) cameras_new[i] += dc[i];
        for (size_t i = 0; i < dp.size(); ++i) points_new[i] += dp[i];
        const auto te = Clock::now();
        valid = model_change > 0.0 && Cost(cameras_new, points_new, &new_cost);
        s.jacobian_seconds += std::chrono::duration<double>(Clock::now() - te).count();
      }
      if (valid) {
        if (std::abs(cost - new_cost) <= options_.function_tolerance * std::abs(cost)) {
          s.termination = "CONVERGENCE";
          message = "function tolerance reached";
          break;
        }
      }
      const double rho = valid ? (cost - new_cost) / model_change : -1.0;
      if (valid && rho > kMinRelativeDecrease) {
        ++s.successful_iterations;
        p_.cameras.swap(cameras_new);
        p_.points.swap(points_new);
        radius =
            std::min(kMaxRadius, radius / std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * rho - 1.0, 3)));
        decrease_factor = 2.0;
        const auto te = Clock::now();
        if (!Linearize(&cost)) {
          s.termination = "FAILURE";
          message = "residuals could not be evaluated at an accepted point";
          break;
        }
        s.jacobian_seconds += std::chrono::duration<double>(Clock::now() - te).count();
        if (GradientMaxNorm() <= options_.gradient_tolerance) {
          s.termination = "CONVERGENCE";
          message = "gradient tolerance reached";
        }
      } else {
        radius /= decrease_factor;
        decrease_factor *= 2.0;
        if (radius < kMinRadius) {
          s.termination = "CONVERGENCE";
          message = "minimum trust region radius reached";
        }
      }
    }
    s.final_cost = cost;
    s.converged = s.termination == "CONVERGENCE";
    s.solve_seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    std::ostringstream report;
    report << "Cairn native LM + dense Schur, iterations: " << s.iterations
           << ", initial cost: " << s.initial_cost << ", final cost: " << s.final_cost
           << ", termination: " << s.termination << " (" << message << ")";
    s.ceres_report = report.str();
    s.ceres_full_report = report.str();
    return s;
  }

 private:
  static double SquaredNorm(const std::vector<double>& v) {
    double s = 0.0;
    for (const double x : v) s += x * x;
    return s;
  }

  // Residuals and Jacobians at the current parameters; accumulates U, V, W, the gradient.
  bool Linearize(double* cost) {
    U_.assign(num_cameras_, Mat99::Zero());
    V_.assign(num_points_, Eigen::Matrix3d::Zero());
    gc_.assign(num_cameras_, Vec9::Zero());
    gp_.assign(num_points_, Eigen::Vector3d::Zero());
    double c = 0.0;
    const int n = p_.num_observations();
    for (int k = 0; k < n; ++k) {
      const BalObservation& o = p_.observations[k];
      double* r = &r_[2 * k];
      if (!Snavely::Compute(p_.camera(o.camera), p_.point(o.point), o.uv, r, Jc_[k].data(),
                            Jp_[k].data())) {
        return false;
      }
      c += 0.5 * (r[0] * r[0] + r[1] * r[1]);
      const Eigen::Map<const Eigen::Vector2d> rv(r);
      U_[o.camera].noalias() += Jc_[k].transpose().lazyProduct(Jc_[k]);
      V_[o.point].noalias() += Jp_[k].transpose().lazyProduct(Jp_[k]);
      W_[k].noalias() = Jc_[k].transpose().lazyProduct(Jp_[k]);
      gc_[o.camera].noalias() += Jc_[k].transpose() * rv;
      gp_[o.point].noalias() += Jp_[k].transpose() * rv;
    }
    for (int i = 0; i < num_cameras_; ++i) {
      for (int c2 = 0; c2 < kBalCameraSize; ++c2) {
        if (fixed_[kBalCameraSize * i + c2]) gc_[i][c2] = 0.0;
      }
    }
    *cost = c;
    return std::isfinite(c);
  }

  double GradientMaxNorm() const {
    double m = 0.0;
    for (const Vec9& g : gc_) m = std::max(m, g.cwiseAbs().maxCoeff());
    for (const Eigen::Vector3d& g : gp_) m = std::max(m, g.cwiseAbs().maxCoeff());
    return m;
  }

  bool Cost(const std::vector<double>& cameras, const std::vector<double>& points,
            double* cost) const {
    double c = 0.0;
    const int n = p_.num_observations();
    for (int k = 0; k < n; ++k) {
      const BalObservation& o = p_.observations[k];
      double r[2];
      if (!Snavely::Compute(cameras.data() + kBalCameraSize * o.camera,
                            points.data() + kBalPointSize * o.point, o.uv, r, nullptr, nullptr)) {
        return false;
      }
      c += 0.5 * (r[0] * r[0] + r[1] * r[1]);
    }
    *cost = c;
    return std::isfinite(c);
  }

  static double Clamp(double d) { return std::min(std::max(d, kMinDiagonal), kMaxDiagonal); }

  // Solves (H + lambda D) dx = -g, D = clamped diag(H), by eliminating the points.
  bool ComputeStep(double lambda, Eigen::VectorXd* dc, std::vector<double>* dp) {
    const int nc = kBalCameraSize * num_cameras_;
    S_.setZero(nc, nc);
    Eigen::VectorXd rhs(nc);
    for (int i = 0; i < num_cameras_; ++i) {
      Mat99 u = U_[i];
      for (int c = 0; c < kBalCameraSize; ++c) u(c, c) += lambda * Clamp(U_[i](c, c));
      S_.block<9, 9>(9 * i, 9 * i) = u;
      rhs.segment<9>(9 * i) = -gc_[i];
    }
    Vinv_.resize(num_points_);
    for (int j = 0; j < num_points_; ++j) {
      Eigen::Matrix3d v = V_[j];
      for (int c = 0; c < 3; ++c) v(c, c) += lambda * Clamp(V_[j](c, c));
      Vinv_[j] = v.inverse();
      if (!Vinv_[j].allFinite()) return false;
      const int begin = track_start_[j], end = track_start_[j + 1];
      for (int a = begin; a < end; ++a) {
        const int ka = track_obs_[a];
        T_[ka].noalias() = W_[ka].lazyProduct(Vinv_[j]);
        rhs.segment<9>(9 * p_.observations[ka].camera).noalias() += T_[ka] * gp_[j];
      }
      // Lower triangle: block (ca, cb) with ca >= cb.
      for (int a = begin; a < end; ++a) {
        const int ka = track_obs_[a];
        const int ca = p_.observations[ka].camera;
        for (int b = begin; b < end; ++b) {
          const int kb = track_obs_[b];
          const int cb = p_.observations[kb].camera;
          if (ca < cb) continue;
          S_.block<9, 9>(9 * ca, 9 * cb).noalias() -= T_[ka].lazyProduct(W_[kb].transpose());
        }
      }
    }
    for (int i = 0; i < nc; ++i) {
      if (!fixed_[i]) continue;
      S_.row(i).setZero();
      S_.col(i).setZero();
      S_(i, i) = 1.0;
      rhs[i] = 0.0;
    }
    llt_.compute(S_);
    if (llt_.info() != Eigen::Success) return false;
    *dc = llt_.solve(rhs);
    if (!dc->allFinite()) return false;
    for (int j = 0; j < num_points_; ++j) {
      Eigen::Vector3d b = -gp_[j];
      for (int a = track_start_[j]; a < track_start_[j + 1]; ++a) {
        const int ka = track_obs_[a];
        b.noalias() -= W_[ka].transpose() * dc->segment<9>(9 * p_.observations[ka].camera);
      }
      Eigen::Map<Eigen::Vector3d>(dp->data() + 3 * j) = Vinv_[j] * b;
    }
    return true;
  }

  // 1/2 (|r|^2 - |r + J dx|^2), the decrease the linear model predicts.
  double ModelCostChange(const Eigen::VectorXd& dc, const std::vector<double>& dp) const {
    double change = 0.0;
    const int n = p_.num_observations();
    for (int k = 0; k < n; ++k) {
      const BalObservation& o = p_.observations[k];
      const Eigen::Vector2d jd =
          Jc_[k] * dc.segment<9>(9 * o.camera) +
          Jp_[k] * Eigen::Map<const Eigen::Vector3d>(dp.data() + 3 * o.point);
      const Eigen::Map<const Eigen::Vector2d> r(&r_[2 * k]);
      change -= r.dot(jd) + 0.5 * jd.squaredNorm();
    }
    return change;
  }

  BalProblem& p_;
  const BundleAdjusterOptions& options_;
  int num_cameras_ = 0, num_points_ = 0;
  std::vector<int> track_start_, track_obs_;
  std::vector<bool> fixed_;
  std::vector<double> r_;
  std::vector<Mat29> Jc_;
  std::vector<Mat23> Jp_;
  std::vector<Mat93> W_, T_;
  std::vector<Mat99> U_;
  std::vector<Eigen::Matrix3d> V_, Vinv_;
  std::vector<Vec9> gc_;
  std::vector<Eigen::Vector3d> gp_;
  Eigen::MatrixXd S_;
  Eigen::LLT<Eigen::MatrixXd> llt_;
};

}  // namespace

bool NativeSolverSupports(const BundleAdjusterOptions& options) {
  return options.linear_solver == ceres::DENSE_SCHUR &&
         options.strategy == ceres::LEVENBERG_MARQUARDT &&
         options.loss == BundleAdjusterLoss::kTrivial && options.use_analytic_jacobians;
}

BundleAdjusterSummary SolveBalNative(BalProblem* problem, const BundleAdjusterOptions& options) {
  NativeSolver solver(problem, options);
  return solver.Solve();
}

}  // namespace cairn::backend::internal
