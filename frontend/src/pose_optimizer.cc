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
#include "cairn/factors/sqrt_information.h"

namespace cairn::frontend {

void PoseOptimizerOptions::Check() const {
  if (rounds < 1) throw std::invalid_argument("PoseOptimizerOptions.rounds must be >= 1");
  if (rounds_without_loss < 0) {
    throw std::invalid_argument("PoseOptimizerOptions.rounds_without_loss must be >= 0");
  }
  if (!(chi2_mono > 0) || !(chi2_stereo > 0) || !(chi2_depth > 0)) {
    throw std::invalid_argument("PoseOptimizerOptions.chi2_* must be > 0");
  }
  solver.Check("PoseOptimizerOptions.solver");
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
  // Whitening with factors::Whiten, S = diag(1 / sigma) for the pixel rows and 1 / depth_sigma for
  // the depth row. The pixel Jacobian is whitened before the chain rule: d r_w = S d_uv R_cb d_pb.
  const Eigen::Vector2d pixel_weights = Eigen::Vector2d::Constant(1.0 / o.sigma);
  auto project = [&](int camera, int row) {
    const Eigen::Matrix3d& R_cb = cam_from_body_rotation_[camera];
    const Eigen::Vector3d p_c = R_cb * p_b + cam_from_body_translation_[camera];
    Eigen::Vector2d uv;
    Eigen::Matrix<double, 2, 3> d_uv;
    if (!rig_.camera(camera).Project(p_c, &uv, want_jacobian ? &d_uv : nullptr)) return false;
    const Eigen::Vector2d& observed = row == 0 ? o.uv : *o.uv_right;
    out->residual.segment<2>(row) = uv - observed;
    factors::Whiten(pixel_weights.asDiagonal(), out->residual.segment<2>(row));
    if (want_jacobian) {
      factors::Whiten(pixel_weights.asDiagonal(), d_uv);
      out->jacobian.middleRows<2>(row) = d_uv * R_cb * d_pb;
    }
    if (row == 0 && o.depth) {
      const Eigen::Matrix<double, 1, 1> depth_weight(1.0 / o.depth_sigma);
      out->residual(2) = p_c.z() - *o.depth;
      factors::Whiten(depth_weight, out->residual.segment<1>(2));
      if (want_jacobian) {
        out->jacobian.row(2) = R_cb.row(2) * d_pb;
        factors::Whiten(depth_weight, out->jacobian.row(2));
      }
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

using Vector6 = Eigen::Matrix<double, 6, 1>;
using Matrix6 = Eigen::Matrix<double, 6, 6>;

// rho(s) of a squared whitened residual s with threshold b^2, and its IRLS weight rho'(s)
// (Ceres' conventions, factors/solver_options.h).
struct Robust {
  double rho;
  double weight;
};
Robust Loss(factors::RobustLoss loss, double s, double b2) {
  switch (loss) {
    case factors::RobustLoss::kNone:
      break;
    case factors::RobustLoss::kHuber: {
      if (s <= b2) break;
      const double root = std::sqrt(s);
      const double b = std::sqrt(b2);
      return {2.0 * b * root - b2, b / root};
    }
    case factors::RobustLoss::kCauchy:
      return {b2 * std::log1p(s / b2), 1.0 / (1.0 + s / b2)};
  }
  return {s, 1.0};
}

// Levenberg-Marquardt over the 6 tangent coordinates of SE3Manifold, one dense 6x6 system per
// iteration with hand-written residuals: with the points constant the problem is this small,
// and a ceres::Problem per round cost more than the solve (12 ms per stereo frame at ~800
// observations, against well under 1 ms here).
class PoseSolver {
 public:
  PoseSolver(const factors::CameraRig& rig, const std::vector<PoseObservation>& observations,
             const PoseOptimizerOptions& options, std::vector<bool>* inliers)
      : observations_(observations), options_(options), inliers_(*inliers), evaluator_(rig) {
    for (const PoseObservation& o : observations) {
      chi2_.push_back(o.uv_right ? options.chi2_stereo
                                 : (o.depth ? options.chi2_depth : options.chi2_mono));
    }
  }

  // One classification round from *pose: LM over the current inliers (robust or not), then every
  // observation re-classified. False when fewer than 3 inliers or the start cannot be evaluated.
  bool Round(bool robust, std::array<double, 7>* pose, PoseOptimizerSummary* summary) {
    int active = 0;
    for (bool inlier : inliers_) active += inlier ? 1 : 0;
    if (active < 3) return false;
    const factors::RobustLoss loss = robust ? options_.solver.loss : factors::RobustLoss::kNone;
    double cost = 0.0;
    Matrix6 H;
    Vector6 g;
    if (!NormalEquations(pose->data(), loss, &cost, &H, &g)) return false;
    Iterate(loss, pose, &cost, &H, &g, summary);
    summary->final_cost = cost;
    summary->success = true;
    Classify(pose->data());
    return true;
  }

 private:
  // Robust cost of the active set at pose `x` and the Gauss-Newton system (IRLS weights) in the
  // tangent space at x. Returns false when a residual cannot be evaluated.
  bool NormalEquations(const double* x, factors::RobustLoss loss, double* cost, Matrix6* H,
                       Vector6* g) {
    const factors::SE3d T = factors::SE3d::FromData(x);
    const Eigen::Matrix3d R_bw = T.rotation().Matrix().transpose();
    *cost = 0.0;
    H->setZero();
    g->setZero();
    for (size_t i = 0; i < observations_.size(); ++i) {
      if (!inliers_[i]) continue;
      if (!evaluator_.Evaluate(observations_[i], R_bw, T.translation(), &residual_, true)) {
        return false;
      }
      const int m = residual_.rows;
      const double s = residual_.residual.head(m).squaredNorm();
      const Robust rho = Loss(loss, s, chi2_[i]);
      *cost += 0.5 * rho.rho;
      const auto J = residual_.jacobian.topRows(m);
      H->noalias() += rho.weight * J.transpose() * J;
      g->noalias() += rho.weight * J.transpose() * residual_.residual.head(m);
    }
    return true;
  }

  // Damped steps from *pose (cost, H, g at *pose in, at the result out), at most
  // solver.max_iterations.
  void Iterate(factors::RobustLoss loss, std::array<double, 7>* pose, double* cost, Matrix6* H,
               Vector6* g, PoseOptimizerSummary* summary) {
    double lambda = 1e-4;
    for (int iteration = 0; iteration < options_.solver.max_iterations; ++iteration) {
      ++summary->iterations;
      Matrix6 damped = *H;
      damped.diagonal() += lambda * H->diagonal().cwiseMax(1e-9);
      const Vector6 delta = damped.ldlt().solve(-*g);
      if (!delta.allFinite()) break;
      manifold_.Plus(pose->data(), delta.data(), candidate_.data());
      // The system at the candidate comes with its cost: one evaluation per iteration.
      double new_cost = 0.0;
      if (NormalEquations(candidate_.data(), loss, &new_cost, &new_H_, &new_g_) &&
          new_cost <= *cost) {
        *pose = candidate_;
        const bool converged = *cost - new_cost <= options_.solver.function_tolerance * *cost ||
                               delta.norm() < options_.solver.parameter_tolerance;
        *cost = new_cost;
        *H = new_H_;
        *g = new_g_;
        lambda = std::max(lambda / 10.0, 1e-10);
        if (converged) break;
      } else {
        lambda *= 10.0;
        if (lambda > 1e8) break;
      }
    }
  }

  // Every observation is an inlier when it projects and passes its chi-square test at x.
  void Classify(const double* x) {
    const factors::SE3d T = factors::SE3d::FromData(x);
    const Eigen::Matrix3d R_bw = T.rotation().Matrix().transpose();
    for (size_t i = 0; i < observations_.size(); ++i) {
      const bool ok =
          evaluator_.Evaluate(observations_[i], R_bw, T.translation(), &residual_, false);
      inliers_[i] = ok && residual_.residual.head(residual_.rows).squaredNorm() <= chi2_[i];
    }
  }

  const std::vector<PoseObservation>& observations_;
  const PoseOptimizerOptions& options_;
  std::vector<bool>& inliers_;
  const internal::PoseResidualEvaluator evaluator_;
  const factors::SE3Manifold manifold_;
  std::vector<double> chi2_;  // per observation, by its residual dimension
  internal::PoseResidual residual_;
  std::array<double, 7> candidate_;
  Matrix6 new_H_;
  Vector6 new_g_;
};

void CheckObservations(const factors::CameraRig& rig,
                       const std::vector<PoseObservation>& observations) {
  for (size_t i = 0; i < observations.size(); ++i) {
    observations[i].CheckCameras(rig, "OptimizePose: observation " + std::to_string(i));
  }
}

}  // namespace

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
  CheckObservations(rig, observations);

  std::array<double, 7> pose;
  world_from_body->ToData(pose.data());
  PoseSolver solver(rig, observations, options, inliers);
  for (int round = 0; round < options.rounds; ++round) {
    const bool robust = round < options.rounds - options.rounds_without_loss;
    if (!solver.Round(robust, &pose, &summary)) break;
  }
  for (int i = 0; i < 7; ++i) {
    if (!std::isfinite(pose[i])) summary.success = false;
  }
  if (summary.success) *world_from_body = factors::SE3d::FromData(pose.data());
  for (int i = 0; i < n; ++i) summary.num_inliers += (*inliers)[i] ? 1 : 0;
  return summary;
}

}  // namespace cairn::frontend
