#include "cairn/sim/se3_spline.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <utility>

#include <ceres/autodiff_cost_function.h>
#include <ceres/manifold.h>
#include <ceres/problem.h>
#include <ceres/solver.h>

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include "cairn/core/strings.h"

namespace cairn::sim {
namespace {

using factors::SE3d;
using factors::SO3;
using factors::SO3d;

// Cumulative basis Bc_j(u), j = 1..3 (Bc_0 = 1), and its first and second derivatives in u.
struct CumulativeBasis {
  double b[3];
  double db[3];
  double ddb[3];
};

CumulativeBasis ComputeBasis(double u) {
  const double u2 = u * u;
  const double u3 = u2 * u;
  CumulativeBasis c;
  // Rows 1..3 of Mc = 1/6 [6 0 0 0; 5 3 -3 1; 1 3 3 -2; 0 0 0 1].
  c.b[0] = (5.0 + 3.0 * u - 3.0 * u2 + u3) / 6.0;
  c.b[1] = (1.0 + 3.0 * u + 3.0 * u2 - 2.0 * u3) / 6.0;
  c.b[2] = u3 / 6.0;
  c.db[0] = (3.0 - 6.0 * u + 3.0 * u2) / 6.0;
  c.db[1] = (3.0 + 6.0 * u - 6.0 * u2) / 6.0;
  c.db[2] = 3.0 * u2 / 6.0;
  c.ddb[0] = (-6.0 + 6.0 * u) / 6.0;
  c.ddb[1] = (6.0 - 12.0 * u) / 6.0;
  c.ddb[2] = u;
  return c;
}

// Non-cumulative uniform cubic basis B_j(u), j = 0..3 (the weights of p_i..p_{i+3}).
void PositionWeights(double u, double w[4]) {
  const double c[3] = {(5.0 + 3.0 * u - 3.0 * u * u + u * u * u) / 6.0,
                       (1.0 + 3.0 * u + 3.0 * u * u - 2.0 * u * u * u) / 6.0, u * u * u / 6.0};
  w[0] = 1.0 - c[0];
  w[1] = c[0] - c[1];
  w[2] = c[1] - c[2];
  w[3] = c[2];
}

// R(u) of one segment from its four control rotations and the cumulative basis values.
template <typename T>
SO3<T> SegmentRotation(const SO3<T>* R[4], const double* bc) {
  SO3<T> result = *R[0];
  for (int j = 1; j <= 3; ++j) {
    const typename SO3<T>::Vector3 d = (R[j - 1]->Inverse() * *R[j]).Log();
    result = result * SO3<T>::Exp(d * T(bc[j - 1]));
  }
  return result;
}

// Log(R(t_m)^-1 R_m) for one pose; parameters: the segment's four quaternions [x y z w].
struct RotationResidual {
  RotationResidual(const double* bc, const SO3d& measured)
      : bc_{bc[0], bc[1], bc[2]}, measured_(measured) {}
  template <typename T>
  bool operator()(const T* q0, const T* q1, const T* q2, const T* q3, T* residual) const {
    const SO3<T> R0 = SO3<T>::FromData(q0), R1 = SO3<T>::FromData(q1);
    const SO3<T> R2 = SO3<T>::FromData(q2), R3 = SO3<T>::FromData(q3);
    const SO3<T>* R[4] = {&R0, &R1, &R2, &R3};
    const SO3<T> spline = SegmentRotation(R, bc_);
    const typename SO3<T>::Vector3 r = (spline.Inverse() * measured_.Cast<T>()).Log();
    residual[0] = r.x();
    residual[1] = r.y();
    residual[2] = r.z();
    return true;
  }
  const double bc_[3];
  const SO3d measured_;
};

// w (Log(R_{k-1}^-1 R_k) - Log(R_k^-1 R_{k+1})).
struct RotationSmoothnessResidual {
  explicit RotationSmoothnessResidual(double weight) : weight_(weight) {}
  template <typename T>
  bool operator()(const T* q0, const T* q1, const T* q2, T* residual) const {
    const SO3<T> R0 = SO3<T>::FromData(q0), R1 = SO3<T>::FromData(q1);
    const SO3<T> R2 = SO3<T>::FromData(q2);
    const typename SO3<T>::Vector3 r =
        ((R0.Inverse() * R1).Log() - (R1.Inverse() * R2).Log()) * T(weight_);
    residual[0] = r.x();
    residual[1] = r.y();
    residual[2] = r.z();
    return true;
  }
  const double weight_;
};

// q or -q, whichever is closer to `previous` (sign continuity of stored quaternions).
SO3d SignContinuous(const SO3d& R, const SO3d& previous) {
  if (R.quaternion().coeffs().dot(previous.quaternion().coeffs()) >= 0.0) return R;
  return SO3d(Eigen::Quaterniond(-R.quaternion().coeffs()));
}

void MakeSignContinuous(std::vector<SO3d>* rotations) {
  for (std::size_t k = 1; k < rotations->size(); ++k) {
    (*rotations)[k] = SignContinuous((*rotations)[k], (*rotations)[k - 1]);
  }
}

// Geodesic interpolation R_a Exp(s Log(R_a^-1 R_b)); independent of the quaternion signs.
SO3d Interpolate(const SO3d& a, const SO3d& b, double s) {
  return a * SO3d::Exp((a.Inverse() * b).Log() * s);
}

}  // namespace

void SplineFitOptions::Check() const {
  if (!(knot_spacing > 0.0) || !std::isfinite(knot_spacing)) {
    throw std::invalid_argument("SplineFitOptions.knot_spacing must be finite and > 0 (got " +
                                core::FormatDouble(knot_spacing) + ")");
  }
  if (!(smoothing_weight >= 0.0) || !std::isfinite(smoothing_weight)) {
    throw std::invalid_argument("SplineFitOptions.smoothing_weight must be finite and >= 0 (got " +
                                core::FormatDouble(smoothing_weight) + ")");
  }
  if (max_iterations < 1) {
    throw std::invalid_argument("SplineFitOptions.max_iterations must be >= 1 (got " +
                                std::to_string(max_iterations) + ")");
  }
}

std::string SplineFitSummary::ToString() const {
  std::ostringstream s;
  s << "spline fit: " << num_poses << " poses, " << num_control_points
    << " control points, knot spacing " << knot_spacing << " s, position rmse " << position_rmse
    << " m (max " << position_max << "), rotation rmse " << rotation_rmse << " rad (max "
    << rotation_max << "), " << rotation_iterations << " iterations"
    << (rotation_converged ? "" : " (not converged)");
  return s.str();
}

SE3Spline::SE3Spline(double start_time, double knot_spacing, std::vector<SO3d> rotations,
                     std::vector<Eigen::Vector3d> positions)
    : start_time_(start_time),
      knot_spacing_(knot_spacing),
      rotations_(std::move(rotations)),
      positions_(std::move(positions)) {
  if (!std::isfinite(start_time_)) {
    throw std::invalid_argument("SE3Spline: start_time is not finite");
  }
  if (!(knot_spacing_ > 0.0) || !std::isfinite(knot_spacing_)) {
    throw std::invalid_argument("SE3Spline: knot_spacing must be finite and > 0 (got " +
                                core::FormatDouble(knot_spacing_) + ")");
  }
  if (rotations_.size() != positions_.size()) {
    throw std::invalid_argument("SE3Spline: " + std::to_string(rotations_.size()) +
                                " rotation control points but " +
                                std::to_string(positions_.size()) + " position control points");
  }
  if (rotations_.size() < 4) {
    throw std::invalid_argument("SE3Spline: at least 4 control points are needed (got " +
                                std::to_string(rotations_.size()) + ")");
  }
  for (std::size_t k = 0; k < rotations_.size(); ++k) {
    if (!rotations_[k].quaternion().coeffs().allFinite() || !positions_[k].allFinite()) {
      throw std::invalid_argument("SE3Spline: control point " + std::to_string(k) +
                                  " is not finite");
    }
  }
  MakeSignContinuous(&rotations_);
}

std::int64_t SE3Spline::start_ns() const { return std::llround(start_time_ * 1e9); }

std::int64_t SE3Spline::end_ns() const { return start_ns() + std::llround(duration() * 1e9); }

double SE3Spline::TimeFromNs(std::int64_t ns) const {
  return start_time_ + static_cast<double>(ns - start_ns()) * 1e-9;
}

void SE3Spline::Locate(double t, int* segment, double* u) const {
  const double s = (t - start_time_) / knot_spacing_;
  // 1 ns, plus the rounding of epoch-sized times (~0.24 us at 1.4e9 s), in segments.
  const double tolerance = (1e-9 + 8.0 * std::numeric_limits<double>::epsilon() *
                                       std::max(std::abs(start_time_), std::abs(end_time()))) /
                           knot_spacing_;
  const int n = num_segments();
  if (!(s >= -tolerance && s <= n + tolerance)) {
    throw std::out_of_range("SE3Spline: time " + core::FormatDouble(t) + " is outside [" +
                            core::FormatDouble(start_time()) + ", " +
                            core::FormatDouble(end_time()) + "]");
  }
  const double clamped = std::clamp(s, 0.0, static_cast<double>(n));
  const int i = std::min(static_cast<int>(std::floor(clamped)), n - 1);
  *segment = i;
  *u = clamped - i;
}

factors::SE3d SE3Spline::Pose(double t) const {
  int i;
  double u;
  Locate(t, &i, &u);
  const CumulativeBasis c = ComputeBasis(u);
  const SO3d* R[4] = {&rotations_[i], &rotations_[i + 1], &rotations_[i + 2], &rotations_[i + 3]};
  Eigen::Vector3d p = positions_[i];
  for (int j = 1; j <= 3; ++j) p += c.b[j - 1] * (positions_[i + j] - positions_[i + j - 1]);
  return SE3d(SegmentRotation(R, c.b), p);
}

SplineState SE3Spline::Evaluate(double t) const {
  int i;
  double u;
  Locate(t, &i, &u);
  const CumulativeBasis c = ComputeBasis(u);
  const double inv_dt = 1.0 / knot_spacing_;

  Eigen::Vector3d p = positions_[i];
  Eigen::Vector3d dp = Eigen::Vector3d::Zero();
  Eigen::Vector3d ddp = Eigen::Vector3d::Zero();
  SO3d R = rotations_[i];
  Eigen::Vector3d w = Eigen::Vector3d::Zero();
  Eigen::Vector3d dw = Eigen::Vector3d::Zero();
  for (int j = 1; j <= 3; ++j) {
    const Eigen::Vector3d dpos = positions_[i + j] - positions_[i + j - 1];
    p += c.b[j - 1] * dpos;
    dp += c.db[j - 1] * dpos;
    ddp += c.ddb[j - 1] * dpos;

    const Eigen::Vector3d d = (rotations_[i + j - 1].Inverse() * rotations_[i + j]).Log();
    const SO3d A = SO3d::Exp(c.b[j - 1] * d);
    const Eigen::Matrix3d At = A.Matrix().transpose();
    R = R * A;
    w = At * w + c.db[j - 1] * d;
    dw = At * dw + c.ddb[j - 1] * d + c.db[j - 1] * w.cross(d);
  }
  SplineState state;
  state.world_from_body = SE3d(R, p);
  state.angular_velocity = w * inv_dt;
  state.angular_acceleration = dw * (inv_dt * inv_dt);
  state.velocity = dp * inv_dt;
  state.acceleration = ddp * (inv_dt * inv_dt);
  return state;
}

namespace {

void CheckFitPoses(const std::vector<TimedPose>& poses) {
  if (poses.size() < 2) {
    throw std::invalid_argument("SE3Spline::Fit: at least 2 poses are needed (got " +
                                std::to_string(poses.size()) + ")");
  }
  for (std::size_t m = 0; m < poses.size(); ++m) {
    const TimedPose& pose = poses[m];
    if (!std::isfinite(pose.time) || !pose.world_from_body.translation().allFinite() ||
        !pose.world_from_body.rotation().quaternion().coeffs().allFinite()) {
      throw std::invalid_argument("SE3Spline::Fit: pose " + std::to_string(m) + " is not finite");
    }
    if (m > 0 && !(pose.time > poses[m - 1].time)) {
      throw std::invalid_argument("SE3Spline::Fit: pose " + std::to_string(m) + " time " +
                                  core::FormatDouble(pose.time) + " does not follow " +
                                  core::FormatDouble(poses[m - 1].time) +
                                  " (times must increase strictly)");
    }
  }
}

// The knot grid of a fit: n control points at t0 + (k - 1) dt, and each pose's segment and u.
struct FitGrid {
  double t0 = 0.0;
  double dt = 0.0;
  int num_segments = 0;
  int n = 0;
  std::vector<int> segment;
  std::vector<double> u;
};

FitGrid MakeFitGrid(const std::vector<TimedPose>& poses, double knot_spacing) {
  FitGrid grid;
  grid.t0 = poses.front().time;
  const double span = poses.back().time - grid.t0;
  grid.num_segments = std::max(1, static_cast<int>(std::ceil(span / knot_spacing - 1e-9)));
  grid.dt = span / grid.num_segments;
  grid.n = grid.num_segments + 3;
  grid.segment.resize(poses.size());
  grid.u.resize(poses.size());
  for (std::size_t m = 0; m < poses.size(); ++m) {
    const double s = std::clamp((poses[m].time - grid.t0) / grid.dt, 0.0,
                                static_cast<double>(grid.num_segments));
    grid.segment[m] = std::min(static_cast<int>(std::floor(s)), grid.num_segments - 1);
    grid.u[m] = s - grid.segment[m];
  }
  return grid;
}

// Positions: sparse normal equations of the linear least-squares problem (data term plus the
// second-difference smoothing term).
std::vector<Eigen::Vector3d> FitPositions(const std::vector<TimedPose>& poses, const FitGrid& grid,
                                          double smoothing_weight) {
  const int n = grid.n;
  std::vector<Eigen::Triplet<double>> triplets;
  triplets.reserve(poses.size() * 16 + n * 9);
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(n, 3);
  for (std::size_t m = 0; m < poses.size(); ++m) {
    double w[4];
    PositionWeights(grid.u[m], w);
    const int i = grid.segment[m];
    for (int a = 0; a < 4; ++a) {
      rhs.row(i + a) += w[a] * poses[m].world_from_body.translation().transpose();
      for (int b = 0; b < 4; ++b) triplets.emplace_back(i + a, i + b, w[a] * w[b]);
    }
  }
  const double w2 = smoothing_weight * smoothing_weight;
  const double second_difference[3] = {1.0, -2.0, 1.0};
  for (int k = 1; k + 1 < n; ++k) {
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b) {
        triplets.emplace_back(k - 1 + a, k - 1 + b,
                              w2 * second_difference[a] * second_difference[b]);
      }
    }
  }
  // A tiny ridge keeps the system definite when the smoothing weight is 0 and a control point
  // sees no pose.
  for (int k = 0; k < n; ++k) triplets.emplace_back(k, k, 1e-12);
  Eigen::SparseMatrix<double> normal(n, n);
  normal.setFromTriplets(triplets.begin(), triplets.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(normal);
  if (solver.info() != Eigen::Success) {
    throw std::invalid_argument("SE3Spline::Fit: the position problem is singular");
  }
  const Eigen::MatrixXd solution = solver.solve(rhs);
  std::vector<Eigen::Vector3d> positions(n);
  for (int k = 0; k < n; ++k) positions[k] = solution.row(k).transpose();
  return positions;
}

// Rotations: geodesic resampling at the control-point times, linear extrapolation on SO(3) at
// both ends, R_0 = R_1 (R_1^-1 R_2)^-1 and R_{n-1} = R_{n-2} (R_{n-3}^-1 R_{n-2}).
std::vector<SO3d> ResampleRotations(const std::vector<TimedPose>& poses, const FitGrid& grid) {
  const int n = grid.n;
  std::vector<SO3d> rotations(n);
  std::size_t m = 0;
  for (int k = 1; k + 1 < n; ++k) {
    const double tau = std::min(grid.t0 + (k - 1) * grid.dt, poses.back().time);
    while (m + 2 < poses.size() && poses[m + 1].time <= tau) ++m;
    const double ta = poses[m].time, tb = poses[m + 1].time;
    const double s = std::clamp((tau - ta) / (tb - ta), 0.0, 1.0);
    rotations[k] = Interpolate(poses[m].world_from_body.rotation(),
                               poses[m + 1].world_from_body.rotation(), s);
  }
  rotations[0] = rotations[1] * (rotations[1].Inverse() * rotations[2]).Inverse();
  rotations[n - 1] = rotations[n - 2] * (rotations[n - 3].Inverse() * rotations[n - 2]);
  MakeSignContinuous(&rotations);
  return rotations;
}

// Refines the rotation control points with Ceres (data residuals on the cumulative basis, and the
// smoothness residuals when smoothing_weight > 0).
void RefineRotations(const std::vector<TimedPose>& poses, const FitGrid& grid,
                     const SplineFitOptions& options, std::vector<SO3d>* rotations,
                     SplineFitSummary* result) {
  const int n = grid.n;
  std::vector<Eigen::Vector4d> q(n);
  for (int k = 0; k < n; ++k) (*rotations)[k].ToData(q[k].data());
  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  ceres::EigenQuaternionManifold manifold;
  for (std::size_t m = 0; m < poses.size(); ++m) {
    const CumulativeBasis c = ComputeBasis(grid.u[m]);
    const int i = grid.segment[m];
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<RotationResidual, 3, 4, 4, 4, 4>(
                                 new RotationResidual(c.b, poses[m].world_from_body.rotation())),
                             nullptr, q[i].data(), q[i + 1].data(), q[i + 2].data(),
                             q[i + 3].data());
  }
  if (options.smoothing_weight > 0.0) {
    for (int k = 1; k + 1 < n; ++k) {
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<RotationSmoothnessResidual, 3, 4, 4, 4>(
              new RotationSmoothnessResidual(options.smoothing_weight)),
          nullptr, q[k - 1].data(), q[k].data(), q[k + 1].data());
    }
  }
  for (int k = 0; k < n; ++k) {
    if (problem.HasParameterBlock(q[k].data())) problem.SetManifold(q[k].data(), &manifold);
  }
  ceres::Solver::Options solver_options;
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.linear_solver_type =
      ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE) ||
              ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::EIGEN_SPARSE)
          ? ceres::SPARSE_NORMAL_CHOLESKY
          : ceres::DENSE_QR;
  solver_options.function_tolerance = 1e-12;
  solver_options.gradient_tolerance = 1e-14;
  solver_options.parameter_tolerance = 1e-12;
  solver_options.num_threads = 1;
  ceres::Solver::Summary solver_summary;
  ceres::Solve(solver_options, &problem, &solver_summary);
  result->rotation_iterations = static_cast<int>(solver_summary.iterations.size()) - 1;
  result->rotation_converged = solver_summary.termination_type == ceres::CONVERGENCE;
  for (int k = 0; k < n; ++k) (*rotations)[k] = SO3d::FromData(q[k].data());
}

// The fit's residuals at the input poses (RMSE and max of position and rotation errors).
void MeasureFit(const SE3Spline& spline, const std::vector<TimedPose>& poses,
                SplineFitSummary* result) {
  double sum_p = 0.0, sum_r = 0.0;
  for (const TimedPose& pose : poses) {
    const SE3d fitted = spline.Pose(pose.time);
    const double ep = (fitted.translation() - pose.world_from_body.translation()).norm();
    const double er = (fitted.rotation().Inverse() * pose.world_from_body.rotation()).Log().norm();
    sum_p += ep * ep;
    sum_r += er * er;
    result->position_max = std::max(result->position_max, ep);
    result->rotation_max = std::max(result->rotation_max, er);
  }
  result->position_rmse = std::sqrt(sum_p / poses.size());
  result->rotation_rmse = std::sqrt(sum_r / poses.size());
}

}  // namespace

SE3Spline SE3Spline::Fit(const std::vector<TimedPose>& poses, const SplineFitOptions& options,
                         SplineFitSummary* summary) {
  options.Check();
  CheckFitPoses(poses);
  const FitGrid grid = MakeFitGrid(poses, options.knot_spacing);
  std::vector<Eigen::Vector3d> positions = FitPositions(poses, grid, options.smoothing_weight);
  std::vector<SO3d> rotations = ResampleRotations(poses, grid);
  SplineFitSummary result;
  if (options.refine_rotations) RefineRotations(poses, grid, options, &rotations, &result);

  SE3Spline spline(grid.t0, grid.dt, std::move(rotations), std::move(positions));
  if (summary != nullptr) {
    result.num_poses = static_cast<int>(poses.size());
    result.num_control_points = grid.n;
    result.knot_spacing = grid.dt;
    MeasureFit(spline, poses, &result);
    *summary = result;
  }
  return spline;
}

void ProceduralTrajectoryOptions::Check() const {
  if (!(duration > 0.0) || !std::isfinite(duration)) {
    throw std::invalid_argument(
        "ProceduralTrajectoryOptions.duration must be finite and > 0 (got " +
        core::FormatDouble(duration) + ")");
  }
  if (!std::isfinite(start_time)) {
    throw std::invalid_argument("ProceduralTrajectoryOptions.start_time is not finite");
  }
  if (!(knot_spacing > 0.0) || !std::isfinite(knot_spacing)) {
    throw std::invalid_argument(
        "ProceduralTrajectoryOptions.knot_spacing must be finite and > 0 (got " +
        core::FormatDouble(knot_spacing) + ")");
  }
  if (!room_min.allFinite() || !room_max.allFinite() ||
      !(room_max.array() > room_min.array()).all()) {
    throw std::invalid_argument(
        "ProceduralTrajectoryOptions.room_min/room_max must be finite with room_max > room_min");
  }
  if (!(amplitude_fraction > 0.0 && amplitude_fraction < 0.5)) {
    throw std::invalid_argument(
        "ProceduralTrajectoryOptions.amplitude_fraction must be in (0, 0.5) (got " +
        core::FormatDouble(amplitude_fraction) + ")");
  }
  if (!std::isfinite(height)) {
    throw std::invalid_argument("ProceduralTrajectoryOptions.height is not finite");
  }
  if (!std::isfinite(phase)) {
    throw std::invalid_argument("ProceduralTrajectoryOptions.phase is not finite");
  }
}

SE3Spline MakeProceduralTrajectory(const ProceduralTrajectoryOptions& options) {
  options.Check();
  constexpr double kTwoPi = 6.283185307179586;
  const Eigen::Vector3d size = options.room_max - options.room_min;
  const Eigen::Vector3d centre = 0.5 * (options.room_min + options.room_max);
  const double ax = options.amplitude_fraction * size.x();
  const double ay = options.amplitude_fraction * size.y();
  const double margin = std::min(0.5, 0.25 * size.z());
  const double cz =
      std::clamp(options.room_min.z() + options.height, options.room_min.z() + margin + 0.3,
                 options.room_max.z() - margin - 0.3);
  const double az = std::min(0.3, std::max(0.0, 0.25 * size.z() - 0.1));
  const double phi = options.phase;
  // Body axes in the world at yaw = pitch = roll = 0: +z (forward) = world +x, +x (up) = world +z,
  // +y (right) = world -y.
  Eigen::Matrix3d base;
  base << 0, 0, 1, 0, -1, 0, 1, 0, 0;
  auto pose_at = [&](double s) {
    const Eigen::Vector3d p(centre.x() + ax * (0.85 * std::sin(kTwoPi * s / 12.0 + phi) +
                                               0.15 * std::sin(kTwoPi * s / 6.3 + 2.0 * phi)),
                            centre.y() + ay * (0.85 * std::sin(kTwoPi * s / 11.0 + 1.3 + phi) +
                                               0.15 * std::sin(kTwoPi * s / 4.9 + 0.4)),
                            cz + az * std::sin(kTwoPi * s / 8.1 + phi));
    const double yaw = phi + kTwoPi * s / 32.0 + 0.6 * std::sin(kTwoPi * s / 10.3);
    const double pitch = -0.05 + 0.12 * std::sin(kTwoPi * s / 7.7 + 0.5);
    const double roll = 0.07 * std::sin(kTwoPi * s / 5.3 + 1.1);
    const Eigen::Matrix3d R =
        Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
        Eigen::AngleAxisd(-pitch, Eigen::Vector3d::UnitY()).toRotationMatrix() * base *
        Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    return SE3d(SO3d::FromMatrix(R), p);
  };
  const int num_segments =
      std::max(1, static_cast<int>(std::ceil(options.duration / options.knot_spacing - 1e-9)));
  const double dt = options.duration / num_segments;
  std::vector<SO3d> rotations;
  std::vector<Eigen::Vector3d> positions;
  for (int k = 0; k < num_segments + 3; ++k) {
    const SE3d pose = pose_at((k - 1) * dt);
    rotations.push_back(pose.rotation());
    positions.push_back(pose.translation());
  }
  return SE3Spline(options.start_time, dt, std::move(rotations), std::move(positions));
}

}  // namespace cairn::sim
