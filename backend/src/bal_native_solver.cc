#include "bal_native_solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <sstream>
#include <thread>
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

// Runs fn(begin, end, thread) over [0, n) split into num_threads contiguous chunks (the calling
// thread takes the last one). Deterministic: the chunks depend only on n and num_threads.
template <typename F>
void ParallelFor(int num_threads, int n, const F& fn, int min_chunk = 256) {
  const int t = std::max(1, std::min(num_threads, n / min_chunk + 1));
  if (t == 1) {
    fn(0, n, 0);
    return;
  }
  std::vector<std::thread> threads;
  threads.reserve(t - 1);
  for (int i = 0; i < t - 1; ++i) {
    threads.emplace_back([&fn, i, n, t] {
      fn(static_cast<int>(static_cast<long long>(n) * i / t),
         static_cast<int>(static_cast<long long>(n) * (i + 1) / t), i);
    });
  }
  fn(static_cast<int>(static_cast<long long>(n) * (t - 1) / t), n, t - 1);
  for (std::thread& th : threads) th.join();
}

// S_block -= T W^T for 9x3 T, W (column-major), S_block a 9x9 block of a column-major matrix
// with leading dimension ld. Written as column updates that the compiler vectorises (Eigen's
// product for these shapes either dispatches to GEMM or does not vectorise).
inline void SubtractOuterProduct(const Mat93& T, const Mat93& W, double* __restrict S_block,
                                 int ld) {
  const double* __restrict t = T.data();
  const double* __restrict w = W.data();
  for (int c = 0; c < 9; ++c) {
    const double w0 = w[c], w1 = w[9 + c], w2 = w[18 + c];
    double* col = S_block + static_cast<std::ptrdiff_t>(c) * ld;
    for (int r = 0; r < 9; ++r) col[r] -= t[r] * w0 + t[9 + r] * w1 + t[18 + r] * w2;
  }
}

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
    cam_start_.assign(num_cameras_ + 1, 0);
    for (const BalObservation& o : p_.observations) ++cam_start_[o.camera + 1];
    for (int i = 0; i < num_cameras_; ++i) cam_start_[i + 1] += cam_start_[i];
    cam_obs_.resize(n);
    std::vector<int> cam_fill(cam_start_.begin(), cam_start_.end() - 1);
    for (int k = 0; k < n; ++k) cam_obs_[cam_fill[p_.observations[k].camera]++] = k;
    threads_ = std::max(1, options.num_threads);
    partial_.resize(threads_);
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
    U_.resize(num_cameras_);
    V_.resize(num_points_);
    gc_.resize(num_cameras_);
    gp_.resize(num_points_);
    const int n = p_.num_observations();
    std::fill(partial_.begin(), partial_.end(), 0.0);
    std::vector<char> ok(threads_, 1);
    ParallelFor(threads_, n, [&](int begin, int end, int t) {
      double c = 0.0;
      for (int k = begin; k < end; ++k) {
        const BalObservation& o = p_.observations[k];
        double* r = &r_[2 * k];
        if (!Snavely::Compute(p_.camera(o.camera), p_.point(o.point), o.uv, r, Jc_[k].data(),
                              Jp_[k].data())) {
          ok[t] = 0;
          return;
        }
        c += 0.5 * (r[0] * r[0] + r[1] * r[1]);
        W_[k].noalias() = Jc_[k].transpose().lazyProduct(Jp_[k]);
      }
      partial_[t] = c;
    });
    for (const char v : ok) {
      if (!v) return false;
    }
    ParallelFor(threads_, num_points_, [&](int begin, int end, int) {
      for (int j = begin; j < end; ++j) {
        Eigen::Matrix3d V = Eigen::Matrix3d::Zero();
        Eigen::Vector3d g = Eigen::Vector3d::Zero();
        for (int a = track_start_[j]; a < track_start_[j + 1]; ++a) {
          const int k = track_obs_[a];
          V.noalias() += Jp_[k].transpose().lazyProduct(Jp_[k]);
          g.noalias() += Jp_[k].transpose() * Eigen::Map<const Eigen::Vector2d>(&r_[2 * k]);
        }
        V_[j] = V;
        gp_[j] = g;
      }
    });
    ParallelFor(threads_, num_cameras_, [&](int begin, int end, int) {
      for (int i = begin; i < end; ++i) {
        Mat99 U = Mat99::Zero();
        Vec9 g = Vec9::Zero();
        for (int a = cam_start_[i]; a < cam_start_[i + 1]; ++a) {
          const int k = cam_obs_[a];
          U.noalias() += Jc_[k].transpose().lazyProduct(Jc_[k]);
          g.noalias() += Jc_[k].transpose() * Eigen::Map<const Eigen::Vector2d>(&r_[2 * k]);
        }
        for (int c = 0; c < kBalCameraSize; ++c) {
          if (fixed_[kBalCameraSize * i + c]) g[c] = 0.0;
        }
        U_[i] = U;
        gc_[i] = g;
      }
    });
    double c = 0.0;
    for (int t = 0; t < threads_; ++t) c += partial_[t];
    *cost = c;
    return std::isfinite(c);
  }

  double GradientMaxNorm() const {
    double m = 0.0;
    for (const Vec9& g : gc_) m = std::max(m, g.cwiseAbs().maxCoeff());
    for (const Eigen::Vector3d& g : gp_) m = std::max(m, g.cwiseAbs().maxCoeff());
    return m;
  }

  bool Cost(const std::vector<double>& cameras, const std::vector<double>& points, double* cost) {
    const int n = p_.num_observations();
    std::fill(partial_.begin(), partial_.end(), 0.0);
    std::vector<char> ok(threads_, 1);
    ParallelFor(threads_, n, [&](int begin, int end, int t) {
      double c = 0.0;
      for (int k = begin; k < end; ++k) {
        const BalObservation& o = p_.observations[k];
        double r[2];
        if (!Snavely::Compute(cameras.data() + kBalCameraSize * o.camera,
                              points.data() + kBalPointSize * o.point, o.uv, r, nullptr, nullptr)) {
          ok[t] = 0;
          return;
        }
        c += 0.5 * (r[0] * r[0] + r[1] * r[1]);
      }
      partial_[t] = c;
    });
    double c = 0.0;
    for (int t = 0; t < threads_; ++t) {
      if (!ok[t]) return false;
      c += partial_[t];
    }
    *cost = c;
    return std::isfinite(c);
  }

  static double Clamp(double d) { return std::min(std::max(d, kMinDiagonal), kMaxDiagonal); }

  // Solves (H + lambda D) dx = -g, D = clamped diag(H), by eliminating the points.
  bool ComputeStep(double lambda, Eigen::VectorXd* dc, std::vector<double>* dp) {
    const int nc = kBalCameraSize * num_cameras_;
    S_.resize(nc, nc);
    Eigen::VectorXd rhs(nc);
    Vinv_.resize(num_points_);
    std::vector<char> ok(threads_, 1);
    // Damped point blocks, their inverses and T = W V^-1 per observation.
    ParallelFor(threads_, num_points_, [&](int begin, int end, int t) {
      for (int j = begin; j < end; ++j) {
        Eigen::Matrix3d v = V_[j];
        for (int c = 0; c < 3; ++c) v(c, c) += lambda * Clamp(V_[j](c, c));
        Vinv_[j] = v.inverse();
        if (!Vinv_[j].allFinite()) ok[t] = 0;
        for (int a = track_start_[j]; a < track_start_[j + 1]; ++a) {
          const int k = track_obs_[a];
          T_[k].noalias() = W_[k].lazyProduct(Vinv_[j]);
        }
      }
    });
    for (const char v : ok) {
      if (!v) return false;
    }
    // The lower triangle of S, block (ca, cb) with ca >= cb. Thread t owns the block COLUMNS cb
    // with cb % threads == t (and the right-hand side of those cameras): S is column-major, so
    // no two threads write the same block or share more than a cache line at a column edge.
    S_.setZero();
    const int col_threads = std::min(threads_, num_cameras_);
    ParallelFor(
        col_threads, col_threads,
        [&](int t_begin, int t_end, int) {
          for (int t = t_begin; t < t_end; ++t) {
            for (int i = t; i < num_cameras_; i += col_threads) {
              Mat99 u = U_[i];
              for (int c = 0; c < kBalCameraSize; ++c) u(c, c) += lambda * Clamp(U_[i](c, c));
              S_.block<9, 9>(9 * i, 9 * i) = u;
              Vec9 b = -gc_[i];
              for (int a = cam_start_[i]; a < cam_start_[i + 1]; ++a) {
                const int k = cam_obs_[a];
                b.noalias() += T_[k] * gp_[p_.observations[k].point];
              }
              rhs.segment<9>(9 * i) = b;
            }
            for (int j = 0; j < num_points_; ++j) {
              const int begin = track_start_[j], end = track_start_[j + 1];
              for (int b = begin; b < end; ++b) {
                const int kb = track_obs_[b];
                const int cb = p_.observations[kb].camera;
                if (cb % col_threads != t) continue;
                double* column = S_.data() + static_cast<std::ptrdiff_t>(9 * cb) * nc;
                for (int a = begin; a < end; ++a) {
                  const int ka = track_obs_[a];
                  const int ca = p_.observations[ka].camera;
                  if (ca < cb) continue;
                  SubtractOuterProduct(T_[ka], W_[kb], column + 9 * ca, nc);
                }
              }
            }
          }
        },
        1);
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
    ParallelFor(threads_, num_points_, [&](int begin, int end, int) {
      for (int j = begin; j < end; ++j) {
        Eigen::Vector3d b = -gp_[j];
        for (int a = track_start_[j]; a < track_start_[j + 1]; ++a) {
          const int ka = track_obs_[a];
          b.noalias() -= W_[ka].transpose() * dc->segment<9>(9 * p_.observations[ka].camera);
        }
        Eigen::Map<Eigen::Vector3d>(dp->data() + 3 * j) = Vinv_[j] * b;
      }
    });
    return true;
  }

  // 1/2 (|r|^2 - |r + J dx|^2), the decrease the linear model predicts.
  double ModelCostChange(const Eigen::VectorXd& dc, const std::vector<double>& dp) {
    const int n = p_.num_observations();
    std::fill(partial_.begin(), partial_.end(), 0.0);
    ParallelFor(threads_, n, [&](int begin, int end, int t) {
      double change = 0.0;
      for (int k = begin; k < end; ++k) {
        const BalObservation& o = p_.observations[k];
        const Eigen::Vector2d jd =
            Jc_[k] * dc.segment<9>(9 * o.camera) +
            Jp_[k] * Eigen::Map<const Eigen::Vector3d>(dp.data() + 3 * o.point);
        const Eigen::Map<const Eigen::Vector2d> r(&r_[2 * k]);
        change -= r.dot(jd) + 0.5 * jd.squaredNorm();
      }
      partial_[t] = change;
    });
    double change = 0.0;
    for (int t = 0; t < threads_; ++t) change += partial_[t];
    return change;
  }

  BalProblem& p_;
  const BundleAdjusterOptions& options_;
  int num_cameras_ = 0, num_points_ = 0;
  std::vector<int> track_start_, track_obs_;  // observations of each point
  std::vector<int> cam_start_, cam_obs_;      // observations of each camera
  int threads_ = 1;
  std::vector<double> partial_;  // per-thread partial sums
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
