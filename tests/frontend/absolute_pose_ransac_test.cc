// Absolute pose through the project's OpenGV wrapper (geometric_solvers.h, section 1): P3P
// (Kneip, Gao) for a central camera and GP3P for a 3-camera rig, on synthetic correspondences
// with a known pose: exact without noise, within a stated tolerance with 1 px noise, every one
// of 50 % gross outliers rejected with >= 95 % of the inliers kept, clear failures for too few,
// collinear and all-outlier input, bit-identical results for one seed, and argument errors.
#include <cmath>
#include <ostream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "cairn/frontend/geometric_solvers.h"
#include "common/synthetic_geometry.h"

namespace cairn::frontend {
namespace {

using test::SyntheticAbsoluteOptions;
using test::SyntheticAbsoluteProblem;

SyntheticAbsoluteOptions Scene(int num_points, double pixel_sigma = 0.0, double outlier_ratio = 0.0,
                               bool collinear = false) {
  SyntheticAbsoluteOptions options;
  options.num_points = num_points;
  options.pixel_sigma = pixel_sigma;
  options.outlier_ratio = outlier_ratio;
  options.collinear = collinear;
  return options;
}

constexpr double kFocal = 500.0;  // pixels, the noise model of the synthetic bearings

// Central (one camera at the body origin) or a 3-camera rig.
struct SolverCase {
  const char* name;
  bool rig;
  P3PSolver solver;
};
// The case's name in test listings (instead of its bytes).
void PrintTo(const SolverCase& c, std::ostream* os) { *os << c.name; }

class AbsolutePoseTest : public ::testing::TestWithParam<SolverCase> {
 protected:
  SyntheticAbsoluteProblem Make(SyntheticAbsoluteOptions options, uint32_t seed) const {
    options.num_cameras = GetParam().rig ? 3 : 1;
    return test::MakeSyntheticAbsoluteProblem(options, seed);
  }
  AbsolutePoseOptions Options() const {
    AbsolutePoseOptions options;
    options.solver = GetParam().solver;
    options.max_angle_error = AngleFromPixels(4.0, kFocal);  // 4 sigma at 1 px
    return options;
  }
  PoseEstimate Solve(const SyntheticAbsoluteProblem& p, const AbsolutePoseOptions& options) const {
    if (GetParam().rig) {
      return EstimateRigAbsolutePose(p.bearings_in_cam, p.camera_indices, p.points_in_world,
                                     p.body_from_cam, options);
    }
    return EstimateAbsolutePose(p.bearings_in_cam, p.points_in_world, options);
  }
  static void ExpectPoseNear(const PoseEstimate& e, const factors::SE3d& truth, double rotation,
                             double translation) {
    ASSERT_TRUE(e.success) << e.BriefReport();
    EXPECT_LT(test::RotationError(e.transform.rotation(), truth.rotation()), rotation);
    EXPECT_LT((e.transform.translation() - truth.translation()).norm(), translation);
  }
};

TEST_P(AbsolutePoseTest, ExactWithoutNoise) {
  for (uint32_t seed = 1; seed <= 5; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const SyntheticAbsoluteProblem p = Make(Scene(40), seed);
    const PoseEstimate e = Solve(p, Options());
    ExpectPoseNear(e, p.world_from_body, 1e-6, 1e-6);
    EXPECT_EQ(e.inliers.size(), 40u);
    EXPECT_EQ(e.failure, GeometricFailure::kNone);
    EXPECT_EQ(e.reason, "");
  }
}

TEST_P(AbsolutePoseTest, NoisyWithinTolerance) {
  // 200 points at 2-10 m, 1 px at 500 px: the refined pose within 1.5 mrad and 1 cm (seen: at
  // most 0.7 mrad and 4 mm).
  for (uint32_t seed = 1; seed <= 5; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const SyntheticAbsoluteProblem p = Make(Scene(200, 1.0), seed);
    const PoseEstimate e = Solve(p, Options());
    ExpectPoseNear(e, p.world_from_body, 1.5e-3, 0.01);
    EXPECT_GE(e.inliers.size(), 190u);
  }
}

TEST_P(AbsolutePoseTest, RefinementReducesTheErrorOfRansac) {
  double error_ransac = 0.0, error_refined = 0.0;
  for (uint32_t seed = 1; seed <= 10; ++seed) {
    const SyntheticAbsoluteProblem p = Make(Scene(200, 1.0), seed);
    AbsolutePoseOptions options = Options();
    options.refine = false;
    const PoseEstimate raw = Solve(p, options);
    const PoseEstimate refined = Solve(p, Options());
    ASSERT_TRUE(raw.success && refined.success);
    error_ransac += (raw.transform.translation() - p.world_from_body.translation()).norm();
    error_refined += (refined.transform.translation() - p.world_from_body.translation()).norm();
  }
  EXPECT_LT(error_refined, 0.5 * error_ransac);
}

TEST_P(AbsolutePoseTest, RejectsEveryOneOfHalfOutliers) {
  for (uint32_t seed = 1; seed <= 5; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const SyntheticAbsoluteProblem p = Make(Scene(300, 1.0, 0.5), seed);
    const PoseEstimate e = Solve(p, Options());
    ExpectPoseNear(e, p.world_from_body, 3e-3, 0.015);  // seen: 1.3 mrad, 5 mm
    int kept = 0;
    for (int i : e.inliers) {
      EXPECT_FALSE(p.is_outlier[i]) << "outlier " << i << " accepted";
      ++kept;
    }
    EXPECT_GE(kept, 0.95 * 150);
  }
}

TEST_P(AbsolutePoseTest, TooFewPointsIsAClearFailure) {
  const SyntheticAbsoluteProblem p = Make(Scene(3), 1);
  const PoseEstimate e = Solve(p, Options());
  EXPECT_FALSE(e.success);
  EXPECT_EQ(e.failure, GeometricFailure::kTooFewPoints);
  EXPECT_NE(e.reason.find("3 correspondences"), std::string::npos) << e.reason;
  // Enough for the sample, not for min_inliers.
  const PoseEstimate e10 = Solve(Make(Scene(10), 1), Options());
  EXPECT_EQ(e10.failure, GeometricFailure::kTooFewPoints) << e10.BriefReport();
}

TEST_P(AbsolutePoseTest, CollinearPointsAreDegenerate) {
  const SyntheticAbsoluteProblem p = Make(Scene(50, 0.0, 0.0, true), 1);
  const PoseEstimate e = Solve(p, Options());
  EXPECT_FALSE(e.success);
  EXPECT_EQ(e.failure, GeometricFailure::kDegenerate) << e.BriefReport();
}

TEST_P(AbsolutePoseTest, OnlyOutliersGiveTooFewInliers) {
  const SyntheticAbsoluteProblem p = Make(Scene(60, 0.0, 1.0), 3);
  const PoseEstimate e = Solve(p, Options());
  EXPECT_FALSE(e.success);
  EXPECT_EQ(e.failure, GeometricFailure::kTooFewInliers) << e.BriefReport();
}

TEST_P(AbsolutePoseTest, OneSeedGivesBitIdenticalResults) {
  const SyntheticAbsoluteProblem p = Make(Scene(200, 1.0, 0.5), 7);
  AbsolutePoseOptions options = Options();
  options.ransac.seed = 42;
  const PoseEstimate a = Solve(p, options);
  const PoseEstimate b = Solve(p, options);
  ASSERT_TRUE(a.success);
  EXPECT_EQ(a.inliers, b.inliers);
  EXPECT_EQ(a.iterations, b.iterations);
  EXPECT_EQ(a.transform.Matrix(), b.transform.Matrix());  // exact equality
}

const SolverCase kCases[] = {
    {"kneip", false, P3PSolver::kKneip},
    {"gao", false, P3PSolver::kGao},
    {"gp3p_rig", true, P3PSolver::kKneip},
};
INSTANTIATE_TEST_SUITE_P(Solvers, AbsolutePoseTest, ::testing::ValuesIn(kCases),
                         [](const auto& info) { return std::string(info.param.name); });

TEST(AbsolutePoseArguments, BadInputThrowsNamingTheField) {
  const SyntheticAbsoluteProblem p = test::MakeSyntheticAbsoluteProblem(Scene(20), 1);
  const AbsolutePoseOptions options;
  std::vector<Eigen::Vector3d> short_points(p.points_in_world.begin(), p.points_in_world.end() - 1);
  EXPECT_THROW(
      {
        try {
          EstimateAbsolutePose(p.bearings_in_cam, short_points, options);
        } catch (const std::invalid_argument& e) {
          EXPECT_NE(std::string(e.what()).find("EstimateAbsolutePose: bearings_in_cam has 20"),
                    std::string::npos)
              << e.what();
          throw;
        }
      },
      std::invalid_argument);
  std::vector<Eigen::Vector3d> zero = p.bearings_in_cam;
  zero[4].setZero();
  EXPECT_THROW(EstimateAbsolutePose(zero, p.points_in_world, options), std::invalid_argument);
  std::vector<Eigen::Vector3d> nan_points = p.points_in_world;
  nan_points[2].x() = std::nan("");
  EXPECT_THROW(EstimateAbsolutePose(p.bearings_in_cam, nan_points, options), std::invalid_argument);
  std::vector<int> cameras(p.bearings_in_cam.size(), 0);
  cameras[5] = 1;  // only camera 0 exists
  EXPECT_THROW(EstimateRigAbsolutePose(p.bearings_in_cam, cameras, p.points_in_world,
                                       {factors::SE3d()}, options),
               std::invalid_argument);
}

TEST(AbsolutePoseArguments, OptionsCheckNamesTheField) {
  AbsolutePoseOptions options;
  options.max_angle_error = 0.0;
  EXPECT_THROW(options.Check(), std::invalid_argument);
  options = AbsolutePoseOptions();
  options.ransac.probability = 1.0;
  try {
    options.Check();
    ADD_FAILURE() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("AbsolutePoseOptions.ransac.probability"),
              std::string::npos)
        << e.what();
  }
  options = AbsolutePoseOptions();
  options.ransac.min_inliers = 3;
  EXPECT_THROW(options.Check(), std::invalid_argument);
}

TEST(AbsolutePoseArguments, PixelToAngleConversion) {
  EXPECT_DOUBLE_EQ(AngleFromPixels(2.0, 500.0), std::atan(2.0 / 500.0));
  EXPECT_NEAR(AngleFromPixels(2.0, 500.0), 4.0e-3, 3e-8);
  EXPECT_NEAR(AbsolutePoseOptions().max_angle_error, AngleFromPixels(std::sqrt(5.991), 458.0),
              1e-5);
  EXPECT_EQ(P3PSolverFromString("gao"), P3PSolver::kGao);
  EXPECT_STREQ(ToString(P3PSolver::kKneip), "kneip");
  EXPECT_THROW(P3PSolverFromString("epnp"), std::invalid_argument);
}

}  // namespace
}  // namespace cairn::frontend
