#include "cairn/frontend/pose_optimizer.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>

#include "cairn/factors/camera.h"
#include "cairn/factors/pose_manifold.h"
#include "cairn/factors/so3.h"

namespace cairn::frontend {

void PoseOptimizerOptions::Check() const {
  if (rounds < 1) throw std::invalid_argument("PoseOptimizerOptions::rounds must be >= 1");
  if (iterations_per_round < 1) {
    throw std::invalid_argument("PoseOptimizerOptions::iterations_per_round must be >= 1");
  }
  if (rounds_without_loss < 0) {
    throw std::invalid_argument("PoseOptimizerOptions::rounds_without_loss must be >= 0");
  }
  if (!(chi2_mono > 0) || !(chi2_stereo > 0) || !(chi2_depth > 0)) {
    throw std::invalid_argument("PoseOptimizerOptions::chi2_* must be > 0");
  }
}

namespace internal {

PoseResidualEvaluator::PoseResidualEvaluator(const factors::CameraRig& rig) : rig_(rig) {
  for (int c = 0; c < rig.num_cameras(); ++c) {
    const factors::SE3d cam_from_body = rig.body_from_cam(c).Inverse();
    cam_from_body_rotation_.push_back(cam_from_body.rotation().Matrix());
    cam_from_body_translation_.push_back(cam_from_body.translation());
  }
}

bool PoseResidualEvaluator::Evaluate(const PoseObservation& o,
                                     const Eigen::Matrix3d& body_from_world_rotation,
                                     const Eigen::Vector3d& world_from_body_translation,
                                     PoseResidual* out, bool want_jacobian) const {
  const Eigen::Vector3d p_b =
      body_from_world_rotation * (o.point_in_world - world_from_body_translation);
  // d p_b / d [rho; phi] = [-I, [p_b]x] for world_from_body * Exp([rho; phi]).
  Eigen::Matrix<double, 3, 6> d_pb;
  if (want_jacobian) {
    d_pb.leftCols<3>() = -Eigen::Matrix3d::Identity();
    d_pb.rightCols<3>() = factors::SO3d::Hat(p_b);
  }
  const double inv_sigma = 1.0 / o.sigma;
  auto project = [&](int camera, int row) {
    const Eigen::Matrix3d& R_cb = cam_from_body_rotation_[camera];
    const Eigen::Vector3d p_c = R_cb * p_b + cam_from_body_translation_[camera];
    Eigen::Vector2d uv;
    Eigen::Matrix<double, 2, 3> d_uv;
    if (!rig_.camera(camera).Project(p_c, &uv, want_jacobian ? &d_uv : nullptr)) return false;
    const Eigen::Vector2d& observed = row == 0 ? o.uv : *o.uv_right;
    out->residual.segment<2>(row) = inv_sigma * (uv - observed);
    if (want_jacobian) out->jacobian.middleRows<2>(row) = inv_sigma * d_uv * R_cb * d_pb;
    if (row == 0 && o.depth) {
      out->residual(2) = (p_c.z() - *o.depth) / o.depth_sigma;
      if (want_jacobian) out->jacobian.row(2) = (R_cb.row(2) * d_pb) / o.depth_sigma;
    }
    return true;
  };
  out->rows = o.uv_right ? 4 : (o.depth ? 3 : 2);
  if (!project(o.camera_index, 0)) return false;
  if (o.uv_right && !project(o.right_camera_index, 2)) return false;
  return out->residual.head(out->rows).allFinite();
}

}  // namespace internal

namespace {

// Huber's rho(s) of a squared residual s with threshold b^2, and its IRLS weight rho'(s)
// (Ceres' HuberLoss convention: rho(s) = s for s <= b^2, 2 b sqrt(s) - b^2 beyond).
struct Robust {
  double rho;
  double weight;
};
Robust Huber(double s, double b2, bool robust) {
  if (!robust || s <= b2) return {s, 1.0};
  const double root = std::sqrt(s);
  const double b = std::sqrt(b2);
  return {2.0 * b * root - b2, b / root};
}

}  // namespace

// Levenberg-Marquardt over the 6 tangent coordinates of SE3Manifold, one dense 6x6 system per
// iteration with hand-written residuals: with the points constant the problem is this small,
// and a ceres::Problem per round cost more than the solve (12 ms per stereo frame at ~800
// observations, against well under 1 ms here).
PoseOptimizerSummary OptimizePose(const factors::CameraRig& rig,
                                  const std::vector<PoseObservation>& observations,
                                  const PoseOptimizerOptions& options,
                                  factors::SE3d* world_from_body, std::vector<bool>* inliers) {
  options.Check();
  const int n = static_cast<int>(observations.size());
  PoseOptimizerSummary summary;
  summary.num_observations = n;
  inliers->assign(n, true);
  if (n == 0) return summary;

  std::vector<double> chi2(n);
  for (int i = 0; i < n; ++i) {
    const PoseObservation& o = observations[i];
    if (o.camera_index < 0 || o.camera_index >= rig.num_cameras() ||
        (o.uv_right && (o.right_camera_index < 0 || o.right_camera_index >= rig.num_cameras()))) {
      throw std::invalid_argument("OptimizePose: observation " + std::to_string(i) +
                                  " has a camera index outside the rig");
    }
    chi2[i] = o.uv_right ? options.chi2_stereo : (o.depth ? options.chi2_depth : options.chi2_mono);
  }

  using Vector6 = Eigen::Matrix<double, 6, 1>;
  using Matrix6 = Eigen::Matrix<double, 6, 6>;
  const factors::SE3Manifold manifold;
  std::array<double, 7> pose;
  world_from_body->ToData(pose.data());

  const internal::PoseResidualEvaluator evaluator(rig);
  internal::PoseResidual residual;
  // Robust cost of the active set at pose `x` and the Gauss-Newton system (IRLS weights) in the
  // tangent space at x. Returns false when a residual cannot be evaluated.
  auto evaluate = [&](const double* x, bool robust, double* cost, Matrix6* H, Vector6* g) {
    const factors::SE3d T = factors::SE3d::FromData(x);
    const Eigen::Matrix3d R_bw = T.rotation().Matrix().transpose();
    *cost = 0.0;
    H->setZero();
    g->setZero();
    for (int i = 0; i < n; ++i) {
      if (!(*inliers)[i]) continue;
      if (!evaluator.Evaluate(observations[i], R_bw, T.translation(), &residual, true)) {
        return false;
      }
      const int m = residual.rows;
      const double s = residual.residual.head(m).squaredNorm();
      const Robust huber = Huber(s, chi2[i], robust);
      *cost += 0.5 * huber.rho;
      const auto J = residual.jacobian.topRows(m);
      H->noalias() += huber.weight * J.transpose() * J;
      g->noalias() += huber.weight * J.transpose() * residual.residual.head(m);
    }
    return true;
  };

  // Ceres' default function tolerance; the step tolerance is in radians and metres.
  constexpr double kFunctionTolerance = 1e-6;
  constexpr double kStepTolerance = 1e-9;
  std::array<double, 7> candidate;
  Matrix6 new_H;
  Vector6 new_g;
  for (int round = 0; round < options.rounds; ++round) {
    const bool robust = round < options.rounds - options.rounds_without_loss;
    int active = 0;
    for (int i = 0; i < n; ++i) active += (*inliers)[i] ? 1 : 0;
    if (active < 3) break;
    double cost = 0.0;
    Matrix6 H;
    Vector6 g;
    if (!evaluate(pose.data(), robust, &cost, &H, &g)) break;
    double lambda = 1e-4;
    for (int iteration = 0; iteration < options.iterations_per_round; ++iteration) {
      ++summary.iterations;
      Matrix6 damped = H;
      damped.diagonal() += lambda * H.diagonal().cwiseMax(1e-9);
      const Vector6 delta = damped.ldlt().solve(-g);
      if (!delta.allFinite()) break;
      manifold.Plus(pose.data(), delta.data(), candidate.data());
      // The system at the candidate comes with its cost: one evaluation per iteration.
      double new_cost = 0.0;
      if (evaluate(candidate.data(), robust, &new_cost, &new_H, &new_g) && new_cost <= cost) {
        pose = candidate;
        const bool converged =
            cost - new_cost <= kFunctionTolerance * cost || delta.norm() < kStepTolerance;
        cost = new_cost;
        H = new_H;
        g = new_g;
        lambda = std::max(lambda / 10.0, 1e-10);
        if (converged) break;
      } else {
        lambda *= 10.0;
        if (lambda > 1e8) break;
      }
    }
    summary.final_cost = cost;
    summary.success = true;
    // Re-classify every observation at the new pose.
    const factors::SE3d T = factors::SE3d::FromData(pose.data());
    const Eigen::Matrix3d R_bw = T.rotation().Matrix().transpose();
    for (int i = 0; i < n; ++i) {
      const bool ok = evaluator.Evaluate(observations[i], R_bw, T.translation(), &residual, false);
      (*inliers)[i] = ok && residual.residual.head(residual.rows).squaredNorm() <= chi2[i];
    }
  }
  for (int i = 0; i < 7; ++i) {
    if (!std::isfinite(pose[i])) summary.success = false;
  }
  if (summary.success) *world_from_body = factors::SE3d::FromData(pose.data());
  for (int i = 0; i < n; ++i) summary.num_inliers += (*inliers)[i] ? 1 : 0;
  return summary;
}

}  // namespace cairn::frontend
