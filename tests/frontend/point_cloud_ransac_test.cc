// 3D-3D estimators of geometric_solvers.h (sections 2 and 3) with known answers: SE(3) by
// OpenGV's Arun problem on point clouds, and Sim(3) (and its fixed-scale variant) by the
// two-way reprojection test on synthetic keyframe pairs: exact without noise, within a stated
// tolerance with noise, 50 % outliers rejected with >= 95 % of the inliers kept, clear failures
// for too few and collinear points, bit-identical results for one seed.
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "cairn/frontend/geometric_solvers.h"
#include "common/synthetic_geometry.h"

namespace cairn::frontend {
namespace {

// ---- SE(3) point-cloud alignment -------------------------------------------------------------

struct CloudPair {
  factors::SE3d a_from_b;
  std::vector<Eigen::Vector3d> points_in_a, points_in_b;
  std::vector<bool> is_outlier;
};

// Points in a 10 m box; noise N(0, sigma^2) per axis on points_in_a; outliers moved >= 1 m.
CloudPair MakeClouds(int n, double sigma, double outlier_ratio, bool collinear, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> box(-5.0, 5.0);
  std::normal_distribution<double> noise(0.0, 1.0);
  CloudPair c;
  c.a_from_b = factors::SE3d(factors::SO3d::Exp(Eigen::Vector3d(0.3, -1.1, 0.7)),
                             Eigen::Vector3d(2.0, -1.0, 0.5));
  const int outliers = static_cast<int>(std::lround(outlier_ratio * n));
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d p_b = collinear ? Eigen::Vector3d(1, 2, 3) * box(rng) * 0.2
                                          : Eigen::Vector3d(box(rng), box(rng), box(rng));
    Eigen::Vector3d p_a = c.a_from_b * p_b;
    p_a += Eigen::Vector3d(noise(rng), noise(rng), noise(rng)) * sigma;
    const bool outlier = i < outliers;  // the first ones
    if (outlier) {
      Eigen::Vector3d moved;
      do {
        moved = Eigen::Vector3d(box(rng), box(rng), box(rng));
      } while ((moved - p_a).norm() < 1.0);
      p_a = moved;
    }
    c.points_in_a.push_back(p_a);
    c.points_in_b.push_back(p_b);
    c.is_outlier.push_back(outlier);
  }
  return c;
}

// Every outlier out and >= 95 % of the inliers kept.
template <typename Estimate>
void ExpectOutliersRejected(const Estimate& e, const std::vector<bool>& is_outlier) {
  int inliers_total = 0, kept = 0;
  for (bool outlier : is_outlier) inliers_total += outlier ? 0 : 1;
  for (int i : e.inliers) {
    EXPECT_FALSE(is_outlier[i]) << "outlier " << i << " accepted";
    kept += is_outlier[i] ? 0 : 1;
  }
  EXPECT_GE(kept, 0.95 * inliers_total) << kept << " of " << inliers_total;
}

TEST(RigidAlignment, ExactWithoutNoise) {
  const CloudPair c = MakeClouds(30, 0.0, 0.0, false, 1);
  const PoseEstimate e = EstimateRigidAlignment(c.points_in_a, c.points_in_b, {});
  ASSERT_TRUE(e.success) << e.BriefReport();
  EXPECT_LT(test::RotationError(e.transform.rotation(), c.a_from_b.rotation()), 1e-9);
  EXPECT_LT((e.transform.translation() - c.a_from_b.translation()).norm(), 1e-9);
  EXPECT_EQ(e.inliers.size(), 30u);
}

TEST(RigidAlignment, NoisyWithinTolerance) {
  // 1 cm per axis on 200 points in a 10 m box: within 2 mrad and 5 mm.
  const CloudPair c = MakeClouds(200, 0.01, 0.0, false, 2);
  const PoseEstimate e = EstimateRigidAlignment(c.points_in_a, c.points_in_b, {});
  ASSERT_TRUE(e.success) << e.BriefReport();
  EXPECT_LT(test::RotationError(e.transform.rotation(), c.a_from_b.rotation()), 2e-3);
  EXPECT_LT((e.transform.translation() - c.a_from_b.translation()).norm(), 5e-3);
  EXPECT_GE(e.inliers.size(), 195u);
}

TEST(RigidAlignment, RejectsEveryOneOfHalfOutliers) {
  for (uint32_t seed = 1; seed <= 5; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const CloudPair c = MakeClouds(200, 0.01, 0.5, false, seed);
    const PoseEstimate e = EstimateRigidAlignment(c.points_in_a, c.points_in_b, {});
    ASSERT_TRUE(e.success) << e.BriefReport();
    EXPECT_LT(test::RotationError(e.transform.rotation(), c.a_from_b.rotation()), 3e-3);
    ExpectOutliersRejected(e, c.is_outlier);
  }
}

TEST(RigidAlignment, TooFewAndCollinearPointsFail) {
  const CloudPair few = MakeClouds(2, 0.0, 0.0, false, 1);
  const PoseEstimate e = EstimateRigidAlignment(few.points_in_a, few.points_in_b, {});
  EXPECT_EQ(e.failure, GeometricFailure::kTooFewPoints) << e.BriefReport();
  const CloudPair line = MakeClouds(50, 0.0, 0.0, true, 1);
  const PoseEstimate d = EstimateRigidAlignment(line.points_in_a, line.points_in_b, {});
  EXPECT_FALSE(d.success);
  EXPECT_EQ(d.failure, GeometricFailure::kDegenerate) << d.BriefReport();
}

TEST(RigidAlignment, BadArgumentsThrow) {
  const CloudPair c = MakeClouds(20, 0.0, 0.0, false, 1);
  std::vector<Eigen::Vector3d> shorter(c.points_in_b.begin() + 1, c.points_in_b.end());
  EXPECT_THROW(EstimateRigidAlignment(c.points_in_a, shorter, {}), std::invalid_argument);
  RigidAlignmentOptions options;
  options.max_point_error = -1.0;
  EXPECT_THROW(EstimateRigidAlignment(c.points_in_a, c.points_in_b, options),
               std::invalid_argument);
}

// ---- Sim(3) with the two-way reprojection test ------------------------------------------------

test::SyntheticKeyframePairOptions Pair(int n, double scale, double pixel_sigma = 0.0,
                                        double point_sigma_ratio = 0.0, double outliers = 0.0,
                                        bool collinear = false) {
  test::SyntheticKeyframePairOptions options;
  options.num_matches = n;
  options.scale = scale;
  options.pixel_sigma = pixel_sigma;
  options.point_sigma_ratio = point_sigma_ratio;
  options.outlier_ratio = outliers;
  options.collinear = collinear;
  return options;
}

void ExpectSim3Near(const SimilarityEstimate& e, const factors::Sim3d& truth, double rotation,
                    double translation, double scale) {
  ASSERT_TRUE(e.success) << e.BriefReport();
  EXPECT_LT(test::RotationError(e.transform.rotation(), truth.rotation()), rotation);
  EXPECT_LT((e.transform.translation() - truth.translation()).norm(), translation);
  EXPECT_LT(std::abs(e.transform.scale() / truth.scale() - 1.0), scale);
}

TEST(SimilarityRansac, ExactWithoutNoise) {
  const factors::Camera camera = test::SyntheticPinhole();
  for (uint32_t seed = 1; seed <= 3; ++seed) {
    const test::SyntheticKeyframePair p = test::MakeSyntheticKeyframePair(Pair(60, 2.5), seed);
    const SimilarityEstimate e = EstimateSimilarity(p.matches, camera, camera, {});
    ExpectSim3Near(e, p.cam1_from_cam2, 1e-6, 1e-6, 1e-6);
    EXPECT_EQ(e.inliers.size(), 60u);
  }
}

TEST(SimilarityRansac, NoisyWithinTolerance) {
  // 1 px (x octave sigma) and 0.5 % of the depth on both keyframes' points: RANSAC's 3-point
  // hypothesis is within 20 mrad, 10 cm and 2 % of scale (seen: 10 mrad, 5 cm, 0.7 %; the
  // refinement does better, two_view_refinement_test.cc).
  const factors::Camera camera = test::SyntheticPinhole();
  for (uint32_t seed = 1; seed <= 3; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const test::SyntheticKeyframePair p =
        test::MakeSyntheticKeyframePair(Pair(200, 0.7, 1.0, 0.005), seed);
    const SimilarityEstimate e = EstimateSimilarity(p.matches, camera, camera, {});
    ExpectSim3Near(e, p.cam1_from_cam2, 0.02, 0.1, 0.02);
  }
}

// 0.5 px and 0.2 % of the depth: the 3-point hypotheses are good enough to keep >= 95 % (at 1 px
// and 0.5 %, RANSAC alone keeps 91-99 %; RefineSimilarity brings that back, see its test).
TEST(SimilarityRansac, RejectsEveryOneOfHalfOutliers) {
  const factors::Camera camera = test::SyntheticPinhole();
  for (uint32_t seed = 1; seed <= 5; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const test::SyntheticKeyframePair p =
        test::MakeSyntheticKeyframePair(Pair(200, 1.8, 0.5, 0.002, 0.5), seed);
    const SimilarityEstimate e = EstimateSimilarity(p.matches, camera, camera, {});
    ASSERT_TRUE(e.success) << e.BriefReport();
    ExpectOutliersRejected(e, p.is_outlier);
  }
}

TEST(SimilarityRansac, FixedScaleForMetricMaps) {
  const factors::Camera camera = test::SyntheticPinhole();
  const test::SyntheticKeyframePair p = test::MakeSyntheticKeyframePair(Pair(80, 1.0), 4);
  SimilarityRansacOptions options;
  options.fix_scale = true;
  const SimilarityEstimate e = EstimateSimilarity(p.matches, camera, camera, options);
  ExpectSim3Near(e, p.cam1_from_cam2, 1e-6, 1e-6, 1e-12);
  EXPECT_EQ(e.transform.scale(), 1.0);
}

TEST(SimilarityRansac, TooFewAndCollinearPointsFail) {
  const factors::Camera camera = test::SyntheticPinhole();
  const test::SyntheticKeyframePair few = test::MakeSyntheticKeyframePair(Pair(10, 2.0), 1);
  const SimilarityEstimate e = EstimateSimilarity(few.matches, camera, camera, {});
  EXPECT_EQ(e.failure, GeometricFailure::kTooFewPoints) << e.BriefReport();
  EXPECT_NE(e.reason.find("min_inliers 20"), std::string::npos) << e.reason;
  const test::SyntheticKeyframePair line =
      test::MakeSyntheticKeyframePair(Pair(60, 2.0, 0.0, 0.0, 0.0, true), 1);
  const SimilarityEstimate d = EstimateSimilarity(line.matches, camera, camera, {});
  EXPECT_FALSE(d.success);
  EXPECT_EQ(d.failure, GeometricFailure::kDegenerate) << d.BriefReport();
}

TEST(SimilarityRansac, OneSeedGivesBitIdenticalResults) {
  const factors::Camera camera = test::SyntheticPinhole();
  const test::SyntheticKeyframePair p =
      test::MakeSyntheticKeyframePair(Pair(200, 1.8, 1.0, 0.005, 0.4), 9);
  SimilarityRansacOptions options;
  options.ransac.seed = 1234;
  const SimilarityEstimate a = EstimateSimilarity(p.matches, camera, camera, options);
  const SimilarityEstimate b = EstimateSimilarity(p.matches, camera, camera, options);
  ASSERT_TRUE(a.success) << a.BriefReport();
  EXPECT_EQ(a.inliers, b.inliers);
  EXPECT_EQ(a.transform.Matrix(), b.transform.Matrix());
}

TEST(SimilarityRansac, TwoWayChi2IsScaledBySigma) {
  const factors::Camera camera = test::SyntheticPinhole();
  KeyframeMatch m;
  m.point_in_cam1 = Eigen::Vector3d(0.0, 0.0, 5.0);
  m.point_in_cam2 = Eigen::Vector3d(0.0, 0.0, 2.5);  // S = scale 2
  m.uv1 = Eigen::Vector2d(323.0, 244.0);             // 5 px off the image of S p2
  m.uv2 = Eigen::Vector2d(320.0, 240.0);
  m.sigma1 = 2.0;
  const TwoWayChi2 chi2 =
      EvaluateTwoWayChi2(m, camera, camera, factors::Sim3d(factors::SO3d(), {0, 0, 0}, 2.0));
  EXPECT_NEAR(chi2.in_image1, 25.0 / 4.0, 1e-12);
  EXPECT_NEAR(chi2.in_image2, 0.0, 1e-12);
  m.point_in_cam1.z() = -5.0;  // behind camera 2 after S^-1
  EXPECT_TRUE(std::isinf(
      EvaluateTwoWayChi2(m, camera, camera, factors::Sim3d(factors::SO3d(), {0, 0, 0}, 2.0))
          .in_image2));
}

TEST(SimilarityRansac, BadMatchThrowsNamingIt) {
  const factors::Camera camera = test::SyntheticPinhole();
  test::SyntheticKeyframePair p = test::MakeSyntheticKeyframePair(Pair(30, 1.0), 1);
  p.matches[7].sigma2 = 0.0;
  try {
    EstimateSimilarity(p.matches, camera, camera, {});
    ADD_FAILURE() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("EstimateSimilarity: matches[7]"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace cairn::frontend
