// The RANSAC loop behind geometric_solvers.h, over OpenGV sample-consensus problems, and the
// helpers every estimator shares (degeneracy, argument checks, result builders).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <random>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <ceres/problem.h>

#include <Eigen/Core>

#include "cairn/frontend/geometric_solvers.h"

namespace cairn::frontend::internal {

// sigma_2 / sigma_1 of the points' principal standard deviations (0 for fewer than 2 points or
// coincident points). `indices` selects the points; empty = all.
double SpreadRatio(const std::vector<Eigen::Vector3d>& points, const std::vector<int>& indices);
inline bool IsCollinear(const std::vector<Eigen::Vector3d>& points,
                        const std::vector<int>& indices) {
  return SpreadRatio(points, indices) < kCollinearRatio;
}

// Minimal samples are rejected as near-collinear below this spread ratio (stricter than
// kCollinearRatio: a thin triangle gives an ill-conditioned minimal solution).
inline constexpr double kSampleSpreadRatio = 1e-2;
inline bool IsSampleCollinear(const std::vector<Eigen::Vector3d>& points,
                              const std::vector<int>& sample) {
  return SpreadRatio(points, sample) < kSampleSpreadRatio;
}

// Throws std::invalid_argument "<function>: <name>[i] is not finite" (or "... is zero" when
// nonzero is asked) for the first bad vector.
void RequireFiniteVectors(std::string_view function, std::string_view name,
                          const std::vector<Eigen::Vector3d>& vectors, bool nonzero);
// Throws std::invalid_argument naming "<function>: matches[i]" for a non-finite point or pixel or
// a sigma that is not finite and positive.
void RequireValidMatches(std::string_view function, const std::vector<KeyframeMatch>& matches);
// Appends the matches' point_in_cam1 and point_in_cam2.
void SplitPoints(const std::vector<KeyframeMatch>& matches, std::vector<Eigen::Vector3d>* in_cam1,
                 std::vector<Eigen::Vector3d>* in_cam2);

// Throws "<function>: <name_a> has <n_a> entries but <name_b> has <n_b>" when they differ.
void RequireSameSize(std::string_view function, std::string_view name_a, std::size_t n_a,
                     std::string_view name_b, std::size_t n_b);

// A failed estimate with `failure` and `reason`.
template <typename Transform>
GeometricEstimate<Transform> Failed(GeometricFailure failure, const std::string& reason) {
  GeometricEstimate<Transform> estimate;
  estimate.failure = failure;
  estimate.reason = reason;
  return estimate;
}

// "<n> correspondences, <needed> needed (sample size <s>, min_inliers <m>)".
std::string TooFewPointsReason(int n, int needed, int sample_size, int min_inliers);

// False and *out = the kTooFewPoints failure when n < sample_size or n < min_inliers.
template <typename Transform>
bool CheckPointCount(int n, int sample_size, int min_inliers, GeometricEstimate<Transform>* out) {
  const int needed = std::max(sample_size, min_inliers);
  if (n >= needed) return true;
  *out = Failed<Transform>(GeometricFailure::kTooFewPoints,
                           TooFewPointsReason(n, needed, sample_size, min_inliers));
  return false;
}

// "<n> inliers, min_inliers <m>".
std::string TooFewInliersReason(std::size_t n, int min_inliers);

// The final checks of every estimator: kTooFewInliers below min_inliers, kDegenerate when the
// inliers' `points` are collinear, else success. The transform, inliers and iterations are kept
// in failures too (for reports).
template <typename Transform>
GeometricEstimate<Transform> Finish(const Transform& transform, const std::vector<int>& inliers,
                                    int iterations, int min_inliers,
                                    const std::vector<Eigen::Vector3d>& points) {
  GeometricEstimate<Transform> estimate;
  if (static_cast<int>(inliers.size()) < min_inliers) {
    estimate = Failed<Transform>(GeometricFailure::kTooFewInliers,
                                 TooFewInliersReason(inliers.size(), min_inliers));
  } else if (IsCollinear(points, inliers)) {
    estimate =
        Failed<Transform>(GeometricFailure::kDegenerate, "the inliers' points are collinear");
  } else {
    estimate.success = true;
    estimate.failure = GeometricFailure::kNone;
  }
  estimate.transform = transform;
  estimate.inliers = inliers;
  estimate.iterations = iterations;
  return estimate;
}

// Ceres problem options that borrow cost functions' losses and manifolds (stack objects).
ceres::Problem::Options BorrowingProblemOptions();
// Solves a small dense problem (DENSE_QR, one thread, silent) for at most max_iterations; adds
// the iterations run to *iterations (may be nullptr). False when Ceres reports the solution
// unusable.
bool SolveSmallProblem(ceres::Problem* problem, int max_iterations, int* iterations);

// Sorted indices i with distances[i] < threshold.
std::vector<int> Inliers(const std::vector<double>& distances, double threshold);

template <typename Model>
struct RansacOutcome {
  bool found = false;  // a hypothesis was scored
  Model model;
  std::vector<int> inliers;  // sorted, distance < threshold under `model`
  int iterations = 0;        // hypotheses scored
};

// RANSAC over `problem` (an OpenGV SampleConsensusProblem: getSampleSize,
// computeModelCoefficients, getSelectedDistancesToModel, all const) on correspondences
// 0..num_points-1 (num_points >= sample size). `sample_ok(sample)` rejects degenerate samples
// (up to 10 draws per hypothesis). Sampling: partial Fisher-Yates with rng() % range of
// std::mt19937(options.seed), the same sequence on every platform. See geometric_solvers.h.
template <typename Problem, typename SampleOk>
RansacOutcome<typename Problem::model_t> RunRansac(const Problem& problem, int num_points,
                                                   double threshold, const RansacOptions& options,
                                                   const SampleOk& sample_ok) {
  using Model = typename Problem::model_t;
  constexpr int kDrawsPerHypothesis = 10;
  RansacOutcome<Model> outcome;
  const int sample_size = problem.getSampleSize();
  std::mt19937 rng(options.seed);
  std::vector<int> all(num_points);
  std::iota(all.begin(), all.end(), 0);
  std::vector<int> shuffled = all;
  std::vector<int> sample(sample_size);
  std::vector<double> distances;
  Model model;
  int best_count = -1;
  double needed = std::numeric_limits<double>::infinity();
  const int max_attempts = kDrawsPerHypothesis * options.max_iterations;
  for (int attempt = 0; attempt < max_attempts && outcome.iterations < options.max_iterations &&
                        outcome.iterations < needed;
       ++attempt) {
    for (int i = 0; i < sample_size; ++i) {
      const int j = i + static_cast<int>(rng() % static_cast<uint32_t>(num_points - i));
      std::swap(shuffled[i], shuffled[j]);
    }
    std::copy(shuffled.begin(), shuffled.begin() + sample_size, sample.begin());
    if (!sample_ok(sample) || !problem.computeModelCoefficients(sample, model)) continue;
    ++outcome.iterations;
    distances.clear();
    problem.getSelectedDistancesToModel(model, all, distances);
    int count = 0;
    for (double d : distances) count += d < threshold ? 1 : 0;
    if (count <= best_count) continue;
    best_count = count;
    outcome.found = true;
    outcome.model = model;
    const double w = static_cast<double>(count) / num_points;
    const double p_fail =
        std::clamp(1.0 - std::pow(w, sample_size), std::numeric_limits<double>::epsilon(),
                   1.0 - std::numeric_limits<double>::epsilon());
    needed = std::log(1.0 - options.probability) / std::log(p_fail);
  }
  if (outcome.found) {
    distances.clear();
    problem.getSelectedDistancesToModel(outcome.model, all, distances);
    outcome.inliers = Inliers(distances, threshold);
  }
  return outcome;
}

}  // namespace cairn::frontend::internal
