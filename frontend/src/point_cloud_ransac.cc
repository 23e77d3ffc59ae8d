// 3D-3D estimators: SE(3) by OpenGV's Arun PointCloudSacProblem, Sim(3) by a sample-consensus
// problem of our own (Umeyama, ORB-SLAM's two-way reprojection test); geometric_solvers.h,
// sections 2 and 3.
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <Eigen/Geometry>
#include <opengv/point_cloud/PointCloudAdapter.hpp>
#include <opengv/point_cloud/methods.hpp>
#include <opengv/sac/SampleConsensusProblem.hpp>
#include <opengv/sac_problems/point_cloud/PointCloudSacProblem.hpp>

#include "cairn/frontend/geometric_solvers.h"
#include "geometric_ransac.h"

namespace cairn::frontend {

namespace {

// Sim(3) hypotheses cam1_from_cam2 from 3 matches (Umeyama, PAMI 1991; without scale when
// fix_scale); distance = max(e1, e2) of EvaluateTwoWayChi2, so that "distance < chi2_threshold"
// is ORB-SLAM's test of both images.
class SimilaritySacProblem final : public opengv::sac::SampleConsensusProblem<factors::Sim3d> {
 public:
  SimilaritySacProblem(const std::vector<KeyframeMatch>& matches, const factors::Camera& camera1,
                       const factors::Camera& camera2, bool fix_scale)
      : SampleConsensusProblem(/*randomSeed=*/false),
        matches_(matches),
        camera1_(camera1),
        camera2_(camera2),
        fix_scale_(fix_scale) {
    setUniformIndices(static_cast<int>(matches.size()));
  }

  int getSampleSize() const override { return 3; }

  bool computeModelCoefficients(const std::vector<int>& indices, model_t& model) const override {
    Eigen::Matrix3Xd in_cam2(3, indices.size()), in_cam1(3, indices.size());
    for (std::size_t k = 0; k < indices.size(); ++k) {
      in_cam2.col(k) = matches_[indices[k]].point_in_cam2;
      in_cam1.col(k) = matches_[indices[k]].point_in_cam1;
    }
    // in_cam1 ~ T * in_cam2 with T = [s R, t; 0, 1].
    const Eigen::Matrix4d T = Eigen::umeyama(in_cam2, in_cam1, !fix_scale_);
    if (!T.allFinite()) return false;
    const Eigen::Matrix3d sR = T.topLeftCorner<3, 3>();
    const double s = fix_scale_ ? 1.0 : std::cbrt(sR.determinant());
    if (!(s > 0.0) || !std::isfinite(s)) return false;
    model = factors::Sim3d(factors::SO3d::FromMatrix(sR / s), T.topRightCorner<3, 1>(), s);
    return true;
  }

  void getSelectedDistancesToModel(const model_t& model, const std::vector<int>& indices,
                                   std::vector<double>& scores) const override {
    for (int i : indices) {
      const TwoWayChi2 chi2 = EvaluateTwoWayChi2(matches_[i], camera1_, camera2_, model);
      scores.push_back(std::max(chi2.in_image1, chi2.in_image2));
    }
  }

  void optimizeModelCoefficients(const std::vector<int>& inliers, const model_t& model,
                                 model_t& optimized) override {
    if (!computeModelCoefficients(inliers, optimized)) optimized = model;
  }

 private:
  const std::vector<KeyframeMatch>& matches_;
  const factors::Camera& camera1_;
  const factors::Camera& camera2_;
  const bool fix_scale_;
};

factors::SE3d ToSE3(const opengv::transformation_t& T) {
  return factors::SE3d(factors::SO3d::FromMatrix(T.leftCols<3>()), T.col(3));
}

// False and *out = kDegenerate when either point set is collinear.
template <typename Transform>
bool CheckSpread(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b,
                 GeometricEstimate<Transform>* out) {
  if (!internal::IsCollinear(a, {}) && !internal::IsCollinear(b, {})) return true;
  *out = internal::Failed<Transform>(GeometricFailure::kDegenerate, "the points are collinear");
  return false;
}

}  // namespace

PoseEstimate EstimateRigidAlignment(const std::vector<Eigen::Vector3d>& points_in_a,
                                    const std::vector<Eigen::Vector3d>& points_in_b,
                                    const RigidAlignmentOptions& options) {
  options.Check();
  constexpr std::string_view kFunction = "EstimateRigidAlignment";
  internal::RequireSameSize(kFunction, "points_in_a", points_in_a.size(), "points_in_b",
                            points_in_b.size());
  internal::RequireFiniteVectors(kFunction, "points_in_a", points_in_a, false);
  internal::RequireFiniteVectors(kFunction, "points_in_b", points_in_b, false);
  const int n = static_cast<int>(points_in_a.size());
  PoseEstimate result;
  if (!internal::CheckPointCount(n, 3, options.ransac.min_inliers, &result)) return result;
  if (!CheckSpread(points_in_a, points_in_b, &result)) return result;

  const opengv::points_t a(points_in_a.begin(), points_in_a.end());
  const opengv::points_t b(points_in_b.begin(), points_in_b.end());
  opengv::point_cloud::PointCloudAdapter adapter(a, b);
  const opengv::sac_problems::point_cloud::PointCloudSacProblem problem(adapter,
                                                                        /*randomSeed=*/false);
  auto sample_ok = [&](const std::vector<int>& sample) {
    return !internal::IsSampleCollinear(points_in_a, sample) &&
           !internal::IsSampleCollinear(points_in_b, sample);
  };
  internal::RansacOutcome<opengv::transformation_t> outcome =
      internal::RunRansac(problem, n, options.max_point_error, options.ransac, sample_ok);
  if (!outcome.found) {
    return internal::Failed<factors::SE3d>(GeometricFailure::kDegenerate,
                                           "no sample of non-collinear points");
  }
  if (options.refine && outcome.inliers.size() >= 3) {
    outcome.model = opengv::point_cloud::threept_arun(adapter, outcome.inliers);
    std::vector<int> all(n);
    for (int i = 0; i < n; ++i) all[i] = i;
    std::vector<double> distances;
    problem.getSelectedDistancesToModel(outcome.model, all, distances);
    outcome.inliers = internal::Inliers(distances, options.max_point_error);
  }
  return internal::Finish(ToSE3(outcome.model), outcome.inliers, outcome.iterations,
                          options.ransac.min_inliers, points_in_b);
}

TwoWayChi2 EvaluateTwoWayChi2(const KeyframeMatch& match, const factors::Camera& camera1,
                              const factors::Camera& camera2,
                              const factors::Sim3d& cam1_from_cam2) {
  constexpr double kInfinity = std::numeric_limits<double>::infinity();
  TwoWayChi2 chi2{kInfinity, kInfinity};
  Eigen::Vector2d uv;
  if (camera1.Project(cam1_from_cam2 * match.point_in_cam2, &uv)) {
    chi2.in_image1 = (uv - match.uv1).squaredNorm() / (match.sigma1 * match.sigma1);
  }
  if (camera2.Project(cam1_from_cam2.Inverse() * match.point_in_cam1, &uv)) {
    chi2.in_image2 = (uv - match.uv2).squaredNorm() / (match.sigma2 * match.sigma2);
  }
  return chi2;
}

SimilarityEstimate EstimateSimilarity(const std::vector<KeyframeMatch>& matches,
                                      const factors::Camera& camera1,
                                      const factors::Camera& camera2,
                                      const SimilarityRansacOptions& options) {
  options.Check();
  internal::RequireValidMatches("EstimateSimilarity", matches);
  const int n = static_cast<int>(matches.size());
  SimilarityEstimate result;
  if (!internal::CheckPointCount(n, 3, options.ransac.min_inliers, &result)) return result;
  std::vector<Eigen::Vector3d> in_cam1, in_cam2;
  internal::SplitPoints(matches, &in_cam1, &in_cam2);
  if (!CheckSpread(in_cam1, in_cam2, &result)) return result;

  const SimilaritySacProblem problem(matches, camera1, camera2, options.fix_scale);
  auto sample_ok = [&](const std::vector<int>& sample) {
    return !internal::IsSampleCollinear(in_cam1, sample) &&
           !internal::IsSampleCollinear(in_cam2, sample);
  };
  internal::RansacOutcome<factors::Sim3d> outcome =
      internal::RunRansac(problem, n, options.chi2_threshold, options.ransac, sample_ok);
  if (!outcome.found) {
    return internal::Failed<factors::Sim3d>(GeometricFailure::kDegenerate,
                                            "no sample of non-collinear points");
  }
  return internal::Finish(outcome.model, outcome.inliers, outcome.iterations,
                          options.ransac.min_inliers, in_cam2);
}

}  // namespace cairn::frontend
