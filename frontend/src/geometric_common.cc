// Options checks, enum names, reports and the shared helpers of geometric_ransac.h.
#include <ceres/solver.h>

#include <Eigen/Eigenvalues>

#include "cairn/core/check.h"
#include "cairn/core/enum_names.h"
#include "cairn/core/strings.h"
#include "geometric_ransac.h"

namespace cairn::frontend {

namespace {

constexpr core::EnumNames<GeometricFailure, 5> kFailureNames(
    "geometric failure", {{{GeometricFailure::kNone, "none"},
                           {GeometricFailure::kTooFewPoints, "too few points"},
                           {GeometricFailure::kDegenerate, "degenerate"},
                           {GeometricFailure::kTooFewInliers, "too few inliers"},
                           {GeometricFailure::kRefinementFailed, "refinement failed"}}});
constexpr core::EnumNames<P3PSolver, 2> kP3PSolverNames("P3P solver",
                                                        {{{P3PSolver::kKneip, "kneip"},
                                                          {P3PSolver::kGao, "gao"}}});

}  // namespace

const char* ToString(GeometricFailure failure) { return kFailureNames.ToString(failure); }
const char* ToString(P3PSolver solver) { return kP3PSolverNames.ToString(solver); }
P3PSolver P3PSolverFromString(const std::string& name) { return kP3PSolverNames.FromString(name); }

template <typename Transform>
std::string GeometricEstimate<Transform>::BriefReport() const {
  if (success) {
    return core::StrCat("success: ", inliers.size(), " inliers, ", iterations, " iterations");
  }
  return core::StrCat("failure (", ToString(failure), "): ", reason);
}
template struct GeometricEstimate<factors::SE3d>;
template struct GeometricEstimate<factors::Sim3d>;

void RansacOptions::Check(std::string_view owner) const {
  const core::Checker check(std::string(owner) + ".ransac");
  check(max_iterations >= 1, "max_iterations must be >= 1, got ", max_iterations);
  check(probability > 0.0 && probability < 1.0, "probability must be in (0, 1), got ", probability);
  check(min_inliers >= 1, "min_inliers must be >= 1, got ", min_inliers);
}

void AbsolutePoseOptions::Check() const {
  const core::Checker check("AbsolutePoseOptions");
  check(solver == P3PSolver::kKneip || solver == P3PSolver::kGao, "solver is not a P3PSolver");
  check(max_angle_error > 0.0 && max_angle_error < M_PI / 2,
        "max_angle_error must be in (0, pi/2) radians, got ", max_angle_error);
  check(refine_rounds >= 1, "refine_rounds must be >= 1, got ", refine_rounds);
  check(refine_max_iterations >= 1, "refine_max_iterations must be >= 1, got ",
        refine_max_iterations);
  ransac.Check("AbsolutePoseOptions");
  check(ransac.min_inliers >= 4, "ransac.min_inliers must be >= 4 (the P3P sample), got ",
        ransac.min_inliers);
}

void RigidAlignmentOptions::Check() const {
  core::RequirePositive("RigidAlignmentOptions", "max_point_error", max_point_error);
  ransac.Check("RigidAlignmentOptions");
  core::Require(ransac.min_inliers >= 3,
                "RigidAlignmentOptions.ransac.min_inliers must be >= 3 (the sample), got ",
                ransac.min_inliers);
}

void SimilarityRansacOptions::Check() const {
  core::RequirePositive("SimilarityRansacOptions", "chi2_threshold", chi2_threshold);
  ransac.Check("SimilarityRansacOptions");
  core::Require(ransac.min_inliers >= 3,
                "SimilarityRansacOptions.ransac.min_inliers must be >= 3 (the sample), got ",
                ransac.min_inliers);
}

void TwoViewRefinementOptions::Check() const {
  const core::Checker check("TwoViewRefinementOptions");
  core::RequirePositive("TwoViewRefinementOptions", "chi2_threshold", chi2_threshold);
  check(first_iterations >= 1, "first_iterations must be >= 1, got ", first_iterations);
  check(second_iterations >= 0, "second_iterations must be >= 0, got ", second_iterations);
  check(min_inliers >= 3, "min_inliers must be >= 3, got ", min_inliers);
}

namespace internal {

double SpreadRatio(const std::vector<Eigen::Vector3d>& points, const std::vector<int>& indices) {
  const std::size_t n = indices.empty() ? points.size() : indices.size();
  if (n < 2) return 0.0;
  auto point = [&](std::size_t k) -> const Eigen::Vector3d& {
    return indices.empty() ? points[k] : points[indices[k]];
  };
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k < n; ++k) mean += point(k);
  mean /= static_cast<double>(n);
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::Vector3d d = point(k) - mean;
    scatter.noalias() += d * d.transpose();
  }
  // Eigenvalues in increasing order: the principal variances times n.
  const Eigen::Vector3d variances =
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(scatter, Eigen::EigenvaluesOnly).eigenvalues();
  if (!(variances(2) > 0.0)) return 0.0;
  return std::sqrt(std::max(variances(1), 0.0) / variances(2));
}

void RequireFiniteVectors(std::string_view function, std::string_view name,
                          const std::vector<Eigen::Vector3d>& vectors, bool nonzero) {
  for (std::size_t i = 0; i < vectors.size(); ++i) {
    core::Require(vectors[i].allFinite(), function, ": ", name, "[", i, "] is not finite");
    core::Require(!nonzero || vectors[i].squaredNorm() > 0.0, function, ": ", name, "[", i,
                  "] is zero");
  }
}

void RequireSameSize(std::string_view function, std::string_view name_a, std::size_t n_a,
                     std::string_view name_b, std::size_t n_b) {
  core::Require(n_a == n_b, function, ": ", name_a, " has ", n_a, " entries but ", name_b, " has ",
                n_b);
}

void RequireValidMatches(std::string_view function, const std::vector<KeyframeMatch>& matches) {
  for (std::size_t i = 0; i < matches.size(); ++i) {
    const KeyframeMatch& m = matches[i];
    core::Require(m.point_in_cam1.allFinite() && m.point_in_cam2.allFinite() && m.uv1.allFinite() &&
                      m.uv2.allFinite(),
                  function, ": matches[", i, "] has a non-finite point or pixel");
    core::Require(
        std::isfinite(m.sigma1) && m.sigma1 > 0 && std::isfinite(m.sigma2) && m.sigma2 > 0,
        function, ": matches[", i, "].sigma1 and sigma2 must be finite and > 0, got ", m.sigma1,
        " and ", m.sigma2);
  }
}

void SplitPoints(const std::vector<KeyframeMatch>& matches, std::vector<Eigen::Vector3d>* in_cam1,
                 std::vector<Eigen::Vector3d>* in_cam2) {
  for (const KeyframeMatch& m : matches) {
    in_cam1->push_back(m.point_in_cam1);
    in_cam2->push_back(m.point_in_cam2);
  }
}

std::string TooFewPointsReason(int n, int needed, int sample_size, int min_inliers) {
  return core::StrCat(n, " correspondences, ", needed, " needed (sample size ", sample_size,
                      ", min_inliers ", min_inliers, ")");
}

std::string TooFewInliersReason(std::size_t n, int min_inliers) {
  return core::StrCat(n, " inliers, min_inliers ", min_inliers);
}

ceres::Problem::Options BorrowingProblemOptions() {
  ceres::Problem::Options options;
  options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  return options;
}

bool SolveSmallProblem(ceres::Problem* problem, int max_iterations, int* iterations) {
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = max_iterations;
  options.num_threads = 1;
  options.logging_type = ceres::SILENT;
  options.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary summary;
  ceres::Solve(options, problem, &summary);
  if (iterations != nullptr) *iterations += static_cast<int>(summary.iterations.size());
  return summary.IsSolutionUsable();
}

std::vector<int> Inliers(const std::vector<double>& distances, double threshold) {
  std::vector<int> inliers;
  for (std::size_t i = 0; i < distances.size(); ++i) {
    if (distances[i] < threshold) inliers.push_back(static_cast<int>(i));
  }
  return inliers;
}

}  // namespace internal
}  // namespace cairn::frontend
