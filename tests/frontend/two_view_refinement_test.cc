// RefineSimilarity (Sim(3), monocular) and RefineRigid (SE(3), metric) of geometric_solvers.h,
// section 4, on synthetic keyframe pairs with a known cam1_from_cam2: exact from a perturbed
// start without noise, within a stated tolerance with noise, every one of 50 % outliers rejected
// with >= 95 % of the inliers kept after RANSAC + refinement, clear failures for too few,
// collinear and hopeless input.
#include <cmath>
#include <ostream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "cairn/frontend/geometric_solvers.h"
#include "common/synthetic_geometry.h"

namespace cairn::frontend {
namespace {

struct RefinementCase {
  const char* name;
  bool rigid;    // RefineRigid (scale 1) instead of RefineSimilarity
  double scale;  // of the synthetic pair
};
// The case's name in test listings (instead of its bytes).
void PrintTo(const RefinementCase& c, std::ostream* os) { *os << c.name; }

// Either refinement, as a Sim(3) result.
struct Refined {
  bool success = false;
  GeometricFailure failure = GeometricFailure::kNone;
  std::string report;
  factors::Sim3d transform;
  std::vector<int> inliers;
};

class TwoViewRefinementTest : public ::testing::TestWithParam<RefinementCase> {
 protected:
  test::SyntheticKeyframePair Make(int n, double pixel_sigma, double point_sigma_ratio,
                                   double outliers, uint32_t seed, bool collinear = false) const {
    test::SyntheticKeyframePairOptions options;
    options.num_matches = n;
    options.scale = GetParam().scale;
    options.pixel_sigma = pixel_sigma;
    options.point_sigma_ratio = point_sigma_ratio;
    options.outlier_ratio = outliers;
    options.collinear = collinear;
    return test::MakeSyntheticKeyframePair(options, seed);
  }

  Refined Refine(const test::SyntheticKeyframePair& p, const factors::Sim3d& initial) const {
    const TwoViewRefinementOptions options;
    Refined r;
    if (GetParam().rigid) {
      const PoseEstimate e = RefineRigid(p.matches, camera_, camera_, initial.Rigid(), options);
      r = {e.success, e.failure, e.BriefReport(), factors::Sim3d(e.transform), e.inliers};
    } else {
      const SimilarityEstimate e = RefineSimilarity(p.matches, camera_, camera_, initial, options);
      r = {e.success, e.failure, e.BriefReport(), e.transform, e.inliers};
    }
    return r;
  }

  // The truth moved by 20 mrad, 5 cm and (Sim(3) only) 3 % of scale.
  factors::Sim3d Perturbed(const factors::Sim3d& truth) const {
    const factors::Sim3d delta(factors::SO3d::Exp(Eigen::Vector3d(0.012, -0.01, 0.012)),
                               Eigen::Vector3d(0.03, -0.03, 0.03), GetParam().rigid ? 1.0 : 1.03);
    return truth * delta;
  }

  static void ExpectNear(const Refined& r, const factors::Sim3d& truth, double rotation,
                         double translation, double scale) {
    ASSERT_TRUE(r.success) << r.report;
    EXPECT_LT(test::RotationError(r.transform.rotation(), truth.rotation()), rotation);
    EXPECT_LT((r.transform.translation() - truth.translation()).norm(), translation);
    EXPECT_LT(std::abs(r.transform.scale() / truth.scale() - 1.0), scale);
  }

  const factors::Camera camera_ = test::SyntheticPinhole();
};

TEST_P(TwoViewRefinementTest, ExactFromAPerturbedStart) {
  for (uint32_t seed = 1; seed <= 3; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const test::SyntheticKeyframePair p = Make(80, 0.0, 0.0, 0.0, seed);
    const Refined r = Refine(p, Perturbed(p.cam1_from_cam2));
    ExpectNear(r, p.cam1_from_cam2, 1e-6, 1e-6, 1e-6);
    EXPECT_EQ(r.inliers.size(), 80u);
  }
}

TEST_P(TwoViewRefinementTest, NoisyWithinTolerance) {
  // 1 px (x octave sigma), 0.5 % of the depth on both keyframes' points, 200 matches.
  for (uint32_t seed = 1; seed <= 3; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const test::SyntheticKeyframePair p = Make(200, 1.0, 0.005, 0.0, seed);
    const Refined r = Refine(p, Perturbed(p.cam1_from_cam2));
    ExpectNear(r, p.cam1_from_cam2, 2e-3, 0.01, 0.01);  // seen: 0.9 mrad, 6 mm, 0.7 %
    EXPECT_GE(r.inliers.size(), 190u);
  }
}

TEST_P(TwoViewRefinementTest, RansacThenRefinementRejectsEveryOneOfHalfOutliers) {
  for (uint32_t seed = 1; seed <= 5; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const test::SyntheticKeyframePair p = Make(200, 1.0, 0.005, 0.5, seed);
    SimilarityRansacOptions ransac;
    ransac.fix_scale = GetParam().rigid;
    const SimilarityEstimate start = EstimateSimilarity(p.matches, camera_, camera_, ransac);
    ASSERT_TRUE(start.success) << start.BriefReport();
    const Refined r = Refine(p, start.transform);
    ExpectNear(r, p.cam1_from_cam2, 3e-3, 0.02, 0.01);  // seen: 1.6 mrad, 11 mm, 0.5 %
    int kept = 0;
    for (int i : r.inliers) {
      EXPECT_FALSE(p.is_outlier[i]) << "outlier " << i << " accepted";
      kept += p.is_outlier[i] ? 0 : 1;
    }
    EXPECT_GE(kept, 95);
  }
}

TEST_P(TwoViewRefinementTest, TooFewPointsIsAClearFailure) {
  const test::SyntheticKeyframePair p = Make(10, 0.0, 0.0, 0.0, 1);
  const Refined r = Refine(p, p.cam1_from_cam2);
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.failure, GeometricFailure::kTooFewPoints) << r.report;
}

TEST_P(TwoViewRefinementTest, CollinearPointsAreDegenerate) {
  const test::SyntheticKeyframePair p = Make(60, 0.0, 0.0, 0.0, 1, /*collinear=*/true);
  const Refined r = Refine(p, Perturbed(p.cam1_from_cam2));
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.failure, GeometricFailure::kDegenerate) << r.report;
}

TEST_P(TwoViewRefinementTest, HopelessStartIsAFailureNotAnAnswer) {
  // Keyframe 2 turned by 90 degrees: no match agrees (most points project behind a camera).
  const test::SyntheticKeyframePair p = Make(60, 0.0, 0.0, 0.0, 1);
  const factors::Sim3d wrong =
      p.cam1_from_cam2 *
      factors::Sim3d(factors::SO3d::Exp(Eigen::Vector3d(0.0, M_PI / 2, 0.0)), {0, 0, 0}, 1.0);
  const Refined r = Refine(p, wrong);
  EXPECT_FALSE(r.success) << r.report;
  EXPECT_TRUE(r.failure == GeometricFailure::kTooFewInliers ||
              r.failure == GeometricFailure::kRefinementFailed)
      << r.report;
}

const RefinementCase kCases[] = {{"sim3", false, 1.8}, {"se3", true, 1.0}};
INSTANTIATE_TEST_SUITE_P(Groups, TwoViewRefinementTest, ::testing::ValuesIn(kCases),
                         [](const auto& info) { return std::string(info.param.name); });

TEST(TwoViewRefinementOptions, CheckNamesTheField) {
  TwoViewRefinementOptions options;
  options.first_iterations = 0;
  try {
    options.Check();
    ADD_FAILURE() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("TwoViewRefinementOptions.first_iterations"),
              std::string::npos)
        << e.what();
  }
  options = TwoViewRefinementOptions();
  options.chi2_threshold = std::nan("");
  EXPECT_THROW(options.Check(), std::invalid_argument);
}

TEST(TwoViewRefinementOptions, BadInitialScaleThrows) {
  const factors::Camera camera = test::SyntheticPinhole();
  const test::SyntheticKeyframePair p = test::MakeSyntheticKeyframePair({}, 1);
  EXPECT_THROW(RefineSimilarity(p.matches, camera, camera,
                                factors::Sim3d(factors::SO3d(), {0, 0, 0}, -1.0), {}),
               std::invalid_argument);
}

}  // namespace
}  // namespace cairn::frontend
