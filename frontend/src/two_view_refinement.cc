// Sim(3) / SE(3) refinement of cam1_from_cam2 by two-way reprojection errors (ORB-SLAM's
// OptimizeSim3); geometric_solvers.h, section 4.
#include <cmath>
#include <limits>
#include <string_view>
#include <type_traits>
#include <vector>

#include <ceres/autodiff_cost_function.h>
#include <ceres/loss_function.h>
#include <ceres/problem.h>

#include "cairn/core/check.h"
#include "cairn/core/strings.h"
#include "cairn/factors/camera.h"
#include "cairn/factors/pose_manifold.h"
#include "cairn/factors/reprojection_factors.h"
#include "cairn/factors/sqrt_information.h"
#include "cairn/frontend/geometric_solvers.h"
#include "geometric_ransac.h"

namespace cairn::frontend {

namespace {

// r = pi(p) - uv_observed (2, pixels, unwhitened) with p = S * point (image 1, kInverse = false)
// or p = S^-1 * point (image 2, kInverse = true); S = cam1_from_cam2, a Group<T> block
// (factors::Sim3 [qx qy qz qw tx ty tz s] or factors::SE3 [qx qy qz qw tx ty tz]).
template <typename CameraModel, template <typename> class Group, bool kInverse>
class TransferReprojectionError {
 public:
  TransferReprojectionError(const factors::ModelIntrinsics<CameraModel>& intrinsics,
                            const Eigen::Vector3d& point, const Eigen::Vector2d& uv_observed)
      : intrinsics_(intrinsics), point_(point), uv_observed_(uv_observed) {}

  template <typename T>
  bool operator()(const T* cam1_from_cam2, T* residuals) const {
    const Group<T> S = Group<T>::FromData(cam1_from_cam2);
    const Eigen::Matrix<T, 3, 1> point = point_.cast<T>();
    const Eigen::Matrix<T, 3, 1> p = kInverse ? S.Inverse() * point : S * point;
    T params[CameraModel::kNumParams];
    for (int i = 0; i < CameraModel::kNumParams; ++i) params[i] = T(intrinsics_[i]);
    T uv[2];
    if (!CameraModel::Project(params, p.data(), uv)) return false;
    residuals[0] = uv[0] - T(uv_observed_[0]);
    residuals[1] = uv[1] - T(uv_observed_[1]);
    return true;
  }

 private:
  const factors::ModelIntrinsics<CameraModel> intrinsics_;
  const Eigen::Vector3d point_;
  const Eigen::Vector2d uv_observed_;
};

// The whitened (1 / sigma) autodiff cost of one direction of one match, for `camera`'s model.
template <template <typename> class Group, bool kInverse>
ceres::CostFunction* MakeTransferCost(const factors::Camera& camera, const Eigen::Vector3d& point,
                                      const Eigen::Vector2d& uv, double sigma) {
  constexpr int kAmbient = Group<double>::kAmbient;
  return factors::VisitCameraModel(camera.model_type(), [&](auto model) -> ceres::CostFunction* {
    using Model = decltype(model);
    using Functor = TransferReprojectionError<Model, Group, kInverse>;
    using Cost = ceres::AutoDiffCostFunction<Functor, 2, kAmbient>;
    const factors::ModelIntrinsics<Model> intrinsics =
        Eigen::Map<const factors::ModelIntrinsics<Model>>(camera.params().data());
    return new factors::DiagonalSqrtInformationWeighted<Cost, 2, kAmbient>(
        Eigen::Vector2d::Constant(1.0 / sigma), new Functor(intrinsics, point, uv));
  });
}

factors::Sim3d AsSim3(const factors::Sim3d& S) { return S; }
factors::Sim3d AsSim3(const factors::SE3d& T) { return factors::Sim3d(T); }

class TwoViewRefiner {
 public:
  TwoViewRefiner(const std::vector<KeyframeMatch>& matches, const factors::Camera& camera1,
                 const factors::Camera& camera2, const TwoViewRefinementOptions& options)
      : matches_(matches), camera1_(camera1), camera2_(camera2), options_(options) {}

  // Matches with both e1 and e2 below `chi2_bound` under S.
  std::vector<int> Classify(const factors::Sim3d& S, double chi2_bound) const {
    std::vector<int> selected;
    for (std::size_t i = 0; i < matches_.size(); ++i) {
      const TwoWayChi2 chi2 = EvaluateTwoWayChi2(matches_[i], camera1_, camera2_, S);
      if (chi2.in_image1 < chi2_bound && chi2.in_image2 < chi2_bound) {
        selected.push_back(static_cast<int>(i));
      }
    }
    return selected;
  }

  // At most max_iterations Ceres iterations over `active` from *transform; false when unusable.
  template <template <typename> class Group>
  bool Solve(const std::vector<int>& active, int max_iterations, Group<double>* transform,
             int* iterations) const {
    using Manifold =
        std::conditional_t<Group<double>::kDof == 7, factors::Sim3Manifold, factors::SE3Manifold>;
    Manifold manifold;
    ceres::HuberLoss loss(std::sqrt(options_.chi2_threshold));
    ceres::Problem problem(internal::BorrowingProblemOptions());
    double x[Group<double>::kAmbient];
    transform->ToData(x);
    for (int i : active) {
      const KeyframeMatch& m = matches_[i];
      problem.AddResidualBlock(
          MakeTransferCost<Group, false>(camera1_, m.point_in_cam2, m.uv1, m.sigma1), &loss, x);
      problem.AddResidualBlock(
          MakeTransferCost<Group, true>(camera2_, m.point_in_cam1, m.uv2, m.sigma2), &loss, x);
    }
    problem.SetManifold(x, &manifold);
    if (!internal::SolveSmallProblem(&problem, max_iterations, iterations)) return false;
    *transform = Group<double>::FromData(x);
    return true;
  }

  template <template <typename> class Group>
  GeometricEstimate<Group<double>> Refine(const Group<double>& initial) const {
    using Transform = Group<double>;
    std::vector<Eigen::Vector3d> in_cam1, in_cam2;
    internal::SplitPoints(matches_, &in_cam1, &in_cam2);
    GeometricEstimate<Transform> result;
    const int n = static_cast<int>(matches_.size());
    if (!internal::CheckPointCount(n, 3, options_.min_inliers, &result)) return result;
    if (internal::IsCollinear(in_cam1, {}) || internal::IsCollinear(in_cam2, {})) {
      return internal::Failed<Transform>(GeometricFailure::kDegenerate, "the points are collinear");
    }
    // Stage 1: every match both of whose points project at the start (Huber tames the rest).
    constexpr double kInfinity = std::numeric_limits<double>::infinity();
    std::vector<int> active = Classify(AsSim3(initial), kInfinity);
    Transform transform = initial;
    int iterations = 0;
    if (static_cast<int>(active.size()) < 3) {
      return internal::Failed<Transform>(
          GeometricFailure::kTooFewInliers,
          core::StrCat(active.size(), " matches project into both images at the start"));
    }
    if (!Solve<Group>(active, options_.first_iterations, &transform, &iterations)) {
      return internal::Failed<Transform>(GeometricFailure::kRefinementFailed,
                                         "the first refinement stage failed");
    }
    // Stage 2: the inliers of stage 1 only.
    active = Classify(AsSim3(transform), options_.chi2_threshold);
    if (options_.second_iterations > 0 && static_cast<int>(active.size()) >= 3 &&
        !Solve<Group>(active, options_.second_iterations, &transform, &iterations)) {
      return internal::Failed<Transform>(GeometricFailure::kRefinementFailed,
                                         "the second refinement stage failed");
    }
    return internal::Finish(transform, Classify(AsSim3(transform), options_.chi2_threshold),
                            iterations, options_.min_inliers, in_cam2);
  }

 private:
  const std::vector<KeyframeMatch>& matches_;
  const factors::Camera& camera1_;
  const factors::Camera& camera2_;
  const TwoViewRefinementOptions& options_;
};

}  // namespace

SimilarityEstimate RefineSimilarity(const std::vector<KeyframeMatch>& matches,
                                    const factors::Camera& camera1, const factors::Camera& camera2,
                                    const factors::Sim3d& initial,
                                    const TwoViewRefinementOptions& options) {
  options.Check();
  internal::RequireValidMatches("RefineSimilarity", matches);
  core::Require(
      initial.scale() > 0 && std::isfinite(initial.scale()) && initial.translation().allFinite(),
      "RefineSimilarity: initial must be finite with a positive scale");
  return TwoViewRefiner(matches, camera1, camera2, options).Refine<factors::Sim3>(initial);
}

PoseEstimate RefineRigid(const std::vector<KeyframeMatch>& matches, const factors::Camera& camera1,
                         const factors::Camera& camera2, const factors::SE3d& initial,
                         const TwoViewRefinementOptions& options) {
  options.Check();
  internal::RequireValidMatches("RefineRigid", matches);
  core::Require(initial.translation().allFinite(), "RefineRigid: initial must be finite");
  return TwoViewRefiner(matches, camera1, camera2, options).Refine<factors::SE3>(initial);
}

}  // namespace cairn::frontend
